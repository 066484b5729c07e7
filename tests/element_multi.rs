// SPDX-License-Identifier: MIT OR Apache-2.0
//! max-targets > 1 through the element: three objects seeded and corrected by ROI metas
//! replayed every 10th frame keep their ids, a detection after a loss restores the same id,
//! ids are never reused; add-target/remove-target and n-targets; the MOT CSV; bad metadata
//! (outside, empty, NaN confidence, thousands of ROIs) is ignored or capped, never a crash;
//! boxes do not depend on the thread count.

mod common;
mod element_support;

use std::collections::{BTreeSet, HashMap};

use common::scenes;
use element_support::*;
use gst::glib;
use gst::prelude::*;
use gst_video::{VideoFormat, VideoRegionOfInterestMeta};
use gstsparsetrack::sparsetracker::{
    SkipReason, SparseTrackerState, TargetSource, TrackerEventKind,
};
use gstsparsetrack::tracking::BBox;

const MW: u32 = 320;
const MH: u32 = 240;
const SIDE: f32 = 28.0;
const FRAMES: u32 = 110;
/// Object 2 is not in the picture (and not detected) on these frames.
const HIDDEN: std::ops::Range<u32> = 45..75;

/// Top-left of object `o` (0, 1, 2) on frame `k`: three slow straight paths apart.
fn object_at(o: usize, k: u32) -> (f32, f32) {
    let k = k as f32;
    match o {
        0 => (30.0 + 0.5 * k, 30.0),
        1 => (230.0, 40.0 + 0.4 * k),
        _ => (100.0 + 0.3 * k, 160.0),
    }
}

fn visible(o: usize, k: u32) -> bool {
    o != 2 || !HIDDEN.contains(&k)
}

fn truth(o: usize, k: u32) -> BBox {
    let (x, y) = object_at(o, k);
    BBox::new(x, y, SIDE, SIDE)
}

/// Object `o`'s grey at `(u, v)` from its top-left: three different looks (identical objects
/// would let a lost track's whole-frame re-detection take over a twin, which no tracker can
/// tell apart).
fn look(o: usize, u: f32, v: f32) -> f32 {
    match o {
        0 => scenes::target(u, v, SIDE),
        1 => {
            if ((u / 7.0) as i32 + (v / 7.0) as i32) % 2 == 0 {
                30.0
            } else {
                225.0
            }
        }
        _ => {
            if ((u + v) / 5.0) as i32 % 2 == 0 {
                250.0
            } else {
                60.0 + 40.0 * scenes::noise(u, v, 3.0, 7)
            }
        }
    }
}

/// The grey frame: the scenes' textured background with the visible objects.
fn render(k: u32) -> Vec<u8> {
    let (w, h) = (MW as usize, MH as usize);
    let mut d = vec![0u8; w * h];
    for y in 0..h {
        for x in 0..w {
            let (fx, fy) = (x as f32, y as f32);
            let mut v = scenes::background(fx, fy);
            for o in 0..3 {
                let (tx, ty) = object_at(o, k);
                let (u, vv) = (fx - tx, fy - ty);
                if visible(o, k) && (0.0..SIDE).contains(&u) && (0.0..SIDE).contains(&vv) {
                    v = look(o, u, vv);
                }
            }
            d[y * w + x] = v.clamp(0.0, 255.0) as u8;
        }
    }
    d
}

/// A detector's ROI: type "car", id `id`, a `detection` params structure with `confidence`.
fn add_detection(buf: &mut gst::BufferRef, rect: (u32, u32, u32, u32), id: i32, conf: f64) {
    let mut m = VideoRegionOfInterestMeta::add(buf, "car", rect);
    m.set_id(id);
    m.add_param(
        gst::Structure::builder("detection")
            .field("confidence", conf)
            .build(),
    );
}

fn rect_of(b: &BBox) -> (u32, u32, u32, u32) {
    (
        b.x.round() as u32,
        b.y.round() as u32,
        b.w.round() as u32,
        b.h.round() as u32,
    )
}

