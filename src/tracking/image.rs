// SPDX-License-Identifier: MIT OR Apache-2.0
//! Grey input views, the anti-aliasing decimation, and the bilinear warp of a state's box to the
//! template grid (the candidate patch `Y` of Section III.A, unit-L2 normalised).

use super::error::TrackerError;
use super::geometry::Pose;

/// Pixel storage of a [`LumaView`]: 8-bit (visible cameras) or 16-bit (infrared) samples.
#[derive(Debug, Clone, Copy)]
pub enum LumaData<'a> {
    /// 8-bit samples (GRAY8, the Y plane of YUV formats, RGB converted to Y).
    U8(&'a [u8]),
    /// 16-bit samples (GRAY16, infrared), native endianness.
    U16(&'a [u16]),
}

/// A borrowed grey plane: `height` rows of `width` samples, rows `stride` samples apart;
/// optionally with the frame's two 8-bit chroma planes ([`LumaView::with_chroma`]), which
/// only the `colour` extension reads.
#[derive(Debug, Clone, Copy)]
pub struct LumaView<'a> {
    data: LumaData<'a>,
    width: usize,
    height: usize,
    stride: usize,
    chroma: Option<ChromaView<'a>>,
}

/// How many samples a plane of `height` rows `stride` apart, each of `width` samples `step`
/// apart, spans from its first sample to one past its last row's last (the rows' span alone
/// when `width` is 0; 0 without rows); `None` on overflow. A view is valid when its data holds
/// at least that many.
fn extent(width: usize, height: usize, stride: usize, step: usize) -> Option<usize> {
    if height == 0 {
        return Some(0);
    }
    let row = match width {
        0 => 0,
        w => (w - 1).checked_mul(step)?.checked_add(1)?,
    };
    (height - 1).checked_mul(stride)?.checked_add(row)
}

/// The borrowed 8-bit Cb and Cr planes of a YUV frame (BT.601 offsets: 128 is grey). Chroma
/// sample `(x, y)` covers luma pixels `x << sub_x .. (x + 1) << sub_x` (and the same for rows),
/// and is `cb[y * stride + x * step]`: `step` 1 for planar formats, 2 for the interleaved
/// ones (NV12's UV plane), whose `cr` slice then starts one byte after `cb`'s.
#[derive(Debug, Clone, Copy)]
pub struct ChromaView<'a> {
    cb: &'a [u8],
    cr: &'a [u8],
    width: usize,
    height: usize,
    stride: usize,
    step: usize,
    sub_x: u32,
    sub_y: u32,
}

impl<'a> ChromaView<'a> {
    /// Checks that both slices hold `height` rows of `width` samples `step` apart, rows
    /// `stride` bytes apart; `sub_x`, `sub_y` (0, 1 or 2) are the log2 subsampling.
    #[allow(clippy::too_many_arguments)]
    pub fn new(
        cb: &'a [u8],
        cr: &'a [u8],
        width: usize,
        height: usize,
        stride: usize,
        step: usize,
        sub_x: u32,
        sub_y: u32,
    ) -> Result<Self, TrackerError> {
        let len = cb.len().min(cr.len());
        match extent(width, height, stride, step) {
            Some(n) if step >= 1 && sub_x <= 2 && sub_y <= 2 && n <= len => Ok(ChromaView {
                cb,
                cr,
                width,
                height,
                stride,
                step,
                sub_x,
                sub_y,
            }),
            _ => Err(TrackerError::InvalidView {
                width,
                height,
                stride,
                len,
            }),
        }
    }

    /// Chroma samples per row.
    pub fn width(&self) -> usize {
        self.width
    }

    /// Chroma rows.
    pub fn height(&self) -> usize {
        self.height
    }

    /// Log2 of the horizontal subsampling (1 for 4:2:0 and 4:2:2).
    pub fn sub_x(&self) -> u32 {
        self.sub_x
    }

    /// Log2 of the vertical subsampling (1 for 4:2:0).
    pub fn sub_y(&self) -> u32 {
        self.sub_y
    }

    /// Both planes copied with their samples packed (`width * height` each, row after row).
    pub(crate) fn packed(&self) -> (Vec<u8>, Vec<u8>) {
        let n = self.width * self.height;
        let (mut cb, mut cr) = (Vec::with_capacity(n), Vec::with_capacity(n));
        for y in 0..self.height {
            for x in 0..self.width {
                let i = y * self.stride + x * self.step;
                // `new` checked the last sample of the last row
                cb.push(self.cb.get(i).copied().unwrap_or(128));
                cr.push(self.cr.get(i).copied().unwrap_or(128));
            }
        }
        (cb, cr)
    }

    /// The mean Cb and Cr, in [-0.5, 0.5] (0 is grey), of the luma block `x0..x1 x y0..y1`
    /// (luma pixels, `x0 < x1`, `y0 < y1`): the chroma samples that block covers, at least one,
    /// clamped to the plane.
    pub(crate) fn block_mean(&self, x0: usize, x1: usize, y0: usize, y1: usize) -> (f32, f32) {
        if self.width == 0 || self.height == 0 {
            return (0.0, 0.0);
        }
        let cx0 = (x0 >> self.sub_x).min(self.width - 1);
        let cx1 = ((x1.saturating_sub(1)) >> self.sub_x).clamp(cx0, self.width - 1);
        let cy0 = (y0 >> self.sub_y).min(self.height - 1);
        let cy1 = ((y1.saturating_sub(1)) >> self.sub_y).clamp(cy0, self.height - 1);
        let (mut b, mut r) = (0u32, 0u32);
        for y in cy0..=cy1 {
            let row = y * self.stride;
            for x in cx0..=cx1 {
                let i = row + x * self.step;
                // `new` checked the last sample of the last row
                b += u32::from(self.cb.get(i).copied().unwrap_or(128));
                r += u32::from(self.cr.get(i).copied().unwrap_or(128));
            }
        }
        let n = ((cx1 - cx0 + 1) * (cy1 - cy0 + 1)) as f32 * 255.0;
        (b as f32 / n - 128.0 / 255.0, r as f32 / n - 128.0 / 255.0)
    }
}

impl<'a> LumaView<'a> {
    /// An 8-bit view; `stride` is in bytes (= samples).
    pub fn from_u8(
        data: &'a [u8],
        width: usize,
        height: usize,
        stride: usize,
    ) -> Result<Self, TrackerError> {
        Self::check(data.len(), width, height, stride)?;
        Ok(LumaView {
            data: LumaData::U8(data),
            width,
            height,
            stride,
            chroma: None,
        })
    }

