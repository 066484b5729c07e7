// SPDX-License-Identifier: MIT OR Apache-2.0
//! Accelerated proximal gradient for the coefficient step (eq. 17-21, Algorithm 1):
//!
//! ```text
//! min_α  ½‖C − Mα‖² + λ‖α‖₁ + γ‖α − α₀‖²   s.t. α ≥ 0,    M = Φ_S(D), C = Φ_S(y)
//! ```
//!
//! It works on the Gram form only — `G = MᵀM` and `c = MᵀC` — so one dictionary Gram serves
//! every particle of a frame. The gradient is `∇f(α) = G α − c + 2γ(α − α₀)`; eq. 21 prints
//! `2γα`, which is the gradient only for α₀ = 0. The step is `1/L` with `L = ‖G‖₂ + 2γ` and the
//! proximal map of `λ‖·‖₁ + 1_{R+}` is `max(0, b − (∇f(b) + λ)/L)`.
//!
//! Plain FISTA is not monotone; this one restarts its momentum whenever a step would raise the
//! objective and takes the plain proximal step instead (Beck & Teboulle's monotone variant), so
//! the objective never increases.
//!
//! References: A. Beck, M. Teboulle, "A fast iterative shrinkage-thresholding algorithm for
//! linear inverse problems", SIAM J. Imaging Sci. 2009; C. Bao et al., "Real time robust L1
//! tracker using accelerated proximal gradient approach", CVPR 2012.

/// Why a solve stopped.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum StopReason {
    /// The relative step ‖α_{k+1} − α_k‖ / max(1, ‖α_k‖) fell below the tolerance.
    Converged,
    /// The iteration cap was reached first.
    MaxIterations,
}

#[derive(Debug, Clone, Copy, PartialEq)]
pub struct SolveReport {
    pub iterations: usize,
    pub reason: StopReason,
    pub objective: f32,
}

/// One coefficient problem in Gram form.
#[derive(Debug, Clone, Copy)]
pub struct ApgProblem<'a> {
    /// `n x n` row-major `MᵀM` (symmetric).
    pub gram: &'a [f32],
    /// `MᵀC`.
    pub corr: &'a [f32],
    /// `CᵀC`, only needed for the reported objective.
    pub ctc: f32,
    /// `‖MᵀM‖₂` (the `2γ` is added here).
    pub gram_norm: f32,
    pub lambda: f32,
    /// 0 switches the temporal term off.
    pub gamma: f32,
    /// Previous result's coefficients; ignored when `gamma == 0`.
    pub alpha0: &'a [f32],
}

impl ApgProblem<'_> {
    pub fn n(&self) -> usize {
        self.corr.len()
    }

    /// The objective at `a`, given `ga = G a`. The sums run in index order either way; the
    /// temporal term's test is outside the loop, which this function's share of a solve
    /// (a fifth) is sensitive to.
    pub(super) fn objective_with(&self, a: &[f32], ga: &[f32]) -> f32 {
        let (mut quad, mut lin, mut l1, mut temporal) = (0.0f32, 0.0f32, 0.0f32, 0.0f32);
        let n = a.len();
        let (ga, corr) = (&ga[..n], &self.corr[..n]);
        if self.gamma > 0.0 {
            let alpha0 = &self.alpha0[..n];
            for i in 0..n {
                quad += a[i] * ga[i];
                lin += a[i] * corr[i];
                l1 += a[i].abs();
                temporal += (a[i] - alpha0[i]) * (a[i] - alpha0[i]);
            }
        } else {
            for i in 0..n {
                quad += a[i] * ga[i];
                lin += a[i] * corr[i];
                l1 += a[i].abs();
            }
        }
        0.5 * (self.ctc - 2.0 * lin + quad) + self.lambda * l1 + self.gamma * temporal
    }

    #[cfg(test)] // the tests check the objective never increases
    /// The objective of eq. 17 at `a`.
    pub fn objective(&self, a: &[f32]) -> f32 {
        let mut ga = vec![0.0; a.len()];
        matvec(self.gram, a, &mut ga);
        self.objective_with(a, &ga)
    }
}

