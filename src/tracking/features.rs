// SPDX-License-Identifier: MIT OR Apache-2.0
//! Dense cell features for the correlation filter: Felzenszwalb's HOG variant (fHOG, 31
//! channels per cell) plus the cell's mean grey, and the image pyramid the search windows
//! are sampled from.
//!
//! fHOG is written out here because no well-kept Rust crate computes it per cell: imageproc's
//! `hog` returns one block-normalised descriptor vector for a whole image (for classifiers),
//! not the per-cell, four-way-normalised and truncated channels that correlation-filter
//! trackers (KCF, DSST, Staple, CSRT) correlate over. The steps follow the original
//! (`features.cc` of the DPM release, also Piotr Dollár's `fhog`): gradient orientation
//! snapped to 18 signed bins, bilinear spatial voting into cells, four normalisations by the
//! energy of the 2x2 cell blocks around a cell, truncation at 0.2, and 18 signed + 9 unsigned
//! + 4 texture channels.
//!
//! Reference: P. F. Felzenszwalb, R. B. Girshick, D. McAllester, D. Ramanan, "Object detection
//! with discriminatively trained part-based models", IEEE TPAMI 32(9), 2010.

use super::image::{LumaView, Plane};

/// Colour channels per cell when the filter sees colour: the cell's mean Cb and Cr.
pub const COLOUR_CHANNELS: usize = 2;
use rayon::prelude::*;

/// fHOG channels per cell.
pub const HOG_CHANNELS: usize = 31;
/// fHOG plus the mean grey.
pub const CHANNELS: usize = HOG_CHANNELS + 1;

const BINS: usize = 18;

/// Patches of at least this many pixels compute their gradients on the pool's threads; the
/// scale filter's small samples are not worth the hand-off.
const PARALLEL_PIXELS: usize = 64 * 64;

/// Feature channels on a `cells_x x cells_y` grid, channel-major: channel `c` of cell `(x, y)`
/// is `data[c * cells_x * cells_y + y * cells_x + x]`.
#[derive(Debug, Clone, Default)]
pub struct FeatureMap {
    /// Cells per row.
    pub cells_x: usize,
    /// Rows of cells.
    pub cells_y: usize,
    /// Channels per cell.
    pub channels: usize,
    /// `channels` planes of `cells_x * cells_y`.
    pub data: Vec<f32>,
    hist: Vec<f32>,
    norm: Vec<f32>,
    /// Per pixel: the orientation bin and the gradient magnitude (0: no vote).
    grad: Vec<(u8, f32)>,
    /// Per column: the first cell it votes into and the weight of the second.
    cols: Vec<(isize, f32)>,
}

impl FeatureMap {
    /// Plane `c`, row-major.
    pub fn channel(&self, c: usize) -> &[f32] {
        let n = self.cells_x * self.cells_y;
        &self.data[c * n..(c + 1) * n]
    }
}

/// `tan` of the boundaries between the orientation bins of the first quadrant (10°, 30°, 50°,
/// 70°): the bins are centred on multiples of 20°.
const BIN_EDGES_TAN: [f32; 4] = [0.176_326_98, 0.577_350_26, 1.191_753_6, 2.747_477_5];

/// The nearest of the 18 signed orientations `o · 20°` to the gradient `(dx, dy)` (not both
/// zero). The arc tangent it replaces, `round(atan2(dy, dx) / 20°) mod 18`, was a third of the
/// features' cost; comparing `|dy|` with `|dx| tan(edge)` finds the same bin within the
/// quadrant, and the quadrant follows from the signs. A gradient along an axis keeps the bin
/// the arc tangent gave it (a vertical one sits on the 80°/100° edge and rounded up to 100°).
#[inline]
fn orientation_bin(dx: f32, dy: f32) -> u8 {
    let (ax, ay) = (dx.abs(), dy.abs());
    let b = if ax == 0.0 {
        5
    } else {
        BIN_EDGES_TAN.iter().filter(|&&t| ay > ax * t).count() as u8
    };
    match (dx < 0.0 && ax != 0.0, dy < 0.0) {
        (false, false) => b,
        (true, false) => 9 - b,
        (false, true) => (18 - b) % 18,
        (true, true) => 9 + b,
    }
}

