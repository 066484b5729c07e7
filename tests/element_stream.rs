// SPDX-License-Identifier: MIT OR Apache-2.0
//! Stream events while tracking and while lost: caps renegotiation (size up and down, every
//! format change), flushing seeks, segment seeks, reverse playback, a new STREAM_START, GAP,
//! buffers without PTS or with DISCONT, CORRUPTED buffers, EOS before any box.

mod element_support;

use element_support::*;
use gst::prelude::*;
use gst_video::VideoFormat;

use gstsparsetrack::sparsetracker::{SparseTrackerState, TargetSource, TrackerEventKind};

#[test]
fn caps_change_rescales_and_continues() {
    // 256x192 with a 48 px target, then 128x96 with the same scene at half scale
    let mut r = rig(
        VideoFormat::Gray8,
        2 * W,
        2 * H,
        &[("init-box", boxed("60,48,48,48"))],
    );
    for i in 0..3 {
        let (tx, ty) = target_at(i);
        let g = scene(2 * W, 2 * H, 2 * tx, 2 * ty, 2 * TS);
        r.h.push(buffer(&r.info, &g, i as u64)).unwrap();
        rois(&r.h.pull().unwrap(), 2 * W, 2 * H);
    }
    let (w2, h2) = (W, H);
    let info2 = info(VideoFormat::Gray8, w2, h2);
    r.h.set_src_caps(info2.to_caps().unwrap());
    for i in 3..8 {
        let (tx, ty) = target_at(i);
        let g = scene(w2, h2, tx, ty, TS);
        r.h.push(buffer(&info2, &g, i as u64)).unwrap();
        let out = r.h.pull().unwrap();
        let roi = rois(&out, w2, h2);
        assert_eq!(roi.len(), 1, "frame {i}");
        assert_eq!(roi[0].4, 1, "same track id");
        let (cx, cy) = (roi[0].0 + roi[0].2 / 2, roi[0].1 + roi[0].3 / 2);
        let (ex, ey) = (tx + TS / 2, ty + TS / 2);
        assert!(
            (cx as i32 - ex as i32).abs() <= 6 && (cy as i32 - ey as i32).abs() <= 6,
            "frame {i}: {roi:?}"
        );
    }
    let c = drain(&r.bus);
    let resized: Vec<_> = c
        .events
        .iter()
        .filter(|e| e.kind == TrackerEventKind::Resized)
        .collect();
    assert_eq!(resized.len(), 1);
    assert_eq!(resized[0].old_frame_size, Some((2 * W, 2 * H)));
    assert_eq!((resized[0].frame_width, resized[0].frame_height), (w2, h2));
    let b = resized[0].bbox.unwrap();
    assert!(b.width < 28.0 && b.width > 20.0, "box rescaled: {b:?}");
    assert!(c
        .events
        .iter()
        .any(|e| e.kind == TrackerEventKind::Acquired && e.source == Some(TargetSource::Resize)));
    // and a format change at the same size just goes on
    let info3 = info(VideoFormat::I420, w2, h2);
    r.h.set_src_caps(info3.to_caps().unwrap());
    let (tx, ty) = target_at(8);
    r.h.push(buffer(&info3, &scene(w2, h2, tx, ty, TS), 8))
        .unwrap();
    assert_eq!(rois(&r.h.pull().unwrap(), w2, h2).len(), 1);
}

#[test]
fn flush_reinitialises_from_the_last_box_and_new_stream_resets() {
    let mut r = rig(
        VideoFormat::Gray8,
        W,
        H,
        &[("init-box", boxed(&init_box_for(0)))],
    );
    for i in 0..4 {
        r.push_scene(i);
    }
    drain(&r.bus);
    r.h.push_event(gst::event::FlushStart::new());
    r.h.push_event(gst::event::FlushStop::new(true));
    r.h.push_event(gst::event::Segment::new(&gst::FormattedSegment::<
        gst::ClockTime,
    >::new()));
    let out = r.push_scene(4);
    assert_eq!(rois(&out, W, H)[0].4, 1);
    let c = drain(&r.bus);
    assert_eq!(c.events.len(), 1);
    assert_eq!(c.events[0].kind, TrackerEventKind::Acquired);
    assert_eq!(c.events[0].source, Some(TargetSource::Flush));
    assert_eq!(c.events[0].track_id, 1);
    // a new stream: reset, then init-box applies again with a new track id
    r.h.push_event(gst::event::StreamStart::new("another-stream"));
    r.h.push_event(gst::event::Segment::new(&gst::FormattedSegment::<
        gst::ClockTime,
    >::new()));
    let out = r.push_scene(0);
    assert_eq!(rois(&out, W, H)[0].4, 2);
    let c = drain(&r.bus);
    let kinds: Vec<_> = c.events.iter().map(|e| e.kind).collect();
    assert_eq!(kinds, [TrackerEventKind::Reset, TrackerEventKind::Acquired]);
}