    /// A 16-bit view; `stride` is in samples (bytes / 2).
    pub fn from_u16(
        data: &'a [u16],
        width: usize,
        height: usize,
        stride: usize,
    ) -> Result<Self, TrackerError> {
        Self::check(data.len(), width, height, stride)?;
        Ok(LumaView {
            data: LumaData::U16(data),
            width,
            height,
            stride,
            chroma: None,
        })
    }

    fn check(len: usize, width: usize, height: usize, stride: usize) -> Result<(), TrackerError> {
        match extent(width, height, stride, 1) {
            Some(n) if stride >= width && n <= len => Ok(()),
            _ => Err(TrackerError::InvalidView {
                width,
                height,
                stride,
                len,
            }),
        }
    }

    /// The same view with the frame's chroma planes, which must cover the luma plane
    /// (`chroma.width() << sub_x >= width`, likewise for rows); otherwise an error.
    pub fn with_chroma(self, chroma: ChromaView<'a>) -> Result<Self, TrackerError> {
        let covers = (chroma.width << chroma.sub_x) >= self.width
            && (chroma.height << chroma.sub_y) >= self.height;
        if !covers {
            return Err(TrackerError::InvalidView {
                width: chroma.width,
                height: chroma.height,
                stride: chroma.stride,
                len: chroma.cb.len(),
            });
        }
        Ok(LumaView {
            chroma: Some(chroma),
            ..self
        })
    }

    /// The chroma planes, when the frame has them.
    pub fn chroma(&self) -> Option<&ChromaView<'a>> {
        self.chroma.as_ref()
    }

    /// Samples per row.
    pub fn width(&self) -> usize {
        self.width
    }

    /// Rows.
    pub fn height(&self) -> usize {
        self.height
    }

    /// Samples from one row's start to the next's.
    pub fn stride(&self) -> usize {
        self.stride
    }

    /// The borrowed samples.
    pub fn data(&self) -> LumaData<'a> {
        self.data
    }

    /// Writes every sample into `out` (`width * height`, rows packed) in [0, 1] units, each
    /// value `v / full` correctly rounded, as the block means of [`Plane::decimate`] are.
    fn copy_rows(&self, out: &mut [f32]) {
        static LUT8: std::sync::LazyLock<[f32; 256]> =
            std::sync::LazyLock::new(|| std::array::from_fn(|v| (v as f64 / 255.0) as f32));
        let rows = out.chunks_exact_mut(self.width.max(1)).enumerate();
        match self.data {
            LumaData::U8(d) => {
                let lut = &*LUT8;
                for (y, o) in rows {
                    let start = y * self.stride;
                    for (o, &v) in o.iter_mut().zip(&d[start..start + self.width]) {
                        *o = lut[v as usize];
                    }
                }
            }
            LumaData::U16(d) => {
                // the same correctly rounded quotients, looked up: a division per sample was
                // the costliest instruction of a 16-bit frame
                static LUT16: std::sync::LazyLock<Vec<f32>> = std::sync::LazyLock::new(|| {
                    (0..=u16::MAX)
                        .map(|v| (v as f64 / 65535.0) as f32)
                        .collect()
                });
                let lut = &*LUT16;
                for (y, o) in rows {
                    let start = y * self.stride;
                    for (o, &v) in o.iter_mut().zip(&d[start..start + self.width]) {
                        *o = lut[v as usize];
                    }
                }
            }
        }
    }

    /// Adds the samples of row `y` into the column sums `acc` (one per pixel: a loop the
    /// compiler vectorises, where summing `factor`-wide blocks row by row does not); returns
    /// the full-scale value of a sample (255 or 65535).
    fn accumulate_row(&self, y: usize, acc: &mut [u32]) -> u32 {
        let start = y * self.stride;
        match self.data {
            LumaData::U8(d) => {
                for (a, &v) in acc.iter_mut().zip(&d[start..start + self.width]) {
                    *a += v as u32;
                }
                255
            }
            LumaData::U16(d) => {
                for (a, &v) in acc.iter_mut().zip(&d[start..start + self.width]) {
                    *a += v as u32;
                }
                65535
            }
        }
    }
}

/// A float grey plane, possibly decimated by a power-of-two `factor` (block means), in [0, 1].
#[derive(Debug, Clone, Default)]
pub struct Plane {
    /// `width * height` values, rows packed.
    pub data: Vec<f32>,
    /// Columns after decimation.
    pub width: usize,
    /// Rows after decimation.
    pub height: usize,
    /// Frame pixels per plane pixel on a side (1, 2, 4, ...).
    pub factor: usize,
    /// Column sums of the last decimation, kept so no frame allocates.
    sums: Vec<u32>,
    /// The quotients of full 8-bit blocks, kept so no frame recomputes them.
    means: BlockMeans,
}

/// `s / d` rounded as [`Plane::decimate`] rounds it, for every block sum `s` of an 8-bit plane
/// (at most `d`, the block's full scale times its pixels), computed once for each `d`.
#[derive(Debug, Clone, Default)]
struct BlockMeans {
    divisor: u32,
    table: Vec<f32>,
}

impl BlockMeans {
    /// Blocks of up to 16x16 pixels (a table of at most 65281 values); larger ones divide.
    const MAX_DIVISOR: u32 = 255 * 16 * 16;

    fn table(&mut self, divisor: u32) -> Option<&[f32]> {
        if divisor == 0 || divisor > Self::MAX_DIVISOR {
            return None;
        }
        if self.divisor != divisor {
            self.table = (0..=divisor)
                .map(|s| (s as f64 / divisor as f64) as f32)
                .collect();
            self.divisor = divisor;
        }
        Some(&self.table)
    }
}

