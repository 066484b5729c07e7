// SPDX-License-Identifier: MIT OR Apache-2.0
//! The multi-target manager on synthetic scenes with known truth: ids kept through a run with
//! sparse detections, a detection restoring a lost track's id, probation, the lost timeout,
//! duplicate suppression, bad detections, and the two identities (one target without detections
//! is a plain `Tracker`; the thread count changes nothing), and a track that its tracker's
//! re-detection moves while tracking reported `Relocated`.

use gstsparsetrack::tracking::targets::{
    Detection, EventKind, FrameTimes, TargetState, Targets, TargetsConfig, TargetsError,
    TargetsReport, TerminateReason, TrackSource,
};
use gstsparsetrack::tracking::{BBox, LumaView, TrackState, Tracker, TrackerParams};

mod common;
use common::scenes;

const W: usize = 320;
const H: usize = 240;
const SIDE: f32 = 24.0;
const FRAME_NS: u64 = 33_333_333;

/// An object: where its top-left corner is on frame `k` (None = not visible) and its texture.
struct Object {
    at: fn(usize) -> Option<(f32, f32)>,
    /// Grey level at `(u, v)` inside the object on frame `k`.
    texture: fn(usize, f32, f32) -> f32,
}

/// A low-contrast textured background with three kinds of textured objects drawn over it.
fn render(objects: &[Object], k: usize) -> Vec<u8> {
    let mut d = vec![0u8; W * H];
    for y in 0..H {
        for x in 0..W {
            let (fx, fy) = (x as f32, y as f32);
            let mut v = 70.0
                + 15.0 * ((fx * 0.21).sin() * (fy * 0.17).cos())
                + ((x * 7 + y * 13) % 11) as f32;
            for o in objects {
                if let Some((ox, oy)) = (o.at)(k) {
                    let (u, w) = (fx - ox, fy - oy);
                    if (0.0..SIDE).contains(&u) && (0.0..SIDE).contains(&w) {
                        v = (o.texture)(k, u, w);
                    }
                }
            }
            d[y * W + x] = v.clamp(0.0, 255.0) as u8;
        }
    }
    d
}

fn truth(o: &Object, k: usize) -> Option<BBox> {
    (o.at)(k).map(|(x, y)| BBox::new(x, y, SIDE, SIDE))
}

/// A restarted tracker reports its box through the affine state, which rounds the box it was
/// given by an ulp or so; 1e-3 px is far below anything a tracker step could move.
fn assert_close(a: BBox, b: BBox) {
    let d = [a.x - b.x, a.y - b.y, a.w - b.w, a.h - b.h];
    assert!(d.iter().all(|d| d.abs() < 1e-3), "{a:?} != {b:?}");
}

fn checker(u: f32, v: f32) -> f32 {
    if ((u as usize / 4) + (v as usize / 4)).is_multiple_of(2) {
        240.0
    } else {
        120.0
    }
}

fn cross(u: f32, v: f32) -> f32 {
    if (u - SIDE / 2.0).abs() < 4.0 || (v - SIDE / 2.0).abs() < 4.0 {
        230.0
    } else {
        150.0
    }
}

fn rings(u: f32, v: f32) -> f32 {
    let r = ((u - SIDE / 2.0).powi(2) + (v - SIDE / 2.0).powi(2)).sqrt();
    if (r as usize / 3).is_multiple_of(2) {
        250.0
    } else {
        130.0
    }
}

fn params(seed: u64) -> TrackerParams {
    TrackerParams {
        particles: 150,
        template_size: 16,
        seed,
        ..TrackerParams::default()
    }
}

fn config(max_targets: usize) -> TargetsConfig {
    TargetsConfig {
        max_targets,
        ..TargetsConfig::default()
    }
}

fn times(k: usize) -> FrameTimes {
    let t = k as u64 * FRAME_NS;
    FrameTimes {
        stream_time: Some(t),
        running_time: Some(t),
    }
}

