// SPDX-License-Identifier: MIT OR Apache-2.0
//! A multi-channel discriminative correlation filter (extension `cf_weight`): the
//! discriminative appearance beside the sparse model.
//!
//! The search window is a square of `padding · sqrt(w h)` frame pixels around the target,
//! resampled so that it always covers `cells x cells` feature cells (the target covers
//! `cells / padding` cells whatever its size in pixels: this is what makes 12 px targets and
//! 350 px targets equally trackable). Features are fHOG plus grey ([`super::features`]) under
//! a cosine window. The filter is the closed-form ridge regression of MOSSE/DSST in the
//! Fourier domain, one numerator per channel over a shared denominator,
//!
//! ```text
//! A_l = Ĝ ⊙ conj(X̂_l),   B = Σ_l X̂_l ⊙ conj(X̂_l),   response(z) = F⁻¹{ Σ_l A_l ⊙ Ẑ_l / (B + λ) }
//! ```
//!
//! with a Gaussian label `g` peaked at zero displacement; `A` and `B` are running averages
//! with learning rate η. The response's peak is the target's displacement; its
//! peak-to-sidelobe ratio (PSR) says how sure the filter is.
//!
//! References: D. S. Bolme et al., "Visual object tracking using adaptive correlation
//! filters", CVPR 2010; M. Danelljan et al., "Accurate scale estimation for robust visual
//! tracking" (DSST), BMVC 2014; J. F. Henriques et al., "High-speed tracking with kernelized
//! correlation filters", TPAMI 2015.

use super::camera_motion::{gaussian_vertex, peak_to_sidelobe};
use super::features::{
    add_colour_cells, cell_features, FeatureMap, Pyramid, CHANNELS, COLOUR_CHANNELS,
};
use super::fft::{Complex32, Fft2};
use super::per_thread::PerThread;
use rayon::prelude::*;

/// Fixed settings of a filter.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct FilterConfig {
    /// Feature cells per window side.
    pub cells: usize,
    /// Pixels per cell side in the resampled window.
    pub cell: usize,
    /// Window side over the target's geometric size sqrt(w h).
    pub padding: f32,
    /// Gaussian label width over the target's size in cells (KCF's output sigma factor).
    pub sigma: f32,
    /// Ridge regulariser λ.
    pub lambda: f32,
    /// Constrain the filter's support to the target box (CSR-DCF, solved by ADMM) instead of
    /// the whole window: with a 4x window a plain filter learns mostly background, and locks
    /// onto it when the target moves across a textured scene.
    pub constrained: bool,
    /// Add the cells' mean Cb and Cr to the grey features (extension `colour`); on frames
    /// without chroma those channels are zero.
    pub colour: bool,
}

impl FilterConfig {
    /// Feature channels per cell: fHOG, the grey, and with `colour` Cb and Cr.
    pub fn channels(&self) -> usize {
        CHANNELS + if self.colour { COLOUR_CHANNELS } else { 0 }
    }
}

impl Default for FilterConfig {
    fn default() -> Self {
        FilterConfig {
            cells: 48,
            cell: 4,
            padding: 4.0,
            sigma: 0.1,
            lambda: 1e-3,
            constrained: true,
            colour: false,
        }
    }
}

/// A correlation response over the search window.
#[derive(Debug, Clone, Default)]
pub struct Response {
    /// Window centre, frame pixels.
    pub cx: f32,
    /// Window centre, frame pixels.
    pub cy: f32,
    /// Window side, frame pixels.
    pub side: f32,
    /// Cells on a side of the map.
    pub cells: usize,
    /// `cells x cells`, row-major, centred: entry `(cells/2, cells/2)` is zero displacement.
    pub map: Vec<f32>,
    /// The peak, frame pixels (sub-cell).
    pub peak_x: f32,
    /// The peak, frame pixels (sub-cell).
    pub peak_y: f32,
    /// The peak's response.
    pub peak: f32,
    /// Peak-to-sidelobe ratio: how clearly the peak stands out of the map.
    pub psr: f32,
}

impl Response {
    /// Frame pixels per cell.
    pub fn cell_px(&self) -> f32 {
        self.side / self.cells.max(1) as f32
    }

    /// The response at frame point `(x, y)` (bilinear between cells); points outside the
    /// window get the smallest value of the map.
    pub fn at(&self, x: f32, y: f32) -> f32 {
        let n = self.cells;
        if n < 2 || self.map.len() != n * n {
            return 0.0;
        }
        let c = self.cell_px();
        let u = (x - self.cx) / c + (n / 2) as f32;
        let v = (y - self.cy) / c + (n / 2) as f32;
        let max = (n - 1) as f32;
        if !(u >= 0.0 && v >= 0.0 && u <= max && v <= max) {
            return self.min();
        }
        let (x0, y0) = ((u as usize).min(n - 2), (v as usize).min(n - 2));
        let (fx, fy) = (u - x0 as f32, v - y0 as f32);
        let i = y0 * n + x0;
        let m = &self.map;
        let top = m[i] + fx * (m[i + 1] - m[i]);
        let bot = m[i + n] + fx * (m[i + n + 1] - m[i + n]);
        top + fy * (bot - top)
    }

