// SPDX-License-Identifier: MIT OR Apache-2.0
//! Extension `exact_coding`: the coefficient problem of eq. 17, the one [`super::apg`] solves,
//! solved exactly by an active set instead of by a capped number of APG iterations.
//!
//! With α ≥ 0 the ℓ1 term is linear, so eq. 17 in Gram form is a non-negative quadratic
//! program,
//!
//! ```text
//! min_α  ½ αᵀHα − bᵀα   s.t. α ≥ 0,    H = G + 2γI,   b = c − λ1 + 2γα₀
//! ```
//!
//! (G = MᵀM, c = MᵀC as in `apg`; the constant ½CᵀC + γ‖α₀‖² is dropped). Lawson and Hanson's
//! active-set method in Bro and de Jong's Gram form: the passive set P (the non-zero
//! coefficients) grows by the most violated optimality condition; on P the problem is the
//! linear system `H_PP z = b_P`, and a step that would make a coefficient negative stops where
//! the first one reaches zero and drops it. The dictionary has a few dozen atoms and the
//! solutions a handful of non-zeros, so each solve is a few small Cholesky factorisations.
//!
//! Why: on the tracker's dictionaries APG hits its cap of 100 iterations on almost every
//! candidate (the positive templates are nearly parallel, so G is ill-conditioned), which made
//! it the largest part of a frame, and its result is then only near the minimiser. The
//! `paper` preset keeps APG (Algorithm 1).
//!
//! Stopped after 100 steps from α = 0, APG also regularises: like any early-stopped gradient
//! method it shrinks the code along the dictionary's weak directions, as a ridge would. The exact
//! minimiser of eq. 17 alone tracked worse (docs/RESULTS.md, "Notes moved from the code"), so the
//! exact solve takes that ridge explicitly, `+ μ‖α‖²` (extension `coding_ridge`), which adds `2μ`
//! to H's diagonal.
//!
//! The Cholesky factorisation is written out because it runs on a reused buffer for every
//! change of the passive set of every candidate: nalgebra's decompositions own their matrix
//! and would allocate each time.
//!
//! References: C. L. Lawson, R. J. Hanson, "Solving least squares problems", 1974, ch. 23;
//! R. Bro, S. de Jong, "A fast non-negativity-constrained least squares algorithm",
//! J. Chemometrics 11, 1997.

use super::apg::{self, ApgProblem, SolveReport, StopReason};

/// Per-thread working memory of [`solve`], so the particle loop does not allocate.
#[derive(Debug, Default, Clone)]
pub struct ActiveSetScratch {
    b: Vec<f32>,
    /// The negative gradient `b − Hα`.
    w: Vec<f32>,
    passive: Vec<bool>,
    /// Atoms refused because they are linearly dependent on the passive set.
    blocked: Vec<bool>,
    chol: Factor,
    z: Vec<f32>,
    /// `Gα`, for the reported objective.
    ga: Vec<f32>,
    /// The non-zero coefficients `(k, α_k)`, ascending in `k`.
    nz: Vec<(usize, f32)>,
}