fn view(d: &[u8]) -> LumaView<'_> {
    LumaView::from_u8(d, W, H, W).unwrap()
}

/// Detections of every visible object from the truth, on frames `k % every == 0`;
/// confidences fall with the object's index so ids follow the order of `objects`.
fn detect(objects: &[Object], k: usize, every: usize) -> Vec<Detection> {
    if !k.is_multiple_of(every) {
        return Vec::new();
    }
    objects
        .iter()
        .enumerate()
        .filter_map(|(i, o)| truth(o, k).map(|b| Detection::new(b, 0.9 - 0.1 * i as f32)))
        .collect()
}

fn run(
    targets: &mut Targets,
    objects: &[Object],
    frames: usize,
    every: usize,
) -> Vec<TargetsReport> {
    (0..frames)
        .map(|k| {
            let f = render(objects, k);
            targets.update(&view(&f), &detect(objects, k, every), times(k))
        })
        .collect()
}

/// What the third object looks like after it was hidden (turned over, lit differently):
/// horizontal stripes, unlike the rings in grey and in their gradients (one orientation
/// against all of them), so that only a detection can give it back its id.
/// (The rings in negative were not enough: the filter's contrast-insensitive channels still
/// know them, and a lost track found its own object again on its own, at the right place.)
fn changed_look(_u: f32, v: f32) -> f32 {
    if (v as usize / 3).is_multiple_of(2) {
        250.0
    } else {
        130.0
    }
}

/// Three objects far apart; the third is hidden on frames 28..44 while it keeps moving, and
/// looks different when it comes back.
fn three_objects() -> [Object; 3] {
    [
        Object {
            at: |k| Some((20.0 + 2.0 * k as f32, 20.0)),
            texture: |_, u, v| checker(u, v),
        },
        Object {
            at: |k| {
                Some((
                    270.0 - 1.5 * k as f32,
                    100.0 + 10.0 * (k as f32 * 0.1).sin(),
                ))
            },
            texture: |_, u, v| cross(u, v),
        },
        Object {
            at: |k| {
                (!(28..44).contains(&k)).then_some((40.0 + 1.0 * k as f32, 180.0 - 0.5 * k as f32))
            },
            texture: |k, u, v| {
                if k < 44 {
                    rings(u, v)
                } else {
                    changed_look(u, v)
                }
            },
        },
    ]
}

#[test]
fn three_objects_keep_their_ids_with_a_detection_every_tenth_frame() {
    let objects = three_objects();
    let mut targets = Targets::new(params(1), config(8)).unwrap();
    let reports = run(&mut targets, &objects, 80, 10);

    // ids 1, 2, 3 are the three objects, in order of detection confidence; no other id ever
    let mut lost_frame = None;
    let mut restored_frame = None;
    for (k, r) in reports.iter().enumerate() {
        for t in &r.tracks {
            assert!((1..=3).contains(&t.id), "frame {k}: unexpected id {}", t.id);
            if t.state != TargetState::Tracking {
                continue;
            }
            let obj = &objects[(t.id - 1) as usize];
            match truth(obj, k) {
                Some(truth) => {
                    let err = t.bbox.centre_distance(&truth);
                    assert!(
                        err < 8.0,
                        "frame {k}: id {} is {err} px from its object",
                        t.id
                    );
                }
                // the tracker needs lost_frames (5) low frames to call a vanished object lost
                None => assert!(k < 28 + 5, "frame {k}: id {} tracked while hidden", t.id),
            }
        }
        for e in &r.events {
            assert!(
                !matches!(e.kind, EventKind::Terminated { .. }),
                "frame {k}: {e:?}"
            );
            match e.kind {
                EventKind::Lost if e.id == 3 => lost_frame = lost_frame.or(Some(k)),
                EventKind::Reacquired { by_detection } if e.id == 3 => {
                    assert!(
                        by_detection,
                        "frame {k}: only a detection knows its new look"
                    );
                    restored_frame = restored_frame.or(Some(k))
                }
                EventKind::Lost => panic!("frame {k}: visible object {} lost", e.id),
                _ => {}
            }
        }
    }
    let lost = lost_frame.expect("the hidden object is reported lost");
    assert!((28..44).contains(&lost), "lost at {lost}");
    // the first detection after it is back, frame 50
    assert_eq!(
        restored_frame,
        Some(50),
        "the hidden object gets its id back"
    );
    // confirmed on frame 5 (probation), every object is tracked on every frame it is visible,
    // but for the third between its return and the detection
    for (i, obj) in objects.iter().enumerate() {
        let id = i as u64 + 1;
        for (k, r) in reports.iter().enumerate().skip(5) {
            let tracked = r
                .tracks
                .iter()
                .any(|t| t.id == id && t.state == TargetState::Tracking);
            let excused = id == 3 && (44..50).contains(&k);
            if truth(obj, k).is_some() && !excused {
                assert!(tracked, "frame {k}: object {id} not tracked");
            }
        }
    }
}

