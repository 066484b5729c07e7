// SPDX-License-Identifier: MIT OR Apache-2.0
//! Coding one candidate patch: the α/S alternation of Algorithm 3 (lines 8-12) and the
//! reconstruction errors ε_p, ε_n that feed the likelihood (eq. 26).
//!
//! Masked pixels are left out of both the coding (Φ_S) and the errors, so an occluder costs a
//! candidate nothing beyond the pixels it hides. Everything is computed in Gram form: with
//! S = 0 the dictionary's `DᵀD` is reused as is; with a mask, `Φ_S(D)ᵀΦ_S(D) = DᵀD − Σ_{i∈S} dᵢdᵢᵀ`
//! costs only the masked pixels.

use std::time::{Duration, Instant};

use super::active_set::{self, ActiveSetScratch};
use super::apg::{self, spectral_norm, ApgProblem, ApgScratch, SolveReport};
use super::dictionary::Dictionary;
use super::graphcut::Graph;
use super::occlusion::{occlusion_mask, raise_eta};

/// What the coding of a candidate uses; derived once per frame from the parameters and model.
#[derive(Debug, Clone, Copy)]
pub struct CodingOptions {
    pub lambda: f32,
    /// Effective γ: 0 when the temporal term is off (model, frame 2, or after an update).
    pub gamma: f32,
    pub occlusion: bool,
    pub rounds: usize,
    pub smoothness: f32,
    pub apg_max_iters: usize,
    pub apg_tol: f32,
    /// Extension `exact_coding`: the active set instead of APG.
    pub exact: bool,
    /// Extension `coding_ridge`, used by the active set.
    pub ridge: f32,
}

/// Result of coding one candidate.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Coding {
    /// ‖Φ_S(y − Dp αp)‖.
    pub eps_p: f32,
    /// ‖Φ_S(y − Dn αn)‖.
    pub eps_n: f32,
    /// Occluded pixel count, ones(S).
    pub occluded: usize,
    /// APG solves run (α/S rounds).
    pub rounds: usize,
    /// The last APG report.
    pub report: SolveReport,
    /// APG iterations over all rounds.
    pub apg_iterations: usize,
    /// Time in the APG solves and in the S-step (residual + min-cut).
    pub apg_time: Duration,
    pub cut_time: Duration,
}

/// Per-thread working memory, so the particle loop does not allocate.
#[derive(Debug)]
pub struct CodingScratch {
    pub y: Vec<f32>,
    /// Free buffer of q values for callers (a reconstruction).
    pub rec: Vec<f32>,
    pub alpha: Vec<f32>,
    pub mask: Vec<bool>,
    corr: Vec<f32>,
    /// Unmasked `Dᵀy`, kept so a new mask starts from it instead of correlating again.
    corr0: Vec<f32>,
    gram: Vec<f32>,
    resid: Vec<f32>,
    unary: Vec<f32>,
    new_mask: Vec<bool>,
    pow: Vec<f32>,
    graph: Graph,
    apg: ApgScratch,
    exact: ActiveSetScratch,
}

impl CodingScratch {
    pub fn new(q: usize, n: usize) -> Self {
        CodingScratch {
            y: vec![0.0; q],
            rec: vec![0.0; q],
            alpha: vec![0.0; n],
            mask: vec![false; q],
            corr: vec![0.0; n],
            corr0: vec![0.0; n],
            gram: vec![0.0; n * n],
            resid: vec![0.0; q],
            unary: vec![0.0; q],
            new_mask: vec![false; q],
            pow: Vec::new(),
            graph: Graph::new(q, 2 * q),
            apg: ApgScratch::default(),
            exact: ActiveSetScratch::default(),
        }
    }

    /// Resizes the buffers for a dictionary of `n` atoms over `q` pixels (keeps `y`'s content
    /// when `q` is unchanged).
    fn fit(&mut self, q: usize, n: usize) {
        self.y.resize(q, 0.0);
        for v in [&mut self.resid, &mut self.unary] {
            v.resize(q, 0.0);
        }
        self.mask.resize(q, false);
        self.new_mask.resize(q, false);
        self.alpha.resize(n, 0.0);
        self.corr.resize(n, 0.0);
        self.corr0.resize(n, 0.0);
        self.gram.resize(n * n, 0.0);
    }
}

