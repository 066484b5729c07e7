// SPDX-License-Identifier: MIT OR Apache-2.0
//! Re-detection in the tracker core: a target hidden for 30 frames that reappears 200 px away
//! is reported lost while hidden and reacquired (TrackState::Lost, then Tracking at the new
//! place) within 5 frames of its return; a track held by a look-alike that the sparse model
//! accepts and the correlation filter doubts finds its target 600 px away without ever being
//! lost (extension `redetect_unsure`).

use gstsparsetrack::tracking::{LumaView, TrackOutput, TrackState, Tracker, TrackerParams};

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
            states.push(out.state);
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

#[test]
fn a_track_held_by_a_look_alike_finds_its_target_600_px_away_while_still_tracking() {
    const WIDE: usize = 900;
    let (a, b) = ((100.0, 160.0), (700.0, 160.0));
    let (before, after) = (20, 40);
    let (frames, truth) = scenes::look_alike_swap(WIDE, 360, SIDE, a, b, (before, after));
    let view = |i: usize| LumaView::from_u8(&frames[i], WIDE, 360, WIDE).unwrap();
    let run = |params: TrackerParams| {
        let mut t = Tracker::new(params, &view(0), truth[0]).unwrap();
        (1..frames.len())
            .map(|i| t.step(&view(i)))
            .collect::<Vec<_>>()
    };
    // the frame of `outs` (frame i+1 at index i) from which the box is on the target
    let on_target = |outs: &[TrackOutput]| {
        (0..outs.len())
            .find(|&k| {
                outs[k..]
                    .iter()
                    .enumerate()
                    .all(|(j, o)| o.bbox.centre_distance(&truth[k + j + 1]) < 6.0)
            })
            .map(|k| k + 1)
    };
    for seed in [1u64, 2, 3] {
        let params = TrackerParams {
            seed,
            ..TrackerParams::default()
        };
        let n = params.extensions.redetect_unsure;
        assert!(n > 0, "redetect-unsure is off in the default preset");
        // the scene is the case: without the search the track stays on the look-alike,
        // tracking, to the end
        let mut off = params.clone();
        off.extensions.redetect_unsure = 0;
        let outs = run(off);
        let last = outs.last().unwrap();
        assert!(
            last.bbox.centre_distance(&truth[frames.len() - 1]) > 500.0
                && outs[before..]
                    .iter()
                    .all(|o| o.state == TrackState::Tracking),
            "seed {seed}: without redetect-unsure the look-alike does not hold the track"
        );
        assert!(
            outs.iter().all(|o| !o.relocated),
            "seed {seed}: relocated while off"
        );
        let outs = run(params);
        let found =
            on_target(&outs).unwrap_or_else(|| panic!("seed {seed}: the target was never found"));
        // n unsure frames, then the search alternates the last position and the tiles
        // nearest first: a few frames more
        assert!(
            found <= before + n as usize + 12,
            "seed {seed}: on the target from frame {found}, the swap was at frame {before}"
        );
        assert!(
            outs.iter().all(|o| o.state == TrackState::Tracking),
            "seed {seed}: reported lost: {:?}",
            outs.iter().map(|o| o.state).collect::<Vec<_>>()
        );
        // the jump is reported once, on the frame that made it: a frame whose box moved from
        // the look-alike onto the target
        let jumps: Vec<u64> = outs
            .iter()
            .filter(|o| o.relocated)
            .map(|o| o.frame)
            .collect();
        assert_eq!(jumps.len(), 1, "seed {seed}: relocated on frames {jumps:?}");
        let k = jumps[0] as usize - 1; // index into `truth`
        assert!(
            k > before && k <= found && outs[k - 1].bbox.centre_distance(&truth[k]) < 6.0,
            "seed {seed}: relocated on frame {} but on the target from {found}",
            jumps[0]
        );
    }
}
