// SPDX-License-Identifier: MIT OR Apache-2.0
//! The particle filter of §III.C.1: resampling by the previous frame's weights, a Gaussian
//! transition over the affine state (eq. 24), the observation likelihood (eq. 26) and the MAP
//! choice (eq. 27).

use super::geometry::Pose;
use super::params::MotionParams;
use super::rng::TrackerRng;

/// Log of the observation likelihood of eq. 26: `p(Y|X) = exp(−β(ε_p − κ ε_n))`.
#[inline]
pub fn log_likelihood(eps_p: f32, eps_n: f32, beta: f32, kappa: f32) -> f32 {
    -beta * (eps_p - kappa * eps_n)
}

/// Particles with their (normalised) weights.
#[derive(Debug, Clone)]
pub struct ParticleSet {
    pub states: Vec<Pose>,
    pub weights: Vec<f32>,
    scratch: Vec<Pose>,
}

impl ParticleSet {
    /// `count` copies of `state` with equal weights (frame 1).
    pub fn new(state: Pose, count: usize) -> Self {
        ParticleSet {
            states: vec![state; count],
            weights: vec![1.0 / count as f32; count],
            scratch: Vec::with_capacity(count),
        }
    }

    pub fn len(&self) -> usize {
        self.states.len()
    }

    /// Resets every particle to `state` (re-targeting, or recentring after loss).
    pub fn reset(&mut self, state: Pose) {
        self.states.iter_mut().for_each(|s| *s = state);
        let w = 1.0 / self.len() as f32;
        self.weights.iter_mut().for_each(|x| *x = w);
    }

    /// Moves every particle's centre by `(dx, dy)`, keeping its shape and weight: the scene
    /// moved (camera motion), or the estimate jumped or coasted and the hypotheses go with it.
    pub fn shift(&mut self, dx: f32, dy: f32) {
        for s in self.states.iter_mut() {
            s.cx += dx;
            s.cy += dy;
        }
    }

    /// Systematic resampling by weight (Algorithm 3, line 14): one uniform draw, P evenly
    /// spaced pointers, so a particle of weight w gets ⌊Pw⌋ or ⌈Pw⌉ copies.
    pub fn resample(&mut self, rng: &mut TrackerRng) {
        let n = self.len();
        let total: f32 = self.weights.iter().sum();
        if n == 0 || !(total > 0.0 && total.is_finite()) {
            return;
        }
        let step = total / n as f32;
        let mut u = rng.uniform() * step;
        let mut acc = self.weights[0];
        let mut i = 0;
        self.scratch.clear();
        for _ in 0..n {
            while u > acc && i + 1 < n {
                i += 1;
                acc += self.weights[i];
            }
            self.scratch.push(self.states[i]);
            u += step;
        }
        std::mem::swap(&mut self.states, &mut self.scratch);
        let w = 1.0 / n as f32;
        self.weights.iter_mut().for_each(|x| *x = w);
    }

    /// Gaussian random walk over the affine parameters (eq. 24). `size` is sqrt(w·h) of the
    /// current target in pixels, `widen` multiplies the translation spread, `drift` is added to
    /// every centre (a motion prediction; (0, 0) in the paper). A `wide.0` fraction of the
    /// particles, spread evenly over the set, get a `wide.1` times larger translation spread.
    pub fn propagate(
        &mut self,
        m: &MotionParams,
        size: f32,
        widen: f32,
        drift: (f32, f32),
        wide: (f32, f32),
        rng: &mut TrackerRng,
    ) {
        let sigma_t = m.translation_sigma(size) * widen;
        let n = self.states.len();
        let n_wide = ((wide.0 * n as f32).round() as usize).min(n);
        for (i, s) in self.states.iter_mut().enumerate() {
            // particle i is wide when it crosses a multiple of n / n_wide
            let is_wide = n_wide > 0 && (i * n_wide) / n != ((i + 1) * n_wide) / n;
            let st = if is_wide { sigma_t * wide.1 } else { sigma_t };
            s.cx += drift.0 + st * rng.normal();
            s.cy += drift.1 + st * rng.normal();
            s.scale *= (m.scale * rng.normal()).exp();
            s.aspect *= (m.aspect * rng.normal()).exp();
            s.rotation += m.rotation * rng.normal();
            s.skew += m.skew * rng.normal();
        }
    }