/// Computes fHOG and mean-grey channels of the `width x height` patch `img` (row-major, values
/// in [0, 1]) with `cell x cell` pixel cells; the grid is `width / cell x height / cell` cells
/// (pixels past the last whole cell vote into it bilinearly but add no cell).
pub fn cell_features(img: &[f32], width: usize, height: usize, cell: usize, out: &mut FeatureMap) {
    let cell = cell.max(1);
    let (cx_n, cy_n) = (width / cell, height / cell);
    let n = cx_n * cy_n;
    out.cells_x = cx_n;
    out.cells_y = cy_n;
    out.channels = CHANNELS;
    out.data.clear();
    out.data.resize(CHANNELS * n, 0.0);
    out.hist.clear();
    out.hist.resize(BINS * n, 0.0);
    out.norm.clear();
    out.norm.resize(n, 0.0);
    if n == 0 || img.len() < width * height {
        return;
    }
    // The gradients (a square root and an arc tangent per pixel, most of the cost) are
    // independent per pixel and computed in parallel rows; the votes that sum them into
    // cells stay in raster order, so the sums are the same whatever the thread count.
    out.grad.clear();
    out.grad.resize(width * height, (0, 0.0));
    let gradient_row = |y: usize, row: &mut [(u8, f32)]| {
        let line = |r: usize| &img[r * width..(r + 1) * width];
        let (up, mid) = (line(y.saturating_sub(1)), line(y));
        let down = line((y + 1).min(height - 1));
        for (x, ((g, &u), &d)) in row.iter_mut().zip(up).zip(down).enumerate() {
            let (xm, xp) = (x.saturating_sub(1), (x + 1).min(width - 1));
            let dx = mid[xp] - mid[xm];
            let dy = d - u;
            let mag = (dx * dx + dy * dy).sqrt();
            if mag <= 0.0 {
                *g = (0, 0.0);
                continue;
            }
            *g = (orientation_bin(dx, dy), mag);
        }
    };
    if width * height >= PARALLEL_PIXELS {
        out.grad
            .par_chunks_mut(width)
            .enumerate()
            .for_each(|(y, row)| gradient_row(y, row));
    } else {
        for (y, row) in out.grad.chunks_mut(width).enumerate() {
            gradient_row(y, row);
        }
    }
    let inv_cell = 1.0 / cell as f32;
    // bilinear vote weights along x, the same for every row
    out.cols.clear();
    out.cols.extend((0..width).map(|x| {
        let fx = (x as f32 + 0.5) * inv_cell - 0.5;
        let ix = fx.floor();
        (ix as isize, fx - ix)
    }));
    for (y, row) in out.grad.chunks_exact(width).enumerate() {
        // bilinear vote weights along y, the same for the whole row
        let fy = (y as f32 + 0.5) * inv_cell - 0.5;
        let iy = fy.floor();
        let wy1 = fy - iy;
        let iy = iy as isize;
        for (&(o, mag), &(ix, wx1)) in row.iter().zip(&out.cols) {
            if mag <= 0.0 {
                continue;
            }
            let o = o as usize;
            for (cy, wy) in [(iy, 1.0 - wy1), (iy + 1, wy1)] {
                if cy < 0 || cy >= cy_n as isize {
                    continue;
                }
                for (cx, wx) in [(ix, 1.0 - wx1), (ix + 1, wx1)] {
                    if cx < 0 || cx >= cx_n as isize {
                        continue;
                    }
                    let c = cy as usize * cx_n + cx as usize;
                    out.hist[o * n + c] += wx * wy * mag;
                }
            }
        }
    }
    // energy of the unsigned histogram per cell
    for c in 0..n {
        let mut e = 0.0;
        for o in 0..BINS / 2 {
            let v = out.hist[o * n + c] + out.hist[(o + BINS / 2) * n + c];
            e += v * v;
        }
        out.norm[c] = e;
    }
    let norm_at = |x: isize, y: isize, norm: &[f32]| {
        let xx = x.clamp(0, cx_n as isize - 1) as usize;
        let yy = y.clamp(0, cy_n as isize - 1) as usize;
        norm[yy * cx_n + xx]
    };
    const EPS: f32 = 1e-4;
    for y in 0..cy_n as isize {
        for x in 0..cx_n as isize {
            let c = y as usize * cx_n + x as usize;
            // the four 2x2 blocks that contain the cell
            let mut inv = [0.0f32; 4];
            for (k, (ox, oy)) in [(0, 0), (-1, 0), (0, -1), (-1, -1)].iter().enumerate() {
                let e = norm_at(x + ox, y + oy, &out.norm)
                    + norm_at(x + ox + 1, y + oy, &out.norm)
                    + norm_at(x + ox, y + oy + 1, &out.norm)
                    + norm_at(x + ox + 1, y + oy + 1, &out.norm);
                inv[k] = 1.0 / (e + EPS).sqrt();
            }
            let mut texture = [0.0f32; 4];
            for o in 0..BINS {
                let h = out.hist[o * n + c];
                let mut sum = 0.0;
                for (k, &nk) in inv.iter().enumerate() {
                    let v = (h * nk).min(0.2);
                    sum += v;
                    texture[k] += v;
                }
                out.data[o * n + c] = 0.5 * sum;
            }
            for o in 0..BINS / 2 {
                let h = out.hist[o * n + c] + out.hist[(o + BINS / 2) * n + c];
                let sum: f32 = inv.iter().map(|&nk| (h * nk).min(0.2)).sum();
                out.data[(BINS + o) * n + c] = 0.5 * sum;
            }
            for (k, t) in texture.iter().enumerate() {
                out.data[(BINS + BINS / 2 + k) * n + c] = 0.2357 * t;
            }
        }
    }
    // mean grey per cell, centred on the patch mean
    let grey = HOG_CHANNELS * n;
    let mut total = 0.0f32;
    for cy in 0..cy_n {
        for cx in 0..cx_n {
            let mut s = 0.0;
            for y in cy * cell..(cy + 1) * cell {
                s += img[y * width + cx * cell..y * width + (cx + 1) * cell]
                    .iter()
                    .sum::<f32>();
            }
            let m = s / (cell * cell) as f32;
            out.data[grey + cy * cx_n + cx] = m;
            total += m;
        }
    }
    let mean = total / n as f32;
    out.data[grey..grey + n].iter_mut().for_each(|v| *v -= mean);
}