/// Codes the patch in `s.y` over `dict`; leaves α in `s.alpha` and S in `s.mask`.
pub fn code_candidate(
    dict: &Dictionary,
    opts: &CodingOptions,
    alpha0: &[f32],
    s: &mut CodingScratch,
) -> Coding {
    let n = dict.n();
    s.fit(dict.q, n);
    dict.correlate(&s.y, &mut s.corr0);
    s.corr.copy_from_slice(&s.corr0);
    let ctc0: f32 = s.y.iter().map(|v| v * v).sum();
    let mut ctc = ctc0;
    s.mask.iter_mut().for_each(|m| *m = false);
    let mut masked = false;
    let mut gram_norm = dict.gram_norm;
    let mut report;
    let mut rounds = 0;
    let mut occluded = 0;
    let mut eta = 0.0f32;
    let mut apg_time = Duration::ZERO;
    let mut apg_iterations = 0;
    let mut cut_time = Duration::ZERO;
    loop {
        rounds += 1;
        let t0 = Instant::now();
        let gram: &[f32] = if masked { &s.gram } else { &dict.gram };
        let problem = ApgProblem {
            gram,
            corr: &s.corr,
            ctc,
            gram_norm,
            lambda: opts.lambda,
            gamma: opts.gamma,
            alpha0,
        };
        report = if opts.exact {
            active_set::solve(&problem, opts.ridge, &mut s.alpha, &mut s.exact)
        } else {
            apg::solve(
                &problem,
                opts.apg_max_iters,
                opts.apg_tol,
                &mut s.alpha,
                &mut s.apg,
            )
        };
        let t1 = Instant::now();
        apg_time += t1 - t0;
        apg_iterations += report.iterations;
        if !opts.occlusion || rounds >= opts.rounds {
            break;
        }
        // S-step on the full residual y − Dα
        dict.reconstruct(&s.alpha, &mut s.resid);
        for (r, y) in s.resid.iter_mut().zip(&s.y) {
            *r = y - *r;
        }
        eta = raise_eta(eta, &s.resid);
        let count = occlusion_mask(
            &mut s.graph,
            dict.side,
            &s.resid,
            eta,
            opts.smoothness,
            &mut s.unary,
            &mut s.new_mask,
        );
        if s.new_mask == s.mask {
            cut_time += t1.elapsed();
            break;
        }
        std::mem::swap(&mut s.mask, &mut s.new_mask);
        occluded = count;
        // masked Gram, correlation and energy from the unmasked ones
        s.corr.copy_from_slice(&s.corr0);
        s.gram.copy_from_slice(&dict.gram);
        ctc = ctc0;
        // each masked pixel's values in every atom are one contiguous row of `by_pixel`
        let pixels = dict.by_pixel.chunks_exact(n.max(1)).zip(&s.y).zip(&s.mask);
        for ((col, &yi), _) in pixels.filter(|(_, &m)| m) {
            ctc -= yi * yi;
            for ((c, &da), g) in s.corr.iter_mut().zip(col).zip(s.gram.chunks_exact_mut(n)) {
                *c -= da * yi;
                for (g, &db) in g.iter_mut().zip(col) {
                    *g -= da * db;
                }
            }
        }
        ctc = ctc.max(0.0);
        // only APG's step needs it
        if !opts.exact {
            gram_norm = spectral_norm(&s.gram, n, &mut s.pow);
        }
        masked = true;
        cut_time += t1.elapsed();
    }
    let gram: &[f32] = if masked { &s.gram } else { &dict.gram };
    let eps_p = block_error(gram, n, &s.corr, ctc, &s.alpha, 0, dict.np);
    let eps_n = block_error(gram, n, &s.corr, ctc, &s.alpha, dict.np, n);
    Coding {
        eps_p,
        eps_n,
        occluded,
        rounds,
        report,
        apg_iterations,
        apg_time,
        cut_time,
    }
}