#[test]
fn a_detection_restores_a_lost_track_that_moved_away() {
    // hidden on 5..20, then back 30 px to the right of where it vanished, looking different
    let objects = [Object {
        at: |k| match k {
            0..5 => Some((100.0, 100.0)),
            5..20 => None,
            _ => Some((130.0, 100.0)),
        },
        texture: |k, u, v| if k < 5 { checker(u, v) } else { cross(u, v) },
    }];
    let mut targets = Targets::new(params(2), config(4)).unwrap();
    let id = targets
        .add_target(BBox::new(100.0, 100.0, SIDE, SIDE))
        .unwrap();
    let mut events = Vec::new();
    for k in 0..26 {
        let f = render(&objects, k);
        // a detector that only fires at frame 25
        let dets = if k == 25 {
            detect(&objects, k, 1)
        } else {
            Vec::new()
        };
        let r = targets.update(&view(&f), &dets, times(k));
        events.extend(r.events.iter().map(|e| (k, e.kind.clone())));
        assert_eq!(r.tracks.len(), 1, "frame {k}: {:?}", r.tracks);
        let t = &r.tracks[0];
        assert_eq!(t.id, id);
        if (10..25).contains(&k) {
            assert_eq!(t.state, TargetState::Lost, "frame {k}");
        }
        if k == 25 {
            assert_eq!(t.state, TargetState::Tracking);
            assert!(t.corrected && t.matched == Some(0));
            assert_eq!(t.bbox, BBox::new(130.0, 100.0, SIDE, SIDE));
        }
    }
    let lost_at = events
        .iter()
        .find(|(_, e)| *e == EventKind::Lost)
        .map(|(k, _)| *k);
    assert_eq!(
        events.first(),
        Some(&(
            0,
            EventKind::Acquired {
                source: TrackSource::Added
            }
        ))
    );
    assert!(matches!(lost_at, Some(5..10)), "{events:?}");
    assert_eq!(
        events.last(),
        Some(&(25, EventKind::Reacquired { by_detection: true }))
    );
    assert_eq!(events.len(), 3, "{events:?}");
}

#[test]
fn one_target_without_detections_is_a_plain_tracker() {
    let objects = three_objects();
    let init = truth(&objects[0], 0).unwrap();
    let frames: Vec<Vec<u8>> = (0..30).map(|k| render(&objects, k)).collect();
    for max_targets in [1, 4] {
        let p = params(7);
        let mut plain = Tracker::new(p.clone(), &view(&frames[0]), init).unwrap();
        let mut targets = Targets::new(p, config(max_targets)).unwrap();
        assert_eq!(targets.add_target(init), Ok(1));
        let first = targets.update(&view(&frames[0]), &[], times(0));
        assert_eq!(first.tracks[0].bbox, plain.initial_output().bbox);
        for (k, f) in frames.iter().enumerate().skip(1) {
            let a = plain.step(&view(f));
            let r = targets.update(&view(f), &[], times(k));
            let b = r.tracks[0].output.expect("stepped");
            assert_eq!(
                (a.bbox, a.pose, a.confidence, a.occlusion, a.state),
                (b.bbox, b.pose, b.confidence, b.occlusion, b.state),
                "frame {k}"
            );
            assert_eq!(r.tracks[0].bbox, a.bbox);
        }
    }
}