/// Appends the colour channels to `out` (made by [`cell_features`]): `cb` and `cr` hold one
/// sample per cell (`cells_x * cells_y`, row-major, as [`Pyramid::sample_chroma`] samples them
/// at the cell pitch), each plane with its window mean removed like the grey channel's, so
/// the filter learns where the target's colour differs from its surroundings. Chroma that is
/// not one sample per cell adds zero planes, never a panic.
pub fn add_colour_cells(out: &mut FeatureMap, cb: &[f32], cr: &[f32]) {
    let n = out.cells_x * out.cells_y;
    out.channels += COLOUR_CHANNELS;
    for plane in [cb, cr] {
        let start = out.data.len();
        if plane.len() == n && n > 0 {
            let mean = plane.iter().sum::<f32>() / n as f32;
            out.data.extend(plane.iter().map(|v| v - mean));
        } else {
            out.data.resize(start + n, 0.0);
        }
    }
}

/// A frame and its 2x2-averaged coarser levels, built once per frame, from which search
/// windows of any size are sampled without aliasing.
#[derive(Debug, Clone, Default)]
pub struct Pyramid {
    /// `levels[k]` has `base_factor << k` frame pixels per sample.
    levels: Vec<Plane>,
    base_factor: usize,
    frame_w: usize,
    frame_h: usize,
    /// With colour: the Cb and Cr levels, `cb[k]` at `chroma_factor << k` frame pixels per
    /// sample (never finer than the chroma planes); this frame's only when `colour` is set.
    cb: Vec<Plane>,
    cr: Vec<Plane>,
    chroma_factor: usize,
    colour: bool,
}

impl Pyramid {
    /// Rebuilds from `view`: the finest level is `view` block-averaged by `base_factor` (a power
    /// of two), then halved until the coarsest level is at most 32 samples on its longer side.
    pub fn build(&mut self, view: &LumaView<'_>, base_factor: usize) {
        self.build_with_colour(view, base_factor, false);
    }

    /// [`Pyramid::build`], and with `colour` (and a view that has chroma) the colour levels
    /// too, which [`Pyramid::sample_chroma`] reads.
    pub fn build_with_colour(&mut self, view: &LumaView<'_>, base_factor: usize, colour: bool) {
        self.build_grey(view, base_factor);
        self.colour = false;
        let Some(chroma) = view.chroma().filter(|_| colour) else {
            return;
        };
        let sub = 1usize << chroma.sub_x().max(chroma.sub_y());
        let f = self.base_factor.max(sub);
        self.chroma_factor = f;
        for levels in [&mut self.cb, &mut self.cr] {
            if levels.is_empty() {
                levels.push(Plane::default());
            }
        }
        let (w, h) = (view.width(), view.height());
        Plane::decimate_chroma(chroma, w, h, f, &mut self.cb[0], &mut self.cr[0]);
        halve_levels(&mut self.cb);
        halve_levels(&mut self.cr);
        self.colour = true;
    }