/// `‖C − M_B α_B‖` for the column block `B = lo..hi`, from the Gram form.
fn block_error(
    gram: &[f32],
    n: usize,
    corr: &[f32],
    ctc: f32,
    alpha: &[f32],
    lo: usize,
    hi: usize,
) -> f32 {
    let mut quad = 0.0;
    let mut lin = 0.0;
    for i in lo..hi {
        if alpha[i] == 0.0 {
            continue;
        }
        lin += alpha[i] * corr[i];
        for j in lo..hi {
            quad += alpha[i] * gram[i * n + j] * alpha[j];
        }
    }
    (ctc - 2.0 * lin + quad).max(0.0).sqrt()
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::tracking::geometry::{BBox, Pose};
    use crate::tracking::image::{warp_patch, LumaView, Plane};
    use crate::tracking::rng::TrackerRng;

    fn setup(nn: usize) -> (Plane, Dictionary, Pose) {
        let w = 160;
        let h = 120;
        let data: Vec<u8> = (0..w * h)
            .map(|i| {
                let (x, y) = (i % w, i / w);
                let inside = (60..100).contains(&x) && (40..80).contains(&y);
                if inside {
                    (200 - (x - 60) * 3) as u8
                } else {
                    ((x * 13 + y * 7) % 90) as u8
                }
            })
            .collect();
        let v = LumaView::from_u8(&data, w, h, w).unwrap();
        let mut p = Plane::default();
        Plane::decimate(&v, 1, &mut p);
        let st = Pose::from_box(&BBox::new(60.0, 40.0, 40.0, 40.0));
        let d = Dictionary::new(
            &p,
            &st,
            40.0,
            40.0,
            16,
            10,
            nn,
            4.0,
            8.0,
            30.0,
            &mut TrackerRng::new(3),
        );
        (p, d, st)
    }

    fn opts(occlusion: bool) -> CodingOptions {
        CodingOptions {
            lambda: 1e-4,
            gamma: 0.0,
            occlusion,
            rounds: 2,
            smoothness: 0.1,
            apg_max_iters: 500,
            apg_tol: 1e-6,
            exact: false,
            ridge: 0.0,
        }
    }

    #[test]
    fn errors_match_direct_reconstruction() {
        let (p, d, st) = setup(15);
        let mut s = CodingScratch::new(d.q, d.n());
        let off = Pose {
            cx: st.cx + 15.0,
            ..st
        };
        warp_patch(&p, &off, 40.0, 40.0, 16, &mut s.y);
        let c = code_candidate(&d, &opts(false), &vec![0.0; d.n()], &mut s);
        let mut ap = s.alpha.clone();
        ap[d.np..].iter_mut().for_each(|a| *a = 0.0);
        let mut rec = vec![0.0; d.q];
        d.reconstruct(&ap, &mut rec);
        let direct: f32 =
            s.y.iter()
                .zip(&rec)
                .map(|(a, b)| (a - b).powi(2))
                .sum::<f32>()
                .sqrt();
        assert!((direct - c.eps_p).abs() < 1e-3, "{direct} vs {}", c.eps_p);
    }

    /// The positives-only dictionary of `setup` and, in the scratch, the target's patch with a
    /// bright 4x4 block painted on it (6% of the patch: η = 4.5σ² only flags occluders below
    /// ~12%, since a larger one inflates σ itself). Negatives could absorb the occluder; the
    /// positives alone cannot explain it.
    fn occluded_target() -> (Dictionary, CodingScratch) {
        let (p, d, st) = setup(0);
        let mut s = CodingScratch::new(d.q, d.n());
        warp_patch(&p, &st, 40.0, 40.0, 16, &mut s.y);
        for y in 4..8 {
            for x in 4..8 {
                s.y[y * 16 + x] = 0.15;
            }
        }
        crate::tracking::image::normalise(&mut s.y);
        (d, s)
    }

    #[test]
    fn the_target_is_coded_by_positives_and_an_occluder_is_masked() {
        let (p, d, st) = setup(15);
        let mut s = CodingScratch::new(d.q, d.n());
        warp_patch(&p, &st, 40.0, 40.0, 16, &mut s.y);
        let c = code_candidate(&d, &opts(false), &vec![0.0; d.n()], &mut s);
        assert!(c.eps_p < 0.05, "{c:?}");
        assert!(c.eps_p < c.eps_n);
        // the S-step on the positives alone (`occluded_target`)
        let (d, mut s) = occluded_target();
        let plain = code_candidate(&d, &opts(false), &vec![0.0; d.n()], &mut s);
        let occ = code_candidate(&d, &opts(true), &vec![0.0; d.n()], &mut s);
        assert!((12..=24).contains(&occ.occluded), "{occ:?}");
        let hit = (4..8)
            .flat_map(|y| (4..8).map(move |x| y * 16 + x))
            .filter(|&i| s.mask[i])
            .count();
        assert!(hit >= 12, "mask covers {hit} of the 16 occluded pixels");
        assert!(occ.eps_p < plain.eps_p, "{occ:?} vs {plain:?}");
    }

    /// The masked Gram is `Φ_S(D)ᵀΦ_S(D)` computed from the masked pixels alone, symmetric to
    /// the bit (the active set reads its columns as rows), and equal to the Gram of the
    /// atoms with the masked pixels zeroed.
    #[test]
    fn the_masked_gram_is_the_gram_of_the_unmasked_pixels_and_symmetric() {
        let (d, mut s) = occluded_target();
        let occ = code_candidate(&d, &opts(true), &vec![0.0; d.n()], &mut s);
        assert!(occ.occluded > 0, "{occ:?}");
        let n = d.n();
        for a in 0..n {
            for b in 0..n {
                assert_eq!(s.gram[a * n + b].to_bits(), s.gram[b * n + a].to_bits());
                let direct: f64 = (0..d.q)
                    .filter(|&i| !s.mask[i])
                    .map(|i| d.atom(a)[i] as f64 * d.atom(b)[i] as f64)
                    .sum();
                assert!(
                    (s.gram[a * n + b] as f64 - direct).abs() < 1e-4,
                    "({a}, {b})"
                );
            }
            // the pixel-major copy is the atoms transposed
            for i in 0..d.q {
                assert_eq!(d.by_pixel[i * n + a], d.atom(a)[i]);
            }
        }
    }
}
