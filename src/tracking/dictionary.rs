// SPDX-License-Identifier: MIT OR Apache-2.0
//! The joint dictionary `D = [Dp, Dn]` (eq. 2-6): positive templates cropped within `r1` of the
//! target centre (eq. 3), negative templates from the `r2..r3` annulus (eq. 5), every column
//! unit-L2 normalised, and the Gram matrix `DᵀD` shared by all particles of a frame.

use super::apg::{dot, dots, spectral_norm};
use super::geometry::Pose;
use super::image::{warp_patch, Plane};
use super::rng::TrackerRng;

#[derive(Debug, Clone)]
pub struct Dictionary {
    /// Pixels per template, q = side².
    pub q: usize,
    pub side: usize,
    pub np: usize,
    pub nn: usize,
    /// Atom `k` is `atoms[k*q..(k+1)*q]`; positives first.
    pub atoms: Vec<f32>,
    /// `(np+nn)²` row-major `DᵀD`.
    pub gram: Vec<f32>,
    /// `‖DᵀD‖₂`.
    pub gram_norm: f32,
    /// The atoms pixel by pixel: pixel `i`'s value in every atom is `by_pixel[i*n..(i+1)*n]`
    /// (`Dᵀ`, row-major). Kept with the Gram by [`Dictionary::update_gram`], for the masked
    /// Gram of the occlusion step, which reads whole pixels.
    pub by_pixel: Vec<f32>,
    /// Template weights ζ of Algorithm 2 (positives only).
    pub weights: Vec<f32>,
    scratch: Vec<f32>,
}

impl Dictionary {
    pub fn n(&self) -> usize {
        self.np + self.nn
    }

    pub fn atom(&self, k: usize) -> &[f32] {
        &self.atoms[k * self.q..(k + 1) * self.q]
    }

    /// Builds the positive and negative templates around `state` (Algorithm 3, line 2).
    ///
    /// The first positive template is the target itself; the others are drawn uniformly in the
    /// open disc of radius `r1` (eq. 3). ζ starts uniform at 1/Np: Algorithm 2 writes 1/P, but P
    /// there can only be the template count, since the weights are normalised to sum to 1 (§III.C.2).
    #[allow(clippy::too_many_arguments)]
    pub fn new(
        plane: &Plane,
        state: &Pose,
        w0: f32,
        h0: f32,
        side: usize,
        np: usize,
        nn: usize,
        r1: f32,
        r2: f32,
        r3: f32,
        rng: &mut TrackerRng,
    ) -> Self {
        let q = side * side;
        let mut d = Dictionary {
            q,
            side,
            np,
            nn,
            atoms: vec![0.0; (np + nn) * q],
            gram: vec![0.0; (np + nn) * (np + nn)],
            gram_norm: 0.0,
            by_pixel: vec![0.0; (np + nn) * q],
            weights: vec![1.0 / np as f32; np],
            scratch: Vec::new(),
        };
        for k in 0..np {
            let (dx, dy) = if k == 0 {
                (0.0, 0.0)
            } else {
                rng.in_annulus(0.0, r1)
            };
            let s = Pose {
                cx: state.cx + dx,
                cy: state.cy + dy,
                ..*state
            };
            warp_patch(plane, &s, w0, h0, side, &mut d.atoms[k * q..(k + 1) * q]);
        }
        d.resample_negatives(plane, state, w0, h0, r2, r3, rng);
        d
    }

    /// Replaces every negative template by a fresh draw from the annulus around `state`
    /// (§III.C.2: "remove the templates in the previous and add the new templates").
    #[allow(clippy::too_many_arguments)]
    pub fn resample_negatives(
        &mut self,
        plane: &Plane,
        state: &Pose,
        w0: f32,
        h0: f32,
        r2: f32,
        r3: f32,
        rng: &mut TrackerRng,
    ) {
        let q = self.q;
        for k in self.np..self.n() {
            let (dx, dy) = rng.in_annulus(r2, r3);
            let s = Pose {
                cx: state.cx + dx,
                cy: state.cy + dy,
                ..*state
            };
            warp_patch(
                plane,
                &s,
                w0,
                h0,
                self.side,
                &mut self.atoms[k * q..(k + 1) * q],
            );
        }
        self.update_gram();
    }

    /// Overwrites positive template `k` with the unit-norm patch `y`.
    pub fn set_positive(&mut self, k: usize, y: &[f32]) {
        let q = self.q;
        self.atoms[k * q..(k + 1) * q].copy_from_slice(y);
        self.update_gram();
    }

    /// Recomputes `DᵀD`, its spectral norm and the pixel-major copy: once per frame, never per
    /// particle.
    pub fn update_gram(&mut self) {
        let n = self.n();
        for i in 0..n {
            for j in i..n {
                let v = dot(self.atom(i), self.atom(j));
                self.gram[i * n + j] = v;
                self.gram[j * n + i] = v;
            }
        }
        self.gram_norm = spectral_norm(&self.gram, n, &mut self.scratch);
        self.by_pixel.resize(n * self.q, 0.0);
        transpose::transpose(&self.atoms, &mut self.by_pixel, self.q, n);
    }

    /// `out = Dᵀ y`.
    pub fn correlate(&self, y: &[f32], out: &mut [f32]) {
        dots(&self.atoms, y, out);
    }

    /// `out = D α` (the reconstruction).
    pub fn reconstruct(&self, alpha: &[f32], out: &mut [f32]) {
        out.iter_mut().for_each(|x| *x = 0.0);
        for (k, &a) in alpha.iter().enumerate() {
            if a != 0.0 {
                for (o, d) in out.iter_mut().zip(self.atom(k)) {
                    *o += a * d;
                }
            }
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::tracking::geometry::BBox;
    use crate::tracking::image::LumaView;

    #[test]
    fn templates_are_unit_norm_and_gram_is_consistent() {
        let w = 120;
        let h = 90;
        let data: Vec<u8> = (0..w * h)
            .map(|i| (((i % w) * 7 + (i / w) * 3) % 256) as u8)
            .collect();
        let v = LumaView::from_u8(&data, w, h, w).unwrap();
        let mut p = Plane::default();
        Plane::decimate(&v, 1, &mut p);
        let s = Pose::from_box(&BBox::new(40.0, 30.0, 30.0, 20.0));
        let mut rng = TrackerRng::new(1);
        let d = Dictionary::new(&p, &s, 30.0, 20.0, 16, 10, 15, 4.0, 8.0, 30.0, &mut rng);
        assert_eq!(d.n(), 25);
        for k in 0..d.n() {
            let n = dot(d.atom(k), d.atom(k));
            assert!((n - 1.0).abs() < 1e-4);
            assert!((d.gram[k * 25 + k] - 1.0).abs() < 1e-4);
        }
        assert!(d.gram_norm >= 1.0 && d.gram_norm <= 25.0 * 1.01);
        // the first positive template is the target patch itself
        let mut y = vec![0.0; 256];
        warp_patch(&p, &s, 30.0, 20.0, 16, &mut y);
        assert_eq!(&y[..], d.atom(0));
    }
}
