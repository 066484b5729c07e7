// SPDX-License-Identifier: MIT OR Apache-2.0
//! A one-dimensional scale filter in the style of DSST (extension `scale_filter`): scale that
//! holds on approaching and receding targets.
//!
//! Around the located centre, the target box is sampled at `S` scales `a^n` (n = −(S−1)/2 ..
//! (S−1)/2), each resampled to a fixed model size of at most [`MODEL_AREA`] pixels and
//! described by fHOG cells; the descriptors form `d` signals of length `S`, one per feature,
//! weighted by a Hann window over the scales. A filter over the scale dimension, learnt in
//! closed form as in [`super::correlation`] (one numerator per feature, shared denominator,
//! Gaussian label over scales), gives the response per scale; its peak is the scale change.
//!
//! Reference: M. Danelljan, G. Häger, F. S. Khan, M. Felsberg, "Accurate scale estimation for
//! robust visual tracking", BMVC 2014.

use std::sync::Arc;

use rustfft::{Fft, FftPlanner};

use super::camera_motion::gaussian_vertex;
use super::features::{cell_features, FeatureMap, Pyramid, HOG_CHANNELS};
use super::fft::Complex32;
use super::per_thread::PerThread;
use rayon::prelude::*;

/// Largest area of the resampled target, pixels (DSST's `scale_model_max_area`).
pub const MODEL_AREA: f32 = 512.0;
const CELL: usize = 4;

/// The scale filter.
#[derive(Clone)]
pub struct ScaleFilter {
    scales: usize,
    step: f32,
    lambda: f32,
    /// Model size in pixels (multiples of the cell).
    model_w: usize,
    model_h: usize,
    window: Vec<f32>,
    label: Vec<Complex32>,
    /// `dims x scales`, row-major by feature.
    num: Vec<Complex32>,
    den: Vec<f32>,
    dims: usize,
    trained: bool,
    fwd: Arc<dyn Fft<f32>>,
    inv: Arc<dyn Fft<f32>>,
    scratch: Vec<Complex32>,
    sig: Vec<Complex32>,
    /// `scales x dims`, row-major by scale: each scale's descriptor, filled in parallel.
    desc: Vec<f32>,
    /// Each pool thread's resampled patch and its features.
    workers: PerThread<(Vec<f32>, FeatureMap)>,
    /// Per-scale buffers of `train` (energy) and `detect` (response), kept between frames.
    energy: Vec<f32>,
    acc: Vec<Complex32>,
}

impl std::fmt::Debug for ScaleFilter {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        write!(
            f,
            "ScaleFilter({} scales of {}, model {}x{})",
            self.scales, self.step, self.model_w, self.model_h
        )
    }
}

impl ScaleFilter {
    /// A filter over `scales` scales `step` apart for a target of `w x h` pixels.
    pub fn new(w: f32, h: f32, scales: usize, step: f32) -> Self {
        let scales = scales.clamp(3, 65) | 1;
        let (w, h) = (w.max(1.0), h.max(1.0));
        // the model keeps the target's aspect, at most MODEL_AREA pixels and at least two
        // cells a side
        let k = (MODEL_AREA / (w * h)).sqrt();
        let round_cells = |v: f32| ((v / CELL as f32).round() as usize).max(2) * CELL;
        let (model_w, model_h) = (round_cells(w * k), round_cells(h * k));
        let dims = (model_w / CELL) * (model_h / CELL) * HOG_CHANNELS;
        let window: Vec<f32> = (0..scales)
            .map(|i| {
                let t = (i as f32 + 0.5) / scales as f32;
                0.5 - 0.5 * (std::f32::consts::TAU * t).cos()
            })
            .collect();
        let sigma = 0.25 * (scales as f32).sqrt();
        let mid = (scales / 2) as isize;
        let mut label: Vec<Complex32> = (0..scales)
            .map(|i| {
                // peak at scale index 0 of the circular signal (no change)
                let d = {
                    let d = i as isize;
                    if d > mid {
                        d - scales as isize
                    } else {
                        d
                    }
                } as f32;
                Complex32::new((-(d * d) / (2.0 * sigma * sigma)).exp(), 0.0)
            })
            .collect();
        let mut planner = FftPlanner::new();
        let fwd = planner.plan_fft_forward(scales);
        let inv = planner.plan_fft_inverse(scales);
        let mut scratch = vec![
            Complex32::new(0.0, 0.0);
            fwd.get_inplace_scratch_len()
                .max(inv.get_inplace_scratch_len())
        ];
        fwd.process_with_scratch(&mut label, &mut scratch);
        ScaleFilter {
            scales,
            step,
            lambda: 1e-2,
            model_w,
            model_h,
            window,
            label,
            num: vec![Complex32::new(0.0, 0.0); dims * scales],
            den: vec![0.0; scales],
            dims,
            trained: false,
            fwd,
            inv,
            scratch,
            sig: vec![Complex32::new(0.0, 0.0); dims * scales],
            desc: vec![0.0; dims * scales],
            workers: PerThread::new(),
            energy: vec![0.0; scales],
            acc: vec![Complex32::new(0.0, 0.0); scales],
        }
    }