/// `out = G x` for a symmetric row-major `G` (a Gram matrix), as a sum of rows weighted by
/// the entries of `x`. Zero entries are skipped: APG iterates are sparse after the proximal
/// step, so this costs `nnz(x) · n` instead of `n²`, in contiguous, vectorisable loops.
#[inline]
pub fn matvec(g: &[f32], x: &[f32], out: &mut [f32]) {
    let n = x.len();
    out.iter_mut().for_each(|o| *o = 0.0);
    for (row, &xj) in g.chunks_exact(n).zip(x) {
        if xj != 0.0 {
            for (o, &gij) in out.iter_mut().zip(row) {
                *o += xj * gij;
            }
        }
    }
}

/// Dot product with eight independent accumulators, so the compiler can vectorise it. On a
/// CPU with AVX the eight lanes are one 256-bit register instead of two 128-bit ones (the
/// default x86-64 target has only SSE2): the same additions in the same order, so the same
/// bits, in half the instructions. It is the correlation `Dᵀy` of every candidate.
#[inline]
pub fn dot(a: &[f32], b: &[f32]) -> f32 {
    #[cfg(target_arch = "x86_64")]
    if std::arch::is_x86_feature_detected!("avx") {
        // SAFETY: `dot_avx` only requires AVX, which the CPU was just found to have.
        return unsafe { dot_avx(a, b) };
    }
    dot_lanes(a, b)
}

#[cfg(target_arch = "x86_64")]
#[target_feature(enable = "avx")]
fn dot_avx(a: &[f32], b: &[f32]) -> f32 {
    dot_lanes(a, b)
}

#[inline(always)]
fn dot_lanes(a: &[f32], b: &[f32]) -> f32 {
    let mut acc = [0.0f32; 8];
    let ca = a.chunks_exact(8);
    let cb = b.chunks_exact(8);
    let (ra, rb) = (ca.remainder(), cb.remainder());
    for (x, y) in ca.zip(cb) {
        for k in 0..8 {
            acc[k] += x[k] * y[k];
        }
    }
    let mut s: f32 = acc.iter().sum();
    for (x, y) in ra.iter().zip(rb) {
        s += x * y;
    }
    s
}

/// `out[k] = dot(atom k, y)` for the atoms laid end to end in `atoms` (`q = y.len()` values
/// each): the dictionary correlation `Dᵀy`, four atoms a pass.
///
/// Why not one [`dot`] per atom, or a GEMM crate: a lone dot product is one chain of dependent
/// vector additions, so it waits on the adder's latency, not its throughput. Four atoms against
/// the same `y` are four independent chains that load `y` once, nearly twice as fast
/// (docs/RESULTS.md, "Notes moved from the code"). Each atom's sums are still [`dot`]'s, in its
/// order, so the result is the same to the bit and a seed gives the same boxes; a GEMM kernel
/// (`matrixmultiply`, nalgebra) blocks and orders its sums its own way, which reshuffles every
/// seed's run.
pub fn dots(atoms: &[f32], y: &[f32], out: &mut [f32]) {
    #[cfg(target_arch = "x86_64")]
    if std::arch::is_x86_feature_detected!("avx") {
        // SAFETY: `dots_avx` only requires AVX, which the CPU was just found to have.
        return unsafe { dots_avx(atoms, y, out) };
    }
    dots_lanes(atoms, y, out)
}

#[cfg(target_arch = "x86_64")]
#[target_feature(enable = "avx")]
fn dots_avx(atoms: &[f32], y: &[f32], out: &mut [f32]) {
    use std::arch::x86_64::{__m256, _mm256_add_ps, _mm256_loadu_ps, _mm256_mul_ps};
    use std::arch::x86_64::{_mm256_setzero_ps, _mm256_storeu_ps};
    let q = y.len();
    let n = atoms.len().checked_div(q).map_or(0, |m| m.min(out.len()));
    if n < 4 {
        return dots_lanes(atoms, y, out);
    }
    let (ys, ytail) = y.as_chunks::<8>();
    let tail = q - ytail.len();
    let load = |c: &[f32; 8]| -> __m256 {
        // SAFETY: `c` is eight readable f32s; AVX is enabled in this function
        unsafe { _mm256_loadu_ps(c.as_ptr()) }
    };
    for (block, o) in atoms[..n * q]
        .chunks_exact(4 * q)
        .zip(out.chunks_exact_mut(4))
    {
        let a = [
            &block[..q],
            &block[q..2 * q],
            &block[2 * q..3 * q],
            &block[3 * q..],
        ];
        let c = a.map(|a| a.as_chunks::<8>().0);
        let mut acc = [_mm256_setzero_ps(); 4];
        // `dot_lanes`'s eight lane sums for each atom: a product, then an addition, in the
        // same order (no fused multiply-add, which would round once instead of twice)
        for (i, yc) in ys.iter().enumerate() {
            let yv = load(yc);
            for (acc, c) in acc.iter_mut().zip(&c) {
                *acc = _mm256_add_ps(*acc, _mm256_mul_ps(load(&c[i]), yv));
            }
        }
        for ((o, acc), a) in o.iter_mut().zip(acc).zip(a) {
            let mut lane = [0.0f32; 8];
            // SAFETY: `lane` is eight writable f32s
            unsafe { _mm256_storeu_ps(lane.as_mut_ptr(), acc) };
            let mut s: f32 = lane.iter().sum();
            for (x, v) in a[tail..].iter().zip(ytail) {
                s += x * v;
            }
            *o = s;
        }
    }
    let done = n - n % 4;
    dots_lanes(&atoms[done * q..], y, &mut out[done..]);
}