    /// The smallest response in the map.
    pub fn min(&self) -> f32 {
        self.map
            .iter()
            .copied()
            .fold(f32::INFINITY, f32::min)
            .min(0.0)
    }

    /// The `k` highest local maxima (3x3 neighbourhoods, at least `sep` cells apart), as
    /// `(x, y, value)` in frame pixels, best first.
    pub fn peaks(&self, k: usize, sep: usize) -> Vec<(f32, f32, f32)> {
        let n = self.cells;
        let m = &self.map;
        let mut cand: Vec<(usize, usize, f32)> = Vec::new();
        for y in 1..n.saturating_sub(1) {
            for x in 1..n - 1 {
                let v = m[y * n + x];
                let local = (-1isize..=1).all(|dy| {
                    (-1isize..=1).all(|dx| {
                        let j = ((y as isize + dy) as usize) * n + (x as isize + dx) as usize;
                        j == y * n + x || m[j] <= v
                    })
                });
                if local {
                    cand.push((x, y, v));
                }
            }
        }
        cand.sort_by(|a, b| b.2.total_cmp(&a.2).then((a.1, a.0).cmp(&(b.1, b.0))));
        let mut out: Vec<(usize, usize, f32)> = Vec::new();
        for c in cand {
            if out.len() >= k {
                break;
            }
            if out
                .iter()
                .all(|o| o.0.abs_diff(c.0).max(o.1.abs_diff(c.1)) >= sep)
            {
                out.push(c);
            }
        }
        let cp = self.cell_px();
        out.iter()
            .map(|&(x, y, v)| {
                (
                    self.cx + (x as f32 - (n / 2) as f32) * cp,
                    self.cy + (y as f32 - (n / 2) as f32) * cp,
                    v,
                )
            })
            .collect()
    }
}

/// The filter and its working memory.
#[derive(Debug, Clone)]
pub struct CorrelationFilter {
    cfg: FilterConfig,
    fft: Fft2,
    window: Vec<f32>,
    label: Vec<Complex32>,
    num: Vec<Complex32>,
    den: Vec<f32>,
    /// The constrained filters Ĥ_l (one per channel), when `constrained`.
    filt: Vec<Complex32>,
    trained: bool,
    /// Counts trainings, so the wide search knows when its cached filters are stale.
    version: u64,
    wide: Option<Wide>,
    admm: Admm,
    /// Each pool thread's transform and solver for the per-channel work.
    workers: PerThread<(Fft2, Admm)>,
    patch: Vec<f32>,
    /// Cb and Cr at the cell pitch, with `colour`.
    chroma: (Vec<f32>, Vec<f32>),
    feat: FeatureMap,
    spec: Vec<Complex32>,
    acc: Vec<Complex32>,
    /// `cfg.channels()`.
    channels: usize,
}

impl CorrelationFilter {
    /// An untrained filter (at least 4 cells on a side).
    pub fn new(cfg: FilterConfig) -> Self {
        let cells = cfg.cells.max(4);
        let cfg = FilterConfig { cells, ..cfg };
        let n = cells * cells;
        let hann: Vec<f32> = (0..cells)
            .map(|i| {
                let t = (i as f32 + 0.5) / cells as f32;
                0.5 - 0.5 * (std::f32::consts::TAU * t).cos()
            })
            .collect();
        let window = (0..n).map(|i| hann[i % cells] * hann[i / cells]).collect();
        // Gaussian label, peak at zero displacement = index (0, 0) of the circular grid
        let sigma = (cfg.sigma * cells as f32 / cfg.padding).max(0.25);
        let wrap = |k: usize| {
            if k > cells / 2 {
                k as f32 - cells as f32
            } else {
                k as f32
            }
        };
        let mut label: Vec<Complex32> = (0..n)
            .map(|i| {
                let (x, y) = (wrap(i % cells), wrap(i / cells));
                Complex32::new((-(x * x + y * y) / (2.0 * sigma * sigma)).exp(), 0.0)
            })
            .collect();
        let mut fft = Fft2::new(cells, cells);
        fft.forward(&mut label);
        let channels = cfg.channels();
        CorrelationFilter {
            cfg,
            fft,
            window,
            label,
            num: vec![Complex32::new(0.0, 0.0); channels * n],
            den: vec![0.0; n],
            filt: vec![Complex32::new(0.0, 0.0); channels * n],
            trained: false,
            version: 0,
            wide: None,
            admm: Admm::new(n),
            workers: PerThread::new(),
            patch: Vec::new(),
            chroma: (Vec::new(), Vec::new()),
            feat: FeatureMap::default(),
            spec: vec![Complex32::new(0.0, 0.0); channels * n],
            acc: vec![Complex32::new(0.0, 0.0); n],
            channels,
        }
    }