fn multi_rig(props: &[(&str, glib::Value)]) -> Rig {
    let mut all: Vec<(&str, glib::Value)> = vec![
        ("max-targets", 4u32.to_value()),
        ("probation-frames", 2u32.to_value()),
        ("max-missed-detections", 1u32.to_value()),
    ];
    all.extend(props.iter().cloned());
    rig(VideoFormat::Gray8, MW, MH, &all)
}

/// The run: detections of the visible objects on every 10th frame (ROI ids 100, 101, 102).
/// Returns the collected messages and, per frame, our ROI metas (x, y, w, h, id, parent).
/// Our ROIs of one frame: box, id, parent id.
type FrameRois = Vec<(BBox, i32, i32)>;

fn run_three(props: &[(&str, glib::Value)]) -> (Collected, Vec<FrameRois>) {
    let mut r = multi_rig(props);
    let mut rois_per_frame = Vec::new();
    let mut c = Collected::default();
    for k in 0..FRAMES {
        let mut buf = buffer(&r.info, &render(k), k as u64);
        if k % 10 == 0 {
            let b = buf.get_mut().unwrap();
            for o in (0..3).filter(|&o| visible(o, k)) {
                add_detection(b, rect_of(&truth(o, k)), 100 + o as i32, 0.9);
            }
        }
        r.h.push(buf).unwrap();
        let out = r.h.pull().unwrap();
        rois_per_frame.push(
            rois(&out, MW, MH)
                .into_iter()
                .map(|(x, y, w, h, id, parent, _)| {
                    (
                        BBox::new(x as f32, y as f32, w as f32, h as f32),
                        id,
                        parent,
                    )
                })
                .collect(),
        );
        c.extend(drain(&r.bus));
    }
    (c, rois_per_frame)
}

#[test]
fn three_objects_keep_their_ids_and_a_detection_after_a_loss_restores_the_id() {
    let (c, rois_per_frame) = run_three(&[]);
    assert!(c.errors.is_empty() && c.warnings.is_empty(), "{c:?}");

    // each object is acquired once, from a detection, on the first frames
    let acquired = c.events_of(TrackerEventKind::Acquired);
    assert_eq!(acquired.len(), 3, "{acquired:?}");
    let mut id_of = HashMap::new();
    for e in &acquired {
        let b = e.bbox.unwrap();
        let o = (0..3)
            .max_by(|&a, &bb| {
                b.iou(&truth(a, e.frame as u32 - 1))
                    .total_cmp(&b.iou(&truth(bb, e.frame as u32 - 1)))
            })
            .unwrap();
        assert!(
            id_of.insert(o, e.track_id).is_none(),
            "two ids for object {o}"
        );
    }
    let ids: BTreeSet<u64> = id_of.values().copied().collect();
    assert_eq!(ids, BTreeSet::from([1, 2, 3]), "ids from 1, one per object");

    // every ROI we output sits on the object its id was given to; parent = that object's ROI
    for (k, rois) in rois_per_frame.iter().enumerate() {
        let k = k as u32;
        for (b, id, parent) in rois {
            let o = *id_of
                .iter()
                .find(|(_, v)| **v == *id as u64)
                .unwrap_or_else(|| panic!("frame {k}: unknown id {id}"))
                .0;
            let iou = b.iou(&truth(o, k));
            assert!(
                iou > 0.3,
                "frame {k}: id {id} at {b:?} is off object {o} (IoU {iou})"
            );
            assert_eq!(*parent, 100 + o as i32, "frame {k}: parent of id {id}");
        }
    }
    // all three are reported before the hide and at the end
    assert_eq!(rois_per_frame[40].len(), 3, "{:?}", rois_per_frame[40]);
    assert_eq!(rois_per_frame[FRAMES as usize - 1].len(), 3);

    // the hidden object is lost at the first detection round without it, and the detection
    // after it comes back restores its id
    let hidden_id = id_of[&2];
    let lost = c
        .events
        .iter()
        .find(|e| e.kind == TrackerEventKind::Lost && e.track_id == hidden_id)
        .expect("lost event for the hidden object");
    assert!(
        HIDDEN.contains(&(lost.frame as u32 - 1)),
        "lost at {}",
        lost.frame
    );
    let back = c
        .events
        .iter()
        .find(|e| e.kind == TrackerEventKind::Reacquired && e.track_id == hidden_id)
        .expect("reacquired event for the hidden object");
    assert!(
        back.frame as u32 > HIDDEN.end,
        "reacquired at {}",
        back.frame
    );
    assert!(back.frame as u32 - 1 <= HIDDEN.end + 10);
    // no other track lost it, nothing ended, no id beyond the three
    assert!(c
        .events
        .iter()
        .all(|e| e.kind != TrackerEventKind::Terminated && e.track_id <= 3));
    for m in &c.frames {
        assert!(m.targets.iter().all(|t| (1..=3).contains(&t.id)), "{m:?}");
        let tracked = m
            .targets
            .iter()
            .filter(|t| t.state == SparseTrackerState::Tracking)
            .count();
        let k = m.frame as u32 - 1;
        if k > 2 && !(HIDDEN.start..HIDDEN.end + 10).contains(&k) {
            assert_eq!(tracked, 3, "frame {k}: {m:?}");
        }
    }
}