#[test]
fn gap_discont_and_missing_timestamps_are_tolerated() {
    let mut r = rig(
        VideoFormat::Gray8,
        W,
        H,
        &[("init-box", boxed(&init_box_for(0)))],
    );
    r.push_scene(0);
    r.h.push_event(gst::event::Gap::builder(gst::ClockTime::from_mseconds(33)).build());
    let (tx, ty) = target_at(2);
    let mut b = buffer(&r.info, &scene(W, H, tx, ty, TS), 2);
    {
        let b = b.get_mut().unwrap();
        b.set_flags(gst::BufferFlags::DISCONT);
        b.set_pts(gst::ClockTime::NONE);
        b.set_duration(gst::ClockTime::NONE);
    }
    r.h.push(b).unwrap();
    let out = r.h.pull().unwrap();
    assert_eq!(rois(&out, W, H).len(), 1);
    let c = drain(&r.bus);
    assert_eq!(c.errors.len(), 0);
    let last = c.frames.last().unwrap();
    assert_eq!(
        (last.timestamp, last.running_time, last.duration),
        (None, None, None)
    );
}

#[test]
fn eos_before_any_target_is_no_error() {
    init();
    let p = gst::parse::launch(
        "videotestsrc num-buffers=5 ! video/x-raw,width=64,height=48 ! sparsetracker ! fakesink",
    )
    .unwrap()
    .downcast::<gst::Pipeline>()
    .unwrap();
    let c = run_pipeline(&p);
    assert_eq!(c.frames.len(), 5);
    assert!(c
        .frames
        .iter()
        .all(|m| m.state == SparseTrackerState::Idle && m.bbox.is_none()));
    assert!(c.warnings.is_empty());
}

#[test]
fn corrupted_buffers_pass_untracked_and_tracking_resumes() {
    let mut r = rig(
        VideoFormat::Gray8,
        W,
        H,
        &[("init-box", boxed(&init_box_for(0)))],
    );
    r.push_scene(0);
    r.push_scene(1);
    // a concealed frame: garbage pixels flagged CORRUPTED
    let mut b = buffer(&r.info, &vec![0u8; (W * H) as usize], 2);
    b.get_mut().unwrap().set_flags(gst::BufferFlags::CORRUPTED);
    r.h.push(b).unwrap();
    let out = r.h.pull().unwrap();
    assert!(rois(&out, W, H).is_empty(), "a corrupted buffer got a ROI");
    for i in 3..8 {
        r.push_scene(i);
    }
    let c = drain(&r.bus);
    assert_eq!(c.errors.len(), 0);
    let last = c.frames.last().unwrap();
    assert_eq!(last.state, SparseTrackerState::Tracking);
    assert!(centre_err(last, 7) < 5.0, "{last:?}");
}

#[test]
fn a_target_request_on_a_corrupted_buffer_waits_for_the_first_good_one() {
    let mut r = rig(
        VideoFormat::Gray8,
        W,
        H,
        &[("init-box", boxed(&init_box_for(0)))],
    );
    // the very first buffer, where init-box would apply, is a concealed frame
    let mut b = buffer(&r.info, &vec![0u8; (W * H) as usize], 0);
    b.get_mut().unwrap().set_flags(gst::BufferFlags::CORRUPTED);
    r.h.push(b).unwrap();
    assert!(rois(&r.h.pull().unwrap(), W, H).is_empty());
    let c = drain(&r.bus);
    assert!(
        !c.events
            .iter()
            .any(|e| e.kind == TrackerEventKind::Acquired),
        "templates were built from a corrupted buffer: {:?}",
        c.events
    );
    // the next good buffer starts the track, and it follows the target from there
    assert_eq!(rois(&r.push_scene(0), W, H).len(), 1);
    let c = drain(&r.bus);
    let acquired: Vec<_> = c
        .events
        .iter()
        .filter(|e| e.kind == TrackerEventKind::Acquired)
        .collect();
    assert_eq!(acquired.len(), 1);
    assert_eq!(acquired[0].frame, 2);
    for i in 1..6 {
        r.push_scene(i);
    }
    let c = drain(&r.bus);
    assert!(centre_err(c.frames.last().unwrap(), 5) < 5.0);
}
