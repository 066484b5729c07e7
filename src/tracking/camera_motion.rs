// SPDX-License-Identifier: MIT OR Apache-2.0
//! Global frame-to-frame translation by phase correlation (extension `camera_motion`).
//!
//! UAV video pans by 10-33 px a frame at 10 frames/s, far beyond the particles' random walk.
//! The whole frame is block-averaged to at most [`WORK_SIDE`] samples a side, its mean removed,
//! Hann-windowed and transformed; the normalised cross-power spectrum of two consecutive
//! frames is (for a pure translation `d`) the phase ramp `e^{-2πi u·d}`, whose inverse
//! transform is a peak at `d`. The peak is refined to sub-sample precision with a parabola
//! through its neighbours on each axis. A frame without structure (flat, or a scene that
//! changed) has no clear peak: when the peak-to-sidelobe ratio is below [`MIN_PSR`] the
//! estimate is "no motion", so a failed estimate never moves the particles.
//!
//! Reference: C. D. Kuglin, D. C. Hines, "The phase correlation image alignment method",
//! IEEE Conf. on Cybernetics and Society, 1975.

use super::fft::{Complex32, Fft2};
use super::image::{LumaView, Plane};

/// Largest side of the grid the correlation runs on (frame block-averaged down to it).
pub const WORK_SIDE: usize = 256;

/// Width (standard deviation, grid samples) the correlation peak is smoothed to.
const PEAK_SIGMA: f32 = 1.0;

/// Peak-to-sidelobe ratio below which a peak is not trusted.
pub const MIN_PSR: f32 = 8.0;

/// A measured global shift, frame pixels: a scene point at `p` in the previous frame is at
/// `p + (dx, dy)` in this one.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct GlobalShift {
    /// Horizontal shift.
    pub dx: f32,
    /// Vertical shift.
    pub dy: f32,
    /// Peak-to-sidelobe ratio of the correlation peak.
    pub psr: f32,
}

/// Phase-correlation state: the previous frame's spectrum and the plans for its grid.
#[derive(Debug, Clone, Default)]
pub struct CameraMotion {
    frame_size: (usize, usize),
    factor: usize,
    fft: Option<Fft2>,
    window: Vec<f32>,
    /// Gaussian low-pass over the cross-power spectrum (see `configure`).
    lowpass: Vec<f32>,
    prev: Vec<Complex32>,
    have_prev: bool,
    cur: Vec<Complex32>,
    plane: Plane,
}

impl CameraMotion {
    /// An estimator with no previous frame (the first estimate returns `None`).
    pub fn new() -> Self {
        Self::default()
    }

    /// Forgets the previous frame (after a gap or a re-initialisation).
    pub fn reset(&mut self) {
        self.have_prev = false;
    }

    /// Takes `frame` and returns its shift against the previous frame, or `None` when there
    /// is no previous frame of the same size or no trustworthy peak.
    pub fn estimate(&mut self, frame: &LumaView<'_>) -> Option<GlobalShift> {
        let (fw, fh) = (frame.width(), frame.height());
        if fw < 8 || fh < 8 {
            self.have_prev = false;
            return None;
        }
        if self.frame_size != (fw, fh) || self.fft.is_none() {
            self.configure(fw, fh);
        }
        Plane::decimate(frame, self.factor, &mut self.plane);
        let fft = self.fft.as_mut()?;
        let (w, h) = (fft.width(), fft.height());
        // the plane may be a sample larger than the grid (odd sizes); the grid is its top-left
        let mut sum = 0.0f64;
        for y in 0..h {
            let row = &self.plane.data[y * self.plane.width..y * self.plane.width + w];
            sum += row.iter().map(|&v| v as f64).sum::<f64>();
        }
        let mean = (sum / (w * h) as f64) as f32;
        for y in 0..h {
            let row = &self.plane.data[y * self.plane.width..y * self.plane.width + w];
            for (x, &v) in row.iter().enumerate() {
                let i = y * w + x;
                self.cur[i] = Complex32::new((v - mean) * self.window[i], 0.0);
            }
        }
        fft.forward(&mut self.cur);
        let result = if self.have_prev {
            self.correlate()
        } else {
            None
        };
        std::mem::swap(&mut self.cur, &mut self.prev);
        self.have_prev = true;
        result
    }

