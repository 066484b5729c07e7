// SPDX-License-Identifier: MIT OR Apache-2.0
//! Live sources: the element answers the latency query, and a buffer that reaches it more
//! than `max-lateness` late on a live source is passed on untracked (`skipped=late`), so a
//! tracker that cannot keep up tracks a later frame instead of every frame later and later.
//! The policy is tested with a test clock the test moves, never with wall-clock time.

mod element_support;

use element_support::*;
use gst::prelude::*;
use gst_check::Harness;
use gst_video::VideoFormat;

use gstsparsetrack::sparsetracker::{SkipReason, SparseTrackerState, TrackerEventKind};

#[test]
fn the_latency_query_is_answered_on_a_live_pipeline() {
    init();
    let p = gst::parse::launch(
        "videotestsrc is-live=true pattern=ball ! video/x-raw,format=I420,width=96,height=72,framerate=30/1 \
         ! sparsetracker post-messages=true name=t init-box=30,20,24,24 particles=20 ! fakesink sync=true",
    )
    .unwrap()
    .downcast::<gst::Pipeline>()
    .unwrap();
    p.set_state(gst::State::Playing).unwrap();
    let (res, _, _) = p.state(gst::ClockTime::from_seconds(10));
    res.unwrap();
    let t = p.by_name("t").unwrap();
    let mut q = gst::query::Latency::new();
    assert!(t.static_pad("src").unwrap().query(&mut q));
    let (live, min, _max) = q.result();
    p.set_state(gst::State::Null).unwrap();
    assert!(live);
    // videotestsrc reports one frame; the tracker works in place and adds nothing
    assert_eq!(min, gst::ClockTime::SECOND / 30);
}

/// A harness whose clock the test sets; upstream answers the latency query as `live`.
fn clocked_rig(props: &[(&str, gst::glib::Value)], live: bool) -> Rig {
    init();
    let elem = gst::ElementFactory::make("sparsetracker")
        .property("particles", 60u32)
        .property("post-messages", true)
        .property("seed", 3u64)
        .build()
        .unwrap();
    for (k, v) in props {
        elem.set_property_from_value(k, v);
    }
    let bus = gst::Bus::new();
    elem.set_bus(Some(&bus));
    let mut h = Harness::with_element(&elem, Some("sink"), Some("src"));
    h.use_testclock();
    let latency = gst::ClockTime::from_mseconds(33);
    // upstream's answer to the latency query, live or not
    h.srcpad()
        .unwrap()
        .add_probe(gst::PadProbeType::QUERY_UPSTREAM, move |_, info| {
            if let Some(gst::PadProbeData::Query(q)) = info.data.as_mut() {
                if let gst::QueryViewMut::Latency(l) = q.view_mut() {
                    l.set(live, latency, gst::ClockTime::NONE);
                    return gst::PadProbeReturn::Handled;
                }
            }
            gst::PadProbeReturn::Ok
        });
    h.play();
    let info = info(VideoFormat::Gray8, W, H);
    h.set_src_caps(info.to_caps().unwrap());
    Rig { h, bus, elem, info }
}

/// Pushes scene frame `i` stamped `pts_ms` with the clock at `now_ms` (the test clock only
/// moves forward).
fn push_at(r: &mut Rig, i: u32, pts_ms: u64, now_ms: u64) -> gst::Buffer {
    r.h.set_time(gst::ClockTime::from_mseconds(now_ms)).unwrap();
    let (tx, ty) = target_at(i);
    let mut b = buffer(&r.info, &scene(W, H, tx, ty, TS), 0);
    b.get_mut()
        .unwrap()
        .set_pts(gst::ClockTime::from_mseconds(pts_ms));
    r.h.push(b).unwrap();
    r.h.pull().unwrap()
}

#[test]
fn buffers_too_late_on_a_live_source_pass_untracked_and_tracking_catches_up() {
    let mut r = clocked_rig(&[("init-box", init_box_for(0).to_value())], true);
    // on time: frame i arrives at its running time + upstream latency (33 ms)
    for i in 0..3 {
        let pts = i as u64 * 33;
        assert_eq!(rois(&push_at(&mut r, i, pts, pts + 33), W, H).len(), 1);
    }
    // the tracker fell behind: frames 3 and 4 arrive 400 ms late, beyond max-lateness (100 ms)
    for i in 3..5 {
        let pts = i as u64 * 33;
        let out = push_at(&mut r, i, pts, pts + 33 + 400);
        assert!(
            rois(&out, W, H).is_empty(),
            "frame {i} tracked although late"
        );
    }
    // meanwhile the live source went on: its next frame is stamped 566 ms; 60 ms late is
    // within max-lateness, and the one after is on time again
    assert_eq!(rois(&push_at(&mut r, 5, 566, 566 + 33 + 60), W, H).len(), 1);
    assert_eq!(rois(&push_at(&mut r, 6, 666, 666 + 33), W, H).len(), 1);
    let c = drain(&r.bus);
    assert!(c.errors.is_empty() && c.warnings.is_empty());
    let skipped: Vec<_> = c.frames.iter().map(|m| m.skipped).collect();
    assert_eq!(
        skipped,
        [
            None,
            None,
            None,
            Some(SkipReason::Late),
            Some(SkipReason::Late),
            None,
            None
        ]
    );
    // a skipped buffer keeps the track: same id, no lost/reacquired, the last tracked box
    for m in &c.frames[3..5] {
        assert_eq!((m.state, m.track_id), (SparseTrackerState::Tracking, 1));
        assert_eq!(m.bbox, c.frames[2].bbox);
    }
    assert_eq!(
        c.events.iter().map(|e| e.kind).collect::<Vec<_>>(),
        [TrackerEventKind::Acquired]
    );
    assert!(centre_err(c.frames.last().unwrap(), 6) < 5.0);
}

#[test]
fn a_target_given_on_a_late_buffer_starts_on_the_next_timely_one() {
    let mut r = clocked_rig(&[], true);
    push_at(&mut r, 0, 0, 33);
    r.elem.set_property("init-box", init_box_for(1));
    assert!(rois(&push_at(&mut r, 1, 33, 33 + 33 + 500), W, H).is_empty());
    assert_eq!(rois(&push_at(&mut r, 1, 566, 566 + 33), W, H).len(), 1);
    let c = drain(&r.bus);
    let acquired: Vec<_> = c
        .events
        .iter()
        .filter(|e| e.kind == TrackerEventKind::Acquired)
        .collect();
    assert_eq!(acquired.len(), 1);
    assert_eq!(acquired[0].frame, 3);
}

#[test]
fn every_buffer_is_tracked_when_not_live_or_with_max_lateness_off() {
    for (live, props) in [
        (false, vec![]),
        (true, vec![("max-lateness", (-1i64).to_value())]),
    ] {
        let mut props = props;
        props.push(("init-box", init_box_for(0).to_value()));
        let mut r = clocked_rig(&props, live);
        for i in 0..4 {
            // every frame a second late
            let out = push_at(&mut r, i, i as u64 * 33, i as u64 * 33 + 1000);
            assert_eq!(rois(&out, W, H).len(), 1, "live={live} frame {i}");
        }
        let c = drain(&r.bus);
        assert!(c.frames.iter().all(|m| m.skipped.is_none()), "live={live}");
    }
}