#[test]
fn same_boxes_for_one_and_two_threads() {
    let objects = three_objects();
    let summary = |threads: usize| {
        let cfg = TargetsConfig {
            threads,
            ..config(8)
        };
        let mut targets = Targets::new(params(5), cfg).unwrap();
        run(&mut targets, &objects, 30, 10)
            .into_iter()
            .map(|r| {
                let tracks: Vec<_> = r
                    .tracks
                    .iter()
                    .map(|t| (t.id, t.state, t.bbox, t.confidence))
                    .collect();
                (tracks, r.events)
            })
            .collect::<Vec<_>>()
    };
    let one = summary(1);
    assert_eq!(one, summary(2));
    assert!(one.last().unwrap().0.len() == 3);
}

#[test]
fn probation_confirms_held_tracks_and_drops_empty_ones() {
    // one real object; a second "detection" on the flat corner where there is nothing
    let objects = [Object {
        at: |_| Some((60.0, 60.0)),
        texture: |_, u, v| rings(u, v),
    }];
    let flat = |k: usize| {
        let mut f = render(&objects, k);
        for y in 180..240 {
            for x in 240..320 {
                f[y * W + x] = 90;
            }
        }
        f
    };
    let dets = [
        Detection::new(BBox::new(60.0, 60.0, SIDE, SIDE), 0.9),
        Detection::new(BBox::new(270.0, 200.0, SIDE, SIDE), 0.8),
    ];
    let cfg = TargetsConfig {
        probation_frames: 5,
        ..config(4)
    };
    let mut targets = Targets::new(params(3), cfg).unwrap();
    let mut acquired = Vec::new();
    for k in 0..12 {
        let f = flat(k);
        let d: &[Detection] = if k == 0 { &dets } else { &[] };
        let r = targets.update(&view(&f), d, times(k));
        if k == 0 {
            assert_eq!(r.tracks.len(), 2);
            assert!(r.tracks.iter().all(|t| t.state == TargetState::Tentative));
            assert!(r.events.is_empty());
        }
        for e in &r.events {
            acquired.push((k, e.clone()));
        }
    }
    // the object is confirmed after 5 held frames; the empty box never is, and leaves no event
    assert_eq!(acquired.len(), 1, "{acquired:?}");
    assert_eq!(acquired[0].0, 5);
    assert_eq!(acquired[0].1.id, 1);
    assert_eq!(
        acquired[0].1.kind,
        EventKind::Acquired {
            source: TrackSource::Detection
        }
    );
    let left: Vec<u64> = targets.tracks().iter().map(|t| t.id).collect();
    assert_eq!(left, [1]);

    // probation 0: confirmed at once; and a second detection confirms a tentative track at once
    for (probation, confirm_at) in [(0u32, 0usize), (50, 3)] {
        let cfg = TargetsConfig {
            probation_frames: probation,
            ..config(4)
        };
        let mut targets = Targets::new(params(3), cfg).unwrap();
        for k in 0..4 {
            let f = flat(k);
            let d: &[Detection] = if k == 0 || k == 3 { &dets[..1] } else { &[] };
            let r = targets.update(&view(&f), d, times(k));
            let confirmed = r
                .events
                .iter()
                .any(|e| matches!(e.kind, EventKind::Acquired { .. }));
            assert_eq!(
                confirmed,
                k == confirm_at,
                "probation {probation}, frame {k}"
            );
        }
    }
}