    fn configure(&mut self, fw: usize, fh: usize) {
        self.frame_size = (fw, fh);
        self.factor = fw.max(fh).div_ceil(WORK_SIDE).max(1);
        let (w, h) = (fw / self.factor, fh / self.factor);
        let (w, h) = (w.max(2), h.max(2));
        self.fft = Some(Fft2::new(w, h));
        let hann = |n: usize| -> Vec<f32> {
            (0..n)
                .map(|i| {
                    let t = (i as f32 + 0.5) / n as f32;
                    0.5 - 0.5 * (std::f32::consts::TAU * t).cos()
                })
                .collect()
        };
        let (hx, hy) = (hann(w), hann(h));
        self.window = (0..w * h).map(|i| hx[i % w] * hy[i / w]).collect();
        // A Gaussian of PEAK_SIGMA samples in space: the whitened spectrum's peak becomes a
        // smooth Gaussian instead of a sinc, so a Gaussian fit through three samples finds the
        // sub-sample vertex without the parabola's bias, and single-bin noise is damped.
        let freq = |k: usize, n: usize| {
            let k = if k > n / 2 {
                k as f32 - n as f32
            } else {
                k as f32
            };
            k / n as f32
        };
        let a = 2.0 * std::f32::consts::PI.powi(2) * PEAK_SIGMA * PEAK_SIGMA;
        self.lowpass = (0..w * h)
            .map(|i| {
                let (u, v) = (freq(i % w, w), freq(i / w, h));
                (-a * (u * u + v * v)).exp()
            })
            .collect();
        self.prev = vec![Complex32::new(0.0, 0.0); w * h];
        self.cur = self.prev.clone();
        self.have_prev = false;
    }

    /// Inverse transform of the normalised cross-power spectrum (overwrites `cur`'s copy in
    /// a scratch buffer) and its peak.
    fn correlate(&mut self) -> Option<GlobalShift> {
        let fft = self.fft.as_mut()?;
        let (w, h) = (fft.width(), fft.height());
        let mut r: Vec<Complex32> = self
            .cur
            .iter()
            .zip(&self.prev)
            .map(|(c, p)| c * p.conj())
            .collect();
        // Normalise each bin to unit magnitude, but regularised: bins with almost no energy
        // (a narrow-band scene, JPEG-flattened high frequencies) would otherwise be pure
        // noise of the same weight as the informative ones.
        let mean_mag = r.iter().map(|x| x.norm()).sum::<f32>() / r.len().max(1) as f32;
        // NaN-safe: a NaN magnitude (corrupt input) is no motion too
        if mean_mag.is_nan() || mean_mag <= 1e-12 {
            return None;
        }
        let eps = 0.05 * mean_mag;
        for (x, g) in r.iter_mut().zip(&self.lowpass) {
            *x *= g / (x.norm() + eps);
        }
        fft.inverse(&mut r);
        let surface: Vec<f32> = r.iter().map(|c| c.re).collect();
        let (px, py, peak) = argmax(&surface, w);
        let psr = peak_to_sidelobe(&surface, w, h, px, py, peak);
        if psr.is_nan() || psr < MIN_PSR {
            return None;
        }
        let at = |x: isize, y: isize| {
            let xx = x.rem_euclid(w as isize) as usize;
            let yy = y.rem_euclid(h as isize) as usize;
            surface[yy * w + xx]
        };
        let (ix, iy) = (px as isize, py as isize);
        let sx = gaussian_vertex(at(ix - 1, iy), peak, at(ix + 1, iy));
        let sy = gaussian_vertex(at(ix, iy - 1), peak, at(ix, iy + 1));
        // the grid is circular: peaks past the middle are negative shifts
        let signed = |p: usize, n: usize| {
            if p > n / 2 {
                p as f32 - n as f32
            } else {
                p as f32
            }
        };
        let f = self.factor as f32;
        Some(GlobalShift {
            dx: (signed(px, w) + sx) * f,
            dy: (signed(py, h) + sy) * f,
            psr,
        })
    }
}

/// Index and value of the largest sample; ties go to the first.
fn argmax(s: &[f32], w: usize) -> (usize, usize, f32) {
    let mut best = 0;
    for (i, &v) in s.iter().enumerate() {
        if v > s[best] {
            best = i;
        }
    }
    (
        best % w.max(1),
        best / w.max(1),
        s.get(best).copied().unwrap_or(0.0),
    )
}

/// `(peak − mean) / std` of the surface outside an 11x11 neighbourhood of the peak (circular).
pub fn peak_to_sidelobe(s: &[f32], w: usize, h: usize, px: usize, py: usize, peak: f32) -> f32 {
    let (mut n, mut sum, mut sq) = (0.0f64, 0.0f64, 0.0f64);
    let near = |a: usize, b: usize, len: usize| {
        let d = a.abs_diff(b);
        d.min(len - d) <= 5
    };
    for y in 0..h {
        let ny = near(y, py, h);
        for x in 0..w {
            if ny && near(x, px, w) {
                continue;
            }
            let v = s[y * w + x] as f64;
            n += 1.0;
            sum += v;
            sq += v * v;
        }
    }
    if n < 2.0 {
        return 0.0;
    }
    let mean = sum / n;
    let sd = (sq / n - mean * mean).max(0.0).sqrt();
    if sd <= 1e-12 {
        return 0.0;
    }
    ((peak as f64 - mean) / sd) as f32
}

