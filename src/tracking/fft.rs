// SPDX-License-Identifier: MIT OR Apache-2.0
//! 2-D FFTs of row-major complex grids, built on rustfft's 1-D plans (rows in one batched
//! call, then the columns through a transpose), shared by the camera-motion estimate and the
//! correlation filter. Plans and scratch are made once per grid size; no frame allocates.

use std::sync::Arc;

pub use rustfft::num_complex::Complex32;
use rustfft::{Fft, FftPlanner};

/// Forward and inverse 2-D transforms of a `height x width` grid. Unnormalised both ways:
/// `inverse(forward(x)) = width * height * x`.
pub struct Fft2 {
    width: usize,
    height: usize,
    row_fwd: Arc<dyn Fft<f32>>,
    row_inv: Arc<dyn Fft<f32>>,
    col_fwd: Arc<dyn Fft<f32>>,
    col_inv: Arc<dyn Fft<f32>>,
    scratch: Vec<Complex32>,
    transposed: Vec<Complex32>,
}

impl std::fmt::Debug for Fft2 {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        write!(f, "Fft2({}x{})", self.width, self.height)
    }
}

impl Clone for Fft2 {
    fn clone(&self) -> Self {
        Fft2::new(self.width, self.height)
    }
}

impl Fft2 {
    /// Plans for a grid of `width x height` (both at least 1).
    pub fn new(width: usize, height: usize) -> Self {
        let (width, height) = (width.max(1), height.max(1));
        let mut planner = FftPlanner::new();
        let row_fwd = planner.plan_fft_forward(width);
        let row_inv = planner.plan_fft_inverse(width);
        let col_fwd = planner.plan_fft_forward(height);
        let col_inv = planner.plan_fft_inverse(height);
        let scratch_len = [&row_fwd, &row_inv, &col_fwd, &col_inv]
            .iter()
            .map(|p| p.get_inplace_scratch_len())
            .max()
            .unwrap_or(0);
        Fft2 {
            width,
            height,
            row_fwd,
            row_inv,
            col_fwd,
            col_inv,
            scratch: vec![Complex32::new(0.0, 0.0); scratch_len],
            transposed: vec![Complex32::new(0.0, 0.0); width * height],
        }
    }

    pub fn width(&self) -> usize {
        self.width
    }

    pub fn height(&self) -> usize {
        self.height
    }

    /// In-place forward transform of `data` (`height` rows of `width`).
    pub fn forward(&mut self, data: &mut [Complex32]) {
        self.run(data, true);
    }

    /// In-place inverse transform (unnormalised).
    pub fn inverse(&mut self, data: &mut [Complex32]) {
        self.run(data, false);
    }

    /// Forward transforms of two real grids for the cost of one: `data` holds `a + i b` (grid
    /// `a` in the real parts, `b` in the imaginary ones) and is transformed in place; their
    /// spectra are then split by Hermitian symmetry into `a_hat` and `b_hat`,
    /// `Â(k) = (Z(k) + conj Z(−k)) / 2` and `B̂(k) = (Z(k) − conj Z(−k)) / 2i`.
    pub fn forward_pair(
        &mut self,
        data: &mut [Complex32],
        a_hat: &mut [Complex32],
        b_hat: &mut [Complex32],
    ) {
        self.run(data, true);
        let (w, h) = (self.width, self.height);
        for v in 0..h {
            let nv = (h - v) % h;
            let (row, a_row, b_row) = (
                &data[v * w..(v + 1) * w],
                &mut a_hat[v * w..(v + 1) * w],
                &mut b_hat[v * w..(v + 1) * w],
            );
            let mirror = &data[nv * w..(nv + 1) * w];
            let split = |z: Complex32, m: Complex32, a: &mut Complex32, b: &mut Complex32| {
                let zc = m.conj();
                *a = (z + zc) * 0.5;
                let e = z - zc;
                *b = Complex32::new(0.5 * e.im, -0.5 * e.re);
            };
            // column −u is column 0 for u = 0 and w − u after it
            split(row[0], mirror[0], &mut a_row[0], &mut b_row[0]);
            for (((&z, &m), a), b) in row[1..]
                .iter()
                .zip(mirror[1..].iter().rev())
                .zip(&mut a_row[1..])
                .zip(&mut b_row[1..])
            {
                split(z, m, a, b);
            }
        }
    }