/// Frames of one object that vanishes from frame `gone` on (the background stays).
fn vanishing(gone: usize) -> impl Fn(usize) -> Vec<u8> {
    move |k| {
        let objects = [Object {
            at: |_| Some((100.0, 100.0)),
            texture: |_, u, v| checker(u, v),
        }];
        if k < gone {
            render(&objects, k)
        } else {
            render(&[], k)
        }
    }
}

#[test]
fn lost_tracks_time_out_in_stream_time() {
    let frame = vanishing(3);
    let start = BBox::new(100.0, 100.0, SIDE, SIDE);
    let run = |timeout: Option<u64>, with_times: bool| {
        let cfg = TargetsConfig {
            lost_timeout: timeout,
            ..config(2)
        };
        let mut targets = Targets::new(params(4), cfg).unwrap();
        targets.add_target(start).unwrap();
        let mut lost_at = None;
        let mut ended_at = None;
        for k in 0..40 {
            let t = if with_times {
                times(k)
            } else {
                FrameTimes::default()
            };
            let r = targets.update(&view(&frame(k)), &[], t);
            for e in &r.events {
                match e.kind {
                    EventKind::Lost => lost_at = Some(k),
                    EventKind::Terminated {
                        reason: TerminateReason::Timeout,
                    } => ended_at = Some(k),
                    _ => {}
                }
            }
        }
        (lost_at, ended_at, targets.len())
    };
    // five frames of stream time: the loss frame counts as the first
    let timeout = Some(5 * FRAME_NS);
    let (lost, ended, left) = run(timeout, true);
    let lost = lost.expect("lost once the object is gone");
    assert_eq!(ended, Some(lost + 4), "lost at {lost}");
    assert_eq!(left, 0);
    // without timestamps the fallback frame duration (1/30 s) counts the same
    let (lost2, ended2, _) = run(timeout, false);
    assert_eq!((lost2, ended2), (Some(lost), Some(lost + 4)));
    // no timeout: kept searching
    let (_, ended, left) = run(None, true);
    assert_eq!((ended, left), (None, 1));
}

#[test]
fn duplicates_keep_the_older_id() {
    let objects = three_objects();
    let f = render(&objects, 0);
    let a = truth(&objects[0], 0).unwrap();
    let b = truth(&objects[1], 0).unwrap();
    let mut targets = Targets::new(params(6), config(8)).unwrap();
    assert_eq!(targets.add_target(a), Ok(1));
    assert_eq!(targets.add_target(b), Ok(2));
    // IoU of a box shifted by 2 px on a 24 px box: 22*24 / (2*576 - 528) = 0.85
    assert_eq!(targets.add_target(BBox { x: a.x + 2.0, ..a }), Ok(3));
    let r = targets.update(&view(&f), &[], times(0));
    let ids: Vec<u64> = r.tracks.iter().map(|t| t.id).collect();
    assert_eq!(ids, [1, 2]);
    assert!(r
        .events
        .contains(&gstsparsetrack::tracking::targets::TrackEvent {
            id: 3,
            kind: EventKind::Terminated {
                reason: TerminateReason::Duplicate { of: 1 }
            }
        }));
    // a duplicate detection of a tracked object starts nothing
    let f1 = render(&objects, 1);
    let dup = Detection::new(BBox { x: a.x + 4.0, ..a }, 0.9);
    let r = targets.update(&view(&f1), &[dup], times(1));
    assert_eq!(r.tracks.len(), 2);
    // the next id is 4: 3 is never given again
    assert_eq!(targets.add_target(truth(&objects[2], 2).unwrap()), Ok(4));
}

