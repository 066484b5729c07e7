// SPDX-License-Identifier: MIT OR Apache-2.0
//! Optimal one-to-one assignment of detections to tracks: the Kuhn–Munkres (Hungarian)
//! algorithm of the `pathfinding` crate, wrapped for rectangular score matrices with a gate.

use pathfinding::kuhn_munkres::kuhn_munkres;
use pathfinding::matrix::Matrix;

/// Scores are quantised to integers for `kuhn_munkres` (it needs `Ord` weights). A step of
/// 1e-6 is far below any IoU difference that matters, and a total stays far from `i64::MAX`
/// for any matrix this module is given (at most a few thousand rows).
const SCALE: f64 = 1e6;

/// The maximum-total-score matching between `rows` and `cols` over the pairs whose score is at
/// least `gate` (scores are in [0, 1]; NaN never matches). `score` is row-major
/// (`rows x cols`). Returns `(row, col)` pairs sorted by row.
///
/// Pairs below the gate get weight 0, so a best full assignment over the gated weights is a
/// best matching over the allowed pairs once its zero-weight pairs are dropped.
pub fn assign_max(score: &[f32], rows: usize, cols: usize, gate: f32) -> Vec<(usize, usize)> {
    if rows == 0 || cols == 0 || score.len() != rows * cols {
        return Vec::new();
    }
    let weight = |r: usize, c: usize| -> i64 {
        match score.get(r * cols + c) {
            Some(&s) if s >= gate && s > 0.0 => (f64::from(s.min(1.0)) * SCALE).round() as i64,
            _ => 0,
        }
    };
    // Rows and columns without any allowed pair cannot be matched: leaving them out keeps the
    // O(n^2 m) solver on the few tracks and detections that overlap at all.
    let live_rows: Vec<usize> = (0..rows)
        .filter(|&r| (0..cols).any(|c| weight(r, c) > 0))
        .collect();
    let live_cols: Vec<usize> = (0..cols)
        .filter(|&c| live_rows.iter().any(|&r| weight(r, c) > 0))
        .collect();
    let (nr, nc) = (live_rows.len(), live_cols.len());
    if nr == 0 || nc == 0 {
        return Vec::new();
    }
    let at = |i: usize, j: usize| weight(live_rows[i], live_cols[j]);
    // kuhn_munkres needs rows <= columns (it asserts it): transpose when there are more rows.
    let transposed = nr > nc;
    let m = if transposed {
        Matrix::from_fn(nc, nr, |(j, i)| at(i, j))
    } else {
        Matrix::from_fn(nr, nc, |(i, j)| at(i, j))
    };
    let (_, assignment) = kuhn_munkres(&m);
    let mut pairs: Vec<(usize, usize)> = assignment
        .into_iter()
        .enumerate()
        .map(|(a, b)| if transposed { (b, a) } else { (a, b) })
        .map(|(i, j)| (live_rows[i], live_cols[j]))
        .filter(|&(r, c)| weight(r, c) > 0)
        .collect();
    pairs.sort_unstable();
    pairs
}

#[cfg(test)]
mod tests {
    use super::*;
    use rand::{Rng, SeedableRng};
    use rand_xoshiro::Xoshiro256PlusPlus;

    /// The best total over every partial matching of allowed pairs, by enumeration.
    fn brute_force(score: &[f32], rows: usize, cols: usize, gate: f32) -> f64 {
        fn go(
            r: usize,
            used: &mut Vec<bool>,
            score: &[f32],
            rows: usize,
            cols: usize,
            gate: f32,
        ) -> f64 {
            if r == rows {
                return 0.0;
            }
            // row r unmatched
            let mut best = go(r + 1, used, score, rows, cols, gate);
            for c in 0..cols {
                let s = score[r * cols + c];
                if !used[c] && s >= gate && s > 0.0 {
                    used[c] = true;
                    best = best.max(f64::from(s) + go(r + 1, used, score, rows, cols, gate));
                    used[c] = false;
                }
            }
            best
        }
        go(0, &mut vec![false; cols], score, rows, cols, gate)
    }

    #[test]
    fn equals_brute_force_on_random_matrices() {
        let mut rng = Xoshiro256PlusPlus::seed_from_u64(11);
        for case in 0..2000 {
            let rows = rng.random_range(0..=6);
            let cols = rng.random_range(0..=6);
            let gate = [0.0, 0.3, 0.5][case % 3];
            // sparse, IoU-like matrices: most pairs do not overlap at all
            let score: Vec<f32> = (0..rows * cols)
                .map(|_| {
                    if rng.random::<f32>() < 0.4 {
                        0.0
                    } else {
                        rng.random::<f32>()
                    }
                })
                .collect();
            let pairs = assign_max(&score, rows, cols, gate);
            let mut seen_r = vec![false; rows];
            let mut seen_c = vec![false; cols];
            let mut total = 0.0f64;
            for &(r, c) in &pairs {
                assert!(!seen_r[r] && !seen_c[c], "one-to-one");
                seen_r[r] = true;
                seen_c[c] = true;
                let s = score[r * cols + c];
                assert!(s >= gate && s > 0.0, "gated pair {s} < {gate}");
                total += f64::from(s);
            }
            let best = brute_force(&score, rows, cols, gate);
            // quantisation to 1e-6 per pair
            assert!(
                (total - best).abs() < 1e-5,
                "case {case}: {rows}x{cols} gate {gate}: {total} vs brute force {best}"
            );
        }
    }

    #[test]
    fn empty_mismatched_and_nan_inputs_match_nothing() {
        assert!(assign_max(&[], 0, 5, 0.3).is_empty());
        assert!(assign_max(&[], 5, 0, 0.3).is_empty());
        assert!(assign_max(&[0.9; 3], 2, 2, 0.3).is_empty());
        assert_eq!(
            assign_max(&[f32::NAN, 0.9, f32::INFINITY, f32::NAN], 2, 2, 0.3),
            vec![(0, 1), (1, 0)]
        );
        assert!(assign_max(&[f32::NAN; 4], 2, 2, 0.0).is_empty());
    }
}