/// Solves `p` plus the ridge `ridge · ‖α‖²` exactly, writing the minimiser into `alpha`.
/// `iterations` in the report counts the linear solves; its objective includes the ridge.
pub fn solve(
    p: &ApgProblem<'_>,
    ridge: f32,
    alpha: &mut [f32],
    s: &mut ActiveSetScratch,
) -> SolveReport {
    let n = p.n();
    alpha.iter_mut().for_each(|a| *a = 0.0);
    let finite = p.gram.len() == n * n
        && p.gram.iter().chain(p.corr).all(|v| v.is_finite())
        && (p.gamma == 0.0 || p.alpha0.len() == n);
    if n == 0 || !finite {
        return SolveReport {
            iterations: 0,
            reason: StopReason::Converged,
            objective: 0.5 * p.ctc,
        };
    }
    let two_gamma = 2.0 * p.gamma;
    let ridge = if ridge.is_finite() {
        ridge.max(0.0)
    } else {
        0.0
    };
    let diag = two_gamma + 2.0 * ridge;
    s.b.clear();
    s.b.extend((0..n).map(|i| {
        let t = if p.gamma > 0.0 {
            two_gamma * p.alpha0[i]
        } else {
            0.0
        };
        p.corr[i] - p.lambda + t
    }));
    let h = |i: usize, j: usize| p.gram[i * n + j] + if i == j { diag } else { 0.0 };
    for v in [&mut s.passive, &mut s.blocked] {
        v.clear();
        v.resize(n, false);
    }
    s.w.clear();
    s.w.extend_from_slice(&s.b);
    // a new H and b: no row of an earlier factor holds
    s.chol.start(n);
    // optimality to the rounding of the data: a gradient this small is zero
    let scale = s.b.iter().fold(0.0f32, |m, v| m.max(v.abs()));
    let tol = 1e-6 * scale.max(1e-12);
    let mut solves = 0;
    let mut reason = StopReason::MaxIterations;
    // Lawson-Hanson terminates in finitely many steps; the cap only guards against
    // rounding cycles
    for _ in 0..3 * n + 3 {
        let Some(j) = (0..n)
            .filter(|&i| !s.passive[i] && !s.blocked[i] && s.w[i] > tol)
            .max_by(|&a, &b| s.w[a].total_cmp(&s.w[b]).then(b.cmp(&a)))
        else {
            reason = StopReason::Converged;
            break;
        };
        s.passive[j] = true;
        let mut moved = false;
        for _ in 0..n + 1 {
            solves += 1;
            if !s.chol.solve(&h, &s.b, &s.passive, &mut s.z) {
                // H_PP is singular: the new atom is a combination of the passive ones and
                // cannot lower the objective further
                s.passive[j] = false;
                s.blocked[j] = true;
                break;
            }
            if s.z.iter().all(|&z| z > 0.0) {
                for (&i, &z) in s.chol.idx.iter().zip(&s.z) {
                    alpha[i] = z;
                }
                moved = true;
                break;
            }
            // step from α towards z until the first coefficient reaches zero
            let mut t = 1.0f32;
            for (&i, &z) in s.chol.idx.iter().zip(&s.z) {
                if z <= 0.0 {
                    let a = alpha[i];
                    let ti = if a - z > 0.0 { a / (a - z) } else { 0.0 };
                    t = t.min(ti);
                }
            }
            for (&i, &z) in s.chol.idx.iter().zip(&s.z) {
                alpha[i] += t * (z - alpha[i]);
                if alpha[i] <= 0.0 || (z <= 0.0 && alpha[i] <= 1e-12) {
                    alpha[i] = 0.0;
                    s.passive[i] = false;
                }
            }
            moved = true;
            if !s.passive.iter().any(|&v| v) {
                break;
            }
        }
        if moved {
            // a new point: atoms blocked against the old passive set may help again
            s.blocked.iter_mut().for_each(|b| *b = false);
        }
        // w = b − Hα over the few non-zero coefficients (in index order, as a full loop
        // that skips zeros would add them). A coefficient at a time over all of w, not an
        // entry of w at a time: the same subtractions in the same order for each entry, but
        // n independent ones in flight (and in vector lanes) instead of one chain that waits
        // on each. Column k of H is read as its row k: H is symmetric, and the tracker's
        // Gram matrices are so to the bit (each pair of entries is one product, or equal
        // products summed in the same order).
        s.nz.clear();
        s.nz.extend(
            alpha
                .iter()
                .enumerate()
                .filter(|(_, &a)| a != 0.0)
                .map(|(k, &a)| (k, a)),
        );
        s.w.copy_from_slice(&s.b);
        for &(k, a) in &s.nz {
            let wk = s.w[k];
            for (w, &g) in s.w.iter_mut().zip(&p.gram[k * n..(k + 1) * n]) {
                *w -= g * a;
            }
            // the diagonal's h(k, k) includes the ridge and the temporal term
            s.w[k] = wk - h(k, k) * a;
        }
    }
    SolveReport {
        iterations: solves,
        reason,
        objective: {
            s.ga.clear();
            s.ga.resize(n, 0.0);
            apg::matvec(p.gram, alpha, &mut s.ga);
            p.objective_with(alpha, &s.ga) + ridge * alpha.iter().map(|a| a * a).sum::<f32>()
        },
    }
}