impl Plane {
    /// Block-average `view` by `factor`. Averaging before the bilinear warp is the anti-aliasing
    /// step: a 355 px wide car warped to 32 px would otherwise sample every 11th pixel.
    pub fn decimate(view: &LumaView<'_>, factor: usize, out: &mut Plane) {
        // a 64x64 block of 16-bit samples sums to at most 2^28: u32 cannot overflow
        let factor = factor.clamp(1, 64);
        let w = view.width.div_ceil(factor);
        let h = view.height.div_ceil(factor);
        out.data.clear();
        out.data.resize(w * h, 0.0);
        out.width = w;
        out.height = h;
        out.factor = factor;
        if factor == 1 {
            view.copy_rows(&mut out.data);
            return;
        }
        // column sums over a block's rows, then the blocks' sums from them
        let mut sums = std::mem::take(&mut out.sums);
        let mut means = std::mem::take(&mut out.means);
        for by in 0..h {
            sums.clear();
            sums.resize(view.width, 0);
            let y0 = by * factor;
            let y1 = (y0 + factor).min(view.height);
            let mut full = 255;
            for y in y0..y1 {
                full = view.accumulate_row(y, &mut sums);
            }
            let rows = (y1 - y0) as u32;
            // The mean is one division of exact integers, so an 8-bit plane and the same
            // plane scaled to 16 bits (v * 257) give bit-identical values: 257 s / (65535 n)
            // and s / (255 n) are the same real number, rounded once. A full block of an
            // 8-bit plane looks its quotient up in a table of those same divisions (kept
            // between frames): the division per block was a decimation's costliest step.
            let full_blocks = view.width / factor;
            let lut = if full == 255 && rows as usize == factor {
                means.table(full * rows * factor as u32)
            } else {
                None
            };
            for (bx, (a, block)) in out.data[by * w..(by + 1) * w]
                .iter_mut()
                .zip(sums.chunks(factor))
                .enumerate()
            {
                let sum: u32 = block.iter().sum();
                let cols = (view.width - bx * factor).min(factor) as u32;
                *a = match lut {
                    Some(t) if bx < full_blocks => t.get(sum as usize).copied().unwrap_or(0.0),
                    _ => (sum as f64 / (full * rows * cols) as f64) as f32,
                };
            }
        }
        out.sums = sums;
        out.means = means;
    }

    /// The chroma of a `width x height` luma frame averaged over `factor x factor` luma blocks
    /// into `cb` and `cr` (values in [-0.5, 0.5], 0 = grey), each `width / factor` by
    /// `height / factor` (rounded up): the colour levels beside [`Plane::decimate`]'s grey.
    pub fn decimate_chroma(
        chroma: &ChromaView<'_>,
        width: usize,
        height: usize,
        factor: usize,
        cb: &mut Plane,
        cr: &mut Plane,
    ) {
        let factor = factor.clamp(1, 64);
        let (w, h) = (width.div_ceil(factor), height.div_ceil(factor));
        for p in [&mut *cb, &mut *cr] {
            p.data.clear();
            p.data.resize(w * h, 0.0);
            p.width = w;
            p.height = h;
            p.factor = factor;
        }
        for by in 0..h {
            let (y0, y1) = (by * factor, ((by + 1) * factor).min(height));
            for bx in 0..w {
                let (x0, x1) = (bx * factor, ((bx + 1) * factor).min(width));
                let (b, r) = chroma.block_mean(x0, x1, y0, y1);
                cb.data[by * w + bx] = b;
                cr.data[by * w + bx] = r;
            }
        }
    }

    /// Bilinear sample at plane coordinates, replicating the border (no panic anywhere).
    #[inline]
    pub fn sample(&self, x: f32, y: f32) -> f32 {
        if self.width == 0 || self.height == 0 || self.data.len() < self.width * self.height {
            return 0.0;
        }
        let (x0, x1, fx) = border_cell(x, self.width);
        let (y0, y1, fy) = border_cell(y, self.height);
        let r0 = y0 * self.width;
        let r1 = y1 * self.width;
        let top = self.data[r0 + x0] + fx * (self.data[r0 + x1] - self.data[r0 + x0]);
        let bot = self.data[r1 + x0] + fx * (self.data[r1 + x1] - self.data[r1 + x0]);
        top + fy * (bot - top)
    }
}

impl Plane {
    /// [`Plane::sample`] at every point `(x0 + i dx, y0 + j dy)` of an axis-aligned
    /// `out_w x out_h` grid, row-major into `out`. The same numbers, but the column's cell and
    /// weight are found once per column and the row's once per row instead of once per sample:
    /// the search windows of the correlation and scale filters are such grids.
    #[allow(clippy::too_many_arguments)]
    pub fn sample_grid(
        &self,
        x0: f32,
        dx: f32,
        y0: f32,
        dy: f32,
        out_w: usize,
        out_h: usize,
        out: &mut [f32],
    ) {
        // the column table is per thread (the scale filter samples on every pool thread),
        // kept between calls so that no frame allocates
        thread_local! {
            static COLS: std::cell::RefCell<Vec<(usize, usize, f32)>> =
                const { std::cell::RefCell::new(Vec::new()) };
        }
        if self.width == 0 || self.height == 0 || self.data.len() < self.width * self.height {
            out.iter_mut().for_each(|o| *o = 0.0);
            return;
        }
        COLS.with_borrow_mut(|cols| {
            cols.clear();
            cols.extend((0..out_w).map(|i| border_cell(x0 + i as f32 * dx, self.width)));
            for (j, row) in out.chunks_exact_mut(out_w.max(1)).take(out_h).enumerate() {
                let (ya, yb, fy) = border_cell(y0 + j as f32 * dy, self.height);
                let w = self.width;
                let (r0, r1) = (&self.data[ya * w..][..w], &self.data[yb * w..][..w]);
                for (o, &(xa, xb, fx)) in row.iter_mut().zip(cols.iter()) {
                    let top = r0[xa] + fx * (r0[xb] - r0[xa]);
                    let bot = r1[xa] + fx * (r1[xb] - r1[xa]);
                    *o = top + fy * (bot - top);
                }
            }
        })
    }

    /// Bilinear sample for the fast path, where the caller has checked that `(x, y)` lies in
    /// `[0, width - 1) x [0, height - 1)`. The cell indices are clamped to the last full cell
    /// anyway, so every read is in bounds by construction (the largest index is
    /// `(h - 2) w + (w - 2) + w + 1 = h w - 1`) whatever the caller passes, NaN included
    /// (`NaN as i32` is 0). Inside the checked region the clamp changes nothing, so this
    /// equals [`Plane::sample`] there. Requires `width, height >= 2`.
    #[inline]
    fn sample_inside(&self, x: f32, y: f32) -> f32 {
        let w = self.width;
        let (x0, fx0) = cell_index(x, w - 2);
        let (y0, fy0) = cell_index(y, self.height - 2);
        let fx = x - fx0;
        let fy = y - fy0;
        let i = y0 * w + x0;
        let (a, b) = (self.data[i], self.data[i + 1]);
        let (c, d) = (self.data[i + w], self.data[i + w + 1]);
        let top = a + fx * (b - a);
        let bot = c + fx * (d - c);
        top + fy * (bot - top)
    }
}

