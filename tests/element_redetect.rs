// SPDX-License-Identifier: MIT OR Apache-2.0
//! Re-detection through the element in a pipeline (`appsrc ! sparsetracker post-messages=true ! appsink`, GRAY8):
//! a target hidden for 30 frames that reappears 200 px away gives a `sparsetracker-lost`
//! message, then `sparsetracker-reacquired` within 5 frames of its return, and ROI meta at the
//! new place; a track held by a look-alike while the target stands 600 px away gives one
//! `sparsetracker-relocated` message, never `lost`, and ROI meta on the target.

use gst::prelude::*;
use gstsparsetrack::sparsetracker::{TrackerEvent, TrackerEventKind};

mod common;
use common::scenes;

const W: usize = 640;
const H: usize = 480;
const SIDE: f32 = 40.0;

/// Pushes `frames` (GRAY8, `w x h`) through `appsrc ! sparsetracker post-messages=true ! appsink` from the box of
/// side SIDE at `a`, seed 1; returns the tracker's events and each buffer's ROI.
#[allow(clippy::type_complexity)]
fn run(
    frames: &[Vec<u8>],
    w: usize,
    h: usize,
    a: (f32, f32),
) -> (Vec<TrackerEvent>, Vec<Option<(u32, u32, u32, u32)>>) {
    gst::init().unwrap();
    gstsparsetrack::plugin_register_static().expect("register plugin");
    let pipeline = gst::Pipeline::new();
    let caps = gst_video::VideoInfo::builder(gst_video::VideoFormat::Gray8, w as u32, h as u32)
        .fps(gst::Fraction::new(30, 1))
        .build()
        .unwrap()
        .to_caps()
        .unwrap();
    let src = gst_app::AppSrc::builder()
        .caps(&caps)
        .format(gst::Format::Time)
        .build();
    let tracker = gst::ElementFactory::make("sparsetracker")
        .property("init-box", format!("{},{},{SIDE},{SIDE}", a.0, a.1))
        .property("seed", 1u64)
        .property("post-messages", false)
        // the synthetic scenes hold still around the target: their frames are tracked as
        // new ones, not skipped as repeats of the picture before
        .property("skip-repeats", false)
        .build()
        .unwrap();
    let sink = gst_app::AppSink::builder().sync(false).build();
    let rois = std::sync::Arc::new(std::sync::Mutex::new(Vec::new()));
    let r2 = rois.clone();
    sink.set_callbacks(
        gst_app::AppSinkCallbacks::builder()
            .new_sample(move |s| {
                let sample = s.pull_sample().map_err(|_| gst::FlowError::Eos)?;
                let buf = sample.buffer().expect("buffer");
                let roi = buf
                    .meta::<gst_video::VideoRegionOfInterestMeta>()
                    .map(|m| m.rect());
                r2.lock().unwrap().push(roi);
                Ok(gst::FlowSuccess::Ok)
            })
            .build(),
    );
    pipeline
        .add_many([src.upcast_ref(), &tracker, sink.upcast_ref()])
        .unwrap();
    gst::Element::link_many([src.upcast_ref(), &tracker, sink.upcast_ref()]).unwrap();
    pipeline.set_state(gst::State::Playing).unwrap();
    let dur = gst::ClockTime::SECOND / 30;
    for (i, f) in frames.iter().enumerate() {
        let mut buf = gst::Buffer::from_slice(f.clone());
        {
            let b = buf.get_mut().unwrap();
            b.set_pts(dur * i as u64);
            b.set_duration(dur);
        }
        src.push_buffer(buf).unwrap();
    }
    src.end_of_stream().unwrap();
    let bus = pipeline.bus().unwrap();
    let mut events = Vec::new();
    for msg in bus.iter_timed(gst::ClockTime::from_seconds(120)) {
        match msg.view() {
            gst::MessageView::Eos(..) => break,
            gst::MessageView::Error(e) => panic!("{e:?}"),
            gst::MessageView::Element(m) => {
                if let Some(s) = m.structure() {
                    if let Ok(e) = TrackerEvent::try_from(s) {
                        events.push(e);
                    }
                }
            }
            _ => {}
        }
    }
    pipeline.set_state(gst::State::Null).unwrap();
    let rois = rois.lock().unwrap().clone();
    assert_eq!(rois.len(), frames.len());
    (events, rois)
}

/// Whether `roi` is centred within 6 px of the box of side SIDE at `b`.
fn roi_on(roi: Option<(u32, u32, u32, u32)>, b: (f32, f32)) -> bool {
    roi.is_some_and(|(x, y, w, h)| {
        let (cx, cy) = (x as f32 + w as f32 / 2.0, y as f32 + h as f32 / 2.0);
        let (bx, by) = (b.0 + SIDE / 2.0, b.1 + SIDE / 2.0);
        (cx - bx).abs() < 6.0 && (cy - by).abs() < 6.0
    })
}

#[test]
fn hidden_target_reappearing_far_away_is_lost_then_reacquired_in_the_pipeline() {
    let (a, b) = ((120.0, 220.0), (320.0, 220.0));
    let (before, hidden, after) = (20usize, 30usize, 20usize);
    let (frames, _) = scenes::hide_and_reappear(W, H, SIDE, a, b, (before, hidden, after));
    let (events, rois) = run(&frames, W, H, a);

    // frames count from 1: the target is back in frame before + hidden + 1
    let back = (before + hidden + 1) as u64;
    let lost = events
        .iter()
        .find(|e| e.kind == TrackerEventKind::Lost)
        .unwrap_or_else(|| panic!("no lost message: {events:?}"));
    assert!(
        lost.frame > before as u64 && lost.frame < back,
        "lost at frame {}",
        lost.frame
    );
    let re = events
        .iter()
        .find(|e| e.kind == TrackerEventKind::Reacquired && e.frame >= back)
        .unwrap_or_else(|| panic!("no reacquired message after frame {back}: {events:?}"));
    assert!(re.frame < back + 5, "reacquired at frame {}", re.frame);
    assert!(
        roi_on(rois[rois.len() - 1], b),
        "last ROI {:?}, target at {b:?}",
        rois[rois.len() - 1]
    );
}

#[test]
fn a_track_moved_off_a_look_alike_while_tracking_posts_relocated_in_the_pipeline() {
    const WIDE: usize = 900;
    let (a, b) = ((100.0, 160.0), (700.0, 160.0));
    let (before, after) = (20, 40);
    let (frames, _) = scenes::look_alike_swap(WIDE, 360, SIDE, a, b, (before, after));
    let (events, rois) = run(&frames, WIDE, 360, a);
    assert!(
        events.iter().all(|e| e.kind != TrackerEventKind::Lost),
        "reported lost: {events:?}"
    );
    let moved: Vec<_> = events
        .iter()
        .filter(|e| e.kind == TrackerEventKind::Relocated)
        .collect();
    assert_eq!(moved.len(), 1, "{events:?}");
    let e = moved[0];
    // the message carries the new box: the target's, after the swap
    assert!(e.frame > before as u64, "relocated at frame {}", e.frame);
    let bb = e.bbox.expect("the new box");
    let (cx, cy) = bb.centre();
    assert!(
        (cx - (b.0 + SIDE / 2.0)).abs() < 6.0 && (cy - (b.1 + SIDE / 2.0)).abs() < 6.0,
        "relocated to {e:?}, target at {b:?}"
    );
    assert!(
        roi_on(rois[rois.len() - 1], b),
        "last ROI {:?}",
        rois[rois.len() - 1]
    );
}
