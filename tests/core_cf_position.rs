// SPDX-License-Identifier: MIT OR Apache-2.0
//! Extension `cf_position` in the tracker core: a target gliding at a fraction of a pixel
//! a frame over a textured world. Where the correlation filter is sure, its sub-cell peak
//! locates the centre; the best of the particles, half of them jittered by a cell around
//! that peak, is further off. (The default preset goes halfway, and not on frames where a pixel
//! of the result is occluded: the peak may then be the occluder's. The coding here has no
//! occlusion mask, Model C, so that every sure frame moves; the mask's gate has its unit test.)

use gstsparsetrack::tracking::{BBox, LumaView, Model, TrackState, Tracker, TrackerParams};

mod common;
use common::scenes;

const W: usize = 320;
const H: usize = 240;
const SIDE: f32 = 40.0;

/// The target's top-left moves by (1.3, 0.7) px a frame from (80, 70); the camera stands.
fn gliding() -> (Vec<Vec<u8>>, Vec<BBox>) {
    let mut frames = Vec::new();
    let mut truth = Vec::new();
    for k in 0..40 {
        let at = (80.0 + 1.3 * k as f32, 70.0 + 0.7 * k as f32);
        frames.push(scenes::render(W, H, (0.0, 0.0), Some(at), SIDE));
        truth.push(BBox::new(at.0, at.1, SIDE, SIDE));
    }
    (frames, truth)
}

/// The mean centre error over the frames after the first, asserting the track is never lost.
fn mean_error(params: TrackerParams, frames: &[Vec<u8>], truth: &[BBox]) -> f32 {
    let view = |i: usize| LumaView::from_u8(&frames[i], W, H, W).unwrap();
    let mut t = Tracker::new(params, &view(0), truth[0]).unwrap();
    let mut sum = 0.0;
    for (i, truth) in truth.iter().enumerate().skip(1) {
        let out = t.step(&view(i));
        assert_eq!(out.state, TrackState::Tracking, "frame {i}");
        sum += out.bbox.centre_distance(truth);
    }
    sum / (truth.len() - 1) as f32
}

#[test]
fn the_filters_peak_locates_the_centre_closer_than_the_best_particle() {
    let (frames, truth) = gliding();
    for seed in [1u64, 2, 3] {
        let params = TrackerParams {
            seed,
            model: Model::Temporal,
            ..TrackerParams::default()
        };
        let at = |w: f32| {
            let mut p = params.clone();
            p.extensions.cf_position = w;
            mean_error(p, &frames, &truth)
        };
        let (none, half, all) = (at(0.0), at(0.5), at(1.0));
        assert!(
            all < 0.3 && all < 0.5 * none && half < 0.8 * none,
            "seed {seed}: mean centre error {none:.2} px from the particles, {half:.2} px halfway \
             to the filter's peak, {all:.2} px at the peak"
        );
    }
}
