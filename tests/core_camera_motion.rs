// SPDX-License-Identifier: MIT OR Apache-2.0
//! Camera-motion compensation in the tracker core: a target standing still in a world that the
//! camera shakes by 40 px a frame (the image of the target jumps 40 px every frame, back and
//! forth, so no velocity model can predict it). The plain random walk of the paper loses it;
//! the default preset, which moves its particles with the measured global shift, keeps it.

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
        states.push(out.track_state);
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
