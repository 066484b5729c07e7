// SPDX-License-Identifier: MIT OR Apache-2.0
//! Re-detection in the tracker core: a target hidden for 30 frames that reappears 200 px away
//! is reported lost while hidden and reacquired (TrackState::Lost, then Tracking at the new
//! place) within 5 frames of its return.

use gstsparsetrack::tracking::{LumaView, TrackState, Tracker, TrackerParams};

mod common;
use common::scenes;

pub const W: usize = 640;
pub const H: usize = 480;
pub const SIDE: f32 = 40.0;

#[test]
fn a_target_hidden_for_30_frames_is_reacquired_200_px_away_within_5_frames() {
    let (a, b) = ((120.0, 220.0), (320.0, 220.0));
    let (before, hidden, after) = (20, 30, 20);
    let (frames, truth) = scenes::hide_and_reappear(W, H, SIDE, a, b, (before, hidden, after));
    for seed in [1u64, 2, 3] {
        let params = TrackerParams {
            seed,
            ..TrackerParams::default()
        };
        let view = |i: usize| LumaView::from_u8(&frames[i], W, H, W).unwrap();
        let mut t = Tracker::new(params, &view(0), truth[0].unwrap()).unwrap();
        let mut states = vec![TrackState::Tracking];
        let mut boxes = vec![truth[0].unwrap()];
        for i in 1..frames.len() {
            let out = t.step(&view(i));
            states.push(out.track_state);
            boxes.push(out.bbox);
        }
        let back = before + hidden;
        assert!(
            states[before..back].contains(&TrackState::Lost),
            "seed {seed}: never lost while hidden: {states:?}"
        );
        assert_eq!(
            states[back - 1],
            TrackState::Lost,
            "seed {seed}: still lost when it comes back"
        );
        let found = (back..frames.len())
            .find(|&i| states[i] == TrackState::Tracking)
            .unwrap_or_else(|| panic!("seed {seed}: never reacquired: {states:?}"));
        assert!(
            found < back + 5,
            "seed {seed}: reacquired {} frames after its return",
            found - back
        );
        for i in found..frames.len() {
            let e = boxes[i].centre_distance(&truth[i].unwrap());
            assert!(
                states[i] == TrackState::Tracking && e < 6.0,
                "seed {seed}, frame {i}: {:?} with centre error {e}",
                states[i]
            );
        }
    }
}
