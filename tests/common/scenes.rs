// SPDX-License-Identifier: MIT OR Apache-2.0
//! Synthetic grey scenes with known truth for the extension tests: a textured target over a
//! textured world, seen by a camera that may pan, with the target hidden for a while.
#![allow(dead_code)]

use gstsparsetrack::tracking::BBox;

/// Smooth value noise in [-0.5, 0.5] on a lattice of `cell` pixels (a continuous function of
/// the position, so a pan by a fraction of a pixel is well defined).
pub fn noise(x: f32, y: f32, cell: f32, salt: u32) -> f32 {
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

/// The world's background grey at world point `(x, y)`: noise at two scales, mid contrast.
pub fn background(x: f32, y: f32) -> f32 {
    110.0 + 70.0 * noise(x, y, 21.0, 11) + 35.0 * noise(x, y, 7.0, 12)
}

/// The target's grey at `(u, v)` relative to its top-left corner (`side` pixels square): a
/// bright ring with a dark cross, unlike anything in the background.
pub fn target(u: f32, v: f32, side: f32) -> f32 {
    let (cu, cv) = (u - side / 2.0, v - side / 2.0);
    let r = (cu * cu + cv * cv).sqrt() / (side / 2.0);
    if cu.abs() < side * 0.08 || cv.abs() < side * 0.08 {
        15.0
    } else if (0.55..0.85).contains(&r) {
        245.0
    } else {
        170.0 + 60.0 * noise(u, v, 4.0, 99)
    }
}

/// One frame: the world seen with the camera at `(cam_x, cam_y)` (a world point `p` is at
/// image `p − cam`), the target's top-left at image `at` when it is visible.
pub fn render(w: usize, h: usize, cam: (f32, f32), at: Option<(f32, f32)>, side: f32) -> Vec<u8> {
    let mut d = vec![0u8; w * h];
    for y in 0..h {
        for x in 0..w {
            let (fx, fy) = (x as f32, y as f32);
            let mut v = background(fx + cam.0, fy + cam.1);
            if let Some((tx, ty)) = at {
                let (u, vv) = (fx - tx, fy - ty);
                if (0.0..side).contains(&u) && (0.0..side).contains(&vv) {
                    v = target(u, vv, side);
                }
            }
            d[y * w + x] = v.clamp(0.0, 255.0) as u8;
        }
    }
    d
}

/// A camera panning by `pan` pixels a frame over a world where the target stands still
/// (world top-left `(200, 150)`): `frames` images and the target's true boxes.
pub fn panning(
    frames: usize,
    w: usize,
    h: usize,
    side: f32,
    pan: (f32, f32),
) -> (Vec<Vec<u8>>, Vec<BBox>) {
    let world = (200.0f32, 150.0f32);
    let mut out = Vec::new();
    let mut truth = Vec::new();
    for k in 0..frames {
        let cam = (pan.0 * k as f32, pan.1 * k as f32);
        let at = (world.0 - cam.0, world.1 - cam.1);
        out.push(render(w, h, cam, Some(at), side));
        truth.push(BBox::new(at.0, at.1, side, side));
    }
    (out, truth)
}

/// A still camera; the target sits at `a` for `before` frames, is hidden for `hidden` frames,
/// then stands at `b` for `after` frames. Returns the frames and the target's box per frame
/// (`None` while hidden).
pub fn hide_and_reappear(
    w: usize,
    h: usize,
    side: f32,
    a: (f32, f32),
    b: (f32, f32),
    (before, hidden, after): (usize, usize, usize),
) -> (Vec<Vec<u8>>, Vec<Option<BBox>>) {
    let mut out = Vec::new();
    let mut truth = Vec::new();
    for k in 0..before + hidden + after {
        let at = if k < before {
            Some(a)
        } else if k < before + hidden {
            None
        } else {
            Some(b)
        };
        out.push(render(w, h, (0.0, 0.0), at, side));
        truth.push(at.map(|p| BBox::new(p.0, p.1, side, side)));
    }
    (out, truth)
}

/// The target's look box-blurred with radius `r`, row-major `side x side`: the same grey
/// layout without its edges (a look-alike the sparse grey model accepts and the gradient
/// filter doubts).
pub fn blurred_target(side: usize, r: i32) -> Vec<u8> {
    let s = side as f32;
    let mut out = Vec::with_capacity(side * side);
    for v in 0..side {
        for u in 0..side {
            let mut sum = 0.0;
            for dy in -r..=r {
                for dx in -r..=r {
                    let uu = (u as f32 + dx as f32).clamp(0.0, s - 1.0);
                    let vv = (v as f32 + dy as f32).clamp(0.0, s - 1.0);
                    sum += target(uu, vv, s);
                }
            }
            out.push((sum / ((2 * r + 1) * (2 * r + 1)) as f32).clamp(0.0, 255.0) as u8);
        }
    }
    out
}

/// A still camera; the target stands at `a` for `before` frames, then at `b` for `after`
/// frames, while a look-alike (the target blurred, radius 7) takes its place at `a`. `a` must
/// be whole pixels with the look-alike inside the frame. Returns the frames and the target's
/// boxes.
pub fn look_alike_swap(
    w: usize,
    h: usize,
    side: f32,
    a: (f32, f32),
    b: (f32, f32),
    (before, after): (usize, usize),
) -> (Vec<Vec<u8>>, Vec<BBox>) {
    let n = side as usize;
    let decoy = blurred_target(n, 7);
    let (ax, ay) = (a.0 as usize, a.1 as usize);
    assert!(ax as f32 == a.0 && ay as f32 == a.1 && ax + n <= w && ay + n <= h);
    let mut out = Vec::new();
    let mut truth = Vec::new();
    for k in 0..before + after {
        let at = if k < before { a } else { b };
        let mut f = render(w, h, (0.0, 0.0), Some(at), side);
        if k >= before {
            for (row, src) in decoy.chunks_exact(n).enumerate() {
                let start = (ay + row) * w + ax;
                f[start..start + n].copy_from_slice(src);
            }
        }
        out.push(f);
        truth.push(BBox::new(at.0, at.1, side, side));
    }
    (out, truth)
}