/// Sub-sample offset of the vertex of the Gaussian through `(-1, a), (0, b), (1, c)` (a
/// parabola through the logarithms), in [-0.5, 0.5]; the plain parabola when a value is not
/// positive.
pub fn gaussian_vertex(a: f32, b: f32, c: f32) -> f32 {
    let tiny = 1e-6 * b.abs().max(1e-30);
    if a > tiny && b > tiny && c > tiny {
        parabola(a.ln(), b.ln(), c.ln())
    } else {
        parabola(a, b, c)
    }
}

/// Sub-sample offset of the vertex of the parabola through `(-1, a), (0, b), (1, c)`, in
/// [-0.5, 0.5].
pub fn parabola(a: f32, b: f32, c: f32) -> f32 {
    let d = a - 2.0 * b + c;
    if d.abs() > 1e-12 && d < 0.0 {
        (0.5 * (a - c) / d).clamp(-0.5, 0.5)
    } else {
        0.0
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// Value noise: a random lattice (cell `cell` px) interpolated smoothly, at `(x, y)`.
    fn noise(x: f32, y: f32, cell: f32, salt: u32) -> f32 {
        let lattice = |i: i64, j: i64| {
            let mut h = (i as u32).wrapping_mul(374_761_393)
                ^ (j as u32).wrapping_mul(668_265_263)
                ^ salt.wrapping_mul(2_246_822_519);
            h = (h ^ (h >> 13)).wrapping_mul(1_274_126_177);
            ((h ^ (h >> 16)) & 0xffff) as f32 / 65535.0 - 0.5
        };
        let (u, v) = (x / cell, y / cell);
        let (i, j) = (u.floor(), v.floor());
        let smooth = |t: f32| t * t * (3.0 - 2.0 * t);
        let (fx, fy) = (smooth(u - i), smooth(v - j));
        let (i, j) = (i as i64, j as i64);
        let top = lattice(i, j) + fx * (lattice(i + 1, j) - lattice(i, j));
        let bot = lattice(i, j + 1) + fx * (lattice(i + 1, j + 1) - lattice(i, j + 1));
        top + fy * (bot - top)
    }

    /// A scene of value noise at three scales, seen with the camera moved by `(ox, oy)`:
    /// the scene point at `p` appears at `p + (ox, oy)`.
    pub fn texture(w: usize, h: usize, ox: f32, oy: f32) -> Vec<u8> {
        (0..w * h)
            .map(|i| {
                let (x, y) = ((i % w) as f32 - ox, (i / w) as f32 - oy);
                let v = 160.0 * noise(x, y, 23.0, 1)
                    + 90.0 * noise(x, y, 9.0, 2)
                    + 50.0 * noise(x, y, 4.0, 3);
                (128.0 + v).clamp(0.0, 255.0) as u8
            })
            .collect()
    }

    #[test]
    fn a_synthetic_pan_is_recovered_within_half_a_pixel() {
        for (w, h) in [(320usize, 240usize), (1280, 720)] {
            let mut cm = CameraMotion::new();
            let (mut ox, mut oy) = (0.0f32, 0.0f32);
            let f0 = texture(w, h, ox, oy);
            assert!(cm
                .estimate(&LumaView::from_u8(&f0, w, h, w).unwrap())
                .is_none());
            for &(dx, dy) in &[(5.3f32, -2.7f32), (-12.6, 8.2), (31.0, 0.4), (0.0, 0.0)] {
                ox += dx;
                oy += dy;
                let f = texture(w, h, ox, oy);
                let s = cm
                    .estimate(&LumaView::from_u8(&f, w, h, w).unwrap())
                    .expect("a clear peak");
                assert!(
                    (s.dx - dx).abs() < 0.5 && (s.dy - dy).abs() < 0.5,
                    "{w}x{h}: shift ({dx}, {dy}) estimated as {s:?}"
                );
            }
        }
    }

    #[test]
    fn a_flat_or_random_frame_gives_no_motion() {
        let (w, h) = (160, 120);
        let mut cm = CameraMotion::new();
        let flat = vec![90u8; w * h];
        let v = LumaView::from_u8(&flat, w, h, w).unwrap();
        assert!(cm.estimate(&v).is_none());
        assert!(cm.estimate(&v).is_none());
        // two unrelated noise frames: no consistent shift
        let mut rng = crate::tracking::rng::TrackerRng::new(5);
        let a: Vec<u8> = (0..w * h).map(|_| (rng.uniform() * 255.0) as u8).collect();
        let b: Vec<u8> = (0..w * h).map(|_| (rng.uniform() * 255.0) as u8).collect();
        cm.estimate(&LumaView::from_u8(&a, w, h, w).unwrap());
        assert!(cm
            .estimate(&LumaView::from_u8(&b, w, h, w).unwrap())
            .is_none());
        // a size change restarts
        let small = vec![0u8; 64];
        assert!(cm
            .estimate(&LumaView::from_u8(&small, 8, 8, 8).unwrap())
            .is_none());
    }
}