#[test]
fn boxes_do_not_depend_on_the_thread_count() {
    let boxes = |threads: u32| {
        let (c, _) = run_three(&[("threads", threads.to_value())]);
        c.frames
            .iter()
            .map(|m| {
                m.targets
                    .iter()
                    .map(|t| (t.id, t.state, t.bbox.map(|b| (b.x, b.y, b.w, b.h))))
                    .collect::<Vec<_>>()
            })
            .collect::<Vec<_>>()
    };
    let one = boxes(1);
    assert!(one.iter().any(|t| t.len() == 3));
    assert_eq!(one, boxes(2));
}

#[test]
fn add_and_remove_targets_with_n_targets_and_ids_never_reused() {
    init();
    let mut r = rig(
        VideoFormat::Gray8,
        W,
        H,
        &[("max-targets", 3u32.to_value())],
    );
    let add = |r: &Rig, x: f64, y: f64| -> u64 {
        r.elem
            .emit_by_name::<u64>("add-target", &[&x, &y, &24.0f64, &24.0f64])
    };
    r.push_scene(0);
    assert_eq!(r.elem.property::<u32>("n-targets"), 0);
    assert_eq!(add(&r, 10.0, 10.0), 1);
    assert_eq!(add(&r, 60.0, 10.0), 2);
    assert_eq!(add(&r, 10.0, 60.0), 3);
    // full: refused with a warning
    assert_eq!(add(&r, 90.0, 60.0), 0);
    // not a box: refused at once
    assert_eq!(add(&r, f64::NAN, 60.0), 0);
    let d = drain(&r.bus);
    assert_eq!(d.warnings.len(), 2, "{:?}", d.warnings);
    assert!(
        d.warnings[0].contains("max-targets = 3"),
        "{}",
        d.warnings[0]
    );
    r.push_scene(1);
    assert_eq!(r.elem.property::<u32>("n-targets"), 3);
    let d = drain(&r.bus);
    let acquired: Vec<u64> = d
        .events_of(TrackerEventKind::Acquired)
        .iter()
        .map(|e| e.track_id)
        .collect();
    assert_eq!(acquired, [1, 2, 3]);
    assert!(d
        .events
        .iter()
        .all(|e| e.source.is_none_or(|s| s == TargetSource::AddTarget)));
    let m = d.frames.last().unwrap();
    assert_eq!(
        m.targets.iter().map(|t| t.id).collect::<Vec<_>>(),
        [1, 2, 3]
    );
    assert_eq!(rois(&r.push_scene(2), W, H).len(), 3);
    drain(&r.bus);

    assert!(r.elem.emit_by_name::<bool>("remove-target", &[&2u64]));
    assert!(!r.elem.emit_by_name::<bool>("remove-target", &[&2u64]));
    assert!(!r.elem.emit_by_name::<bool>("remove-target", &[&77u64]));
    r.push_scene(3);
    assert_eq!(r.elem.property::<u32>("n-targets"), 2);
    let d = drain(&r.bus);
    let ended = d.events_of(TrackerEventKind::Terminated);
    assert_eq!(ended.len(), 1);
    assert_eq!(ended[0].track_id, 2);
    assert_eq!(ended[0].reason.as_deref(), Some("removed"));
    // the freed room takes a new id, never 2 again
    assert_eq!(add(&r, 60.0, 10.0), 4);
    r.push_scene(4);
    let m = drain(&r.bus).frames.pop().unwrap();
    assert_eq!(
        m.targets.iter().map(|t| t.id).collect::<Vec<_>>(),
        [1, 3, 4]
    );

    // reset: no targets; ids go on, so that no two objects share one in the results
    r.elem.emit_by_name::<()>("reset", &[]);
    r.push_scene(5);
    assert_eq!(r.elem.property::<u32>("n-targets"), 0);
    assert_eq!(add(&r, 10.0, 10.0), 5);
}