    /// Whether the pyramid has colour levels.
    pub fn has_colour(&self) -> bool {
        self.colour
    }

    /// Samples Cb and Cr over the square window of `side` frame pixels centred on `(cx, cy)`
    /// onto `out_side x out_side` grids, like [`Pyramid::sample_square`] does the grey; without
    /// colour levels both are 0 (grey).
    pub fn sample_chroma(
        &self,
        cx: f32,
        cy: f32,
        side: f32,
        out_side: usize,
        cb: &mut Vec<f32>,
        cr: &mut Vec<f32>,
    ) {
        let (lb, lr): (&[Plane], &[Plane]) = if self.colour {
            (&self.cb, &self.cr)
        } else {
            (&[], &[])
        };
        let step = side / out_side.max(1) as f32;
        let window = Window {
            cx,
            cy,
            w: side,
            h: side,
            out_w: out_side,
            out_h: out_side,
            level_step: step,
        };
        window.sample(lb, self.chroma_factor, cb);
        window.sample(lr, self.chroma_factor, cr);
    }

    fn build_grey(&mut self, view: &LumaView<'_>, base_factor: usize) {
        let base = base_factor.clamp(1, 64).next_power_of_two();
        self.base_factor = base;
        self.frame_w = view.width();
        self.frame_h = view.height();
        if self.levels.is_empty() {
            self.levels.push(Plane::default());
        }
        Plane::decimate(view, base, &mut self.levels[0]);
        halve_levels(&mut self.levels);
    }

    /// Width and height of the frame the pyramid was built from.
    pub fn frame_size(&self) -> (usize, usize) {
        (self.frame_w, self.frame_h)
    }

    /// Frame pixels per sample of the finest level.
    pub fn base_factor(&self) -> usize {
        self.base_factor
    }

    /// Samples the square window of `side` frame pixels centred on `(cx, cy)` onto an
    /// `out_side x out_side` grid (row-major) by bilinear interpolation on the coarsest level
    /// with at most one sample per output sample (so between one and two level samples per
    /// output sample: no aliasing, little blur); outside the frame the border is replicated.
    pub fn sample_square(&self, cx: f32, cy: f32, side: f32, out_side: usize, out: &mut Vec<f32>) {
        self.sample_rect(cx, cy, side, side, out_side, out_side, out);
    }

    /// Samples the `w x h` frame-pixel rectangle centred on `(cx, cy)` onto `out_w x out_h`
    /// samples (row-major), like [`Pyramid::sample_square`].
    #[allow(clippy::too_many_arguments)]
    pub fn sample_rect(
        &self,
        cx: f32,
        cy: f32,
        w: f32,
        h: f32,
        out_w: usize,
        out_h: usize,
        out: &mut Vec<f32>,
    ) {
        let step = (w / out_w.max(1) as f32).min(h / out_h.max(1) as f32);
        self.sample_rect_level(cx, cy, w, h, out_w, out_h, step, out);
    }

    /// [`Pyramid::sample_rect`] with the level chosen for `level_step` frame pixels per
    /// sample, so that a series of windows (the scale filter's) comes from one level and
    /// changes smoothly with the window size instead of jumping where the level would change.
    #[allow(clippy::too_many_arguments)]
    pub fn sample_rect_level(
        &self,
        cx: f32,
        cy: f32,
        w: f32,
        h: f32,
        out_w: usize,
        out_h: usize,
        level_step: f32,
        out: &mut Vec<f32>,
    ) {
        let window = Window {
            cx,
            cy,
            w,
            h,
            out_w,
            out_h,
            level_step,
        };
        window.sample(&self.levels, self.base_factor, out);
    }

    /// The finest level with at most `max_side` samples on the longer side.
    pub fn level_within(&self, max_side: usize) -> Option<(&Plane, usize)> {
        self.levels
            .iter()
            .enumerate()
            .find(|(_, p)| p.width.max(p.height) <= max_side)
            .map(|(k, p)| (p, self.base_factor << k))
    }
}

