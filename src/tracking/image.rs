// SPDX-License-Identifier: MIT OR Apache-2.0
//! Grey input views, the anti-aliasing decimation, and the bilinear warp of a state's box to the
//! template grid (the candidate patch `Y` of Section III.A, unit-L2 normalised).

use super::error::TrackerError;
use super::geometry::AffineState;

/// Pixel storage of a [`LumaView`]: 8-bit (visible cameras) or 16-bit (infrared) samples.
#[derive(Debug, Clone, Copy)]
pub enum LumaData<'a> {
    U8(&'a [u8]),
    U16(&'a [u16]),
}

/// A borrowed grey plane: `height` rows of `width` samples, rows `stride` samples apart.
#[derive(Debug, Clone, Copy)]
pub struct LumaView<'a> {
    data: LumaData<'a>,
    width: usize,
    height: usize,
    stride: usize,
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
        })
    }

    fn check(len: usize, width: usize, height: usize, stride: usize) -> Result<(), TrackerError> {
        let needed = if height == 0 {
            Some(0)
        } else {
            (height - 1)
                .checked_mul(stride)
                .and_then(|v| v.checked_add(width))
        };
        match needed {
            Some(n) if stride >= width && n <= len => Ok(()),
            _ => Err(TrackerError::InvalidView {
                width,
                height,
                stride,
                len,
            }),
        }
    }

    pub fn width(&self) -> usize {
        self.width
    }

    pub fn height(&self) -> usize {
        self.height
    }

    pub fn stride(&self) -> usize {
        self.stride
    }

    pub fn data(&self) -> LumaData<'a> {
        self.data
    }

    /// Sums each `factor x factor` block of a row range into `acc`, in [0, 1] units.
    fn accumulate_row(&self, y: usize, factor: usize, acc: &mut [f32]) {
        let start = y * self.stride;
        match self.data {
            LumaData::U8(d) => {
                let row = &d[start..start + self.width];
                for (a, block) in acc.iter_mut().zip(row.chunks(factor)) {
                    *a += block.iter().map(|&v| v as u32).sum::<u32>() as f32 * (1.0 / 255.0);
                }
            }
            LumaData::U16(d) => {
                let row = &d[start..start + self.width];
                for (a, block) in acc.iter_mut().zip(row.chunks(factor)) {
                    *a += block.iter().map(|&v| v as u32).sum::<u32>() as f32 * (1.0 / 65535.0);
                }
            }
        }
    }
}

/// A float grey plane, possibly decimated by a power-of-two `factor` (block means), in [0, 1].
#[derive(Debug, Clone, Default)]
pub struct Plane {
    pub data: Vec<f32>,
    pub width: usize,
    pub height: usize,
    pub factor: usize,
}

impl Plane {
    /// Block-average `view` by `factor`. Averaging before the bilinear warp is the anti-aliasing
    /// step: a 355 px wide car warped to 32 px would otherwise sample every 11th pixel.
    pub fn decimate(view: &LumaView<'_>, factor: usize, out: &mut Plane) {
        let factor = factor.max(1);
        let w = view.width.div_ceil(factor);
        let h = view.height.div_ceil(factor);
        out.data.clear();
        out.data.resize(w * h, 0.0);
        out.width = w;
        out.height = h;
        out.factor = factor;
        for by in 0..h {
            let acc = &mut out.data[by * w..(by + 1) * w];
            let y0 = by * factor;
            let y1 = (y0 + factor).min(view.height);
            for y in y0..y1 {
                view.accumulate_row(y, factor, acc);
            }
            let rows = (y1 - y0) as f32;
            for (bx, a) in acc.iter_mut().enumerate() {
                let cols = (view.width - bx * factor).min(factor) as f32;
                *a /= rows * cols;
            }
        }
    }

    /// Bilinear sample at plane coordinates, replicating the border (no panic anywhere).
    #[inline]
    fn sample(&self, x: f32, y: f32) -> f32 {
        let maxx = (self.width - 1) as f32;
        let maxy = (self.height - 1) as f32;
        let x = if x.is_finite() {
            x.clamp(0.0, maxx)
        } else {
            0.0
        };
        let y = if y.is_finite() {
            y.clamp(0.0, maxy)
        } else {
            0.0
        };
        let x0 = x as usize;
        let y0 = y as usize;
        let x1 = (x0 + 1).min(self.width - 1);
        let y1 = (y0 + 1).min(self.height - 1);
        let fx = x - x0 as f32;
        let fy = y - y0 as f32;
        let r0 = y0 * self.width;
        let r1 = y1 * self.width;
        let top = self.data[r0 + x0] + fx * (self.data[r0 + x1] - self.data[r0 + x0]);
        let bot = self.data[r1 + x0] + fx * (self.data[r1 + x1] - self.data[r1 + x0]);
        top + fy * (bot - top)
    }
}