#[test]
fn bad_detections_are_ignored_clamped_or_capped_never_a_crash() {
    let objects = three_objects();
    let mut targets = Targets::new(params(8), config(16)).unwrap();
    let f = render(&objects, 0);
    let mut dets = vec![
        Detection::new(BBox::new(f32::NAN, 0.0, 10.0, 10.0), 0.9),
        Detection::new(BBox::new(10.0, 10.0, 10.0, 10.0), f32::NAN),
        Detection::new(BBox::new(1e9, 1e9, 10.0, 10.0), 0.9),
        Detection::new(BBox::new(10.0, 10.0, 0.0, 0.0), 0.9),
        Detection::new(BBox::new(10.0, 10.0, f32::INFINITY, 10.0), 0.9),
        Detection::new(BBox::new(-1e30, -1e30, 1e30, 1e30), 0.9),
        // partly outside: clamped to 0,0,14,14
        Detection::new(BBox::new(-10.0, -10.0, 24.0, 24.0), 5.0),
    ];
    // thousands more, all on one object: capped, and they start one track only
    let a = truth(&objects[1], 0).unwrap();
    dets.extend((0..5000).map(|i| {
        Detection::new(
            BBox {
                x: a.x + (i % 3) as f32,
                ..a
            },
            0.5,
        )
    }));
    let r = targets.update(&view(&f), &dets, times(0));
    assert_eq!(r.detections.given, 5007);
    assert_eq!(r.detections.ignored, 6);
    assert_eq!(r.detections.used, 256);
    assert_eq!(r.detections.capped, 5001 - 256);
    let boxes: Vec<BBox> = r.tracks.iter().map(|t| t.bbox).collect();
    assert_eq!(boxes.len(), 2, "{boxes:?}");
    assert!(boxes.contains(&BBox::new(0.0, 0.0, 14.0, 14.0)));
    for t in &r.tracks {
        assert_eq!(t.confidence.clamp(0.0, 1.0), t.confidence);
    }

    // detections on a frame too small to track: nothing starts, nothing breaks
    let tiny = vec![0u8; 4 * 4];
    let tv = LumaView::from_u8(&tiny, 4, 4, 4).unwrap();
    let r = targets.update(
        &tv,
        &[Detection::new(BBox::new(0.0, 0.0, 4.0, 4.0), 1.0)],
        times(1),
    );
    assert!(r
        .tracks
        .iter()
        .all(|t| t.output.map(|o| o.state) == Some(TrackState::Lost) || t.output.is_none()));
}

#[test]
fn add_remove_reset_and_capacity() {
    let objects = three_objects();
    let f = render(&objects, 0);
    let mut targets = Targets::new(params(9), config(2)).unwrap();
    let a = truth(&objects[0], 0).unwrap();
    let b = truth(&objects[1], 0).unwrap();
    assert_eq!(targets.add_target(a), Ok(1));
    assert_eq!(targets.add_target(b), Ok(2));
    assert_eq!(
        targets.add_target(a),
        Err(TargetsError::Full { max_targets: 2 })
    );
    // a request not applied yet can be withdrawn; its id is spent
    assert!(targets.remove_target(2));
    assert_eq!(
        targets.add_target(BBox::new(5000.0, 0.0, 20.0, 20.0)),
        Ok(3)
    );
    let r = targets.update(&view(&f), &[], times(0));
    assert_eq!(r.tracks.iter().map(|t| t.id).collect::<Vec<_>>(), [1]);
    assert!(r
        .events
        .iter()
        .any(|e| e.id == 3 && matches!(e.kind, EventKind::Rejected { .. })));
    assert!(targets.remove_target(1));
    assert!(!targets.remove_target(1));
    assert!(!targets.remove_target(99));
    let r = targets.update(&view(&f), &[], times(1));
    assert!(r.tracks.is_empty());
    assert_eq!(r.events[0].id, 1);
    assert_eq!(
        r.events[0].kind,
        EventKind::Terminated {
            reason: TerminateReason::Removed
        }
    );
    assert_eq!(targets.add_target(b), Ok(4));
    targets.reset();
    assert_eq!(targets.add_target(b), Ok(1));
    let r = targets.update(&view(&f), &[], times(0));
    assert_eq!(r.frame, 1);
    assert_eq!(r.tracks[0].first_seen, Some(0));
}