/// The portable path: one [`dot_lanes`] per atom (the compiler does not keep four atoms'
/// lanes in registers by itself); atoms missing at the end (none in the tracker's calls)
/// correlate to 0.
#[inline(always)]
fn dots_lanes(atoms: &[f32], y: &[f32], out: &mut [f32]) {
    let q = y.len();
    if q == 0 {
        out.iter_mut().for_each(|o| *o = 0.0);
        return;
    }
    let mut chunks = atoms.chunks_exact(q);
    for o in out.iter_mut() {
        *o = chunks.next().map_or(0.0, |a| dot_lanes(a, y));
    }
}

/// Largest eigenvalue of a symmetric positive semi-definite row-major matrix, by power
/// iteration, slightly inflated so that `1/L` stays a safe step.
pub fn spectral_norm(g: &[f32], n: usize, scratch: &mut Vec<f32>) -> f32 {
    if n == 0 {
        return 0.0;
    }
    scratch.clear();
    scratch.resize(2 * n, 0.0);
    let (v, w) = scratch.split_at_mut(n);
    v.iter_mut().for_each(|x| *x = 1.0 / (n as f32).sqrt());
    let mut lam = 0.0;
    for _ in 0..50 {
        matvec(g, v, w);
        let norm = w.iter().map(|x| x * x).sum::<f32>().sqrt();
        if !(norm > 0.0 && norm.is_finite()) {
            break;
        }
        let prev = lam;
        lam = norm;
        for (a, b) in v.iter_mut().zip(w.iter()) {
            *a = b / norm;
        }
        if (lam - prev).abs() <= 1e-6 * lam {
            break;
        }
    }
    // the Gershgorin row-sum bound is an upper bound; never exceed it
    let rowsum = g
        .chunks_exact(n)
        .map(|r| r.iter().map(|x| x.abs()).sum::<f32>())
        .fold(0.0f32, f32::max);
    (lam * 1.01).min(rowsum).max(lam)
}

/// Per-thread working memory of [`solve`], so the particle loop does not allocate.
#[derive(Debug, Default, Clone)]
pub struct ApgScratch {
    prev: Vec<f32>,
    b: Vec<f32>,
    ga: Vec<f32>,
    gprev: Vec<f32>,
    gb: Vec<f32>,
    next: Vec<f32>,
    gnext: Vec<f32>,
}