impl Plane {
    /// Bilinear sample at `0 <= x < width - 1`, `0 <= y < height - 1`.
    #[inline]
    fn sample_inside(&self, x: f32, y: f32) -> f32 {
        let x0 = x as usize;
        let y0 = y as usize;
        let fx = x - x0 as f32;
        let fy = y - y0 as f32;
        let i = y0 * self.width + x0;
        let (a, b) = (self.data[i], self.data[i + 1]);
        let (c, d) = (self.data[i + self.width], self.data[i + self.width + 1]);
        let top = a + fx * (b - a);
        let bot = c + fx * (d - c);
        top + fy * (bot - top)
    }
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

/// Warps the box of `state` (initial size `w0 x h0`) onto a `side x side` grid, row-major, and
/// normalises it to unit L2 norm. No mean subtraction: the angle test of Algorithm 2 (τ = 35°)
/// is calibrated for plain unit-norm patches (see README, "silent choices").
pub fn warp_patch(
    plane: &Plane,
    state: &AffineState,
    w0: f32,
    h0: f32,
    side: usize,
    out: &mut [f32],
) {
    debug_assert_eq!(out.len(), side * side);
    let [a11, a12, a21, a22] = state.matrix(w0, h0);
    let f = plane.factor as f32;
    // frame pixel i covers [i, i+1); plane sample b sits at the centre (b + 0.5) f of its block
    let inv = 1.0 / f;
    let step = 1.0 / side as f32;
    // plane coordinates of template pixel (i, j) are affine in (i, j): origin plus steps
    let u0 = 0.5 * step - 0.5;
    let ox = (state.cx + (a11 + a12) * u0) * inv - 0.5;
    let oy = (state.cy + (a21 + a22) * u0) * inv - 0.5;
    let (dxi, dyi) = (a11 * step * inv, a21 * step * inv);
    let (dxj, dyj) = (a12 * step * inv, a22 * step * inv);
    let last = (side - 1) as f32;
    let corners = [(0.0, 0.0), (last, 0.0), (0.0, last), (last, last)];
    let inside = corners.iter().all(|&(i, j)| {
        let x = ox + dxi * i + dxj * j;
        let y = oy + dyi * i + dyj * j;
        x >= 0.0 && y >= 0.0 && x < (plane.width - 1) as f32 && y < (plane.height - 1) as f32
    });
    for j in 0..side {
        let row = &mut out[j * side..(j + 1) * side];
        let (mut x, mut y) = (ox + dxj * j as f32, oy + dyj * j as f32);
        if inside {
            // the whole patch is inside: no clamping needed
            for o in row.iter_mut() {
                *o = plane.sample_inside(x, y);
                x += dxi;
                y += dyi;
            }
        } else {
            for o in row.iter_mut() {
                *o = plane.sample(x, y);
                x += dxi;
                y += dyi;
            }
        }
    }
    normalise(out);
}

/// Scales `v` to unit L2 norm; a flat zero patch becomes the uniform unit vector.
pub fn normalise(v: &mut [f32]) {
    let n = v.iter().map(|x| x * x).sum::<f32>().sqrt();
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
    fn sixteen_bit_and_eight_bit_views_give_the_same_patch() {
        let w = 40;
        let h = 30;
        let d8: Vec<u8> = (0..w * h).map(|i| ((i * 37) % 251) as u8).collect();
        let d16: Vec<u16> = d8.iter().map(|&v| v as u16 * 257).collect();
        let v8 = LumaView::from_u8(&d8, w, h, w).unwrap();
        let v16 = LumaView::from_u16(&d16, w, h, w).unwrap();
        let (mut p8, mut p16) = (Plane::default(), Plane::default());
        Plane::decimate(&v8, 1, &mut p8);
        Plane::decimate(&v16, 1, &mut p16);
        let s = AffineState::from_box(&BBox::new(5.0, 5.0, 20.0, 10.0));
        let (mut a, mut b) = (vec![0.0; 64], vec![0.0; 64]);
        warp_patch(&p8, &s, 20.0, 10.0, 8, &mut a);
        warp_patch(&p16, &s, 20.0, 10.0, 8, &mut b);
        for (x, y) in a.iter().zip(&b) {
            assert!((x - y).abs() < 1e-5);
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
        let s = AffineState::from_box(&BBox::new(4.0, 4.0, 8.0, 8.0));
        let mut out = vec![0.0; 64];
        let [a11, a12, a21, a22] = s.matrix(8.0, 8.0);
        assert_eq!([a11, a12, a21, a22], [8.0, 0.0, 0.0, 8.0]);
        // un-normalised check through the sampler: template pixel i samples frame pixel 4 + i
        for i in 0..8 {
            let u = (i as f32 + 0.5) / 8.0 - 0.5;
            let x = s.cx + a11 * u;
            assert!((p.sample(x - 0.5, 6.0) * 255.0 - (4 + i) as f32).abs() < 1e-3);
        }
        let far = AffineState::from_box(&BBox::new(-1e6, 1e9, 8.0, 8.0));
        warp_patch(&p, &far, 8.0, 8.0, 8, &mut out);
        assert!(out.iter().all(|x| x.is_finite()));
        let nan = AffineState { cx: f32::NAN, ..s };
        warp_patch(&p, &nan, 8.0, 8.0, 8, &mut out);
        assert!(out.iter().all(|x| x.is_finite()));
    }

    #[test]
    fn incremental_warp_matches_a_direct_per_pixel_warp() {
        let (w, h) = (90, 70);
        let d: Vec<u8> = (0..w * h).map(|i| ((i * 7919) % 251) as u8).collect();
        let v = LumaView::from_u8(&d, w, h, w).unwrap();
        let mut rng = crate::tracking::rng::TrackerRng::new(4);
        for factor in [1, 2] {
            let mut p = Plane::default();
            Plane::decimate(&v, factor, &mut p);
            for _ in 0..50 {
                let s = AffineState {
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
}