    /// Scale factor of sample `i`.
    fn factor(&self, i: usize) -> f32 {
        // sample order: index 0 is no change, then the circular order of the label
        let mid = (self.scales / 2) as isize;
        let d = if i as isize > mid {
            i as isize - self.scales as isize
        } else {
            i as isize
        };
        self.step.powi(d as i32)
    }

    /// The descriptor signals of the box `w x h` at `(cx, cy)` over all scales, transformed
    /// along the scale axis, into `sig`.
    fn extract(&mut self, pyr: &Pyramid, cx: f32, cy: f32, w: f32, h: f32) {
        let (s, d) = (self.scales, self.dims);
        // the Hann window is centred on "no change": window index (i + mid) mod S
        let mid = s / 2;
        // every scale from the level of the smallest one: no blur jump across the series
        let level_step =
            (w / self.model_w as f32).min(h / self.model_h as f32) * self.factor(mid + 1);
        // the scales are independent samples, each into its own row of `desc`: the same
        // numbers whatever the thread count
        self.workers.fit(|| (Vec::new(), FeatureMap::default()));
        let mut desc = std::mem::take(&mut self.desc);
        desc.resize(s * d, 0.0);
        let (model_w, model_h) = (self.model_w, self.model_h);
        let (this, workers) = (&*self, &self.workers);
        let describe = |i: usize, row: &mut [f32], patch: &mut Vec<f32>, feat: &mut FeatureMap| {
            let f = this.factor(i);
            pyr.sample_rect_level(cx, cy, w * f, h * f, model_w, model_h, level_step, patch);
            cell_features(patch, model_w, model_h, CELL, feat);
            row.copy_from_slice(&feat.data[..d]);
        };
        desc.par_chunks_mut(d).enumerate().for_each(|(i, row)| {
            workers.with(
                || (Vec::new(), FeatureMap::default()),
                |(patch, feat)| describe(i, row, patch, feat),
            )
        });
        for (i, row) in desc.chunks_exact(d).enumerate() {
            let win = self.window[(i + mid) % s];
            for (k, &v) in row.iter().enumerate() {
                self.sig[k * s + i] = Complex32::new(v * win, 0.0);
            }
        }
        self.desc = desc;
        for k in 0..d {
            self.fwd
                .process_with_scratch(&mut self.sig[k * s..(k + 1) * s], &mut self.scratch);
        }
    }

    /// Learns the box at `(cx, cy)` with `rate` (1 replaces the model).
    pub fn train(&mut self, pyr: &Pyramid, cx: f32, cy: f32, w: f32, h: f32, rate: f32) {
        self.extract(pyr, cx, cy, w, h);
        let rate = if self.trained {
            rate.clamp(0.0, 1.0)
        } else {
            1.0
        };
        let keep = 1.0 - rate;
        let s = self.scales;
        let e = &mut self.energy;
        e.iter_mut().for_each(|v| *v = 0.0);
        for k in 0..self.dims {
            let sig = &self.sig[k * s..(k + 1) * s];
            let num = &mut self.num[k * s..(k + 1) * s];
            for (((slot, &x), ei), &g) in num.iter_mut().zip(sig).zip(e.iter_mut()).zip(&self.label)
            {
                *ei += x.norm_sqr();
                *slot = *slot * keep + g * x.conj() * rate;
            }
        }
        for (d, &v) in self.den.iter_mut().zip(e.iter()) {
            *d = *d * keep + v * rate;
        }
        self.trained = true;
    }

