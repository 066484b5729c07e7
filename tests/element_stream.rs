// SPDX-License-Identifier: MIT OR Apache-2.0
//! Stream events while tracking and while lost: caps renegotiation (size up and down, every
//! format change), flushing seeks, segment seeks, reverse playback, a new STREAM_START, GAP,
//! buffers without PTS or with DISCONT, CORRUPTED buffers, GAP buffers (videorate's repeats),
//! interlaced caps, EOS before any box.

mod element_support;

use element_support::*;
use gst::prelude::*;
use gst_video::VideoFormat;

use gstsparsetrack::sparsetracker::{
    SkipReason, SparseTrackerState, TargetSource, TrackerEventKind,
};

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
    assert!(b.w < 28.0 && b.w > 20.0, "box rescaled: {b:?}");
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

/// The scene of frame `i` woven with that of frame `i + 3` on the odd lines (a target that
/// moved between the two fields), or, `doubled`, its even lines (frame `i`) each twice.
fn woven(i: u32, doubled: bool) -> Vec<u8> {
    let (tx, ty) = target_at(i);
    let (nx, ny) = target_at(i + 3);
    let (top, bottom) = (scene(W, H, tx, ty, TS), scene(W, H, nx, ny, TS));
    let w = W as usize;
    (0..H as usize)
        .flat_map(|y| {
            let (src, row) = match (y % 2, doubled) {
                (0, _) => (&top, y),
                (_, true) => (&top, y - 1),
                _ => (&bottom, y),
            };
            src[row * w..(row + 1) * w].to_vec()
        })
        .collect()
}

/// One ROI meta as `rois` reads it.
type Roi = (u32, u32, u32, u32, i32, i32, String);

fn interlaced_info(mode: gst_video::VideoInterlaceMode) -> gst_video::VideoInfo {
    init();
    gst_video::VideoInfo::builder(VideoFormat::Gray8, W, H)
        .interlace_mode(mode)
        .build()
        .unwrap()
}

/// The ROIs of `frames` through a rig whose caps are `info` (progressive when `None`); every
/// buffer flagged INTERLACED when `flag`.
fn rois_of(
    info: Option<gst_video::VideoInfo>,
    frames: &[Vec<u8>],
    flag: bool,
) -> (Vec<Vec<Roi>>, Collected) {
    let mut r = rig(
        VideoFormat::Gray8,
        W,
        H,
        &[("init-box", boxed(&init_box_for(0)))],
    );
    if let Some(info) = info {
        r.info = info;
        r.h.set_src_caps(r.info.to_caps().unwrap());
    }
    let out = frames
        .iter()
        .enumerate()
        .map(|(i, g)| {
            let mut b = buffer(&r.info, g, i as u64);
            if flag {
                let interlaced = gst_video::VideoBufferFlags::INTERLACED.bits();
                b.get_mut()
                    .unwrap()
                    .set_flags(gst::BufferFlags::from_bits_retain(interlaced));
            }
            r.h.push(b).unwrap();
            rois(&r.h.pull().unwrap(), W, H)
        })
        .collect();
    (out, drain(&r.bus))
}

#[test]
fn interlaced_frames_are_tracked_on_their_top_field_with_one_warning() {
    // an analogue thermal camera's capture card: both fields woven in each buffer, the target
    // moved between them
    let woven_frames: Vec<Vec<u8>> = (0..8).map(|i| woven(i, false)).collect();
    let doubled: Vec<Vec<u8>> = (0..8).map(|i| woven(i, true)).collect();
    let interleaved = interlaced_info(gst_video::VideoInterlaceMode::Interleaved);
    let (got, c) = rois_of(Some(interleaved), &woven_frames, false);
    // the boxes of the progressive frames made of the top field, lines doubled
    let (expected, _) = rois_of(None, &doubled, false);
    assert_eq!(got, expected);
    assert!(got.iter().all(|r| r.len() == 1));
    assert_eq!(c.warnings.len(), 1, "{:?}", c.warnings);
    assert!(
        c.warnings[0].contains("interlace-mode=interleaved")
            && c.warnings[0].contains("top field")
            && c.warnings[0].contains("deinterlace"),
        "{:?}",
        c.warnings
    );
    assert!(c.errors.is_empty());
    assert!(centre_err(c.frames.last().unwrap(), 7) < 5.0);
    // mixed caps: a buffer flagged INTERLACED is a woven frame, an unflagged one a picture
    let mixed = interlaced_info(gst_video::VideoInterlaceMode::Mixed);
    assert_eq!(
        rois_of(Some(mixed.clone()), &woven_frames, true).0,
        expected
    );
    let (as_is, _) = rois_of(None, &woven_frames, false);
    assert_eq!(rois_of(Some(mixed), &woven_frames, false).0, as_is);
}

