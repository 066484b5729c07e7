// SPDX-License-Identifier: MIT OR Apache-2.0
//! What a new user meets first, from outside the element: several boxes from a launch line,
//! clamping that warns, `strict` for batch jobs, `add-target` before the element starts,
//! the shape of the event messages, detections' probation rows in the MOT file, and a
//! broken buffer that does not end the stream.

mod element_support;

use gst::prelude::*;
use gst_video::{VideoFormat, VideoRegionOfInterestMeta};

use element_support::*;
use gstsparsetrack::sparsetracker::{SkipReason, SparseTrackerState, TrackerEventKind};

fn launch(desc: &str) -> gst::Pipeline {
    init();
    gst::parse::launch(desc)
        .unwrap()
        .downcast::<gst::Pipeline>()
        .unwrap()
}

/// Plays `p` expecting it to fail (at start or later): the error texts.
fn errors_of(p: &gst::Pipeline) -> Vec<String> {
    let bus = p.bus().unwrap();
    let _ = p.set_state(gst::State::Playing);
    let mut errors = Vec::new();
    for m in bus.iter_timed(gst::ClockTime::from_seconds(60)) {
        match m.view() {
            gst::MessageView::Error(e) => {
                errors.push(format!("{} {:?}", e.error(), e.debug()));
                break;
            }
            gst::MessageView::Eos(_) => break,
            _ => (),
        }
    }
    p.set_state(gst::State::Null).unwrap();
    errors
}

/// The MOT file's rows as (frame, id).
fn mot_rows(path: &std::path::Path) -> Vec<(u64, u64)> {
    std::fs::read_to_string(path)
        .unwrap()
        .lines()
        .map(|l| {
            let f: Vec<&str> = l.split(',').collect();
            assert_eq!(f.len(), 10, "MOT row {l}");
            (f[0].parse().unwrap(), f[1].parse().unwrap())
        })
        .collect()
}

/// Tracks 1 and 2 were acquired, in that order, and both have a MOT row on frame 1.
fn assert_two_tracks_from_frame_1(c: &Collected, mot: &std::path::Path) {
    let acquired: Vec<u64> = c
        .events_of(TrackerEventKind::Acquired)
        .iter()
        .map(|e| e.track_id)
        .collect();
    assert_eq!(acquired, [1, 2]);
    let rows = mot_rows(mot);
    assert!(rows.contains(&(1, 1)) && rows.contains(&(1, 2)), "{rows:?}");
}

#[test]
fn two_boxes_on_a_launch_line_give_two_mot_ids_from_frame_1() {
    let dir = tempfile::tempdir().unwrap();
    let mot = dir.path().join("mot.txt");
    let p = launch(&format!(
        "videotestsrc num-buffers=8 pattern=smpte ! video/x-raw,format=I420,width=160,height=120 \
         ! sparsetracker max-targets=2 particles=60 init-box=\"10,10,30,30;100,60,30,30\" \
         results-location={} ! fakesink",
        mot.display()
    ));
    let c = run_pipeline(&p);
    assert!(c.warnings.is_empty(), "{:?}", c.warnings);
    assert_two_tracks_from_frame_1(&c, &mot);
}

#[test]
fn several_boxes_with_one_target_track_the_first_and_say_so() {
    let p = launch(
        "videotestsrc num-buffers=3 pattern=smpte ! video/x-raw,format=I420,width=160,height=120 \
         ! sparsetracker post-messages=true particles=60 init-box=\"10,10,30,30;100,60,30,30\" ! fakesink",
    );
    let c = run_pipeline(&p);
    assert_eq!(c.warnings.len(), 1, "{:?}", c.warnings);
    assert!(c.warnings[0].contains("max-targets=2"), "{}", c.warnings[0]);
    let b = c.frames[0].bbox.expect("the first box is tracked");
    assert_eq!((b.x, b.y), (10.0, 10.0));
}

#[test]
fn a_box_partly_outside_the_frame_is_clamped_with_one_warning() {
    let p = launch(
        "videotestsrc num-buffers=3 pattern=smpte ! video/x-raw,format=I420,width=160,height=120 \
         ! sparsetracker post-messages=true particles=60 init-box=120,90,80,60 ! fakesink",
    );
    let c = run_pipeline(&p);
    assert_eq!(c.warnings.len(), 1, "{:?}", c.warnings);
    let w = &c.warnings[0];
    assert!(
        w.contains("120,90,80,60") && w.contains("partly outside the 160x120 frame"),
        "{w}"
    );
    assert!(w.contains("120,90,40,30"), "the clamped box: {w}");
    let b = c.frames[0].bbox.unwrap();
    assert!(b.x + b.w <= 160.0 && b.y + b.h <= 120.0, "{b:?}");
}