/// Where [`Plane::sample`] reads along an axis of `n >= 1` samples at coordinate `v`: `v`
/// clamped to `[0, n − 1]` (non-finite to 0), the two samples around it and the weight of the
/// second (the border replicated).
#[inline]
fn border_cell(v: f32, n: usize) -> (usize, usize, f32) {
    let v = if v.is_finite() {
        v.clamp(0.0, (n - 1) as f32)
    } else {
        0.0
    };
    let (i0, f0) = cell_index(v, n - 1);
    (i0, (i0 + 1).min(n - 1), v - f0)
}

/// `x` truncated to an index in `[0, max]`, as `(x as usize).min(max)` (NaN and negatives
/// give 0), with that index as a float. Through `i32`: x86-64 has no instruction for float to
/// `usize` or back, and those conversions were a third of the warp's instructions. Planes are
/// far below `i32::MAX` samples on a side.
#[inline]
fn cell_index(x: f32, max: usize) -> (usize, f32) {
    let m = max.min(i32::MAX as usize) as i32;
    // max/min rather than clamp, which asserts its bounds on every call
    let i = (x as i32).max(0).min(m);
    (i as usize, i as f32)
}

/// The decimation factor for a box of `w x h` frame pixels on a `side x side` template:
/// the largest power of two not above the frame-to-template pixel ratio.
pub fn decimation_factor(w: f32, h: f32, side: usize) -> usize {
    let ratio = (w.max(1.0) * h.max(1.0)).sqrt() / side as f32;
    let mut f = 1usize;
    while (f * 2) as f32 <= ratio && f < 64 {
        f *= 2;
    }
    f
}

/// Plane coordinates of the template grid of a state: pixel `(i, j)` samples
/// `origin + i * di + j * dj`, an affine function of the index.
#[derive(Debug, Clone, Copy)]
struct WarpGrid {
    origin: (f32, f32),
    di: (f32, f32),
    dj: (f32, f32),
}

impl WarpGrid {
    fn new(plane: &Plane, state: &Pose, w0: f32, h0: f32, side: usize) -> Self {
        let [a11, a12, a21, a22] = state.matrix(w0, h0);
        // frame pixel i covers [i, i+1); plane sample b sits at the centre (b + 0.5) f of its
        // block
        let inv = 1.0 / plane.factor.max(1) as f32;
        let step = 1.0 / side as f32;
        let u0 = 0.5 * step - 0.5;
        WarpGrid {
            origin: (
                (state.cx + (a11 + a12) * u0) * inv - 0.5,
                (state.cy + (a21 + a22) * u0) * inv - 0.5,
            ),
            di: (a11 * step * inv, a21 * step * inv),
            dj: (a12 * step * inv, a22 * step * inv),
        }
    }

    #[inline]
    fn at(&self, i: usize, j: usize) -> (f32, f32) {
        let (i, j) = (i as f32, j as f32);
        (
            self.origin.0 + self.di.0 * i + self.dj.0 * j,
            self.origin.1 + self.di.1 * i + self.dj.1 * j,
        )
    }

    /// Fills `out` row by row with `sample` at every grid point, each point computed from its
    /// indices as [`WarpGrid::at`] does (so the eight-lane path below gives the same bits).
    #[inline]
    fn walk(&self, side: usize, out: &mut [f32], sample: impl Fn(f32, f32) -> f32) {
        for (j, row) in out.chunks_exact_mut(side).enumerate() {
            for (i, o) in row.iter_mut().enumerate() {
                let (x, y) = self.at(i, j);
                *o = sample(x, y);
            }
        }
    }

    /// [`WarpGrid::walk`] with [`Plane::sample_inside`], eight grid points at a time with
    /// AVX2 gathers where the CPU has them: the warp of every particle is a quarter of the
    /// tracker's time, and a scalar bilinear sample is latency-bound on its four loads. The
    /// same operations in the same order per lane (no fused multiply-add), so the same bits.
    #[inline]
    fn walk_inside(&self, plane: &Plane, side: usize, out: &mut [f32]) {
        #[cfg(target_arch = "x86_64")]
        if plane.width >= 2
            && plane.height >= 2
            && plane.data.len() == plane.width * plane.height
            && plane.data.len() <= i32::MAX as usize
            && std::arch::is_x86_feature_detected!("avx2")
        {
            // SAFETY: AVX2 was just detected, and the plane's shape was just checked (a safe
            // caller that skipped `inside` cannot make the gathers read out of bounds).
            unsafe { self.walk_inside_avx2(plane, side, out) };
            return;
        }
        self.walk(side, out, |x, y| plane.sample_inside(x, y));
    }