/// Solves `p` from α = 0 (Algorithm 1, line 1), writing the minimiser into `alpha`.
pub fn solve(
    p: &ApgProblem<'_>,
    max_iters: usize,
    tol: f32,
    alpha: &mut [f32],
    s: &mut ApgScratch,
) -> SolveReport {
    let n = p.n();
    let gamma = p.gamma;
    let l = p.gram_norm + 2.0 * gamma;
    alpha.iter_mut().for_each(|x| *x = 0.0);
    if n == 0 || !(l > 0.0 && l.is_finite()) {
        return SolveReport {
            iterations: 0,
            reason: StopReason::Converged,
            objective: p.ctc * 0.5,
        };
    }
    let inv_l = 1.0 / l;
    for v in [
        &mut s.prev,
        &mut s.b,
        &mut s.ga,
        &mut s.gprev,
        &mut s.gb,
        &mut s.next,
        &mut s.gnext,
    ] {
        v.clear();
        v.resize(n, 0.0);
    }
    let mut t_prev = 1.0f32;
    let mut t = 1.0f32;
    let mut f_cur = p.objective_with(alpha, &s.ga);
    let mut reason = StopReason::MaxIterations;
    let mut it = 0;
    while it < max_iters {
        it += 1;
        // b = α + ((t_{k-1} − 1)/t_k)(α − α_prev); G b follows from G α and G α_prev.
        let m = (t_prev - 1.0) / t;
        for ((b, &a), &pr) in s.b.iter_mut().zip(alpha.iter()).zip(&s.prev) {
            *b = a + m * (a - pr);
        }
        for ((gb, &ga), &gp) in s.gb.iter_mut().zip(&s.ga).zip(&s.gprev) {
            *gb = ga + m * (ga - gp);
        }
        prox_step(p, &s.b, &s.gb, inv_l, &mut s.next);
        matvec(p.gram, &s.next, &mut s.gnext);
        let mut f_next = p.objective_with(&s.next, &s.gnext);
        if f_next > f_cur && m != 0.0 {
            // momentum overshot: restart from α with a plain proximal step (monotone)
            prox_step(p, alpha, &s.ga, inv_l, &mut s.next);
            matvec(p.gram, &s.next, &mut s.gnext);
            f_next = p.objective_with(&s.next, &s.gnext);
            t_prev = 1.0;
            t = 1.0;
        } else {
            let t_next = 0.5 * (1.0 + (1.0 + 4.0 * t * t).sqrt());
            t_prev = t;
            t = t_next;
        }
        if f_next > f_cur {
            // even the plain step cannot descend (rounding at the optimum): stop here
            reason = StopReason::Converged;
            break;
        }
        let (mut step, mut norm) = (0.0f32, 0.0f32);
        for (&nx, &a) in s.next.iter().zip(alpha.iter()) {
            step += (nx - a) * (nx - a);
            norm += a * a;
        }
        s.prev.copy_from_slice(alpha);
        s.gprev.copy_from_slice(&s.ga);
        alpha.copy_from_slice(&s.next);
        s.ga.copy_from_slice(&s.gnext);
        f_cur = f_next;
        if step.sqrt() <= tol * norm.sqrt().max(1.0) {
            reason = StopReason::Converged;
            break;
        }
    }
    SolveReport {
        iterations: it,
        reason,
        objective: f_cur,
    }
}

/// `out = max(0, b − (∇f(b) + λ)/L)` with `∇f(b) = G b − c + 2γ(b − α₀)`.
#[inline]
fn prox_step(p: &ApgProblem<'_>, b: &[f32], gb: &[f32], inv_l: f32, out: &mut [f32]) {
    let n = b.len();
    let (gb, corr, out) = (&gb[..n], &p.corr[..n], &mut out[..n]);
    // the temporal test outside the loop lets the element-wise loop vectorise
    if p.gamma > 0.0 {
        let alpha0 = &p.alpha0[..n];
        for i in 0..n {
            let grad = gb[i] - corr[i] + 2.0 * p.gamma * (b[i] - alpha0[i]);
            out[i] = (b[i] - (grad + p.lambda) * inv_l).max(0.0);
        }
    } else {
        for i in 0..n {
            let grad = gb[i] - corr[i];
            out[i] = (b[i] - (grad + p.lambda) * inv_l).max(0.0);
        }
    }
}

#[cfg(test)]
pub(crate) mod tests {
    use super::*;
    use crate::tracking::rng::TrackerRng;

    /// The orthonormal case `G = I` of eq. 17, shared with the active set's tests: the data,
    /// and the closed form `α_i = max(0, (c_i − λ + 2γ α0_i) / (1 + 2γ + 2ρ))` with a ridge
    /// `ρ‖α‖²` (ρ = 0 for APG).
    pub(crate) struct Orthonormal {
        pub g: Vec<f32>,
        pub c: [f32; 6],
        pub a0: [f32; 6],
    }

    impl Orthonormal {
        pub const N: usize = 6;