    /// The scale change of the box at `(cx, cy)` (a factor near 1), `None` before training.
    pub fn detect(&mut self, pyr: &Pyramid, cx: f32, cy: f32, w: f32, h: f32) -> Option<f32> {
        if !self.trained {
            return None;
        }
        self.extract(pyr, cx, cy, w, h);
        let s = self.scales;
        let lambda = self.lambda * self.den.iter().sum::<f32>() / s as f32 + 1e-12;
        let acc = &mut self.acc;
        acc.iter_mut().for_each(|a| *a = Complex32::new(0.0, 0.0));
        for k in 0..self.dims {
            for (i, a) in acc.iter_mut().enumerate() {
                *a += self.num[k * s + i] * self.sig[k * s + i];
            }
        }
        for (a, d) in acc.iter_mut().zip(&self.den) {
            *a /= d + lambda;
        }
        self.inv.process_with_scratch(acc, &mut self.scratch);
        // the response is the real part, read in place
        let r = |i: usize| acc[i].re;
        let mut best = 0;
        for i in 0..s {
            if r(i) > r(best) {
                best = i;
            }
        }
        let sub = gaussian_vertex(r((best + s - 1) % s), r(best), r((best + 1) % s));
        let mid = (s / 2) as isize;
        let d = if best as isize > mid {
            best as isize - s as isize
        } else {
            best as isize
        } as f32
            + sub;
        Some(self.step.powf(d))
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::tracking::image::LumaView;

    /// A ring target of radius `r` at the centre of a flat frame.
    fn ring(w: usize, h: usize, r: f32) -> Vec<u8> {
        (0..w * h)
            .map(|i| {
                let (x, y) = (
                    (i % w) as f32 - w as f32 / 2.0,
                    (i / w) as f32 - h as f32 / 2.0,
                );
                let d = (x * x + y * y).sqrt() / r;
                let v = if d < 1.0 {
                    60.0 + 160.0 * ((d * 9.0).sin() * 0.5 + 0.5)
                } else {
                    100.0
                };
                v as u8
            })
            .collect()
    }

    #[test]
    fn recovers_a_change_of_size() {
        let (w, h) = (200, 200);
        let mut pyr = Pyramid::default();
        let f0 = ring(w, h, 30.0);
        pyr.build(&LumaView::from_u8(&f0, w, h, w).unwrap(), 1);
        let mut sf = ScaleFilter::new(60.0, 60.0, 33, 1.02);
        assert!(sf.detect(&pyr, 100.0, 100.0, 60.0, 60.0).is_none());
        sf.train(&pyr, 100.0, 100.0, 60.0, 60.0, 1.0);
        for grow in [1.0f32, 1.06, 0.93, 1.12] {
            let f = ring(w, h, 30.0 * grow);
            pyr.build(&LumaView::from_u8(&f, w, h, w).unwrap(), 1);
            let s = sf.detect(&pyr, 100.0, 100.0, 60.0, 60.0).unwrap();
            assert!(
                (s / grow - 1.0).abs() < 0.025,
                "grown by {grow}, estimated {s}"
            );
        }
    }

    #[test]
    fn the_same_estimate_on_one_and_three_threads() {
        // the scales are sampled in parallel: the pool size must not change a bit
        let (w, h) = (200, 200);
        let estimate = |threads: usize| {
            let pool = rayon::ThreadPoolBuilder::new()
                .num_threads(threads)
                .build()
                .unwrap();
            pool.install(|| {
                let mut pyr = Pyramid::default();
                let f0 = ring(w, h, 30.0);
                pyr.build(&LumaView::from_u8(&f0, w, h, w).unwrap(), 1);
                let mut sf = ScaleFilter::new(60.0, 60.0, 33, 1.02);
                sf.train(&pyr, 100.0, 100.0, 60.0, 60.0, 1.0);
                let f = ring(w, h, 33.0);
                pyr.build(&LumaView::from_u8(&f, w, h, w).unwrap(), 1);
                sf.detect(&pyr, 101.0, 99.0, 60.0, 60.0).unwrap()
            })
        };
        assert_eq!(estimate(1).to_bits(), estimate(3).to_bits());
    }
}