#[test]
fn reinitialise_rescales_and_keeps_ids() {
    let objects = three_objects();
    let mut targets = Targets::new(params(10), config(4)).unwrap();
    let a = truth(&objects[0], 0).unwrap();
    targets.add_target(a).unwrap();
    let f = render(&objects, 0);
    targets.update(&view(&f), &[], times(0));
    // the stream is now half the size
    targets.reinitialise(0.5, 0.5);
    let half: Vec<u8> = (0..H / 2)
        .flat_map(|y| (0..W / 2).map(move |x| (y, x)))
        .map(|(y, x)| f[2 * y * W + 2 * x])
        .collect();
    let hv = LumaView::from_u8(&half, W / 2, H / 2, W / 2).unwrap();
    let r = targets.update(&hv, &[], times(1));
    let t = &r.tracks[0];
    assert_eq!((t.id, t.state), (1, TargetState::Tracking));
    assert_close(t.bbox, a.scaled(0.5, 0.5));
    assert!(r.events.is_empty());
}

#[test]
fn reinitialise_leaves_lost_tracks_to_detections_or_restarts_them_where_last_seen() {
    let frame = vanishing(3);
    let start = BBox::new(100.0, 100.0, SIDE, SIDE);
    for restart in [false, true] {
        let cfg = TargetsConfig {
            restart_lost_on_reinit: restart,
            ..config(2)
        };
        let mut targets = Targets::new(params(4), cfg).unwrap();
        targets.add_target(start).unwrap();
        let mut last_tracked = start;
        for k in 0.. {
            let r = targets.update(&view(&frame(k)), &[], times(k));
            match r.tracks[0].state {
                TargetState::Lost => break,
                _ => last_tracked = r.tracks[0].bbox,
            }
            assert!(k < 20, "never lost");
        }
        // a flushing seek back to the start
        targets.reinitialise(1.0, 1.0);
        let r = targets.update(&view(&frame(0)), &[], times(0));
        let t = &r.tracks[0];
        assert_eq!(t.id, 1);
        if restart {
            assert_eq!(t.state, TargetState::Tracking);
            assert_close(t.bbox, last_tracked);
            assert!(t.output.is_some());
            assert_eq!(
                r.events[0].kind,
                EventKind::Reacquired {
                    by_detection: false
                }
            );
        } else {
            assert_eq!(t.state, TargetState::Lost);
            assert!(t.output.is_none() && targets.tracker(1).is_none());
            assert!(r.events.is_empty());
            // a detection brings it back with its id
            let f = frame(1);
            let r = targets.update(&view(&f), &[Detection::new(start, 0.9)], times(1));
            assert_eq!(
                (r.tracks[0].id, r.tracks[0].state),
                (1, TargetState::Tracking)
            );
        }
    }
}

#[test]
fn a_track_the_detector_keeps_missing_is_taken_for_drifted() {
    // the tracker holds a static object; the "detector" only ever sees another one, far away
    let objects = [
        Object {
            at: |_| Some((60.0, 60.0)),
            texture: |_, u, v| checker(u, v),
        },
        Object {
            at: |_| Some((220.0, 150.0)),
            texture: |_, u, v| cross(u, v),
        },
    ];
    let other = Detection::new(BBox::new(220.0, 150.0, SIDE, SIDE), 0.9);
    for limit in [None, Some(2)] {
        let cfg = TargetsConfig {
            max_missed_detections: limit,
            probation_frames: 0,
            ..config(4)
        };
        let mut targets = Targets::new(params(12), cfg).unwrap();
        targets.add_target(truth(&objects[0], 0).unwrap()).unwrap();
        let mut lost_at = None;
        for k in 0..8 {
            let f = render(&objects, k);
            let dets = if k % 3 == 1 { vec![other] } else { Vec::new() };
            let r = targets.update(&view(&f), &dets, times(k));
            if r.events
                .iter()
                .any(|e| e.id == 1 && e.kind == EventKind::Lost)
            {
                lost_at = Some(k);
            }
            if k >= 1 {
                // the other object got its own track at once
                assert!(r.tracks.iter().any(|t| t.id == 2));
            }
        }
        let t1 = targets.tracks()[0];
        match limit {
            None => {
                assert_eq!(lost_at, None);
                assert_eq!(t1.state, TargetState::Tracking);
            }
            // frames 1 and 4 had detections that were not it
            Some(_) => {
                assert_eq!(lost_at, Some(4));
                assert_eq!(t1.state, TargetState::Lost);
                assert!(t1.output.is_none() && targets.tracker(1).is_none());
            }
        }
    }
}