#[test]
fn with_one_target_add_target_replaces_the_track_and_remove_target_drops_it() {
    let mut r = rig(
        VideoFormat::Gray8,
        W,
        H,
        &[("init-box", init_box_for(0).to_value())],
    );
    r.push_scene(0);
    assert_eq!(r.elem.property::<u32>("n-targets"), 1);
    drain(&r.bus);
    let (x, y) = target_at(1);
    let id = r.elem.emit_by_name::<u64>(
        "add-target",
        &[&(x as f64), &(y as f64), &24.0f64, &24.0f64],
    );
    assert_eq!(id, 2);
    let out = r.push_scene(1);
    let d = drain(&r.bus);
    assert!(d.warnings.is_empty(), "{d:?}");
    // the one target made way: terminated, and the new one acquired
    let kinds: Vec<_> = d.events.iter().map(|e| (e.kind, e.track_id)).collect();
    assert_eq!(
        kinds,
        [
            (TrackerEventKind::Terminated, 1),
            (TrackerEventKind::Acquired, 2)
        ]
    );
    assert_eq!(d.events[1].source, Some(TargetSource::AddTarget));
    // the per-frame message lists the one target
    let m = d.frames.last().unwrap();
    assert_eq!(m.targets.len(), 1);
    assert_eq!(m.targets[0].id, 2);
    assert_eq!(rois(&out, W, H).len(), 1);
    assert!(!r.elem.emit_by_name::<bool>("remove-target", &[&1u64]));
    assert!(r.elem.emit_by_name::<bool>("remove-target", &[&2u64]));
    r.push_scene(2);
    assert_eq!(r.elem.property::<u32>("n-targets"), 0);
    assert_eq!(
        r.elem.property::<SparseTrackerState>("state"),
        SparseTrackerState::Idle
    );
}

#[test]
fn the_csv_is_in_the_mot_layout() {
    let dir = tempfile::tempdir().unwrap();
    let path = dir.path().join("mot.txt");
    let mut r = rig(
        VideoFormat::Gray8,
        W,
        H,
        &[
            ("max-targets", 2u32.to_value()),
            ("results-location", path.to_str().unwrap().to_value()),
        ],
    );
    r.push_scene(0);
    let (x, y) = target_at(1);
    for (bx, by) in [(x as f64, y as f64), (90.0, 60.0)] {
        let id = r
            .elem
            .emit_by_name::<u64>("add-target", &[&bx, &by, &24.0f64, &24.0f64]);
        assert_ne!(id, 0);
    }
    for i in 1..6 {
        r.push_scene(i);
    }
    let text = std::fs::read_to_string(&path).unwrap();
    let lines: Vec<&str> = text.lines().collect();
    // no header, no row for the frame without targets, one row per tracked target
    let tracked: usize = drain(&r.bus)
        .frames
        .iter()
        .map(|m| {
            m.targets
                .iter()
                .filter(|t| t.state == SparseTrackerState::Tracking)
                .count()
        })
        .sum();
    assert_eq!(lines.len(), tracked, "{text}");
    assert!(tracked >= 8, "{text}");
    for l in &lines {
        let f: Vec<&str> = l.split(',').collect();
        assert_eq!(f.len(), 10, "{l}");
        assert_eq!(&f[7..], &["-1", "-1", "-1"]);
        let frame: u64 = f[0].parse().unwrap();
        assert!((2..=6).contains(&frame), "{l}");
        assert!(["1", "2"].contains(&f[1]), "{l}");
        for v in &f[2..7] {
            assert!(v.parse::<f64>().unwrap().is_finite(), "{l}");
        }
    }
    assert!(lines[0].starts_with("2,1,"), "{}", lines[0]);
}