#[test]
fn eos_before_any_target_warns_once_and_is_no_error() {
    init();
    let p = gst::parse::launch(
        "videotestsrc num-buffers=5 ! video/x-raw,width=64,height=48 ! sparsetracker post-messages=true ! fakesink",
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
    assert!(c.errors.is_empty(), "{:?}", c.errors);
    assert_eq!(c.warnings.len(), 1, "{:?}", c.warnings);
    assert!(
        c.warnings[0].contains("nothing was tracked"),
        "{:?}",
        c.warnings
    );
}

#[test]
fn strict_makes_a_run_that_tracked_nothing_an_error() {
    init();
    let p = gst::parse::launch(
        "videotestsrc num-buffers=5 ! video/x-raw,width=64,height=48 ! sparsetracker strict=true ! fakesink",
    )
    .unwrap()
    .downcast::<gst::Pipeline>()
    .unwrap();
    let c = run_pipeline_to_end(&p);
    assert_eq!(c.errors.len(), 1, "{:?}", c.errors);
    assert!(
        c.errors[0].contains("nothing was tracked"),
        "{:?}",
        c.errors
    );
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
    // the message of the corrupted buffer says so: skipped, the track unchanged, where it
    // was last tracked (never `tracking` with a NaN box)
    let m = &c.frames[2];
    assert_eq!(m.skipped, Some(SkipReason::Corrupted));
    assert_eq!(m.bbox, c.frames[1].bbox);
    assert!(m.bbox.is_some());
    assert_eq!((m.state, m.track_id), (SparseTrackerState::Tracking, 1));
    assert!(c
        .frames
        .iter()
        .enumerate()
        .all(|(i, f)| i == 2 || f.skipped.is_none()));
    assert!(!c.events.iter().any(|e| e.kind == TrackerEventKind::Lost));
    let last = c.frames.last().unwrap();
    assert_eq!(last.state, SparseTrackerState::Tracking);
    assert!(centre_err(last, 7) < 5.0, "{last:?}");
}

/// The scene of frame `i` flagged GAP, as `videorate` repeats a picture, at frame `at`'s PTS.
fn repeat_of(r: &Rig, i: u32, at: u64) -> gst::Buffer {
    let mut b = picture_of(r, i, at);
    b.get_mut().unwrap().set_flags(gst::BufferFlags::GAP);
    b
}

/// The scene of frame `i` at frame `at`'s PTS, without any flag.
fn picture_of(r: &Rig, i: u32, at: u64) -> gst::Buffer {
    let (tx, ty) = target_at(i);
    buffer(&r.info, &scene(W, H, tx, ty, TS), at)
}

#[test]
fn gap_buffers_repeat_the_last_boxes_untracked() {
    for max_targets in [1u32, 2] {
        let mut r = rig(
            VideoFormat::Gray8,
            W,
            H,
            &[
                ("init-box", boxed(&init_box_for(0))),
                ("draw", true.to_value()),
                ("max-targets", max_targets.to_value()),
            ],
        );
        // before any target there is nothing to repeat, and init-box waits for a real frame
        r.h.push(repeat_of(&r, 0, 0)).unwrap();
        assert!(rois(&r.h.pull().unwrap(), W, H).is_empty());
        r.push_scene(0);
        let tracked = r.push_scene(1);
        // frame 1's picture again (videorate's duplicate), then frame 3 two frames later
        r.h.push(repeat_of(&r, 1, 2)).unwrap();
        let repeated = r.h.pull().unwrap();
        let last = r.push_scene(3);
        let c = drain(&r.bus);
        assert_eq!(c.errors.len(), 0);
        let (first, before, gap, after) = (&c.frames[0], &c.frames[2], &c.frames[3], &c.frames[4]);
        assert_eq!(first.skipped, Some(SkipReason::Gap));
        assert_eq!((first.state, first.bbox), (SparseTrackerState::Idle, None));
        // the repeat carries the boxes, metas and drawing of the picture it repeats
        assert_eq!(
            gap.skipped,
            Some(SkipReason::Gap),
            "max-targets {max_targets}"
        );
        assert_eq!((gap.bbox, gap.state), (before.bbox, before.state));
        assert!(gap.bbox.is_some());
        assert_eq!(gap.targets, before.targets);
        let roi = rois(&repeated, W, H);
        assert_eq!(roi.len(), 1);
        assert_eq!(roi, rois(&tracked, W, H));
        assert_eq!(
            repeated.map_readable().unwrap().as_slice(),
            tracked.map_readable().unwrap().as_slice(),
            "the same box drawn"
        );
        // and the next picture is tracked, two frames on
        assert_eq!(after.skipped, None);
        assert!(centre_err(after, 3) < 5.0, "{after:?}");
        assert_eq!(rois(&last, W, H).len(), 1);
        assert!(c.events_of(TrackerEventKind::Lost).is_empty());
    }
}

#[test]
fn unflagged_repeats_carry_the_last_boxes_untracked() {
    for max_targets in [1u32, 2] {
        let mut r = rig(
            VideoFormat::Gray8,
            W,
            H,
            &[
                ("init-box", boxed(&init_box_for(0))),
                ("max-targets", max_targets.to_value()),
            ],
        );
        r.push_scene(0);
        r.push_scene(1);
        // frame 1's picture again without the GAP flag (a stalled source), twice
        for at in [2, 3] {
            r.h.push(picture_of(&r, 1, at)).unwrap();
            r.h.pull().unwrap();
        }
        r.push_scene(4);
        let c = drain(&r.bus);
        let (before, repeats, after) = (&c.frames[1], &c.frames[2..4], &c.frames[4]);
        for m in repeats {
            assert_eq!(
                m.skipped,
                Some(SkipReason::Repeat),
                "max-targets {max_targets}"
            );
            assert_eq!((m.bbox, m.state), (before.bbox, before.state));
            assert_eq!(m.targets, before.targets);
        }
        assert!(before.bbox.is_some());
        // the next picture is tracked, three frames on
        assert_eq!(after.skipped, None);
        assert!(centre_err(after, 4) < 5.0, "{after:?}");
    }

    // what is tracked all the same: a repeat flagged DISCONT, the same picture after a new
    // segment, a repeat a target request lands on, and every repeat with skip-repeats=false
    let mut r = rig(
        VideoFormat::Gray8,
        W,
        H,
        &[("init-box", boxed(&init_box_for(0)))],
    );
    r.push_scene(0);
    r.push_scene(1);
    let mut b = picture_of(&r, 1, 2);
    b.get_mut().unwrap().set_flags(gst::BufferFlags::DISCONT);
    r.h.push(b).unwrap();
    r.h.pull().unwrap();
    r.h.push_event(gst::event::Segment::new(&gst::FormattedSegment::<
        gst::ClockTime,
    >::new()));
    r.h.push(picture_of(&r, 1, 3)).unwrap();
    r.h.pull().unwrap();
    let (x, y) = target_at(1);
    r.elem.emit_by_name::<()>(
        "set-target",
        &[&(x as f64), &(y as f64), &(TS as f64), &(TS as f64)],
    );
    r.h.push(picture_of(&r, 1, 4)).unwrap();
    r.h.pull().unwrap();
    r.elem.set_property("skip-repeats", false);
    r.h.push(picture_of(&r, 1, 5)).unwrap();
    r.h.pull().unwrap();
    // and, back on, a picture tracked while it was off is not taken for the last one: the
    // next picture is tracked, its repeat skipped
    r.elem.set_property("skip-repeats", true);
    for at in [6, 7] {
        r.h.push(picture_of(&r, 1, at)).unwrap();
        r.h.pull().unwrap();
    }
    let c = drain(&r.bus);
    let skipped: Vec<_> = c.frames.iter().map(|m| m.skipped).collect();
    assert_eq!(
        skipped,
        [
            None,
            None,
            None,
            None,
            None,
            None,
            None,
            Some(SkipReason::Repeat)
        ]
    );
    assert_eq!(c.events_of(TrackerEventKind::Acquired).len(), 2);
    assert!(c.frames.iter().all(|m| m.bbox.is_some()));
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

/// Frames of the synthetic scene with the target gone (flat background only).
fn push_empty(r: &mut Rig, w: u32, h: u32, i: u64, info: &gst_video::VideoInfo) {
    let g = scene(w, h, w + 10, h + 10, TS);
    r.h.push(buffer(info, &g, i)).unwrap();
    r.h.pull().unwrap();
}

#[test]
fn caps_renegotiation_while_lost_and_through_every_format() {
    let mut r = rig(
        VideoFormat::Gray8,
        W,
        H,
        &[
            ("init-box", init_box_for(0).to_value()),
            // the empty frames are the same picture: tracked, so that the track is lost
            ("skip-repeats", false.to_value()),
        ],
    );
    for i in 0..3 {
        r.push_scene(i);
    }
    // the target leaves: lost after lost-frames low-confidence frames
    let info = r.info.clone();
    for i in 3..15 {
        push_empty(&mut r, W, H, i, &info);
    }
    assert_eq!(
        r.elem.property::<SparseTrackerState>("state"),
        SparseTrackerState::Lost
    );
    drain(&r.bus);
    // size up and down while lost: a resized message each, the same track id, no error
    for (k, (w, h)) in [(2 * W, 2 * H), (W / 2 + 1, H / 2 + 1), (W, H)]
        .into_iter()
        .enumerate()
    {
        let info = gst_video::VideoInfo::builder(VideoFormat::Gray8, w, h)
            .fps(gst::Fraction::new(30, 1))
            .build()
            .unwrap();
        r.h.set_src_caps(info.to_caps().unwrap());
        push_empty(&mut r, w, h, 20 + k as u64, &info);
        let c = drain(&r.bus);
        assert!(c.errors.is_empty());
        let resized: Vec<_> = c
            .events
            .iter()
            .filter(|e| e.kind == TrackerEventKind::Resized)
            .collect();
        assert_eq!(resized.len(), 1, "{w}x{h}: {:?}", c.events);
        assert_eq!((resized[0].frame_width, resized[0].frame_height), (w, h));
        assert!(c.events.iter().all(|e| e.track_id == 1), "{:?}", c.events);
    }
    // while tracking, through every format at the same size: tracking goes on, no resize
    r.elem.set_property("init-box", init_box_for(30));
    // the target goes right and back (frames 30 to 75 of the clip), so it stays in the picture
    // through all the formats
    let frame_of = |k: usize| 30 + (k % 90).min(90 - k % 90) as u32;
    for (k, &format) in ALL_FORMATS.iter().enumerate() {
        let i = frame_of(k);
        let info = info_of(format, W, H);
        r.h.set_src_caps(info.to_caps().unwrap());
        let (tx, ty) = target_at(i);
        r.h.push(buffer(&info, &scene(W, H, tx, ty, TS), i as u64))
            .unwrap();
        let out = r.h.pull().unwrap();
        assert_eq!(rois(&out, W, H).len(), 1, "{format:?}");
    }
    let c = drain(&r.bus);
    assert!(c.errors.is_empty());
    assert!(!c.events.iter().any(|e| e.kind == TrackerEventKind::Resized));
    let last = c.frames.last().unwrap();
    assert!(
        centre_err(last, frame_of(ALL_FORMATS.len() - 1)) < 5.0,
        "{last:?}"
    );
}

fn info_of(format: VideoFormat, w: u32, h: u32) -> gst_video::VideoInfo {
    gst_video::VideoInfo::builder(format, w, h)
        .fps(gst::Fraction::new(30, 1))
        .build()
        .unwrap()
}

/// Waits (without a time budget of its own) until a seek or state change has completed.
fn settle(p: &gst::Pipeline) {
    let (res, _, _) = p.state(gst::ClockTime::from_seconds(30));
    res.expect("state change completes");
}

#[test]
fn flushing_seeks_in_a_loop_while_playing() {
    init();
    let p = gst::parse::launch(
        "videotestsrc pattern=ball num-buffers=400 ! video/x-raw,format=I420,width=96,height=72 \
         ! sparsetracker post-messages=true init-box=30,20,24,24 particles=40 ! fakesink sync=false",
    )
    .unwrap()
    .downcast::<gst::Pipeline>()
    .unwrap();
    let bus = p.bus().unwrap();
    p.set_state(gst::State::Playing).unwrap();
    settle(&p);
    let mut c = Collected::default();
    for i in 0..40u64 {
        let to = gst::ClockTime::from_mseconds((i % 7) * 100);
        assert!(
            p.seek_simple(gst::SeekFlags::FLUSH | gst::SeekFlags::ACCURATE, to)
                .is_ok(),
            "seek {i}"
        );
        settle(&p);
        while let Some(m) = bus.pop() {
            collect(&mut c, &m);
        }
    }
    for m in bus.iter_timed(gst::ClockTime::from_seconds(60)) {
        collect(&mut c, &m);
        if matches!(
            m.view(),
            gst::MessageView::Eos(_) | gst::MessageView::Error(_)
        ) {
            break;
        }
    }
    p.set_state(gst::State::Null).unwrap();
    assert!(c.errors.is_empty(), "{:?}", c.errors);
    assert!(c.warnings.is_empty(), "{:?}", c.warnings);
    // each flush re-initialises the same track from its last box; nothing else starts one
    let acquired: Vec<_> = c
        .events
        .iter()
        .filter(|e| e.kind == TrackerEventKind::Acquired)
        .collect();
    assert!(acquired.len() > 1, "{:?}", c.events);
    assert!(acquired.iter().all(|e| e.track_id == 1
        && matches!(e.source, Some(TargetSource::Flush | TargetSource::InitBox))));
    assert!(acquired
        .iter()
        .any(|e| e.source == Some(TargetSource::Flush)));
    for m in &c.frames {
        if let Some(b) = m.bbox {
            assert!(b.x >= 0.0 && b.y >= 0.0 && b.x + b.w <= 96.0 && b.y + b.h <= 72.0);
        }
    }
}

#[test]
fn a_segment_seek_ends_with_segment_done() {
    init();
    let p = gst::parse::launch(
        "videotestsrc pattern=ball ! video/x-raw,format=GRAY8,width=96,height=72 \
         ! sparsetracker post-messages=true init-box=30,20,24,24 particles=40 ! fakesink sync=false",
    )
    .unwrap()
    .downcast::<gst::Pipeline>()
    .unwrap();
    let bus = p.bus().unwrap();
    p.set_state(gst::State::Paused).unwrap();
    settle(&p);
    p.seek(
        1.0,
        gst::SeekFlags::FLUSH | gst::SeekFlags::SEGMENT,
        gst::SeekType::Set,
        gst::ClockTime::ZERO,
        gst::SeekType::Set,
        gst::ClockTime::from_mseconds(500),
    )
    .unwrap();
    settle(&p);
    p.set_state(gst::State::Playing).unwrap();
    let mut c = Collected::default();
    let mut done = false;
    for m in bus.iter_timed(gst::ClockTime::from_seconds(60)) {
        collect(&mut c, &m);
        match m.view() {
            gst::MessageView::SegmentDone(_) => {
                done = true;
                break;
            }
            gst::MessageView::Eos(_) | gst::MessageView::Error(_) => break,
            _ => (),
        }
    }
    p.set_state(gst::State::Null).unwrap();
    assert!(done, "no SEGMENT_DONE");
    assert!(c.errors.is_empty(), "{:?}", c.errors);
    let last = c.frames.last().unwrap();
    assert!(last.timestamp.unwrap() < gst::ClockTime::from_mseconds(500));
    assert!(c
        .frames
        .iter()
        .all(|m| m.state == SparseTrackerState::Tracking));
}

#[test]
fn reverse_playback_tracks_backwards_with_rising_running_time() {
    let mut r = rig(
        VideoFormat::Gray8,
        W,
        H,
        &[("init-box", init_box_for(20).to_value())],
    );
    let mut seg = gst::FormattedSegment::<gst::ClockTime>::new();
    seg.set_rate(-1.0);
    seg.set_start(gst::ClockTime::ZERO);
    seg.set_stop(gst::ClockTime::from_mseconds(21 * 33));
    r.h.push_event(gst::event::Segment::new(&seg));
    for i in (0..=20).rev() {
        r.push_scene(i);
    }
    let c = drain(&r.bus);
    assert!(c.errors.is_empty());
    assert_eq!(c.frames.len(), 21);
    let rt: Vec<_> = c.frames.iter().map(|m| m.running_time.unwrap()).collect();
    assert!(rt.windows(2).all(|w| w[0] < w[1]), "{rt:?}");
    for (m, i) in c.frames.iter().zip((0..=20).rev()) {
        assert!(centre_err(m, i) < 5.0, "frame {i}: {m:?}");
    }
}

/// Makes a 30-frame H.264 MP4 and a JPEG sequence of a moving ball in `dir`.
fn make_clips(dir: &std::path::Path) -> (std::path::PathBuf, std::path::PathBuf) {
    init();
    let mp4 = dir.join("clip.mp4");
    let jpegs = dir.join("jpeg");
    std::fs::create_dir_all(&jpegs).unwrap();
    for line in [
        format!(
            "videotestsrc pattern=ball num-buffers=30 ! video/x-raw,width=160,height=120,framerate=30/1 \
             ! x264enc speed-preset=ultrafast key-int-max=10 ! mp4mux faststart=true ! filesink location={}",
            mp4.display()
        ),
        format!(
            "videotestsrc pattern=ball num-buffers=20 ! video/x-raw,width=160,height=120,framerate=30/1 \
             ! jpegenc ! multifilesink location={}/%03d.jpg",
            jpegs.display()
        ),
    ] {
        let p = gst::parse::launch(&line)
            .unwrap()
            .downcast::<gst::Pipeline>()
            .unwrap();
        run_pipeline(&p);
    }
    (mp4, jpegs)
}

/// Flips bytes in the second half of `data` (every 97th byte), keeping the headers intact.
fn garble(data: &mut [u8]) {
    let n = data.len();
    for i in (n / 2..n).step_by(97) {
        data[i] ^= 0x5a;
    }
}

/// Every box reported inside the 160x120 frame, no tracker failure, and any error posted by
/// another element than ours.
fn assert_decoder_errors_only(c: &Collected, what: &str) {
    for e in &c.errors {
        assert!(!e.starts_with("sparsetracker"), "{what}: {e}");
    }
    assert!(
        !c.events.iter().any(|e| e.kind == TrackerEventKind::Error),
        "{what}: tracker failed: {:?}",
        c.events
    );
    for m in &c.frames {
        if let Some(b) = m.bbox {
            assert!(
                b.x >= 0.0 && b.y >= 0.0 && b.x + b.w <= 160.0 && b.y + b.h <= 120.0,
                "{what}: {m:?}"
            );
            assert!(b.w >= 4.0 && b.h >= 4.0, "{what}: {m:?}");
        }
    }
}

#[test]
fn truncated_and_garbled_files_through_decodebin_are_the_decoders_problem() {
    let dir = tempfile::tempdir().unwrap();
    let (mp4, jpegs) = make_clips(dir.path());
    let original = std::fs::read(&mp4).unwrap();
    let damaged = dir.path().join("damaged.mp4");
    let run = |path: &std::path::Path| {
        let p = gst::parse::launch(&format!(
            "filesrc location={} ! decodebin ! videoconvert ! video/x-raw,format=I420 \
             ! sparsetracker post-messages=true init-box=60,40,40,40 particles=40 ! fakesink",
            path.display()
        ))
        .unwrap()
        .downcast::<gst::Pipeline>()
        .unwrap();
        run_pipeline_to_end(&p)
    };
    let clean = run(&mp4);
    assert!(clean.errors.is_empty(), "{:?}", clean.errors);
    assert_eq!(clean.frames.len(), 30);
    for (what, bytes) in [
        (
            "truncated to 60 %",
            original[..original.len() * 6 / 10].to_vec(),
        ),
        (
            "truncated to 95 %",
            original[..original.len() * 95 / 100].to_vec(),
        ),
        ("garbled", {
            let mut v = original.clone();
            garble(&mut v);
            v
        }),
    ] {
        std::fs::write(&damaged, &bytes).unwrap();
        let c = run(&damaged);
        println!("{what}: {} frames, errors {:?}", c.frames.len(), c.errors);
        assert_decoder_errors_only(&c, what);
        // the damage is past the headers: frames up to it reach the tracker and are tracked
        assert!(
            c.frames.iter().filter(|m| m.bbox.is_some()).count() >= 10,
            "{what}"
        );
    }
    // a JPEG sequence with one truncated and one garbled frame
    let frame = |i: u32| jpegs.join(format!("{i:03}.jpg"));
    let f5 = std::fs::read(frame(5)).unwrap();
    std::fs::write(frame(5), &f5[..f5.len() / 2]).unwrap();
    let mut f9 = std::fs::read(frame(9)).unwrap();
    garble(&mut f9);
    std::fs::write(frame(9), &f9).unwrap();
    let p = gst::parse::launch(&format!(
        "multifilesrc location={}/%03d.jpg caps=image/jpeg,framerate=30/1 ! decodebin \
         ! videoconvert ! video/x-raw,format=I420 \
         ! sparsetracker post-messages=true init-box=60,40,40,40 particles=40 ! fakesink",
        jpegs.display()
    ))
    .unwrap()
    .downcast::<gst::Pipeline>()
    .unwrap();
    let c = run_pipeline_to_end(&p);
    println!("jpeg: {} frames, errors {:?}", c.frames.len(), c.errors);
    assert_decoder_errors_only(&c, "jpeg sequence");
    assert!(c.frames.len() >= 5, "frames before the damage are tracked");
}