    /// The configuration in use.
    pub fn config(&self) -> &FilterConfig {
        &self.cfg
    }

    /// True after the first [`CorrelationFilter::train`].
    pub fn is_trained(&self) -> bool {
        self.trained
    }

    /// Window side in frame pixels for a target of geometric size `size` = sqrt(w h).
    pub fn window_side(&self, size: f32) -> f32 {
        (self.cfg.padding * size).max(self.cfg.cells as f32)
    }

    /// Features of the window at `(cx, cy)`, cosine-windowed and transformed, into `spec`.
    fn extract(&mut self, pyr: &Pyramid, cx: f32, cy: f32, side: f32) {
        let px = self.cfg.cells * self.cfg.cell;
        self.features(pyr, cx, cy, side, px);
        let channels = self.channels;
        let cells = self.cfg.cells;
        let n = cells * cells;
        self.workers.fit(|| (Fft2::new(cells, cells), Admm::new(n)));
        let (feat, window, workers) = (&self.feat, &self.window, &self.workers);
        // one transform per pair of channels, each pair into its own slots: the same numbers
        // whatever the thread count (a plan per thread, as plans keep scratch)
        self.spec
            .par_chunks_mut(2 * n)
            .enumerate()
            .for_each(|(k, dst)| {
                // a lone last channel rides with itself, its twin's spectrum discarded
                let a = 2 * k;
                let b = if a + 1 < channels { a + 1 } else { a };
                workers.with(
                    || (Fft2::new(cells, cells), Admm::new(n)),
                    |(fft, admm)| {
                        let Admm { tmp: pair, hc, .. } = admm;
                        for (((p, &sa), &sb), &w) in pair
                            .iter_mut()
                            .zip(feat.channel(a))
                            .zip(feat.channel(b))
                            .zip(window)
                        {
                            *p = Complex32::new(sa * w, sb * w);
                        }
                        let (da, db) = if dst.len() == 2 * n {
                            dst.split_at_mut(n)
                        } else {
                            (dst, &mut hc[1][..])
                        };
                        fft.forward_pair(pair, da, db);
                    },
                )
            });
    }

    /// The features of the `side`-pixel window at `(cx, cy)` resampled to `px` pixels, into
    /// `feat`: fHOG and grey, then with `colour` the cells' Cb and Cr.
    fn features(&mut self, pyr: &Pyramid, cx: f32, cy: f32, side: f32, px: usize) {
        pyr.sample_square(cx, cy, side, px, &mut self.patch);
        cell_features(&self.patch, px, px, self.cfg.cell, &mut self.feat);
        if self.cfg.colour {
            let cells = px / self.cfg.cell.max(1);
            let (cb, cr) = &mut self.chroma;
            pyr.sample_chroma(cx, cy, side, cells, cb, cr);
            add_colour_cells(&mut self.feat, cb, cr);
        }
    }

    /// Learns the window at `(cx, cy)` with rate `rate` (1 replaces the model); `target` is
    /// the target's `(w, h)` in frame pixels (the support of a constrained filter).
    #[allow(clippy::too_many_arguments)]
    pub fn train(
        &mut self,
        pyr: &Pyramid,
        cx: f32,
        cy: f32,
        side: f32,
        target: (f32, f32),
        rate: f32,
    ) {
        self.extract(pyr, cx, cy, side);
        let rate = if self.trained {
            rate.clamp(0.0, 1.0)
        } else {
            1.0
        };
        let n = self.cfg.cells * self.cfg.cells;
        let keep = 1.0 - rate;
        if self.cfg.constrained {
            let cells = self.cfg.cells;
            let cp = side / cells as f32;
            self.admm.set_mask(cells, target.0 / cp, target.1 / cp);
            let lambda = self.cfg.lambda;
            let (label, mask) = (&self.label, &self.admm.mask);
            // channels are solved independently (CSR-DCF), two per task (they share the
            // transforms), each into its own slot: the same numbers whatever the thread count
            let workers = &self.workers;
            self.filt
                .par_chunks_mut(2 * n)
                .zip(self.spec.par_chunks(2 * n))
                .for_each(|(model, x)| {
                    // `extract` fitted the slots
                    workers.with(
                        || (Fft2::new(cells, cells), Admm::new(n)),
                        |(fft, admm)| {
                            let (xa, xb) = x.split_at(n.min(x.len()));
                            let h = admm.solve_pair(fft, xa, xb, label, mask, lambda);
                            for (model, h) in model.chunks_exact_mut(n).zip(h) {
                                for (slot, &v) in model.iter_mut().zip(h) {
                                    *slot = *slot * keep + v * rate;
                                }
                            }
                        },
                    );
                });
        } else {
            for i in 0..n {
                let mut e = 0.0;
                for c in 0..self.channels {
                    let x = self.spec[c * n + i];
                    e += x.norm_sqr();
                    let a = self.label[i] * x.conj();
                    let slot = &mut self.num[c * n + i];
                    *slot = *slot * keep + a * rate;
                }
                self.den[i] = self.den[i] * keep + e * rate;
            }
        }
        self.trained = true;
        self.version += 1;
    }