    /// The eight-lane body of [`WarpGrid::walk_inside`].
    ///
    /// # Safety
    /// The CPU must have AVX2, and `plane` must satisfy `width, height >= 2` and
    /// `data.len() == width * height <= i32::MAX`. Every gather then reads in bounds: each
    /// lane's cell is clamped to `x0 <= width - 2`, `y0 <= height - 2` as in `sample_inside`
    /// (NaN to 0), so the largest index read is `(h - 2) w + (w - 2) + w + 1 = h w - 1`.
    #[cfg(target_arch = "x86_64")]
    #[target_feature(enable = "avx2")]
    unsafe fn walk_inside_avx2(&self, plane: &Plane, side: usize, out: &mut [f32]) {
        use std::arch::x86_64::*;
        let w = plane.width;
        let data = plane.data.as_ptr();
        let zero = _mm256_setzero_ps();
        let (max_x, max_y) = (
            _mm256_set1_ps((w - 2) as f32),
            _mm256_set1_ps((plane.height - 2) as f32),
        );
        let stride = _mm256_set1_epi32(w as i32);
        let lanes = _mm256_setr_ps(0.0, 1.0, 2.0, 3.0, 4.0, 5.0, 6.0, 7.0);
        let (ox, oy) = (_mm256_set1_ps(self.origin.0), _mm256_set1_ps(self.origin.1));
        let (dix, diy) = (_mm256_set1_ps(self.di.0), _mm256_set1_ps(self.di.1));
        for (j, row) in out.chunks_exact_mut(side).enumerate() {
            let fj = j as f32;
            let (jx, jy) = (
                _mm256_set1_ps(self.dj.0 * fj),
                _mm256_set1_ps(self.dj.1 * fj),
            );
            let mut chunks = row.chunks_exact_mut(8);
            for (k, o) in (&mut chunks).enumerate() {
                // (origin + di i) + dj j, as `at` rounds it
                let fi = _mm256_add_ps(_mm256_set1_ps((8 * k) as f32), lanes);
                let x = _mm256_add_ps(_mm256_add_ps(ox, _mm256_mul_ps(dix, fi)), jx);
                let y = _mm256_add_ps(_mm256_add_ps(oy, _mm256_mul_ps(diy, fi)), jy);
                // `cell_index`: truncate, clamp to [0, max]; clamping the float first gives the
                // same integer (and 0 for NaN, as max_ps returns its second operand)
                let xi = _mm256_cvttps_epi32(_mm256_min_ps(_mm256_max_ps(x, zero), max_x));
                let yi = _mm256_cvttps_epi32(_mm256_min_ps(_mm256_max_ps(y, zero), max_y));
                let fx = _mm256_sub_ps(x, _mm256_cvtepi32_ps(xi));
                let fy = _mm256_sub_ps(y, _mm256_cvtepi32_ps(yi));
                let idx = _mm256_add_epi32(_mm256_mullo_epi32(yi, stride), xi);
                // SAFETY: in bounds, see the function's contract
                let (a, b, c, d) = unsafe {
                    (
                        _mm256_i32gather_ps::<4>(data, idx),
                        _mm256_i32gather_ps::<4>(data.add(1), idx),
                        _mm256_i32gather_ps::<4>(data.add(w), idx),
                        _mm256_i32gather_ps::<4>(data.add(w + 1), idx),
                    )
                };
                let top = _mm256_add_ps(a, _mm256_mul_ps(fx, _mm256_sub_ps(b, a)));
                let bot = _mm256_add_ps(c, _mm256_mul_ps(fx, _mm256_sub_ps(d, c)));
                let v = _mm256_add_ps(top, _mm256_mul_ps(fy, _mm256_sub_ps(bot, top)));
                // SAFETY: `o` is a chunk of exactly eight floats
                unsafe { _mm256_storeu_ps(o.as_mut_ptr(), v) };
            }
            let done = side - chunks.into_remainder().len();
            for (i, o) in row.iter_mut().enumerate().skip(done) {
                let (x, y) = self.at(i, j);
                *o = plane.sample_inside(x, y);
            }
        }
    }

    /// Whether the fast sampler applies: the four corners are strictly inside the last full
    /// bilinear cell. The grid's image is the convex hull of its corners, so every pixel is
    /// then inside too, up to the rounding of the row walk; `sample_inside` clamps its cell
    /// indices, so that rounding can never read out of bounds.
    fn inside(&self, plane: &Plane, side: usize) -> bool {
        if plane.width < 2 || plane.height < 2 || plane.data.len() != plane.width * plane.height {
            return false;
        }
        let (maxx, maxy) = (plane.width as f32 - 1.0, plane.height as f32 - 1.0);
        let last = side.saturating_sub(1);
        [(0, 0), (last, 0), (0, last), (last, last)]
            .iter()
            .all(|&(i, j)| {
                let (x, y) = self.at(i, j);
                x >= 0.0 && y >= 0.0 && x < maxx && y < maxy
            })
    }
}

/// Warps the box of `state` (initial size `w0 x h0`) onto a `side x side` grid, row-major, and
/// normalises it to unit L2 norm. No mean subtraction: the angle test of Algorithm 2 (τ = 35°)
/// is calibrated for plain unit-norm patches (see docs/tracker-core.md, "Choices the paper leaves open").
pub fn warp_patch(plane: &Plane, state: &Pose, w0: f32, h0: f32, side: usize, out: &mut [f32]) {
    debug_assert_eq!(out.len(), side * side);
    let grid = WarpGrid::new(plane, state, w0, h0, side);
    if grid.inside(plane, side) {
        // the whole patch is inside: no clamping needed
        grid.walk_inside(plane, side, out);
    } else {
        grid.walk(side, out, |x, y| plane.sample(x, y));
    }
    normalise(out);
}