#[test]
fn bad_detections_are_ignored_clamped_or_capped_never_a_crash() {
    let mut r = multi_rig(&[("probation-frames", 0u32.to_value())]);
    let push = |r: &mut Rig, k: u32, dets: &dyn Fn(&mut gst::BufferRef)| {
        let mut buf = buffer(&r.info, &render(k), k as u64);
        dets(buf.get_mut().unwrap());
        r.h.push(buf).unwrap();
        let out = r.h.pull().unwrap();
        (rois(&out, MW, MH).len(), drain(&r.bus))
    };
    // outside the frame, zero size, NaN and infinite confidence: all ignored
    let (n, d) = push(&mut r, 0, &|b| {
        add_detection(b, (MW + 10, 10, 30, 30), 1, 0.9);
        add_detection(b, (u32::MAX, u32::MAX, u32::MAX, u32::MAX), 2, 0.9);
        add_detection(b, (10, 10, 0, 30), 3, 0.9);
        add_detection(b, (50, 50, 30, 0), 4, 0.9);
        add_detection(b, (100, 100, 30, 30), 5, f64::NAN);
        add_detection(b, (150, 100, 30, 30), 6, f64::INFINITY);
    });
    assert_eq!(n, 0);
    assert!(d.errors.is_empty() && d.warnings.is_empty(), "{d:?}");
    assert_eq!(r.elem.property::<u32>("n-targets"), 0);
    // partly outside: clamped to the frame and tracked there
    let (n, d) = push(&mut r, 1, &|b| {
        add_detection(b, (MW - 25, 100, 40, 30), 7, 0.9)
    });
    assert_eq!(n, 1, "{d:?}");
    let t = &d.frames[0].targets[0];
    let b = t.bbox.unwrap();
    assert!(
        b.x + b.w <= MW as f32 + 1e-3 && b.x >= MW as f32 - 26.0,
        "{t:?}"
    );
    assert_eq!(t.parent_id, 7);
    // thousands of ROIs in one frame: capped, at most max-targets tracks, no error
    let (n, d) = push(&mut r, 2, &|b| {
        for i in 0..5000u32 {
            let (x, y) = ((i * 37) % (MW - 30), (i * 53) % (MH - 30));
            add_detection(b, (x, y, 30, 30), i as i32, (i % 100) as f64 / 100.0);
        }
    });
    assert!(d.errors.is_empty(), "{d:?}");
    assert!(n <= 4);
    assert!(r.elem.property::<u32>("n-targets") <= 4);
    // and the stream goes on
    let (_, d) = push(&mut r, 3, &|_| ());
    assert_eq!(d.frames.len(), 1);
    assert!(d.errors.is_empty());
}

#[test]
fn min_detection_confidence_filters_rois() {
    let mut r = multi_rig(&[
        ("probation-frames", 0u32.to_value()),
        ("min-detection-confidence", 0.5f64.to_value()),
    ]);
    let mut buf = buffer(&r.info, &render(0), 0);
    {
        let b = buf.get_mut().unwrap();
        add_detection(b, rect_of(&truth(0, 0)), 100, 0.4);
        add_detection(b, rect_of(&truth(1, 0)), 101, 0.6);
    }
    r.h.push(buf).unwrap();
    let out = r.h.pull().unwrap();
    let rs = rois(&out, MW, MH);
    assert_eq!(rs.len(), 1, "{rs:?}");
    assert_eq!(rs[0].5, 101);
}

