// SPDX-License-Identifier: MIT OR Apache-2.0
//! The element's safety net, proved with test-only fault injection (`--features
//! fault-injection`, which adds a `fault-frames` property that makes the tracker panic at the
//! listed frames): a panic inside the tracker costs the track, never the stream. The pipeline
//! reaches EOS without an error, every buffer passes, the element posts a warning and a
//! `sparsetracker-error` message naming what failed, and re-initialises from the last good box.

use gst::prelude::*;
use gstsparsetrack::sparsetracker::{
    SkipReason, SparseTrackerState, TargetSource, TrackerEvent, TrackerEventKind, TrackerMessage,
};

fn init() {
    static INIT: std::sync::Once = std::sync::Once::new();
    INIT.call_once(|| {
        gst::init().unwrap();
        gstsparsetrack::plugin_register_static().unwrap();
    });
}

#[derive(Default)]
struct Run {
    frames: Vec<TrackerMessage>,
    events: Vec<TrackerEvent>,
    warnings: Vec<String>,
    errors: Vec<String>,
    buffers: usize,
}

fn run(fault_frames: &str) -> Run {
    init();
    let p = gst::parse::launch(&format!(
        "videotestsrc pattern=ball num-buffers=30 ! video/x-raw,format=I420,width=160,height=120 \
         ! sparsetracker post-messages=true name=t init-box=60,40,40,40 particles=80 seed=1 fault-frames={fault_frames} \
         ! fakesink name=sink signal-handoffs=true"
    ))
    .unwrap()
    .downcast::<gst::Pipeline>()
    .unwrap();
    let count = std::sync::Arc::new(std::sync::atomic::AtomicUsize::new(0));
    let c = count.clone();
    p.by_name("sink")
        .unwrap()
        .connect("handoff", false, move |_| {
            c.fetch_add(1, std::sync::atomic::Ordering::SeqCst);
            None
        });
    let bus = p.bus().unwrap();
    p.set_state(gst::State::Playing).unwrap();
    let mut r = Run::default();
    for m in bus.iter_timed(gst::ClockTime::from_seconds(60)) {
        match m.view() {
            gst::MessageView::Eos(_) => break,
            gst::MessageView::Error(e) => {
                r.errors.push(e.error().to_string());
                break;
            }
            gst::MessageView::Warning(w) => r.warnings.push(w.error().to_string()),
            gst::MessageView::Element(e) => {
                if let Some(s) = e.structure() {
                    if let Ok(f) = TrackerMessage::try_from(s) {
                        r.frames.push(f);
                    } else if let Ok(ev) = TrackerEvent::try_from(s) {
                        r.events.push(ev);
                    }
                }
            }
            _ => (),
        }
    }
    p.set_state(gst::State::Null).unwrap();
    r.buffers = count.load(std::sync::atomic::Ordering::SeqCst);
    r
}

#[test]
fn a_panic_in_a_step_drops_the_track_and_recovers_from_the_last_good_box() {
    let r = run("5");
    assert!(r.errors.is_empty(), "pipeline error: {:?}", r.errors);
    assert_eq!(r.buffers, 30, "every buffer must pass");
    assert_eq!(r.frames.len(), 30);
    let errors: Vec<_> = r
        .events
        .iter()
        .filter(|e| e.kind == TrackerEventKind::Error)
        .collect();
    assert_eq!(errors.len(), 1, "{:?}", r.events);
    assert_eq!(errors[0].frame, 5);
    assert!(
        errors[0]
            .reason
            .as_deref()
            .is_some_and(|s| s.contains("fault injected at frame 5")),
        "{:?}",
        errors[0]
    );
    assert!(
        r.warnings.iter().any(|w| w.contains("Tracker failed")),
        "{:?}",
        r.warnings
    );
    // frame 5 is reported skipped, the track as it stood (where frame 4 tracked it); frame
    // 6 re-initialises from that box, same track id
    assert_eq!(r.frames[4].bbox, r.frames[3].bbox);
    assert_eq!(r.frames[4].state, SparseTrackerState::Tracking);
    assert_eq!(r.frames[4].skipped, Some(SkipReason::TrackerFailed));
    assert!(r.frames.iter().filter(|f| f.skipped.is_some()).count() == 1);
    let recovered = r
        .events
        .iter()
        .find(|e| e.kind == TrackerEventKind::Acquired && e.frame == 6)
        .expect("re-acquired at frame 6");
    assert_eq!(recovered.source, Some(TargetSource::Recovery));
    assert_eq!(recovered.track_id, r.frames[3].track_id);
    assert!(r.frames[5..]
        .iter()
        .all(|f| f.state == SparseTrackerState::Tracking && f.bbox.is_some()));
}

#[test]
fn a_panic_while_recovering_leaves_the_element_idle_and_the_stream_running() {
    let r = run("5,6");
    assert!(r.errors.is_empty(), "pipeline error: {:?}", r.errors);
    assert_eq!(r.buffers, 30);
    let frames: Vec<u64> = r
        .events
        .iter()
        .filter(|e| e.kind == TrackerEventKind::Error)
        .map(|e| e.frame)
        .collect();
    assert_eq!(frames, vec![5, 6]);
    assert!(r.frames[6..]
        .iter()
        .all(|f| f.state == SparseTrackerState::Idle && f.bbox.is_none()));
}

#[test]
fn a_panic_at_initialisation_is_caught_too() {
    let r = run("1");
    assert!(r.errors.is_empty(), "pipeline error: {:?}", r.errors);
    assert_eq!(r.buffers, 30);
    assert!(r
        .events
        .iter()
        .any(|e| e.kind == TrackerEventKind::Error && e.frame == 1));
    assert!(r.frames.iter().all(|f| f.state == SparseTrackerState::Idle));
}