/// The Cholesky factor `L Lᵀ = H_PP` of the last passive set, with `L⁻¹ b_P`, kept across the
/// solves of one [`solve`] call.
///
/// Row `r` of `L` (and of `L⁻¹ b_P`) depends only on the first `r + 1` passive indices, so a
/// new passive set that shares its first indices with the last one keeps those rows and
/// factors only the rest: the same operations on the same values for every row, so the same
/// bits as a factorisation from scratch, in a fraction of the work when an atom is added or
/// dropped late in the index order.
#[derive(Debug, Default, Clone)]
struct Factor {
    /// Row stride: the atom count, the largest passive set.
    n: usize,
    /// `L`, row `r` at `l[r*n..r*n+r+1]`.
    l: Vec<f32>,
    /// `L⁻¹ b_P`.
    fwd: Vec<f32>,
    /// The passive indices `l` and `fwd` were computed for.
    idx: Vec<usize>,
    /// Leading rows of `l` and `fwd` that are valid for `idx`.
    rows: usize,
}

impl Factor {
    /// Forgets every row: for a new `H` and `b` over `n` atoms. (Rows are written before
    /// they are read, so the buffers are only sized, not cleared.)
    fn start(&mut self, n: usize) {
        self.n = n;
        self.l.resize(n * n, 0.0);
        self.fwd.resize(n, 0.0);
        self.idx.clear();
        self.rows = 0;
    }