    fn run(&mut self, data: &mut [Complex32], forward: bool) {
        let (w, h) = (self.width, self.height);
        assert_eq!(data.len(), w * h, "grid size");
        let (row, col) = if forward {
            (&self.row_fwd, &self.col_fwd)
        } else {
            (&self.row_inv, &self.col_inv)
        };
        // every row in one batched call
        row.process_with_scratch(data, &mut self.scratch);
        transpose(data, &mut self.transposed, w, h);
        col.process_with_scratch(&mut self.transposed, &mut self.scratch);
        transpose(&self.transposed, data, h, w);
    }
}

/// `out[x * h + y] = a[y * w + x]` for a `h x w` row-major `a`. The `transpose` crate (what
/// rustfft itself uses) is twice as fast as a blocked loop with bounds checks on these grids,
/// where the two transposes cost more than the butterflies.
fn transpose(a: &[Complex32], out: &mut [Complex32], w: usize, h: usize) {
    transpose::transpose(a, out, w, h);
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn forward_then_inverse_is_the_identity_times_the_size_and_a_delta_is_flat() {
        let (w, h) = (12, 10);
        let mut f = Fft2::new(w, h);
        let orig: Vec<Complex32> = (0..w * h)
            .map(|i| Complex32::new((i % 7) as f32, (i % 3) as f32 - 1.0))
            .collect();
        let mut d = orig.clone();
        f.forward(&mut d);
        f.inverse(&mut d);
        for (a, b) in d.iter().zip(&orig) {
            assert!((a / (w * h) as f32 - b).norm() < 1e-4);
        }
        let mut delta = vec![Complex32::new(0.0, 0.0); w * h];
        delta[0] = Complex32::new(1.0, 0.0);
        f.forward(&mut delta);
        assert!(delta
            .iter()
            .all(|v| (v - Complex32::new(1.0, 0.0)).norm() < 1e-6));
    }

    #[test]
    fn a_pair_of_real_grids_transforms_as_each_alone() {
        let (w, h) = (12, 10);
        let mut f = Fft2::new(w, h);
        let grid = |k: usize| -> Vec<Complex32> {
            (0..w * h)
                .map(|i| Complex32::new(((i * k) % 13) as f32 - 6.0, 0.0))
                .collect()
        };
        let (mut a, mut b) = (grid(7), grid(5));
        let mut pair: Vec<Complex32> = a
            .iter()
            .zip(&b)
            .map(|(x, y)| Complex32::new(x.re, y.re))
            .collect();
        let mut a_hat = vec![Complex32::new(0.0, 0.0); w * h];
        let mut b_hat = a_hat.clone();
        f.forward_pair(&mut pair, &mut a_hat, &mut b_hat);
        f.forward(&mut a);
        f.forward(&mut b);
        for (x, y) in a_hat.iter().zip(&a).chain(b_hat.iter().zip(&b)) {
            assert!((x - y).norm() < 1e-3, "{x} vs {y}");
        }
    }

    #[test]
    fn a_shift_is_a_phase_ramp() {
        // x shifted by (dx, dy) circularly: X'(u, v) = X(u, v) e^{-2πi (u dx / w + v dy / h)}
        let (w, h) = (8, 6);
        let mut f = Fft2::new(w, h);
        let x: Vec<Complex32> = (0..w * h)
            .map(|i| Complex32::new(((i * 31) % 11) as f32, 0.0))
            .collect();
        let (dx, dy) = (3, 2);
        let mut s = vec![Complex32::new(0.0, 0.0); w * h];
        for y in 0..h {
            for xx in 0..w {
                s[((y + dy) % h) * w + (xx + dx) % w] = x[y * w + xx];
            }
        }
        let mut fx = x.clone();
        let mut fs = s;
        f.forward(&mut fx);
        f.forward(&mut fs);
        for v in 0..h {
            for u in 0..w {
                let ph = -std::f32::consts::TAU
                    * (u as f32 * dx as f32 / w as f32 + v as f32 * dy as f32 / h as f32);
                let expect = fx[v * w + u] * Complex32::from_polar(1.0, ph);
                assert!((fs[v * w + u] - expect).norm() < 1e-3);
            }
        }
    }
}