/// A `w x h` frame-pixel rectangle centred on `(cx, cy)`, sampled onto `out_w x out_h` from
/// the level of a stack with `level_step` frame pixels per sample or the coarsest finer one.
struct Window {
    cx: f32,
    cy: f32,
    w: f32,
    h: f32,
    out_w: usize,
    out_h: usize,
    level_step: f32,
}

impl Window {
    /// Samples `levels` (`levels[k]` at `base << k` frame pixels per sample) by bilinear
    /// interpolation into `out`; zeros when there is nothing to sample.
    fn sample(&self, levels: &[Plane], base: usize, out: &mut Vec<f32>) {
        let Window {
            cx,
            cy,
            w,
            h,
            out_w,
            out_h,
            level_step,
        } = *self;
        out.clear();
        out.resize(out_w * out_h, 0.0);
        if levels.is_empty() || out_w == 0 || out_h == 0 || !(w > 0.0 && h > 0.0) {
            return;
        }
        let (sx, sy) = (w / out_w as f32, h / out_h as f32);
        let mut k = 0;
        while k + 1 < levels.len() && ((base << (k + 1)) as f32) <= level_step {
            k += 1;
        }
        let f = (base << k) as f32;
        let x0 = (cx - 0.5 * w + 0.5 * sx) / f - 0.5;
        let y0 = (cy - 0.5 * h + 0.5 * sy) / f - 0.5;
        let (dx, dy) = (sx / f, sy / f);
        levels[k].sample_grid(x0, dx, y0, dy, out_w, out_h, out);
    }
}

/// Halves `levels[0]` into `levels[1]`, and so on until a level is at most 32 samples on its
/// longer side (at most 12 halvings); the planes are kept between frames, so no frame
/// allocates, and the stack is cut to the levels this frame has.
fn halve_levels(levels: &mut Vec<Plane>) {
    let mut k = 0;
    while levels[k].width.max(levels[k].height) > 32 && k < 12 {
        if levels.len() <= k + 1 {
            levels.push(Plane::default());
        }
        let (lo, hi) = levels.split_at_mut(k + 1);
        halve(&lo[k], &mut hi[0]);
        k += 1;
    }
    levels.truncate(k + 1);
}