    /// The response over the window at `(cx, cy)`; `None` before the first training.
    pub fn detect(&mut self, pyr: &Pyramid, cx: f32, cy: f32, side: f32) -> Option<Response> {
        if !self.trained {
            return None;
        }
        self.extract(pyr, cx, cy, side);
        let cells = self.cfg.cells;
        let n = cells * cells;
        if self.cfg.constrained {
            // response = F⁻¹ Σ_l Ẑ_l conj(Ĥ_l), channels weighted equally
            self.acc
                .iter_mut()
                .for_each(|a| *a = Complex32::new(0.0, 0.0));
            for c in 0..self.channels {
                let z = &self.spec[c * n..(c + 1) * n];
                let h = &self.filt[c * n..(c + 1) * n];
                for ((a, &zv), &hv) in self.acc.iter_mut().zip(z).zip(h) {
                    *a += zv * hv.conj();
                }
            }
        } else {
            // λ relative to the mean energy, so it means the same for every feature scale
            let lambda = self.cfg.lambda * self.den.iter().sum::<f32>() / n as f32 + 1e-12;
            for i in 0..n {
                let mut s = Complex32::new(0.0, 0.0);
                for c in 0..self.channels {
                    s += self.num[c * n + i] * self.spec[c * n + i];
                }
                self.acc[i] = s / (self.den[i] + lambda);
            }
        }
        self.fft.inverse(&mut self.acc);
        let scale = self.response_scale(cells);
        Some(build_response(&self.acc, cells, cells, scale, cx, cy, side))
    }

    /// 1 / (grid size · channel weight sum) of the response computed over `grid x grid`.
    fn response_scale(&self, grid: usize) -> f32 {
        let channels = if self.cfg.constrained {
            self.channels
        } else {
            1
        };
        1.0 / (grid * grid * channels) as f32
    }

    /// The filter's spectrum for channel `c` in the constrained convention, response =
    /// F⁻¹ Σ_c Ẑ_c conj(Ĥ_c).
    fn channel_spectrum(&self, c: usize, out: &mut [Complex32]) {
        let n = self.cfg.cells * self.cfg.cells;
        if self.cfg.constrained {
            out.copy_from_slice(&self.filt[c * n..(c + 1) * n]);
        } else {
            let lambda = self.cfg.lambda * self.den.iter().sum::<f32>() / n as f32 + 1e-12;
            for (i, o) in out.iter_mut().enumerate() {
                *o = (self.num[c * n + i] / (self.den[i] + lambda)).conj();
            }
        }
    }

    /// The response over a window `factor` times wider than the filter's (`factor · side`
    /// frame pixels, `factor · cells` cells of the same size) at `(cx, cy)`: the re-detection
    /// search. The filter is taken to the spatial domain, zero-padded to the wide grid and
    /// transformed back (cached until the filter is trained again); the wide window has no
    /// cosine window, a constrained filter only sees its own support anyway.
    pub fn detect_wide(
        &mut self,
        pyr: &Pyramid,
        cx: f32,
        cy: f32,
        side: f32,
        factor: usize,
    ) -> Option<Response> {
        if !self.trained {
            return None;
        }
        let factor = factor.clamp(1, 8);
        let cells = self.cfg.cells;
        let m = cells * factor;
        let (nn, mm) = (cells * cells, m * m);
        let stale = self
            .wide
            .as_ref()
            .is_none_or(|w| w.grid != m || w.version != self.version);
        if stale {
            let mut wide = self
                .wide
                .take()
                .filter(|w| w.grid == m)
                .unwrap_or_else(|| Wide {
                    grid: m,
                    version: 0,
                    fft: Fft2::new(m, m),
                    filters: vec![Complex32::new(0.0, 0.0); self.channels * mm],
                    spec: vec![Complex32::new(0.0, 0.0); mm],
                    acc: vec![Complex32::new(0.0, 0.0); mm],
                });
            let mut h = vec![Complex32::new(0.0, 0.0); nn];
            for c in 0..self.channels {
                self.channel_spectrum(c, &mut h);
                self.fft.inverse(&mut h);
                let dst = &mut wide.filters[c * mm..(c + 1) * mm];
                dst.iter_mut().for_each(|v| *v = Complex32::new(0.0, 0.0));
                // the filter's cells keep their coordinates in the top-left corner
                for y in 0..cells {
                    for x in 0..cells {
                        dst[y * m + x] = Complex32::new(h[y * cells + x].re / nn as f32, 0.0);
                    }
                }
                wide.fft.forward(dst);
            }
            wide.version = self.version;
            self.wide = Some(wide);
        }
        let scale = self.response_scale(cells) * nn as f32 / mm as f32;
        let px = m * self.cfg.cell;
        let wside = side * factor as f32;
        self.features(pyr, cx, cy, wside, px);
        let wide = self.wide.as_mut()?;
        wide.acc
            .iter_mut()
            .for_each(|a| *a = Complex32::new(0.0, 0.0));
        for c in 0..self.channels {
            for (d, &v) in wide.spec.iter_mut().zip(self.feat.channel(c)) {
                *d = Complex32::new(v, 0.0);
            }
            wide.fft.forward(&mut wide.spec);
            let h = &wide.filters[c * mm..(c + 1) * mm];
            for ((a, &z), &hv) in wide.acc.iter_mut().zip(&wide.spec).zip(h) {
                *a += z * hv.conj();
            }
        }
        wide.fft.inverse(&mut wide.acc);
        Some(build_response(&wide.acc, cells, m, scale, cx, cy, wside))
    }
}