#[test]
fn strict_turns_a_refused_box_into_an_error() {
    let p = launch(
        "videotestsrc num-buffers=10 ! video/x-raw,width=64,height=48 \
         ! sparsetracker strict=true init-box=500,500,10,10 ! fakesink",
    );
    let errors = errors_of(&p);
    assert_eq!(errors.len(), 1, "{errors:?}");
    assert!(errors[0].contains("lies outside"), "{errors:?}");
    // and without strict the same box is one warning
    let p = launch(
        "videotestsrc num-buffers=3 ! video/x-raw,width=64,height=48 \
         ! sparsetracker init-box=500,500,10,10 ! fakesink",
    );
    let c = run_pipeline(&p);
    assert!(
        c.warnings.iter().any(|w| w.contains("lies outside")),
        "{:?}",
        c.warnings
    );
}

#[test]
fn strict_turns_an_unusable_results_file_and_a_refused_setting_into_errors() {
    let p = launch(
        "videotestsrc num-buffers=5 ! video/x-raw,width=64,height=48 \
         ! sparsetracker strict=true init-box=10,10,20,20 results-location=/no/such/dir/x.csv ! fakesink",
    );
    let errors = errors_of(&p);
    assert_eq!(errors.len(), 1, "{errors:?}");
    assert!(errors[0].contains("/no/such/dir/x.csv"), "{errors:?}");
    // a refused setting on the line, whatever the order of strict and the setting
    let p = launch(
        "videotestsrc num-buffers=5 ! video/x-raw,width=64,height=48 \
         ! sparsetracker max-targets=0 init-box=10,10,20,20 strict=true ! fakesink",
    );
    let errors = errors_of(&p);
    assert!(
        errors.iter().any(|e| e.contains("max-targets=0")),
        "{errors:?}"
    );
}

#[test]
fn max_targets_out_of_range_warns_and_keeps_the_mode_asked_for() {
    init();
    let e = gst::ElementFactory::make("sparsetracker").build().unwrap();
    e.set_property_from_str("max-targets", "5000");
    assert_eq!(e.property::<u32>("max-targets"), 5000);
    e.set_property_from_str("max-targets", "0");
    assert_eq!(e.property::<u32>("max-targets"), 5000, "0 is refused");
    let dir = tempfile::tempdir().unwrap();
    let mot = dir.path().join("mot.txt");
    let p = launch(&format!(
        "videotestsrc num-buffers=3 pattern=smpte ! video/x-raw,format=I420,width=160,height=120 \
         ! sparsetracker max-targets=5000 particles=60 init-box=10,10,30,30 results-location={} ! fakesink",
        mot.display()
    ));
    let c = run_pipeline(&p);
    assert!(
        c.warnings.iter().any(|w| w.contains("max-targets=5000")),
        "{:?}",
        c.warnings
    );
    // many targets asked for: the MOT layout, not the single-target CSV
    assert_eq!(mot_rows(&mot)[0], (1, 1));
}

#[test]
fn add_target_before_start_is_kept_with_the_id_it_returned() {
    let dir = tempfile::tempdir().unwrap();
    let mot = dir.path().join("mot.txt");
    let p = launch(&format!(
        "videotestsrc num-buffers=4 pattern=smpte ! video/x-raw,format=I420,width=160,height=120 \
         ! sparsetracker name=t max-targets=3 particles=60 results-location={} ! fakesink",
        mot.display()
    ));
    let t = p.by_name("t").unwrap();
    let a = t.emit_by_name::<u64>("add-target", &[&10.0f64, &10.0f64, &30.0f64, &30.0f64]);
    let b = t.emit_by_name::<u64>("add-target", &[&100.0f64, &60.0f64, &30.0f64, &30.0f64]);
    assert_eq!((a, b), (1, 2));
    let c = run_pipeline(&p);
    assert_two_tracks_from_frame_1(&c, &mot);
}