    /// Sets the weights from log-likelihoods (max-shifted, so no underflow to all zeros) and
    /// returns the index of the MAP particle (eq. 27); ties go to the lowest index.
    pub fn weigh(&mut self, log_w: &[f32]) -> usize {
        let mut best = 0;
        let mut max = f32::NEG_INFINITY;
        for (i, &l) in log_w.iter().enumerate() {
            if l > max {
                max = l;
                best = i;
            }
        }
        let mut total = 0.0;
        for (w, &l) in self.weights.iter_mut().zip(log_w) {
            *w = if l.is_finite() { (l - max).exp() } else { 0.0 };
            total += *w;
        }
        if total > 0.0 && total.is_finite() {
            self.weights.iter_mut().for_each(|w| *w /= total);
        } else {
            let w = 1.0 / self.len() as f32;
            self.weights.iter_mut().for_each(|x| *x = w);
        }
        best
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::tracking::geometry::BBox;

    #[test]
    fn a_shift_moves_every_centre_and_nothing_else() {
        let base = Pose::from_box(&BBox::new(10.0, 20.0, 8.0, 6.0));
        let mut p = ParticleSet::new(base, 5);
        for (i, s) in p.states.iter_mut().enumerate() {
            s.cx += i as f32;
            s.scale = 1.0 + i as f32 / 10.0;
        }
        p.weights = vec![0.1, 0.2, 0.3, 0.2, 0.2];
        let before = p.states.clone();
        p.shift(2.5, -1.5);
        for (a, b) in p.states.iter().zip(&before) {
            assert_eq!((a.cx, a.cy), (b.cx + 2.5, b.cy - 1.5));
            assert_eq!((a.scale, a.aspect), (b.scale, b.aspect));
        }
        assert_eq!(p.weights, vec![0.1, 0.2, 0.3, 0.2, 0.2]);
    }

    #[test]
    fn systematic_resampling_copies_in_proportion_to_weight() {
        let mut rng = TrackerRng::new(2);
        let base = Pose::from_box(&BBox::new(0.0, 0.0, 1.0, 1.0));
        let mut p = ParticleSet::new(base, 100);
        for (i, s) in p.states.iter_mut().enumerate() {
            s.cx = i as f32;
        }
        p.weights.iter_mut().for_each(|w| *w = 0.0);
        p.weights[3] = 0.7;
        p.weights[50] = 0.3;
        p.resample(&mut rng);
        let n3 = p.states.iter().filter(|s| s.cx == 3.0).count();
        let n50 = p.states.iter().filter(|s| s.cx == 50.0).count();
        assert!((69..=71).contains(&n3) && (29..=31).contains(&n50) && n3 + n50 == 100);
    }

    #[test]
    fn weights_follow_the_likelihood_and_map_is_the_best() {
        let base = Pose::from_box(&BBox::new(0.0, 0.0, 1.0, 1.0));
        let mut p = ParticleSet::new(base, 3);
        let lw: Vec<f32> = [(0.1, 0.2), (0.05, 0.3), (0.2, 0.1)]
            .iter()
            .map(|&(a, b)| log_likelihood(a, b, 50.0, 0.7))
            .collect();
        assert_eq!(p.weigh(&lw), 1);
        let raw: Vec<f32> = [(0.1f32, 0.2f32), (0.05, 0.3), (0.2, 0.1)]
            .iter()
            .map(|&(a, b)| (-50.0 * (a - 0.7 * b)).exp())
            .collect();
        let t: f32 = raw.iter().sum();
        for (w, r) in p.weights.iter().zip(&raw) {
            assert!((w - r / t).abs() < 1e-5);
        }
    }

    #[test]
    fn propagation_spread_matches_the_parameters() {
        let mut rng = TrackerRng::new(9);
        let base = Pose::from_box(&BBox::new(0.0, 0.0, 10.0, 10.0));
        let mut p = ParticleSet::new(base, 20000);
        let m = MotionParams::default();
        p.propagate(&m, 10.0, 1.0, (3.0, 0.0), (0.0, 1.0), &mut rng);
        let n = p.len() as f32;
        let mean = p.states.iter().map(|s| s.cx).sum::<f32>() / n;
        let sd = (p.states.iter().map(|s| (s.cx - mean).powi(2)).sum::<f32>() / n).sqrt();
        assert!((mean - 8.0).abs() < 0.1, "{mean}");
        assert!((sd - 4.0).abs() < 0.1, "{sd}");
    }
}