        pub fn new() -> Self {
            let n = Self::N;
            let mut g = vec![0.0; n * n];
            for i in 0..n {
                g[i * n + i] = 1.0;
            }
            Orthonormal {
                g,
                c: [0.9, -0.4, 0.05, 0.3, 1.7, 0.0],
                a0: [0.0, 1.0, 0.2, 0.0, 0.5, 0.1],
            }
        }

        pub fn problem(&self, lambda: f32, gamma: f32) -> ApgProblem<'_> {
            ApgProblem {
                gram: &self.g,
                corr: &self.c,
                ctc: 1.0,
                gram_norm: 1.0,
                lambda,
                gamma,
                alpha0: &self.a0,
            }
        }

        pub fn solution(&self, i: usize, lambda: f32, gamma: f32, ridge: f32) -> f32 {
            ((self.c[i] - lambda + 2.0 * gamma * self.a0[i]) / (1.0 + 2.0 * gamma + 2.0 * ridge))
                .max(0.0)
        }
    }

    /// Eq. 17's data in Gram form for atoms `d` and target `y`: `DᵀD`, `Dᵀy` and `yᵀy`.
    pub(crate) fn gram_form(d: &[Vec<f32>], y: &[f32]) -> (Vec<f32>, Vec<f32>, f32) {
        let n = d.len();
        let mut g = vec![0.0; n * n];
        for i in 0..n {
            for j in 0..n {
                g[i * n + j] = dot(&d[i], &d[j]);
            }
        }
        let c = d.iter().map(|a| dot(a, y)).collect();
        (g, c, dot(y, y))
    }

    /// A random problem with dictionary D (q x n, non-negative like image patches) and target y.
    fn random_problem(rng: &mut TrackerRng, q: usize, n: usize) -> (Vec<f32>, Vec<f32>, f32) {
        let d: Vec<Vec<f32>> = (0..n)
            .map(|_| (0..q).map(|_| rng.uniform()).collect())
            .collect();
        let y: Vec<f32> = (0..q).map(|_| rng.uniform()).collect();
        gram_form(&d, &y)
    }

    #[test]
    fn kkt_conditions_hold_on_random_problems() {
        let mut rng = TrackerRng::new(11);
        let mut s = ApgScratch::default();
        let mut scratch = Vec::new();
        for trial in 0..40 {
            let n = 3 + trial % 8;
            let (g, c, ctc) = random_problem(&mut rng, 30, n);
            let a0: Vec<f32> = (0..n).map(|_| rng.uniform()).collect();
            let p = ApgProblem {
                gram: &g,
                corr: &c,
                ctc,
                gram_norm: spectral_norm(&g, n, &mut scratch),
                lambda: 0.01 + 0.5 * rng.uniform(),
                gamma: if trial % 2 == 0 { 0.0 } else { 0.3 },
                alpha0: &a0,
            };
            let mut a = vec![0.0; n];
            solve(&p, 200_000, 1e-9, &mut a, &mut s);
            let mut ga = vec![0.0; n];
            matvec(&g, &a, &mut ga);
            let scale = c.iter().fold(1.0f32, |m, x| m.max(x.abs()));
            for i in 0..n {
                let grad = ga[i] - c[i] + 2.0 * p.gamma * (a[i] - a0[i]) + p.lambda;
                assert!(a[i] >= 0.0);
                if a[i] > 1e-4 {
                    assert!(
                        grad.abs() < 2e-3 * scale,
                        "trial {trial}: active grad {grad}"
                    );
                } else {
                    assert!(grad > -2e-3 * scale, "trial {trial}: inactive grad {grad}");
                }
            }
        }
    }

    #[test]
    fn orthonormal_dictionary_gives_non_negative_soft_threshold() {
        let o = Orthonormal::new();
        let mut s = ApgScratch::default();
        for (lambda, gamma) in [(0.1f32, 0.0f32), (0.2, 0.25), (0.0, 1.0)] {
            let p = o.problem(lambda, gamma);
            let mut a = vec![0.0; Orthonormal::N];
            let r = solve(&p, 10_000, 1e-8, &mut a, &mut s);
            assert_eq!(r.reason, StopReason::Converged);
            for (i, &ai) in a.iter().enumerate() {
                let want = o.solution(i, lambda, gamma, 0.0);
                assert!((ai - want).abs() < 1e-5, "{i}: {ai} vs {want}");
            }
        }
    }

    #[test]
    fn objective_never_increases() {
        let mut rng = TrackerRng::new(5);
        let mut s = ApgScratch::default();
        let mut scratch = Vec::new();
        for _ in 0..20 {
            let n = 25;
            let (g, c, ctc) = random_problem(&mut rng, 64, n);
            let a0 = vec![0.1; n];
            let p = ApgProblem {
                gram: &g,
                corr: &c,
                ctc,
                gram_norm: spectral_norm(&g, n, &mut scratch),
                lambda: 1e-4,
                gamma: 1e-3,
                alpha0: &a0,
            };
            let mut last = p.objective(&vec![0.0; n]);
            let mut a = vec![0.0; n];
            for iters in 1..60 {
                let r = solve(&p, iters, 0.0, &mut a, &mut s);
                assert!(r.objective <= last + 1e-6 * last.abs().max(1.0));
                assert!((p.objective(&a) - r.objective).abs() < 1e-4 * r.objective.abs().max(1.0));
                last = r.objective;
            }
        }
    }

    #[test]
    fn spectral_norm_matches_a_known_matrix() {
        // [[2,1],[1,2]] has eigenvalues 3 and 1
        let g = [2.0, 1.0, 1.0, 2.0];
        let l = spectral_norm(&g, 2, &mut Vec::new());
        assert!((3.0..=3.04).contains(&l), "{l}");
    }

    #[test]
    fn report_says_why_it_stopped() {
        let g = [1.0];
        let c = [0.5];
        let p = ApgProblem {
            gram: &g,
            corr: &c,
            ctc: 1.0,
            gram_norm: 1.0,
            lambda: 0.0,
            gamma: 0.0,
            alpha0: &[0.0],
        };
        let mut a = [0.0];
        let mut s = ApgScratch::default();
        assert_eq!(
            solve(&p, 1000, 1e-6, &mut a, &mut s).reason,
            StopReason::Converged
        );
        let g2 = [1.0, 0.99, 0.99, 1.0];
        let c2 = [1.0, 0.2];
        let p2 = ApgProblem {
            gram: &g2,
            corr: &c2,
            gram_norm: 1.99,
            alpha0: &[0.0, 0.0],
            ..p
        };
        let mut a2 = [0.0; 2];
        let r = solve(&p2, 3, 0.0, &mut a2, &mut s);
        assert_eq!((r.reason, r.iterations), (StopReason::MaxIterations, 3));
    }

    mod dots_property {
        use super::*;
        use proptest::prelude::*;

        proptest! {
            #![proptest_config(ProptestConfig::with_cases(2000))]

            /// The blocked correlation is the per-atom dot product to the bit, for any atom
            /// count (whole blocks of four and the rest) and any length (whole lanes of eight
            /// and the tail), and its sums are the sums a plain loop gives in f64.
            #[test]
            fn dots_are_the_atoms_dot_products_bit_for_bit(
                n in 0usize..11,
                q in 0usize..70,
                seed in any::<u64>(),
            ) {
                let mut rng = TrackerRng::new(seed);
                let atoms: Vec<f32> = (0..n * q).map(|_| rng.uniform() * 2.0 - 1.0).collect();
                let y: Vec<f32> = (0..q).map(|_| rng.uniform() * 2.0 - 1.0).collect();
                let mut out = vec![f32::NAN; n];
                dots(&atoms, &y, &mut out);
                for (k, &o) in out.iter().enumerate() {
                    let a = &atoms[k * q..(k + 1) * q];
                    prop_assert_eq!(o.to_bits(), dot(a, &y).to_bits());
                    let exact: f64 = a.iter().zip(&y).map(|(&u, &v)| u as f64 * v as f64).sum();
                    prop_assert!((o as f64 - exact).abs() <= 1e-5 * (q as f64 + 1.0));
                }
            }
        }

        #[test]
        fn dots_fill_missing_atoms_with_zero() {
            let y = [1.0f32, 2.0, 3.0];
            let atoms = [1.0f32, 1.0, 1.0, 0.5, 0.5, 0.5];
            let mut out = [f32::NAN; 3];
            dots(&atoms, &y, &mut out);
            assert_eq!(out, [6.0, 3.0, 0.0]);
            let mut none = [f32::NAN; 2];
            dots(&[], &[], &mut none);
            assert_eq!(none, [0.0, 0.0]);
        }
    }
}