/// The filter spectra zero-padded to a wide grid, for [`CorrelationFilter::detect_wide`].
#[derive(Debug, Clone)]
struct Wide {
    grid: usize,
    version: u64,
    fft: Fft2,
    filters: Vec<Complex32>,
    spec: Vec<Complex32>,
    acc: Vec<Complex32>,
}

/// The centred response map of a circular correlation `r` over a `grid x grid` window of
/// `side` frame pixels at `(cx, cy)` by a filter of `cells` cells: `r[d]` scores the target
/// at cell `cells/2 + d` of the window, so map cell `q` holds `r[(q − cells/2) mod grid]`.
#[allow(clippy::too_many_arguments)]
fn build_response(
    r: &[Complex32],
    cells: usize,
    grid: usize,
    scale: f32,
    cx: f32,
    cy: f32,
    side: f32,
) -> Response {
    let mut map = vec![0.0f32; grid * grid];
    let shift = grid - (cells / 2) % grid;
    for qy in 0..grid {
        let ry = (qy + shift) % grid;
        for qx in 0..grid {
            let rx = (qx + shift) % grid;
            map[qy * grid + qx] = r[ry * grid + rx].re * scale;
        }
    }
    let mut best = 0;
    for (i, &v) in map.iter().enumerate() {
        if v > map[best] {
            best = i;
        }
    }
    let (bx, by) = (best % grid, best / grid);
    let peak = map[best];
    let psr = peak_to_sidelobe(&map, grid, grid, bx, by, peak);
    let at = |x: usize, y: usize| map[y.min(grid - 1) * grid + x.min(grid - 1)];
    let sx = if bx > 0 && bx + 1 < grid {
        gaussian_vertex(at(bx - 1, by), peak, at(bx + 1, by))
    } else {
        0.0
    };
    let sy = if by > 0 && by + 1 < grid {
        gaussian_vertex(at(bx, by - 1), peak, at(bx, by + 1))
    } else {
        0.0
    };
    let cp = side / grid as f32;
    let half = (grid / 2) as f32;
    Response {
        cx,
        cy,
        side,
        cells: grid,
        peak_x: cx + (bx as f32 + sx - half) * cp,
        peak_y: cy + (by as f32 + sy - half) * cp,
        peak,
        psr,
        map,
    }
}

/// The ADMM of CSR-DCF for one channel: the filter `h` closest to the ridge-regression
/// solution whose support is the mask `m` (the target box),
///
/// ```text
/// Ĥ_c = (Ĝ X̂ + μ Ĥ_m − L̂) / (|X̂|² + μ)
/// h_m = m ⊙ F⁻¹(L̂ + μ Ĥ_c) / (λ / 2D + μ)
/// L̂  ← L̂ + μ (Ĥ_c − Ĥ_m),   μ ← min(β μ, μ_max)
/// ```
///
/// with CSR-DCF's constants (4 iterations, μ = 5, β = 3, μ_max = 20). Reference: A. Lukežič
/// et al., "Discriminative correlation filter with channel and spatial reliability", CVPR
/// 2017 (OpenCV's CSRT).
///
/// Two channels are solved together: `h_m` is real for both, so one complex transform
/// carries channel a in its real part and channel b in its imaginary part (the transforms are
/// most of the training's cost, and this halves them). The inverse needs nothing more, as
/// `F⁻¹(Â + iB̂) = a + i b`; the forward result is split by Hermitian symmetry,
/// `Â(k) = (Z(k) + conj Z(−k)) / 2`, `B̂(k) = (Z(k) − conj Z(−k)) / 2i`.
#[derive(Debug, Clone)]
struct Admm {
    mask: Vec<f32>,
    hc: [Vec<Complex32>; 2],
    hm: [Vec<Complex32>; 2],
    l: [Vec<Complex32>; 2],
    tmp: Vec<Complex32>,
}