/// `out` = `p` averaged over 2x2 blocks (a last odd row or column averaged over what exists).
fn halve(p: &Plane, out: &mut Plane) {
    let (w, h) = (p.width.div_ceil(2).max(1), p.height.div_ceil(2).max(1));
    out.width = w;
    out.height = h;
    out.factor = p.factor * 2;
    out.data.clear();
    out.data.resize(w * h, 0.0);
    if p.width == 0 || p.height == 0 || p.data.len() < p.width * p.height {
        return;
    }
    for y in 0..h {
        let (y0, y1) = (2 * y, (2 * y + 1).min(p.height - 1));
        for x in 0..w {
            let (x0, x1) = (2 * x, (2 * x + 1).min(p.width - 1));
            out.data[y * w + x] = 0.25
                * (p.data[y0 * p.width + x0]
                    + p.data[y0 * p.width + x1]
                    + p.data[y1 * p.width + x0]
                    + p.data[y1 * p.width + x1]);
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn hog_of_vertical_stripes_votes_for_the_horizontal_gradient() {
        let (side, cell) = (32, 4);
        let img: Vec<f32> = (0..side * side)
            .map(|i| if (i % side) / 4 % 2 == 0 { 0.2 } else { 0.8 })
            .collect();
        let mut f = FeatureMap::default();
        cell_features(&img, side, side, cell, &mut f);
        assert_eq!((f.cells_x, f.cells_y, f.channels), (8, 8, CHANNELS));
        assert!(f
            .data
            .iter()
            .all(|v| v.is_finite() && *v >= -1.0 && *v <= 1.0));
        // unsigned channel 0 (0 and π) carries the energy; 90° (channel 18 + 4.5 ≈ 4/5) none
        let c = 3 * 8 + 3;
        let unsigned: Vec<f32> = (0..9).map(|o| f.channel(18 + o)[c]).collect();
        let best = (0..9)
            .max_by(|&a, &b| unsigned[a].total_cmp(&unsigned[b]))
            .unwrap();
        assert_eq!(best, 0, "{unsigned:?}");
        assert!(unsigned[4] < 1e-6 && unsigned[5] < 1e-6);
        // a flat patch has no gradient energy and zero-mean grey
        let flat = vec![0.5; side * side];
        cell_features(&flat, side, side, cell, &mut f);
        assert!(f.data.iter().all(|v| v.abs() < 1e-6));
    }

    #[test]
    fn orientation_bins_are_the_rounded_arc_tangent() {
        // the nearest of 18 orientations by the arc tangent, as fHOG defines it
        let by_angle = |dx: f32, dy: f32| {
            let w = std::f64::consts::PI / 9.0;
            (((dy as f64).atan2(dx as f64) / w).round() as i64).rem_euclid(18) as u8
        };
        for (dx, dy) in [
            (1.0, 0.0),
            (0.0, 1.0),
            (-1.0, 0.0),
            (0.0, -1.0),
            (-0.0, 2.0),
        ] {
            assert_eq!(orientation_bin(dx, dy), by_angle(dx, dy), "({dx}, {dy})");
        }
        // pseudo-random gradients over every direction and many magnitudes; the two may only
        // disagree within rounding of an edge between bins
        let mut seed = 0x2545_f491_u64;
        let mut next = || {
            seed ^= seed << 13;
            seed ^= seed >> 7;
            seed ^= seed << 17;
            (seed >> 40) as f32 / (1u64 << 24) as f32 * 2.0 - 1.0
        };
        let mut checked = 0;
        for k in 0..200_000 {
            let scale = 10f32.powi(k % 7 - 4);
            let (dx, dy) = (next() * scale, next() * scale);
            if dx == 0.0 && dy == 0.0 {
                continue;
            }
            let deg = (dy as f64).atan2(dx as f64).to_degrees();
            // the edges lie at 10° + k 20°
            let r = (deg - 10.0).rem_euclid(20.0);
            let to_edge = r.min(20.0 - r);
            if to_edge > 1e-4 {
                assert_eq!(orientation_bin(dx, dy), by_angle(dx, dy), "({dx}, {dy})");
                checked += 1;
            }
        }
        assert!(checked > 190_000);
    }

    #[test]
    fn pyramid_windows_replicate_borders_and_keep_the_scale() {
        let (w, h) = (200, 120);
        let d: Vec<u8> = (0..w * h).map(|i| ((i % w) + (i / w)) as u8).collect();
        let v = LumaView::from_u8(&d, w, h, w).unwrap();
        let mut p = Pyramid::default();
        p.build(&v, 1);
        let mut out = Vec::new();
        // a 40 px window at (100, 60) onto 40 samples: value (x + y) / 255 at each pixel
        p.sample_square(100.0, 60.0, 40.0, 40, &mut out);
        assert!(
            (out[0] * 255.0 - (80.0 + 40.0)).abs() < 0.6,
            "{}",
            out[0] * 255.0
        );
        // a 160 px window onto 40 samples reads a coarser level, same values on average
        p.sample_square(100.0, 60.0, 160.0, 40, &mut out);
        let mid = out[20 * 40 + 20] * 255.0;
        assert!((mid - 162.0).abs() < 3.0, "{mid}");
        // far outside: replicated border, finite
        p.sample_square(-1e5, 1e5, 50.0, 8, &mut out);
        assert!(out.iter().all(|v| v.is_finite()));
        assert!(p.level_within(32).is_some());
    }

    #[test]
    fn parallel_gradients_give_the_serial_features() {
        // 96 x 80 is above PARALLEL_PIXELS: its gradient rows run on the pool's threads, and
        // the features must be bit-identical to a one-thread pool's
        let (w, h, cell) = (96, 80, 4);
        assert!(w * h >= PARALLEL_PIXELS);
        let img: Vec<f32> = (0..w * h)
            .map(|i| {
                let (x, y) = ((i % w) as f32, (i / w) as f32);
                0.5 + 0.4 * (x * 0.37 + (y * 0.23).sin() * 3.0).sin() * (y * 0.11).cos()
            })
            .collect();
        let features = |threads: usize| {
            let pool = rayon::ThreadPoolBuilder::new()
                .num_threads(threads)
                .build()
                .unwrap();
            let mut f = FeatureMap::default();
            pool.install(|| cell_features(&img, w, h, cell, &mut f));
            f.data.iter().map(|v| v.to_bits()).collect::<Vec<_>>()
        };
        let one = features(1);
        assert!(one.iter().any(|&b| f32::from_bits(b) > 0.01));
        assert_eq!(one, features(2));
        assert_eq!(one, features(4));
    }
}