/// Scales `v` to unit L2 norm; a flat zero patch becomes the uniform unit vector.
pub fn normalise(v: &mut [f32]) {
    // eight-lane dot product: a plain iterator sum of squares cannot vectorise
    let n = super::apg::dot(v, v).sqrt();
    if n > 1e-12 && n.is_finite() {
        let s = 1.0 / n;
        v.iter_mut().for_each(|x| *x *= s);
    } else {
        let u = 1.0 / (v.len() as f32).sqrt();
        v.iter_mut().for_each(|x| *x = u);
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::tracking::geometry::BBox;

    #[test]
    fn a_grid_samples_what_sample_gives_at_each_point() {
        let (w, h) = (23, 17);
        let plane = Plane {
            data: (0..w * h)
                .map(|i| ((i * 37) % 101) as f32 / 101.0)
                .collect(),
            width: w,
            height: h,
            factor: 1,
            ..Plane::default()
        };
        let grids: [(f32, f32, f32, f32, usize, usize); 6] = [
            (2.3, 0.7, 1.1, 0.9, 19, 13),   // inside
            (-5.5, 1.3, -3.2, 1.7, 30, 20), // across every border
            (20.5, 0.01, 15.9, 0.02, 7, 5), // at the far corner
            (f32::NAN, 1.0, 3.0, f32::INFINITY, 4, 3),
            (1.0, -2.5, 40.0, -3.0, 9, 8), // backwards, from outside
            (0.0, 1.0, 0.0, 1.0, 0, 4),    // no columns
        ];
        for (x0, dx, y0, dy, ow, oh) in grids {
            let mut out = vec![-1.0; ow * oh];
            plane.sample_grid(x0, dx, y0, dy, ow, oh, &mut out);
            for j in 0..oh {
                for i in 0..ow {
                    let want = plane.sample(x0 + i as f32 * dx, y0 + j as f32 * dy);
                    assert_eq!(out[j * ow + i].to_bits(), want.to_bits(), "({i}, {j})");
                }
            }
        }
        let mut out = vec![-1.0; 6];
        Plane::default().sample_grid(0.0, 1.0, 0.0, 1.0, 3, 2, &mut out);
        assert!(out.iter().all(|&v| v == 0.0));
    }

    #[test]
    fn view_rejects_short_buffers_and_small_strides() {
        let d = vec![0u8; 100];
        assert!(LumaView::from_u8(&d, 10, 10, 10).is_ok());
        assert!(LumaView::from_u8(&d, 10, 10, 9).is_err());
        assert!(LumaView::from_u8(&d, 10, 11, 10).is_err());
        // last row may be short of the stride padding
        assert!(LumaView::from_u8(&d, 10, 9, 11).is_ok());
    }

    #[test]
    fn decimation_honours_stride_and_averages_blocks() {
        // 4x2 image with stride 6 (two padding bytes of 255 that must be ignored)
        let d = [0u8, 255, 0, 255, 255, 255, 255, 0, 255, 0, 255, 255];
        let v = LumaView::from_u8(&d, 4, 2, 6).unwrap();
        let mut p = Plane::default();
        Plane::decimate(&v, 2, &mut p);
        assert_eq!((p.width, p.height), (2, 1));
        for x in &p.data {
            assert!((x - 0.5).abs() < 1e-6);
        }
        Plane::decimate(&v, 1, &mut p);
        assert_eq!(p.data[1], 1.0);
        assert_eq!(p.data[4], 1.0);
    }

    #[test]
    fn block_means_are_the_correctly_rounded_quotients() {
        // brute force against the division itself, for every factor with a table and past
        // it, blocks full scale included; and every 16-bit value at factor 1
        let (w, h) = (53, 38);
        let mut state = 0x9e37_79b9u32;
        let d8: Vec<u8> = (0..w * h)
            .map(|i| {
                state ^= state << 13;
                state ^= state >> 17;
                state ^= state << 5;
                if i % 7 == 0 {
                    255
                } else {
                    state as u8
                }
            })
            .collect();
        let v8 = LumaView::from_u8(&d8, w, h, w).unwrap();
        let mut p = Plane::default();
        for factor in 1..=18 {
            Plane::decimate(&v8, factor, &mut p);
            for by in 0..p.height {
                for bx in 0..p.width {
                    let (x0, y0) = (bx * factor, by * factor);
                    let (x1, y1) = ((x0 + factor).min(w), (y0 + factor).min(h));
                    let sum: u32 = (y0..y1)
                        .flat_map(|y| (x0..x1).map(move |x| (x, y)))
                        .map(|(x, y)| d8[y * w + x] as u32)
                        .sum();
                    let n = ((x1 - x0) * (y1 - y0)) as f64;
                    let mean = (sum as f64 / (255.0 * n)) as f32;
                    assert_eq!(
                        p.data[by * p.width + bx],
                        mean,
                        "factor {factor} ({bx}, {by})"
                    );
                }
            }
        }
        let d16: Vec<u16> = (0..=u16::MAX).collect();
        let v16 = LumaView::from_u16(&d16, 256, 256, 256).unwrap();
        Plane::decimate(&v16, 1, &mut p);
        for (v, &got) in p.data.iter().enumerate() {
            assert_eq!(got, (v as f64 / 65535.0) as f32, "{v}");
        }
    }

    #[test]
    fn sixteen_bit_and_eight_bit_views_give_bit_identical_planes() {
        // v and v * 257 are the same grey: the element's GRAY8 and GRAY16 paths must track
        // the same picture identically, at every decimation factor (odd sizes: partial blocks)
        let (w, h) = (41, 29);
        let d8: Vec<u8> = (0..w * h).map(|i| ((i * 37) % 251) as u8).collect();
        let d16: Vec<u16> = d8.iter().map(|&v| v as u16 * 257).collect();
        let v8 = LumaView::from_u8(&d8, w, h, w).unwrap();
        let v16 = LumaView::from_u16(&d16, w, h, w).unwrap();
        let (mut p8, mut p16) = (Plane::default(), Plane::default());
        for factor in [1, 2, 4, 8, 64] {
            Plane::decimate(&v8, factor, &mut p8);
            Plane::decimate(&v16, factor, &mut p16);
            assert_eq!((p8.width, p8.height), (p16.width, p16.height));
            assert_eq!(p8.data, p16.data, "factor {factor}");
            let s = Pose::from_box(&BBox::new(5.0, 5.0, 20.0, 10.0));
            let (mut a, mut b) = (vec![0.0; 64], vec![0.0; 64]);
            warp_patch(&p8, &s, 20.0, 10.0, 8, &mut a);
            warp_patch(&p16, &s, 20.0, 10.0, 8, &mut b);
            assert_eq!(a, b);
        }
    }

    #[test]
    fn warp_of_identity_box_reads_the_pixels_and_survives_outside_boxes() {
        // 8x8 box on an image whose value is its x coordinate: the warp must reproduce it.
        let w = 16;
        let d: Vec<u8> = (0..w * w).map(|i| (i % w) as u8).collect();
        let v = LumaView::from_u8(&d, w, w, w).unwrap();
        let mut p = Plane::default();
        Plane::decimate(&v, 1, &mut p);
        let s = Pose::from_box(&BBox::new(4.0, 4.0, 8.0, 8.0));
        let mut out = vec![0.0; 64];
        let [a11, a12, a21, a22] = s.matrix(8.0, 8.0);
        assert_eq!([a11, a12, a21, a22], [8.0, 0.0, 0.0, 8.0]);
        // un-normalised check through the sampler: template pixel i samples frame pixel 4 + i
        for i in 0..8 {
            let u = (i as f32 + 0.5) / 8.0 - 0.5;
            let x = s.cx + a11 * u;
            assert!((p.sample(x - 0.5, 6.0) * 255.0 - (4 + i) as f32).abs() < 1e-3);
        }
        let far = Pose::from_box(&BBox::new(-1e6, 1e9, 8.0, 8.0));
        warp_patch(&p, &far, 8.0, 8.0, 8, &mut out);
        assert!(out.iter().all(|x| x.is_finite()));
        let nan = Pose { cx: f32::NAN, ..s };
        warp_patch(&p, &nan, 8.0, 8.0, 8, &mut out);
        assert!(out.iter().all(|x| x.is_finite()));
    }

    #[test]
    fn warp_matches_a_direct_per_pixel_warp() {
        let (w, h) = (90, 70);
        let d: Vec<u8> = (0..w * h).map(|i| ((i * 7919) % 251) as u8).collect();
        let v = LumaView::from_u8(&d, w, h, w).unwrap();
        let mut rng = crate::tracking::rng::TrackerRng::new(4);
        for factor in [1, 2] {
            let mut p = Plane::default();
            Plane::decimate(&v, factor, &mut p);
            for _ in 0..50 {
                let s = Pose {
                    cx: rng.uniform() * 120.0 - 15.0,
                    cy: rng.uniform() * 100.0 - 15.0,
                    scale: 0.5 + rng.uniform(),
                    aspect: 0.8 + 0.4 * rng.uniform(),
                    rotation: 0.3 * rng.normal(),
                    skew: 0.05 * rng.normal(),
                };
                let side = 12;
                let mut fast = vec![0.0; side * side];
                warp_patch(&p, &s, 30.0, 20.0, side, &mut fast);
                let [a11, a12, a21, a22] = s.matrix(30.0, 20.0);
                let mut slow = vec![0.0; side * side];
                for j in 0..side {
                    for i in 0..side {
                        let u = (i as f32 + 0.5) / side as f32 - 0.5;
                        let vv = (j as f32 + 0.5) / side as f32 - 0.5;
                        let x = s.cx + a11 * u + a12 * vv;
                        let y = s.cy + a21 * u + a22 * vv;
                        slow[j * side + i] =
                            p.sample(x / factor as f32 - 0.5, y / factor as f32 - 0.5);
                    }
                }
                normalise(&mut slow);
                for (a, b) in fast.iter().zip(&slow) {
                    assert!((a - b).abs() < 1e-4, "{a} vs {b} for {s:?}");
                }
            }
        }
    }

    #[test]
    fn decimation_factor_is_a_power_of_two_below_the_ratio() {
        assert_eq!(decimation_factor(32.0, 32.0, 32), 1);
        assert_eq!(decimation_factor(63.0, 63.0, 32), 1);
        assert_eq!(decimation_factor(64.0, 64.0, 32), 2);
        assert_eq!(decimation_factor(355.0, 255.0, 32), 8);
    }

    /// The clamped path: the border-replicating sampler at every pixel of the same grid.
    fn clamped_warp(p: &Plane, s: &Pose, w0: f32, h0: f32, side: usize) -> Vec<f32> {
        let mut out = vec![0.0; side * side];
        WarpGrid::new(p, s, w0, h0, side).walk(side, &mut out, |x, y| p.sample(x, y));
        out
    }

    /// A plane of `w x h` frame pixels decimated by `factor`, with structure everywhere.
    fn test_plane(w: usize, h: usize, factor: usize) -> Plane {
        let d: Vec<u8> = (0..w * h)
            .map(|i| ((i * 7919 + i / w * 31) % 251) as u8)
            .collect();
        let v = LumaView::from_u8(&d, w, h, w).unwrap();
        let mut p = Plane::default();
        Plane::decimate(&v, factor, &mut p);
        p
    }

    #[test]
    fn warp_near_the_bottom_edge_of_a_decimated_plane_stays_in_bounds() {
        // a lost target's particles spread near the bottom edge of a 2x-decimated
        // 1280x720 plane; the accumulated row walk drifted past height - 1 while the corner
        // test passed, and the fast sampler read beyond the plane
        let p = test_plane(1280, 720, 2);
        let side = 64;
        let mut out = vec![0.0; side * side];
        for k in 0..2000 {
            let t = k as f32 / 2000.0;
            let s = Pose {
                cx: 200.0 + 800.0 * t,
                cy: 700.0 + 19.9 * t,
                scale: 0.4 + 0.3 * t,
                aspect: 1.0,
                rotation: 0.02 * (k as f32).sin(),
                skew: 0.0,
            };
            warp_patch(&p, &s, 50.0, 50.0, side, &mut out);
            assert!(out.iter().all(|v| v.is_finite()));
        }
    }

    mod property {
        use super::*;
        use proptest::prelude::*;

        /// Where the patch sits along one axis, in plane units: its low corner `d` past the
        /// first sample, its high corner `d` before the last full cell's end, or anywhere
        /// (a fraction of the plane, possibly far outside, or not finite).
        #[derive(Debug, Clone, Copy)]
        enum Anchor {
            Low(f32),
            High(f32),
            Free(f32),
        }

        fn offset() -> impl Strategy<Value = f32> {
            prop_oneof![
                0.0f32..1e-4,
                -1e-4f32..0.0,
                -1e-2f32..1e-2,
                -1.5f32..1.5,
                Just(0.0),
            ]
        }

        fn anchor() -> impl Strategy<Value = Anchor> {
            prop_oneof![
                offset().prop_map(Anchor::Low),
                offset().prop_map(Anchor::High),
                prop_oneof![-3.0f32..4.0, Just(f32::NAN), Just(1e30), Just(-1e30)]
                    .prop_map(Anchor::Free),
            ]
        }

        fn shape() -> impl Strategy<Value = Pose> {
            (
                prop_oneof![1e-4f32..1e-2, 0.05f32..4.0, 10.0f32..1e4],
                prop_oneof![0.2f32..5.0, Just(1.0)],
                prop_oneof![-4.0f32..4.0, -0.05f32..0.05, Just(0.0)],
                prop_oneof![-3.0f32..3.0, -0.01f32..0.01, Just(0.0)],
            )
                .prop_map(|(scale, aspect, rotation, skew)| Pose {
                    cx: 0.0,
                    cy: 0.0,
                    scale,
                    aspect,
                    rotation,
                    skew,
                })
        }

        /// Moves `s` so that its grid's corners sit as the anchors say.
        fn place(p: &Plane, s: &mut Pose, w0: f32, h0: f32, side: usize, a: (Anchor, Anchor)) {
            let grid = WarpGrid::new(p, s, w0, h0, side);
            let last = side - 1;
            let corners = [(0, 0), (last, 0), (0, last), (last, last)].map(|(i, j)| grid.at(i, j));
            let f = p.factor as f32;
            let axis = |a: Anchor, lo: f32, hi: f32, size: usize| match a {
                Anchor::Low(d) => d - lo,
                Anchor::High(d) => size as f32 - 1.0 - d - hi,
                Anchor::Free(t) => t * size as f32,
            };
            let xs = corners.map(|c| c.0);
            let ys = corners.map(|c| c.1);
            let fold = |v: [f32; 4]| {
                (
                    v.iter().copied().fold(f32::INFINITY, f32::min),
                    v.iter().copied().fold(f32::NEG_INFINITY, f32::max),
                )
            };
            let ((x_lo, x_hi), (y_lo, y_hi)) = (fold(xs), fold(ys));
            s.cx += axis(a.0, x_lo, x_hi, p.width) * f;
            s.cy += axis(a.1, y_lo, y_hi, p.height) * f;
        }

        type Case = (usize, usize, usize, usize, Pose, f32, f32, (Anchor, Anchor));

        fn warp_case() -> impl Strategy<Value = Case> {
            (
                1usize..200,
                1usize..120,
                proptest::sample::select(vec![1usize, 2, 4, 8, 16, 64]),
                4usize..=64,
                shape(),
                1.0f32..400.0,
                1.0f32..400.0,
                (anchor(), anchor()),
            )
        }

        proptest! {
            #![proptest_config(ProptestConfig::with_cases(4000))]

            /// Every warp state, at and around every edge of planes of any size and
            /// decimation, tiny to huge scales, any rotation and skew: no out-of-bounds read
            /// (a panic fails the test), a finite unit-norm patch, and the fast path equal to
            /// the clamped per-pixel path.
            #[test]
            fn warp_is_in_bounds_and_matches_the_clamped_path(
                (w, h, factor, side, mut s, w0, h0, anchors) in warp_case()
            ) {
                let p = test_plane(w * factor.min(4), h * factor.min(4), factor);
                place(&p, &mut s, w0, h0, side, anchors);
                let mut fast = vec![0.0; side * side];
                warp_patch(&p, &s, w0, h0, side, &mut fast);
                prop_assert!(fast.iter().all(|v| v.is_finite()));
                let n: f32 = fast.iter().map(|v| v * v).sum();
                prop_assert!((n - 1.0).abs() < 1e-3, "norm² {}", n);
                let mut slow = clamped_warp(&p, &s, w0, h0, side);
                normalise(&mut slow);
                // Equal up to the grid's rounding: a point computed from its indices can
                // land an ulp or two past the last full cell, where the fast path
                // extrapolates and the clamped one stops. A wrong cell or weight differs by
                // far more than 1e-4 on this noise texture.
                for (a, b) in fast.iter().zip(&slow) {
                    prop_assert!((a - b).abs() <= 1e-4, "fast {} vs clamped {} for {:?}", a, b, s);
                }
            }

            /// The eight-lane sampler gives the scalar one's bits at every grid point (where
            /// the CPU has AVX2; elsewhere both are the scalar walk).
            #[test]
            fn eight_lane_warp_gives_the_scalar_bits(
                (w, h, factor, side, mut s, w0, h0, anchors) in warp_case()
            ) {
                let p = test_plane(w * factor.min(4), h * factor.min(4), factor);
                place(&p, &mut s, w0, h0, side, anchors);
                let grid = WarpGrid::new(&p, &s, w0, h0, side);
                if grid.inside(&p, side) {
                    let (mut lanes, mut scalar) = (vec![0.0; side * side], vec![0.0; side * side]);
                    grid.walk_inside(&p, side, &mut lanes);
                    grid.walk(side, &mut scalar, |x, y| p.sample_inside(x, y));
                    let bits = |v: &[f32]| v.iter().map(|x| x.to_bits()).collect::<Vec<_>>();
                    prop_assert_eq!(bits(&lanes), bits(&scalar));
                }
            }

            /// The fast sampler never reads out of bounds whatever it is given.
            #[test]
            fn fast_sampler_is_in_bounds_for_any_coordinates(
                w in 2usize..40, h in 2usize..40,
                x in prop_oneof![-1e6f32..1e6, Just(f32::NAN), Just(f32::INFINITY)],
                y in prop_oneof![-1e6f32..1e6, Just(f32::NAN), Just(f32::NEG_INFINITY)],
            ) {
                let p = test_plane(w, h, 1);
                let _ = p.sample_inside(x, y);
                if x >= 0.0 && y >= 0.0 && x < (w - 1) as f32 && y < (h - 1) as f32 {
                    prop_assert!((p.sample_inside(x, y) - p.sample(x, y)).abs() <= 1e-6);
                }
            }
        }
    }

    #[test]
    fn chroma_views_check_their_planes_and_average_blocks() {
        // NV12-like: 4x2 chroma samples interleaved Cb, Cr in rows of 10 bytes
        let (w, h, stride) = (4, 2, 10);
        let mut uv = vec![0u8; stride * h];
        for y in 0..h {
            for x in 0..w {
                uv[y * stride + 2 * x] = (100 + 10 * x + y) as u8;
                uv[y * stride + 2 * x + 1] = (200 - 10 * x) as u8;
            }
        }
        let c = ChromaView::new(&uv, &uv[1..], w, h, stride, 2, 1, 1).unwrap();
        // luma block 2..4 x 0..2 is chroma sample (1, 0)
        let (b, r) = c.block_mean(2, 4, 0, 2);
        assert!((b - (110.0 - 128.0) / 255.0).abs() < 1e-6, "{b}");
        assert!((r - (190.0 - 128.0) / 255.0).abs() < 1e-6, "{r}");
        // the whole 8x4 luma frame: the mean of all eight samples
        let (b, _) = c.block_mean(0, 8, 0, 4);
        assert!((b - (115.5 - 128.0) / 255.0).abs() < 1e-6, "{b}");
        // a block past the plane reads its last samples, never out of bounds
        let far = c.block_mean(100, 200, 100, 200);
        assert!(far.0.is_finite() && far.1.is_finite());
        // short planes and a luma frame larger than the chroma covers are refused
        assert!(ChromaView::new(&uv[..stride + 6], &uv[1..], w, h, stride, 2, 1, 1).is_err());
        assert!(ChromaView::new(&uv, &uv[1..], w, h, stride, 0, 1, 1).is_err());
        let y = vec![0u8; 10 * 4];
        let luma = LumaView::from_u8(&y, 10, 4, 10).unwrap();
        assert!(luma.with_chroma(c).is_err());
        let luma = LumaView::from_u8(&y, 8, 4, 10).unwrap();
        assert!(luma.with_chroma(c).unwrap().chroma().is_some());
        // the decimated colour planes: one block of 2x2 luma pixels per chroma sample
        let (mut pb, mut pr) = (Plane::default(), Plane::default());
        Plane::decimate_chroma(&c, 8, 4, 2, &mut pb, &mut pr);
        assert_eq!((pb.width, pb.height), (4, 2));
        assert!((pb.data[5] - (111.0 - 128.0) / 255.0).abs() < 1e-6);
        assert!((pr.data[3] - (170.0 - 128.0) / 255.0).abs() < 1e-6);
    }
}
