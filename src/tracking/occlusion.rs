// SPDX-License-Identifier: MIT OR Apache-2.0
//! The occlusion step (eq. 12-15 and 23): with α fixed, the support S minimises
//!
//! ```text
//! Σ_i (η − ½ r_i²) S_i + ς ‖Θ S‖₁,    r = y − D α,
//! ```
//!
//! an Ising MRF on the 4-connected template grid, solved exactly by a min-cut.
//! η is raised to `max(η, 4.5 σ_r²)` (§III.B.2); since `½ r² > 4.5 σ²` ⇔ `|r| > 3σ`, a pixel is
//! occluded when its residual is a 3σ outlier, unless smoothness outweighs it. η starts at 0 for
//! each candidate and can only rise over the α/S rounds (the paper says "in each frame" without
//! saying of which residual; per candidate keeps every particle's mask independent).
//! The smoothness ς is `occlusion_smoothness · η`: the paper sets ς constant without a value, and
//! tying it to η keeps the trade-off independent of the patch's contrast.

use super::graphcut::{grid_min_cut, Graph};

/// `max(η, 4.5 σ_r²)` with σ_r² the variance of the residual.
pub fn raise_eta(eta: f32, residual: &[f32]) -> f32 {
    let n = residual.len().max(1) as f32;
    let mean = residual.iter().sum::<f32>() / n;
    let var = residual.iter().map(|r| (r - mean).powi(2)).sum::<f32>() / n;
    eta.max(4.5 * var)
}

/// Unary costs `η − ½ r_i²` of setting `S_i = 1`.
pub fn unary_terms(residual: &[f32], eta: f32, out: &mut [f32]) {
    for (u, r) in out.iter_mut().zip(residual) {
        *u = eta - 0.5 * r * r;
    }
}

/// Solves eq. 23 on a `side x side` grid; returns the number of occluded pixels.
pub fn occlusion_mask(
    graph: &mut Graph,
    side: usize,
    residual: &[f32],
    eta: f32,
    smoothness: f32,
    unary: &mut [f32],
    mask: &mut [bool],
) -> usize {
    unary_terms(residual, eta, unary);
    grid_min_cut(graph, side, side, unary, smoothness * eta, mask);
    mask.iter().filter(|&&m| m).count()
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn eta_is_four_and_a_half_variances_and_never_falls() {
        let r = [1.0, -1.0, 1.0, -1.0];
        assert!((raise_eta(0.0, &r) - 4.5).abs() < 1e-6);
        assert_eq!(raise_eta(10.0, &r), 10.0);
    }

    #[test]
    fn a_block_of_large_residuals_is_masked_and_isolated_noise_only_without_smoothness() {
        let side = 16;
        let mut r = vec![0.01f32; side * side];
        for y in 4..8 {
            for x in 6..10 {
                r[y * side + x] = 0.5;
            }
        }
        r[0] = 0.4; // an isolated 3σ outlier
        let eta = raise_eta(0.0, &r);
        let mut g = Graph::new(side * side, 4 * side * side);
        let mut unary = vec![0.0; side * side];
        let mut mask = vec![false; side * side];
        let n = occlusion_mask(&mut g, side, &r, eta, 0.2, &mut unary, &mut mask);
        assert_eq!(n, 16);
        assert!(!mask[0]);
        assert!(mask[5 * side + 8]);
        let n0 = occlusion_mask(&mut g, side, &r, eta, 0.0, &mut unary, &mut mask);
        assert_eq!(n0, 17);
        assert!(mask[0]);
    }
}