#[test]
fn events_carry_stream_time_state_and_guint64_ids() {
    init();
    let p = launch(
        "videotestsrc num-buffers=3 pattern=smpte ! video/x-raw,format=I420,width=160,height=120 \
         ! sparsetracker post-messages=true particles=60 init-box=10,10,30,30 ! fakesink",
    );
    let bus = p.bus().unwrap();
    p.set_state(gst::State::Playing).unwrap();
    let mut acquired = None;
    let mut frame = None;
    for msg in bus.iter_timed(gst::ClockTime::from_seconds(30)) {
        match msg.view() {
            gst::MessageView::Eos(_) | gst::MessageView::Error(_) => break,
            gst::MessageView::Element(e) => {
                let s = e.structure().unwrap().to_owned();
                match s.name().as_str() {
                    "sparsetracker-acquired" => acquired = Some(s),
                    "sparsetracker" if frame.is_none() => frame = Some(s),
                    _ => (),
                }
            }
            _ => (),
        }
    }
    p.set_state(gst::State::Null).unwrap();
    let a = acquired.expect("an acquired event");
    assert_eq!(a.get::<u64>("track-id").unwrap(), 1);
    assert_eq!(a.get::<&str>("state").unwrap(), "tracking");
    assert_eq!(a.get::<u64>("stream-time").unwrap(), 0);
    assert_eq!(a.get::<u64>("running-time").unwrap(), 0);
    assert_eq!(a.get::<u64>("timestamp").unwrap(), 0);
    let f = frame.expect("a frame message");
    assert_eq!(f.get::<u64>("track-id").unwrap(), 1);
    assert_eq!(f.get::<u32>("frame-width").unwrap(), 160);
    assert_eq!(f.get::<u32>("frame-height").unwrap(), 120);
}

#[test]
fn a_buffer_shorter_than_its_caps_is_passed_on_with_one_warning() {
    let mut r = rig(
        VideoFormat::Gray8,
        W,
        H,
        &[("init-box", init_box_for(0).to_value())],
    );
    r.push_scene(0);
    for i in 1..3 {
        // half a frame: a broken upstream
        let short = gst::Buffer::from_mut_slice(vec![0u8; (W * H / 2) as usize]);
        let mut short = short;
        short
            .get_mut()
            .unwrap()
            .set_pts(gst::ClockTime::from_mseconds(33 * i));
        r.h.push(short).unwrap();
        let out = r.h.pull().unwrap();
        assert!(rois(&out, W, H).is_empty());
    }
    for i in 3..6 {
        r.push_scene(i);
    }
    let c = drain(&r.bus);
    assert!(c.errors.is_empty(), "{:?}", c.errors);
    assert_eq!(
        c.warnings.len(),
        1,
        "one warning for both: {:?}",
        c.warnings
    );
    assert!(c.warnings[0].contains("does not hold"), "{}", c.warnings[0]);
    assert_eq!(c.frames.len(), 6);
    assert_eq!(c.frames[1].skipped, Some(SkipReason::Corrupted));
    assert_eq!(c.frames[1].state, SparseTrackerState::Tracking);
    assert!(c.frames[1].bbox.is_some(), "tracking, never with a NaN box");
    assert!(c.frames[5].bbox.is_some() && c.frames[5].skipped.is_none());
}

#[test]
fn a_detected_track_has_mot_rows_from_the_frame_its_detection_came() {
    let dir = tempfile::tempdir().unwrap();
    let mot = dir.path().join("mot.txt");
    let mut r = rig(
        VideoFormat::Gray8,
        W,
        H,
        &[
            ("max-targets", 4u32.to_value()),
            ("probation-frames", 3u32.to_value()),
            ("results-location", mot.display().to_string().to_value()),
        ],
    );
    for i in 0..8u32 {
        let g = scene(W, H, target_at(i).0, target_at(i).1, TS);
        let mut b = buffer(&r.info, &g, i as u64);
        if i == 0 {
            let (x, y) = target_at(0);
            let mut m =
                VideoRegionOfInterestMeta::add(b.get_mut().unwrap(), "object", (x, y, TS, TS));
            m.set_id(7);
        }
        r.h.push(b).unwrap();
        r.h.pull().unwrap();
    }
    let c = drain(&r.bus);
    assert!(c.errors.is_empty(), "{:?}", c.errors);
    let rows = mot_rows(&mot);
    let frames: Vec<u64> = rows.iter().filter(|r| r.1 == 1).map(|r| r.0).collect();
    assert_eq!(frames, (1..=8).collect::<Vec<_>>(), "{rows:?}");
}
