// SPDX-License-Identifier: MIT OR Apache-2.0
//! A static look-alike on the target's path: an exact copy of the target stands still while
//! the target drives over it and on (a parked car of the same make that a car passes, a
//! pedestrian waiting where another walks by). Appearance alone cannot tell them apart, and
//! while they cross the track could go either way: what keeps it on the moving one is the
//! motion: the previous box moves with the target, so the candidates around it find the
//! target, not the copy it left behind. Both presets must follow the moving one past the copy
//! on every seed, the paper's random walk without a velocity too. (A target passing *behind*
//! its copy is not tested: hidden behind an identical picture, no tracker can know which of
//! the two comes out is which.)

use gstsparsetrack::tracking::{BBox, LumaView, Preset, Tracker, TrackerParams};

mod common;
use common::scenes;

const W: usize = 480;
const H: usize = 320;
const SIDE: f32 = 32.0;

/// `frames` images of the target moving right by `speed` px a frame along y = 100 and over
/// its copy, which stands at (240, 100) behind it; with the truth of the moving one.
fn drive_over(frames: usize, speed: f32) -> (Vec<Vec<u8>>, Vec<BBox>, BBox) {
    let copy = BBox::new(240.0, 100.0, SIDE, SIDE);
    let (mut out, mut truth) = (Vec::new(), Vec::new());
    for k in 0..frames {
        let at = (60.0 + speed * k as f32, 100.0);
        let mut f = scenes::render(W, H, (0.0, 0.0), Some((copy.x, copy.y)), SIDE);
        // the moving target in front of the copy
        for v in 0..SIDE as usize {
            for u in 0..SIDE as usize {
                let (x, y) = (at.0 as usize + u, at.1 as usize + v);
                if x < W {
                    f[y * W + x] = scenes::target(u as f32, v as f32, SIDE).clamp(0.0, 255.0) as u8;
                }
            }
        }
        out.push(f);
        truth.push(BBox::new(at.0, at.1, SIDE, SIDE));
    }
    (out, truth, copy)
}

/// The centre error to the moving target per frame, for one run.
fn run(preset: Preset, seed: u64, frames: &[Vec<u8>], truth: &[BBox]) -> Vec<(f32, BBox)> {
    let params = TrackerParams {
        seed,
        ..TrackerParams::preset(preset)
    };
    let view = |i: usize| LumaView::from_u8(&frames[i], W, H, W).unwrap();
    let mut t = Tracker::new(params, &view(0), truth[0]).unwrap();
    (1..frames.len())
        .map(|i| {
            let b = t.step(&view(i)).bbox;
            (b.centre_distance(&truth[i]), b)
        })
        .collect()
}

#[test]
fn a_static_copy_on_the_path_does_not_take_the_track() {
    // 2.5 px a frame: the target covers the copy at frame 72; the last frame is 100 px on.
    // (measured: the paper preset ends 0.1-0.5 px from the moving target on seeds 1-3)
    let (frames, truth, copy) = drive_over(113, 2.5);
    for preset in [Preset::Uav, Preset::Paper] {
        for seed in [1u64, 2, 3] {
            let errors = run(preset, seed, &frames, &truth);
            for (i, (e, b)) in errors.iter().enumerate() {
                assert!(
                    *e < SIDE / 4.0,
                    "{preset:?} seed {seed}, frame {}: centre {e:.1} px off the target, \
                     {:.1} px from the copy",
                    i + 1,
                    b.centre_distance(&copy)
                );
            }
        }
    }
}