    /// Solves `H_PP z = b_P` on the passive indices (then in `self.idx`, ascending); false
    /// when `H_PP` is not numerically positive definite.
    fn solve(
        &mut self,
        h: &impl Fn(usize, usize) -> f32,
        b: &[f32],
        passive: &[bool],
        z: &mut Vec<f32>,
    ) -> bool {
        let n = self.n;
        if passive.len() != n {
            return false;
        }
        // the rows of the last factor whose passive indices are unchanged
        let kept = self.idx[..self.rows]
            .iter()
            .zip((0..n).filter(|&i| passive[i]))
            .take_while(|(a, b)| **a == *b)
            .count();
        self.idx.truncate(kept);
        self.idx.extend((0..n).filter(|&i| passive[i]).skip(kept));
        self.rows = kept;
        let (k, idx, l) = (self.idx.len(), &self.idx, &mut self.l);
        // L Lᵀ = H_PP, row by row, from the first row that changed; a pivot below 1e-6 of
        // its diagonal means dependence
        for r in kept..k {
            for c in 0..=r {
                let mut v = h(idx[r], idx[c]);
                for m in 0..c {
                    v -= l[r * n + m] * l[c * n + m];
                }
                if r == c {
                    let d = h(idx[r], idx[r]);
                    // NaN compares false: not positive definite either
                    let definite = v.is_finite() && v > 1e-6 * d.abs();
                    if !definite {
                        return false;
                    }
                    l[r * n + r] = v.sqrt();
                } else {
                    l[r * n + c] = v / l[c * n + c];
                }
            }
            // forward substitution of the same row
            let mut v = b[idx[r]];
            for m in 0..r {
                v -= l[r * n + m] * self.fwd[m];
            }
            self.fwd[r] = v / l[r * n + r];
            self.rows = r + 1;
        }
        // backward substitution
        z.clear();
        z.extend_from_slice(&self.fwd[..k]);
        for r in (0..k).rev() {
            let mut v = z[r];
            for m in r + 1..k {
                v -= l[m * n + r] * z[m];
            }
            z[r] = v / l[r * n + r];
        }
        z.iter().all(|v| v.is_finite())
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::tracking::apg::tests::{gram_form, Orthonormal};
    use crate::tracking::apg::{dot, spectral_norm, ApgScratch};
    use crate::tracking::rng::TrackerRng;

    /// Dictionary D (q x n, non-negative like image patches, each atom unit norm) and target
    /// y: its Gram `DᵀD`, `Dᵀy` and `yᵀy`. `near` mixes every atom with the first, so the
    /// atoms are nearly parallel as the tracker's positive templates are.
    fn problem(rng: &mut TrackerRng, q: usize, n: usize, near: f32) -> (Vec<f32>, Vec<f32>, f32) {
        let base: Vec<f32> = (0..q).map(|_| rng.uniform()).collect();
        let d: Vec<Vec<f32>> = (0..n)
            .map(|_| {
                let mut v: Vec<f32> = (0..q)
                    .map(|k| near * base[k] + (1.0 - near) * rng.uniform())
                    .collect();
                let s = dot(&v, &v).sqrt();
                v.iter_mut().for_each(|x| *x /= s);
                v
            })
            .collect();
        let mut y: Vec<f32> = (0..q)
            .map(|k| 0.7 * base[k] + 0.3 * rng.uniform())
            .collect();
        let s = dot(&y, &y).sqrt();
        y.iter_mut().for_each(|x| *x /= s);
        gram_form(&d, &y)
    }

    /// The minimum of eq. 17 by brute force: every support, its unconstrained minimiser by
    /// Gaussian elimination in f64, the best one that is non-negative.
    fn brute_force(p: &ApgProblem<'_>) -> f64 {
        let n = p.n();
        let mut best = f64::INFINITY;
        for set in 0u32..(1 << n) {
            let idx: Vec<usize> = (0..n).filter(|&i| set & (1 << i) != 0).collect();
            let k = idx.len();
            let mut m = vec![0.0f64; k * (k + 1)];
            for (r, &i) in idx.iter().enumerate() {
                for (c, &j) in idx.iter().enumerate() {
                    m[r * (k + 1) + c] =
                        p.gram[i * n + j] as f64 + if i == j { 2.0 * p.gamma as f64 } else { 0.0 };
                }
                m[r * (k + 1) + k] =
                    p.corr[i] as f64 - p.lambda as f64 + 2.0 * p.gamma as f64 * p.alpha0[i] as f64;
            }
            for col in 0..k {
                let piv = (col..k)
                    .max_by(|&a, &b| {
                        m[a * (k + 1) + col]
                            .abs()
                            .total_cmp(&m[b * (k + 1) + col].abs())
                    })
                    .unwrap();
                for c in 0..=k {
                    m.swap(col * (k + 1) + c, piv * (k + 1) + c);
                }
                let d = m[col * (k + 1) + col];
                for r in 0..k {
                    if r != col {
                        let f = m[r * (k + 1) + col] / d;
                        for c in 0..=k {
                            m[r * (k + 1) + c] -= f * m[col * (k + 1) + c];
                        }
                    }
                }
            }
            let mut a = vec![0.0f32; n];
            let mut ok = true;
            for (r, &i) in idx.iter().enumerate() {
                let v = m[r * (k + 1) + k] / m[r * (k + 1) + r];
                ok &= v >= 0.0 && v.is_finite();
                a[i] = v as f32;
            }
            if ok {
                best = best.min(p.objective(&a) as f64);
            }
        }
        best
    }

    #[test]
    fn matches_brute_force_over_every_support() {
        let mut rng = TrackerRng::new(3);
        let mut s = ActiveSetScratch::default();
        for trial in 0..60 {
            let n = 2 + trial % 7;
            let near = [0.0, 0.6, 0.95][trial % 3];
            let (g, c, ctc) = problem(&mut rng, 40, n, near);
            let a0: Vec<f32> = (0..n).map(|_| 0.3 * rng.uniform()).collect();
            let p = ApgProblem {
                gram: &g,
                corr: &c,
                ctc,
                gram_norm: 0.0,
                lambda: [1e-4, 0.01, 0.2][trial % 3],
                gamma: if trial % 2 == 0 { 0.0 } else { 1e-3 },
                alpha0: &a0,
            };
            let mut a = vec![0.0; n];
            let r = solve(&p, 0.0, &mut a, &mut s);
            let want = brute_force(&p);
            assert_eq!(r.reason, StopReason::Converged, "trial {trial}");
            assert!(a.iter().all(|&v| v >= 0.0));
            assert!(
                (r.objective as f64 - want).abs() <= 1e-5 * want.abs().max(1e-3),
                "trial {trial}: {} against the brute-force minimum {want}",
                r.objective
            );
        }
    }

    #[test]
    fn long_apg_comes_close_from_above_and_capped_apg_stays_above() {
        // the tracker's shape: 25 unit atoms, ten of them nearly parallel (the positives)
        let mut rng = TrackerRng::new(8);
        let (mut s, mut t) = (ActiveSetScratch::default(), ApgScratch::default());
        let mut norm = Vec::new();
        let mut capped_worse = 0;
        for trial in 0..20 {
            let n = 25;
            let (g, c, ctc) = problem(&mut rng, 256, n, 0.9);
            let a0 = vec![0.0; n];
            let p = ApgProblem {
                gram: &g,
                corr: &c,
                ctc,
                gram_norm: spectral_norm(&g, n, &mut norm),
                lambda: 1e-4,
                gamma: 0.0,
                alpha0: &a0,
            };
            let mut exact = vec![0.0; n];
            let r = solve(&p, 0.0, &mut exact, &mut s);
            let mut long = vec![0.0; n];
            let rl = apg::solve(&p, 200_000, 0.0, &mut long, &mut t);
            let mut short = vec![0.0; n];
            let rs = apg::solve(&p, 100, 1e-4, &mut short, &mut t);
            assert!(
                r.objective <= rl.objective + 1e-6,
                "trial {trial}: exact {} APG {}",
                r.objective,
                rl.objective
            );
            // APG in f32 stalls where the objective's rounding (it is ½CᵀC = ½ minus the
            // fit) hides its progress: close, never below
            assert!(
                (r.objective - rl.objective).abs() < 1e-2 * r.objective,
                "trial {trial}: exact {} APG {} {:?}",
                r.objective,
                rl.objective,
                rl
            );
            assert!(r.objective <= rs.objective + 1e-7);
            if rs.objective > r.objective + 1e-6 {
                capped_worse += 1;
            }
        }
        assert!(capped_worse > 0, "the test problems are too easy for APG");
    }

    #[test]
    fn orthonormal_dictionary_gives_non_negative_soft_threshold() {
        let o = Orthonormal::new();
        let mut s = ActiveSetScratch::default();
        for (lambda, gamma, ridge) in [
            (0.1f32, 0.0f32, 0.0f32),
            (0.2, 0.25, 0.0),
            (0.0, 1.0, 0.0),
            (0.1, 0.0, 0.05),
            (0.2, 0.25, 0.5),
        ] {
            let p = o.problem(lambda, gamma);
            let mut a = vec![0.0; Orthonormal::N];
            solve(&p, ridge, &mut a, &mut s);
            for (i, &ai) in a.iter().enumerate() {
                let want = o.solution(i, lambda, gamma, ridge);
                assert!((ai - want).abs() < 1e-6, "{i}: {ai} vs {want}");
            }
        }
    }

    #[test]
    fn duplicate_atoms_and_bad_numbers_do_not_break_it() {
        // two identical atoms: G is singular, the solution splits or picks one, the
        // objective is still the minimum
        let g = [1.0, 1.0, 0.2, 1.0, 1.0, 0.2, 0.2, 0.2, 1.0];
        let c = [0.8, 0.8, 0.3];
        let mut s = ActiveSetScratch::default();
        let p = ApgProblem {
            gram: &g,
            corr: &c,
            ctc: 1.0,
            gram_norm: 2.2,
            lambda: 1e-4,
            gamma: 0.0,
            alpha0: &[],
        };
        let mut a = [0.0; 3];
        let r = solve(&p, 0.0, &mut a, &mut s);
        let mut t = ApgScratch::default();
        let mut b = [0.0; 3];
        let rl = apg::solve(&p, 200_000, 1e-9, &mut b, &mut t);
        assert!(a.iter().all(|v| v.is_finite() && *v >= 0.0));
        assert!((r.objective - rl.objective).abs() < 1e-5, "{r:?} {rl:?}");
        // not a number in, zeros out
        let bad = [f32::NAN, 0.0, 0.0, 1.0];
        let p = ApgProblem {
            gram: &bad,
            corr: &[0.5, 0.5],
            alpha0: &[],
            ..p
        };
        let mut a = [1.0; 2];
        solve(&p, 0.0, &mut a, &mut s);
        assert_eq!(a, [0.0, 0.0]);
        // an empty dictionary
        let p = ApgProblem {
            gram: &[],
            corr: &[],
            ..p
        };
        assert_eq!(solve(&p, 0.0, &mut [], &mut s).iterations, 0);
    }

    mod properties {
        use super::*;
        use proptest::prelude::*;

        proptest! {
            #![proptest_config(ProptestConfig::with_cases(3000))]

            /// Any dictionary (duplicate, zero or tiny atoms included), any weights: the
            /// result is finite and non-negative, satisfies the optimality conditions, and is
            /// never worse than APG's.
            #[test]
            fn optimal_on_any_dictionary(
                atoms in proptest::collection::vec(
                    proptest::collection::vec(-1.0f32..1.0, 12), 1..10),
                dup in proptest::option::of(0usize..10),
                tiny in 0usize..3,
                y in proptest::collection::vec(-1.0f32..1.0, 12),
                lambda in prop_oneof![Just(0.0f32), 0.0f32..0.5],
                gamma in prop_oneof![Just(0.0f32), 0.0f32..1.0],
                a0 in proptest::collection::vec(0.0f32..1.0, 10),
            ) {
                let mut d = atoms;
                if let Some(k) = dup {
                    let k = k % d.len();
                    d.push(d[k].clone());
                }
                if tiny == 1 {
                    d[0].iter_mut().for_each(|v| *v *= 1e-6);
                } else if tiny == 2 {
                    d[0].iter_mut().for_each(|v| *v = 0.0);
                }
                let n = d.len();
                let (g, c, ctc) = gram_form(&d, &y);
                let a0: Vec<f32> = (0..n).map(|i| a0[i % a0.len()]).collect();
                let p = ApgProblem {
                    gram: &g,
                    corr: &c,
                    ctc,
                    gram_norm: spectral_norm(&g, n, &mut Vec::new()),
                    lambda,
                    gamma,
                    alpha0: &a0,
                };
                let mut a = vec![0.0; n];
                let r = solve(&p, 0.0, &mut a, &mut ActiveSetScratch::default());
                prop_assert!(a.iter().all(|v| v.is_finite() && *v >= 0.0));
                let mut b = vec![0.0; n];
                let ra = apg::solve(&p, 100, 1e-4, &mut b, &mut ApgScratch::default());
                let scale = 1.0 + p.ctc + a0.iter().map(|v| v * v).sum::<f32>();
                prop_assert!(
                    r.objective <= ra.objective + 1e-5 * scale,
                    "exact {} APG {}", r.objective, ra.objective
                );
                // optimality: zero gradient on the support, non-negative off it
                let cscale = c.iter().fold(1.0f32, |m, v| m.max(v.abs()));
                for i in 0..n {
                    let mut grad = p.lambda - c[i] + 2.0 * gamma * (a[i] - a0[i]);
                    for k in 0..n {
                        grad += g[i * n + k] * a[k];
                    }
                    if a[i] > 0.0 {
                        prop_assert!(grad.abs() < 1e-3 * cscale, "{i}: active gradient {grad}");
                    } else {
                        prop_assert!(grad > -1e-3 * cscale, "{i}: inactive gradient {grad}");
                    }
                }
            }

            /// A factor that keeps the rows a new passive set shares with the last one gives
            /// the bits of a factor made from scratch, through any sequence of passive sets
            /// (atoms added and dropped anywhere in the order, dependent sets that fail).
            #[test]
            fn kept_rows_give_the_factor_from_scratch(
                atoms in proptest::collection::vec(
                    proptest::collection::vec(-1.0f32..1.0, 6), 1..9),
                dup in proptest::option::of(0usize..9),
                b in proptest::collection::vec(-1.0f32..1.0, 10),
                sets in proptest::collection::vec(any::<u16>(), 1..12),
            ) {
                let mut d = atoms;
                if let Some(k) = dup {
                    let k = k % d.len();
                    d.push(d[k].clone());
                }
                let n = d.len();
                let (g, _, _) = gram_form(&d, &b[..6]);
                let h = |i: usize, j: usize| g[i * n + j];
                let mut kept = Factor::default();
                kept.start(n);
                let (mut z, mut z0) = (vec![], vec![]);
                for set in sets {
                    let passive: Vec<bool> = (0..n).map(|i| set & (1 << i) != 0).collect();
                    let mut fresh = Factor::default();
                    fresh.start(n);
                    let ok0 = fresh.solve(&h, &b, &passive, &mut z0);
                    let ok = kept.solve(&h, &b, &passive, &mut z);
                    prop_assert_eq!(ok, ok0);
                    let idx = kept.idx.clone();
                    prop_assert_eq!(&idx, &fresh.idx);
                    if ok {
                        let bits = |v: &[f32]| v.iter().map(|x| x.to_bits()).collect::<Vec<_>>();
                        prop_assert_eq!(bits(&z), bits(&z0));
                        // and it solves H_PP z = b_P (to the conditioning the pivot test allows)
                        for (r, &i) in idx.iter().enumerate() {
                            let hz: f64 = idx.iter().zip(&z).map(|(&j, &v)| h(i, j) as f64 * v as f64).sum();
                            let zmax = z.iter().fold(1.0f32, |m, v| m.max(v.abs())) as f64;
                            prop_assert!((hz - b[i] as f64).abs() < 1e-2 * zmax, "row {r}: {hz} against {}", b[i]);
                        }
                    }
                }
            }
        }
    }
}