impl Admm {
    const ITERATIONS: usize = 4;
    const MU: f32 = 5.0;
    const BETA: f32 = 3.0;
    const MU_MAX: f32 = 20.0;

    fn new(n: usize) -> Self {
        let z = vec![Complex32::new(0.0, 0.0); n];
        Admm {
            mask: vec![0.0; n],
            hc: [z.clone(), z.clone()],
            hm: [z.clone(), z.clone()],
            l: [z.clone(), z.clone()],
            tmp: z,
        }
    }

    /// The target box of `w x h` cells centred on the window (where the training target
    /// sits), at least 2x2 cells.
    fn set_mask(&mut self, cells: usize, w: f32, h: f32) {
        let half = cells as f32 / 2.0;
        let (hw, hh) = ((w / 2.0).max(1.0), (h / 2.0).max(1.0));
        for (i, m) in self.mask.iter_mut().enumerate() {
            let (x, y) = (
                (i % cells) as f32 + 0.5 - half,
                (i / cells) as f32 + 0.5 - half,
            );
            *m = if x.abs() <= hw && y.abs() <= hh {
                1.0
            } else {
                0.0
            };
        }
    }

    /// Solves channels `xa` and `xb` (an empty `xb`: channel a alone) with label `g` and
    /// support `mask` (this `Admm`'s own mask is not used, so a per-thread scratch `Admm` can
    /// share the filter's). Returns the filters of the channels given.
    fn solve_pair<'a>(
        &'a mut self,
        fft: &mut Fft2,
        xa: &[Complex32],
        xb: &[Complex32],
        g: &[Complex32],
        mask: &[f32],
        lambda: f32,
    ) -> impl Iterator<Item = &'a [Complex32]> {
        let n = xa.len();
        let channels = if xb.len() == n { 2 } else { 1 };
        // a lone channel rides with itself; its twin's result is not returned
        let xb = if channels == 2 { xb } else { xa };
        let d = n as f32;
        for v in self.hm.iter_mut().chain(self.l.iter_mut()) {
            v.iter_mut().for_each(|v| *v = Complex32::new(0.0, 0.0));
        }
        let mut mu = Self::MU;
        for _ in 0..Self::ITERATIONS {
            for (c, x) in [xa, xb].into_iter().enumerate() {
                for (((hc, &hm), &l), (&xi, &gi)) in self.hc[c]
                    .iter_mut()
                    .zip(&self.hm[c])
                    .zip(&self.l[c])
                    .zip(x.iter().zip(g))
                {
                    *hc = (gi * xi + hm * mu - l) / (xi.norm_sqr() + mu);
                }
            }
            // tmp = (L̂_a + μ Ĥ_c,a) + i (L̂_b + μ Ĥ_c,b)
            for (t, ((&la, &ca), (&lb, &cb))) in self
                .tmp
                .iter_mut()
                .zip((self.l[0].iter().zip(&self.hc[0])).zip(self.l[1].iter().zip(&self.hc[1])))
            {
                let (a, b) = (la + ca * mu, lb + cb * mu);
                *t = Complex32::new(a.re - b.im, a.im + b.re);
            }
            fft.inverse(&mut self.tmp);
            let k = 1.0 / (d * (lambda / (2.0 * d) + mu));
            for (t, &m) in self.tmp.iter_mut().zip(mask) {
                *t *= m * k;
            }
            let [hm_a, hm_b] = &mut self.hm;
            fft.forward_pair(&mut self.tmp, hm_a, hm_b);
            for c in 0..2 {
                for ((l, &hc), &hm) in self.l[c].iter_mut().zip(&self.hc[c]).zip(&self.hm[c]) {
                    *l += (hc - hm) * mu;
                }
            }
            mu = (Self::BETA * mu).min(Self::MU_MAX);
        }
        self.hm.iter().take(channels).map(|v| &v[..])
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::tracking::image::{ChromaView, LumaView};

    /// A textured blob at `(tx, ty)` on a weaker texture that moves with it (a pan).
    fn scene(w: usize, h: usize, tx: f32, ty: f32) -> Vec<u8> {
        (0..w * h)
            .map(|i| {
                let (x, y) = ((i % w) as f32, (i / w) as f32);
                let (u, v) = (x - tx, y - ty);
                let bg = 90.0 + 20.0 * ((u * 0.21).sin() * (v * 0.17).cos());
                if u.abs() < 12.0 && v.abs() < 12.0 {
                    if (u.abs() < 3.0) ^ (v.abs() < 3.0) {
                        230.0
                    } else {
                        40.0
                    }
                } else {
                    bg
                }
                .clamp(0.0, 255.0) as u8
            })
            .collect()
    }

    #[test]
    fn two_channels_solved_together_give_each_one_solved_alone() {
        // spectra of two different real channels, as `extract` makes them
        let cells = 16;
        let n = cells * cells;
        let mut fft = Fft2::new(cells, cells);
        let mut channel = |k: f32| {
            let mut v: Vec<Complex32> = (0..n)
                .map(|i| {
                    let (x, y) = ((i % cells) as f32, (i / cells) as f32);
                    Complex32::new((x * 0.7 * k + y * 0.3).sin() + 0.2 * (x * y * k).cos(), 0.0)
                })
                .collect();
            fft.forward(&mut v);
            v
        };
        let (xa, xb) = (channel(1.0), channel(2.3));
        let cf = CorrelationFilter::new(FilterConfig {
            cells,
            ..FilterConfig::default()
        });
        let mut admm = Admm::new(n);
        admm.set_mask(cells, 5.0, 3.0);
        let mask = admm.mask.clone();
        let solve = |admm: &mut Admm, fft: &mut Fft2, a: &[Complex32], b: &[Complex32]| {
            admm.solve_pair(fft, a, b, &cf.label, &mask, 1e-3)
                .map(|h| h.to_vec())
                .collect::<Vec<_>>()
        };
        let both = solve(&mut admm, &mut fft, &xa, &xb);
        let alone_a = solve(&mut admm, &mut fft, &xa, &[]);
        let alone_b = solve(&mut admm, &mut fft, &xb, &[]);
        assert_eq!((both.len(), alone_a.len()), (2, 1));
        let scale = both[0]
            .iter()
            .chain(&both[1])
            .map(|v| v.norm())
            .fold(0.0, f32::max);
        assert!(scale > 1e-3);
        for (pair, alone) in [(&both[0], &alone_a[0]), (&both[1], &alone_b[0])] {
            for (p, a) in pair.iter().zip(alone) {
                assert!((p - a).norm() <= 1e-4 * scale, "{p} vs {a}");
            }
        }
        // the filter is supported on the mask: its spatial form vanishes outside
        let mut h = both[1].clone();
        fft.inverse(&mut h);
        for (v, &m) in h.iter().zip(&mask) {
            if m == 0.0 {
                assert!(v.norm() <= 1e-4 * scale * n as f32, "{v}");
            }
        }
    }

    #[test]
    fn finds_a_displaced_target_with_sub_cell_accuracy() {
        let (w, h) = (240, 200);
        let f0 = scene(w, h, 120.0, 100.0);
        let mut pyr = Pyramid::default();
        pyr.build(&LumaView::from_u8(&f0, w, h, w).unwrap(), 1);
        let mut cf = CorrelationFilter::new(FilterConfig {
            cells: 32,
            ..FilterConfig::default()
        });
        let side = cf.window_side(24.0);
        assert!(cf.detect(&pyr, 120.0, 100.0, side).is_none());
        cf.train(&pyr, 120.0, 100.0, side, (24.0, 24.0), 1.0);
        for (dx, dy) in [(0.0f32, 0.0f32), (9.0, -5.0), (-17.5, 12.0), (22.0, 14.0)] {
            let f = scene(w, h, 120.0 + dx, 100.0 + dy);
            pyr.build(&LumaView::from_u8(&f, w, h, w).unwrap(), 1);
            let r = cf.detect(&pyr, 120.0, 100.0, side).unwrap();
            assert!(
                (r.peak_x - 120.0 - dx).abs() < 1.5 && (r.peak_y - 100.0 - dy).abs() < 1.5,
                "shift ({dx}, {dy}): peak at ({}, {})",
                r.peak_x - 120.0,
                r.peak_y - 100.0
            );
            assert!(r.psr > 5.0, "psr {}", r.psr);
            let here = r.at(r.peak_x, r.peak_y);
            assert!(here > 0.8 * r.peak && here <= r.peak + 1e-4);
            assert!(r.at(r.peak_x + 20.0, r.peak_y) < 0.5 * r.peak);
            assert!(r.at(-1e4, 0.0) <= r.min() + 1e-6);
            let p = r.peaks(3, 4);
            assert!((p[0].0 - r.peak_x).abs() < r.cell_px() + 1e-3);
        }
        // the wide search finds it far outside the normal window, and agrees with the normal
        // detection where both see it
        let f = scene(w, h, 120.0 - 70.0, 100.0 + 55.0);
        pyr.build(&LumaView::from_u8(&f, w, h, w).unwrap(), 1);
        let r = cf.detect_wide(&pyr, 120.0, 100.0, side, 3).unwrap();
        assert!(
            (r.peak_x - 50.0).abs() < 2.0 && (r.peak_y - 155.0).abs() < 2.0,
            "wide peak at ({}, {})",
            r.peak_x,
            r.peak_y
        );
        let near = cf.detect(&pyr, 55.0, 150.0, side).unwrap();
        assert!((near.peak_x - 50.0).abs() < 1.5 && (near.peak_y - 155.0).abs() < 1.5);
        assert!(
            (r.peak - near.peak).abs() < 0.5 * near.peak,
            "{} vs {}",
            r.peak,
            near.peak
        );
        // nothing to see: a low PSR
        let flat = vec![100u8; w * h];
        pyr.build(&LumaView::from_u8(&flat, w, h, w).unwrap(), 1);
        let r = cf.detect(&pyr, 120.0, 100.0, side).unwrap();
        assert!(r.psr < 8.0, "flat psr {}", r.psr);
    }

    /// A 4:2:0 frame whose luma is flat: the 24 px target at `(cx, cy)` differs from the
    /// background only in colour (Cr high, Cb low), over a background of mild chroma noise.
    fn colour_scene(w: usize, h: usize, cx: f32, cy: f32) -> (Vec<u8>, Vec<u8>, Vec<u8>) {
        let (cw, ch) = (w / 2, h / 2);
        let mut cb = vec![0u8; cw * ch];
        let mut cr = vec![0u8; cw * ch];
        for y in 0..ch {
            for x in 0..cw {
                let (fx, fy) = (2.0 * x as f32 + 1.0, 2.0 * y as f32 + 1.0);
                let k = (x * 7919 + y * 104_729) % 13;
                let inside = (fx - cx).abs() < 12.0 && (fy - cy).abs() < 12.0;
                let (b, r) = if inside {
                    (90, 200)
                } else {
                    (122 + k, 134 - k)
                };
                cb[y * cw + x] = b as u8;
                cr[y * cw + x] = r as u8;
            }
        }
        (vec![120u8; w * h], cb, cr)
    }

    #[test]
    fn with_colour_finds_a_target_that_only_its_colour_tells_apart() {
        let (w, h) = (240, 200);
        let build = |pyr: &mut Pyramid, f: &(Vec<u8>, Vec<u8>, Vec<u8>)| {
            let c = ChromaView::new(&f.1, &f.2, w / 2, h / 2, w / 2, 1, 1, 1).unwrap();
            let v = LumaView::from_u8(&f.0, w, h, w)
                .unwrap()
                .with_chroma(c)
                .unwrap();
            pyr.build_with_colour(&v, 1, true);
        };
        let cfg = FilterConfig {
            cells: 32,
            colour: true,
            ..FilterConfig::default()
        };
        let mut pyr = Pyramid::default();
        build(&mut pyr, &colour_scene(w, h, 120.0, 100.0));
        assert!(pyr.has_colour());
        let mut cf = CorrelationFilter::new(cfg);
        let mut grey = CorrelationFilter::new(FilterConfig {
            colour: false,
            ..cfg
        });
        let side = cf.window_side(24.0);
        cf.train(&pyr, 120.0, 100.0, side, (24.0, 24.0), 1.0);
        grey.train(&pyr, 120.0, 100.0, side, (24.0, 24.0), 1.0);
        for (dx, dy) in [(9.0f32, -5.0f32), (-15.0, 12.0)] {
            build(&mut pyr, &colour_scene(w, h, 120.0 + dx, 100.0 + dy));
            let r = cf.detect(&pyr, 120.0, 100.0, side).unwrap();
            assert!(
                (r.peak_x - 120.0 - dx).abs() < 2.5 && (r.peak_y - 100.0 - dy).abs() < 2.5,
                "shift ({dx}, {dy}): colour peak at ({}, {})",
                r.peak_x - 120.0,
                r.peak_y - 100.0
            );
            assert!(r.psr > 8.0, "colour psr {}", r.psr);
            // the grey features see a flat frame: no peak to trust
            let g = grey.detect(&pyr, 120.0, 100.0, side).unwrap();
            assert!(g.psr.is_nan() || g.psr <= 8.0, "grey psr {}", g.psr);
        }
        // a frame without chroma gives the colour filter zero colour channels, not a panic
        let flat = vec![120u8; w * h];
        pyr.build_with_colour(&LumaView::from_u8(&flat, w, h, w).unwrap(), 1, true);
        assert!(!pyr.has_colour());
        let r = cf.detect(&pyr, 120.0, 100.0, side).unwrap();
        assert!(r.psr.is_finite() && r.psr < 8.0, "no-chroma psr {}", r.psr);
    }
}