/// Twins: two identical objects, each with its own track. When the first is hidden, its lost
/// tracker's wide search finds the other one; that object is taken, so the track that has
/// followed it all along keeps it (and its id), and the lost track goes on waiting.
#[test]
fn a_lost_track_does_not_take_over_a_twin_another_track_follows() {
    let objects = [
        Object {
            at: |k| (k < 15).then_some((60.0, 60.0)),
            texture: |_, u, v| checker(u, v),
        },
        Object {
            at: |k| Some((200.0 + 0.5 * k as f32, 150.0)),
            texture: |_, u, v| checker(u, v),
        },
    ];
    let mut targets = Targets::new(params(3), config(4)).unwrap();
    assert_eq!(targets.add_target(truth(&objects[0], 0).unwrap()), Ok(1));
    assert_eq!(targets.add_target(truth(&objects[1], 0).unwrap()), Ok(2));
    let reports = run(&mut targets, &objects, 80, usize::MAX);
    let mut lost_1 = false;
    for (k, r) in reports.iter().enumerate() {
        for e in &r.events {
            assert!(
                !matches!(e.kind, EventKind::Terminated { .. }),
                "frame {k}: {e:?}"
            );
            lost_1 |= e.id == 1 && e.kind == EventKind::Lost;
        }
        let b = truth(&objects[1], k).unwrap();
        let on_b: Vec<u64> = r
            .tracks
            .iter()
            .filter(|t| t.state == TargetState::Tracking && t.bbox.iou(&b) > 0.3)
            .map(|t| t.id)
            .collect();
        assert_eq!(on_b, [2], "frame {k}: the twin is track 2's");
    }
    assert!(lost_1, "track 1 is lost once its object is hidden");
}

#[test]
fn a_track_moved_off_a_look_alike_while_tracking_is_reported_relocated_once() {
    // the core test's scene (tests/core_redetect.rs): a blurred look-alike takes the
    // target's place while the target stands 600 px away
    let (w, h) = (900, 360);
    let (a, b) = ((100.0, 160.0), (700.0, 160.0));
    let before = 20;
    let (frames, truth) = scenes::look_alike_swap(w, h, 40.0, a, b, (before, 40));
    let p = TrackerParams {
        seed: 1,
        ..TrackerParams::default()
    };
    let mut targets = Targets::new(p, config(1)).unwrap();
    assert_eq!(targets.add_target(truth[0]), Ok(1));
    let mut relocated = Vec::new();
    for (k, f) in frames.iter().enumerate() {
        let r = targets.update(&LumaView::from_u8(f, w, h, w).unwrap(), &[], times(k));
        for e in &r.events {
            assert_ne!(e.kind, EventKind::Lost, "frame {k}");
            if e.kind == EventKind::Relocated {
                assert_eq!(e.id, 1);
                relocated.push(k);
            }
        }
        if relocated.last() == Some(&k) {
            let got = r.tracks[0].bbox;
            assert!(got.centre_distance(&truth[k]) < 6.0, "frame {k}: {got:?}");
        }
    }
    assert_eq!(relocated.len(), 1, "relocated on frames {relocated:?}");
    assert!(relocated[0] > before, "relocated on frame {}", relocated[0]);
}
