// SPDX-License-Identifier: MIT OR Apache-2.0
//! Camera-motion compensation in the tracker core: a target standing still in a world that the
//! camera shakes by 40 px a frame (the image of the target jumps 40 px every frame, back and
//! forth, so no velocity model can predict it). The plain random walk of the paper loses it;
//! the default preset, which moves its particles with the measured global shift, keeps it.
//! And the opposite case: a camera that follows its target while the scene streams past, where
//! the default preset learns to predict in the picture and stops moving the search.

use gstsparsetrack::tracking::{BBox, LumaView, Preset, TrackState, Tracker, TrackerParams};

mod common;
use common::scenes;

const W: usize = 480;
const H: usize = 360;
const SIDE: f32 = 40.0;

/// Camera positions: a zig-zag of (40, 16) px a frame.
fn shaking() -> (Vec<Vec<u8>>, Vec<BBox>) {
    let world = (220.0f32, 160.0f32);
    let mut frames = Vec::new();
    let mut truth = Vec::new();
    for k in 0..30 {
        let s = (k % 2) as f32;
        let cam = (40.0 * s, 16.0 * s);
        let at = (world.0 - cam.0, world.1 - cam.1);
        frames.push(scenes::render(W, H, cam, Some(at), SIDE));
        truth.push(BBox::new(at.0, at.1, SIDE, SIDE));
    }
    (frames, truth)
}

/// Centre errors per frame and the track states.
fn run(params: TrackerParams, frames: &[Vec<u8>], truth: &[BBox]) -> (Vec<f32>, Vec<TrackState>) {
    let view = |i: usize| LumaView::from_u8(&frames[i], W, H, W).unwrap();
    let mut t = Tracker::new(params, &view(0), truth[0]).unwrap();
    let mut errors = vec![0.0];
    let mut states = vec![TrackState::Tracking];
    for (i, truth) in truth.iter().enumerate().skip(1) {
        let out = t.step(&view(i));
        errors.push(out.bbox.centre_distance(truth));
        states.push(out.state);
    }
    (errors, states)
}

#[test]
fn a_target_on_a_40_px_per_frame_shake_is_kept_with_camera_motion_and_lost_without() {
    let (frames, truth) = shaking();
    let seed = |p: TrackerParams| TrackerParams { seed: 7, ..p };

    let (errors, states) = run(seed(TrackerParams::default()), &frames, &truth);
    let worst = errors.iter().fold(0.0f32, |a, &b| a.max(b));
    assert!(worst < 6.0, "default preset: centre errors {errors:?}");
    assert!(
        states.iter().all(|s| *s == TrackState::Tracking),
        "{states:?}"
    );

    let (errors, _) = run(seed(TrackerParams::preset(Preset::Paper)), &frames, &truth);
    let late = errors[10..].iter().sum::<f32>() / (errors.len() - 10) as f32;
    assert!(
        late > 15.0,
        "the paper's random walk was expected to lose the target: {errors:?}"
    );
}

/// The followed target's side: small against the frame, as in UAV video.
const FOLLOWED: f32 = 24.0;

/// The scene's motion on every other frame, px.
const FLICKER: f32 = 16.0;

/// A frame of a world with fine texture (3 and 9 px noise) seen with the camera at `cam`, the
/// target's top-left at image `at`. The fine texture matters: the whitened phase correlation
/// weighs every frequency alike, and over the shared scenes' smooth world the target's sharp
/// ring would hold its peak at no motion.
fn render_fine(cam: (f32, f32), at: (f32, f32)) -> Vec<u8> {
    let mut d = vec![0u8; W * H];
    for y in 0..H {
        for x in 0..W {
            let (fx, fy) = (x as f32, y as f32);
            let (u, v) = (fx - at.0, fy - at.1);
            let g = if (0.0..FOLLOWED).contains(&u) && (0.0..FOLLOWED).contains(&v) {
                scenes::target(u, v, FOLLOWED)
            } else {
                let (wx, wy) = (fx + cam.0, fy + cam.1);
                110.0
                    + 80.0 * scenes::noise(wx, wy, 3.0, 21)
                    + 40.0 * scenes::noise(wx, wy, 9.0, 22)
            };
            d[y * W + x] = g.clamp(0.0, 255.0) as u8;
        }
    }
    d
}

/// A camera that follows its target: the target stays at the same place in the picture while
/// the scene streams by 0 and `FLICKER` px on alternate frames (a speed that flickers the way
/// an estimate dominated by water and wake does). Compensating the scene's motion moves the
/// search away by half of it every frame, alternately up and down, once the velocity has
/// settled on the mean.
fn following() -> (Vec<Vec<u8>>, Vec<BBox>) {
    let at = (220.0f32, 160.0f32);
    let mut frames = Vec::new();
    let mut truth = Vec::new();
    let mut cam = (0.0f32, 0.0f32);
    for k in 0..40usize {
        cam.1 += if k.is_multiple_of(2) { 0.0 } else { FLICKER };
        frames.push(render_fine(cam, at));
        truth.push(BBox::new(at.0, at.1, FOLLOWED, FOLLOWED));
    }
    (frames, truth)
}

/// Per frame: the centre error and the camera shift the search was moved by.
fn run_shifts(params: TrackerParams, frames: &[Vec<u8>], truth: &[BBox]) -> Vec<(f32, (f32, f32))> {
    let view = |i: usize| LumaView::from_u8(&frames[i], W, H, W).unwrap();
    let mut t = Tracker::new(params, &view(0), truth[0]).unwrap();
    truth
        .iter()
        .enumerate()
        .skip(1)
        .map(|(i, truth)| {
            let out = t.step(&view(i));
            (out.bbox.centre_distance(truth), out.camera_shift)
        })
        .collect()
}

#[test]
fn a_target_that_the_camera_follows_is_predicted_in_the_picture_not_the_scene() {
    let (frames, truth) = following();
    for seed in 1..=3 {
        let params = TrackerParams {
            seed,
            ..TrackerParams::default()
        };
        assert!(params.extensions.camera_follow);
        let with = run_shifts(params.clone(), &frames, &truth);
        let mut scene_only = params;
        scene_only.extensions.camera_follow = false;
        let without = run_shifts(scene_only, &frames, &truth);
        for (name, run) in [("follow", &with), ("scene only", &without)] {
            let worst = run.iter().fold(0.0f32, |a, r| a.max(r.0));
            assert!(worst < 6.0, "seed {seed}, {name}: {run:?}");
        }
        // the scene's flicker moves the search on every other frame without the picture's
        // predictor, and never once the picture's leads
        let moved = |r: &(f32, (f32, f32))| r.1 .0.hypot(r.1 .1) > 1.0;
        assert!(
            without[10..].iter().filter(|r| moved(r)).count() >= 10,
            "{without:?}"
        );
        assert!(
            with[10..].iter().all(|r| !moved(r)),
            "seed {seed}: {with:?}"
        );
    }
}