/// The safety net with many targets: a tracker panic costs one frame, never the stream; every
/// track is rebuilt at its box on the next frame with its id.
#[cfg(feature = "fault-injection")]
#[test]
fn a_tracker_failure_reinitialises_every_track_with_its_id() {
    let mut r = rig(
        VideoFormat::Gray8,
        W,
        H,
        &[
            ("max-targets", 2u32.to_value()),
            ("fault-frames", "3".to_value()),
        ],
    );
    r.push_scene(0);
    let (x, y) = target_at(1);
    for (bx, by) in [(x as f64, y as f64), (90.0, 60.0)] {
        r.elem
            .emit_by_name::<u64>("add-target", &[&bx, &by, &24.0f64, &24.0f64]);
    }
    r.push_scene(1);
    drain(&r.bus);
    assert!(rois(&r.push_scene(2), W, H).is_empty(), "frame 3 failed");
    let d = drain(&r.bus);
    assert!(d.errors.is_empty());
    assert_eq!(d.warnings.len(), 1, "{:?}", d.warnings);
    assert!(d.warnings[0].contains("fault injected at frame 3"));
    assert!(d.events.iter().any(|e| e.kind == TrackerEventKind::Error));
    // the failed buffer is reported skipped, the tracks as they stood, no lost/reacquired
    let m = d.frames.last().unwrap();
    assert_eq!(m.skipped, Some(SkipReason::TrackerFailed));
    assert_eq!(m.targets.len(), 2);
    assert!(m
        .targets
        .iter()
        .all(|t| t.state == SparseTrackerState::Tracking));
    assert!(d
        .events
        .iter()
        .all(|e| e.kind != TrackerEventKind::Lost && e.kind != TrackerEventKind::Reacquired));
    let out = r.push_scene(3);
    let ids: Vec<i32> = rois(&out, W, H).iter().map(|r| r.4).collect();
    assert_eq!(ids, [1, 2]);
    let d = drain(&r.bus);
    assert!(d.warnings.is_empty() && d.errors.is_empty(), "{d:?}");
    // each track is acquired again from the recovery, with its id; none lost or ended
    let acquired: Vec<_> = d
        .events
        .iter()
        .filter(|e| e.kind == TrackerEventKind::Acquired)
        .map(|e| (e.track_id, e.source))
        .collect();
    assert_eq!(
        acquired,
        [
            (1, Some(TargetSource::Recovery)),
            (2, Some(TargetSource::Recovery))
        ]
    );
    assert!(d.events.iter().all(|e| !matches!(
        e.kind,
        TrackerEventKind::Terminated | TrackerEventKind::Lost | TrackerEventKind::Reacquired
    )));
    assert_eq!(d.frames.last().unwrap().skipped, None);
}

/// A CORRUPTED buffer with many targets passes untracked, as with one: no ROI meta, the
/// message says `skipped=corrupted` and lists the tracks as they stand.
#[test]
fn a_corrupted_buffer_with_many_targets_carries_no_roi_and_no_mot_row() {
    let dir = tempfile::tempdir().unwrap();
    let csv = dir.path().join("mot.txt");
    let mut r = rig(
        VideoFormat::Gray8,
        W,
        H,
        &[
            ("max-targets", 2u32.to_value()),
            ("results-location", csv.to_str().unwrap().to_value()),
        ],
    );
    r.push_scene(0);
    let (x, y) = target_at(1);
    r.elem.emit_by_name::<u64>(
        "add-target",
        &[&(x as f64), &(y as f64), &24.0f64, &24.0f64],
    );
    assert_eq!(rois(&r.push_scene(1), W, H).len(), 1);
    drain(&r.bus);
    let (tx, ty) = target_at(2);
    let mut buf = buffer(&r.info, &scene(W, H, tx, ty, TS), 2);
    buf.get_mut()
        .unwrap()
        .set_flags(gst::BufferFlags::CORRUPTED);
    r.h.push(buf).unwrap();
    assert!(rois(&r.h.pull().unwrap(), W, H).is_empty());
    let d = drain(&r.bus);
    let m = d.frames.last().unwrap();
    assert_eq!(m.skipped, Some(SkipReason::Corrupted));
    assert_eq!(m.targets.len(), 1);
    assert_eq!(m.targets[0].state, SparseTrackerState::Tracking);
    assert_eq!(rois(&r.push_scene(3), W, H).len(), 1, "tracked again");
    // the MOT file has rows for frames 2 and 4, none for the skipped frame 3
    drop(r);
    let text = std::fs::read_to_string(&csv).unwrap();
    let frames: Vec<&str> = text.lines().map(|l| l.split(',').next().unwrap()).collect();
    assert_eq!(frames, ["2", "4"], "{text}");
}
