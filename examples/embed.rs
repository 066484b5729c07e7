// SPDX-License-Identifier: MIT OR Apache-2.0
//! Embedding `sparsetracker` in an application: the pipeline is built in code, the ROI meta
//! is read from an appsink and printed as JSON lines, the target is moved with the
//! `set-target` action signal, and `lost` / `reacquired` messages are acted upon.
//!
//! `cargo run --release --example embed [-- OTB_DIR]` (default: the bundled clip)

use std::path::{Path, PathBuf};

use gst::prelude::*;
use gst_video::VideoRegionOfInterestMeta;
use gstsparsetrack::sparsetracker::{TrackerEvent, TrackerEventKind};
use serde::Serialize;

#[derive(Serialize)]
struct Line<'a> {
    pts_ns: Option<u64>,
    roi_type: &'a str,
    track_id: i32,
    x: u32,
    y: u32,
    w: u32,
    h: u32,
    confidence: f64,
    occlusion: f64,
}

#[derive(Serialize)]
struct EventLine {
    event: &'static str,
    frame: u64,
    track_id: i32,
}

fn main() -> Result<(), Box<dyn std::error::Error>> {
    let seq: PathBuf = std::env::args()
        .nth(1)
        .map(PathBuf::from)
        .unwrap_or_else(|| Path::new(env!("CARGO_MANIFEST_DIR")).join("tests/data/carchase2"));
    gst::init()?;
    gstsparsetrack::plugin_register_static()?;

    let pipeline = gst::Pipeline::new();
    let src = gst::ElementFactory::make("multifilesrc")
        .property("location", seq.join("img/%04d.jpg").to_str().ok_or("path")?)
        .property("index", 1i32)
        .property(
            "caps",
            gst::Caps::builder("image/jpeg")
                .field("framerate", gst::Fraction::new(30, 1))
                .build(),
        )
        .build()?;
    let dec = gst::ElementFactory::make("jpegdec").build()?;
    let tracker = gst::ElementFactory::make("sparsetracker")
        .property("label", "car")
        .property("particles", 300u32)
        .property("post-messages", false)
        .build()?;
    let sink = gst_app::AppSink::builder().sync(false).build();
    pipeline.add_many([&src, &dec, &tracker, sink.upcast_ref()])?;
    gst::Element::link_many([&src, &dec, &tracker, sink.upcast_ref()])?;

    // start on the first box of the ground truth, through the action signal
    let gt = std::fs::read_to_string(seq.join("groundtruth_rect.txt"))?;
    let first: Vec<f64> = gt
        .lines()
        .next()
        .ok_or("empty ground truth")?
        .split([',', ' ', '\t'])
        .filter_map(|v| v.parse().ok())
        .collect();
    if first.len() != 4 {
        return Err("bad first ground-truth line".into());
    }
    tracker.emit_by_name::<()>("set-target", &[&first[0], &first[1], &first[2], &first[3]]);

    sink.set_callbacks(
        gst_app::AppSinkCallbacks::builder()
            .new_sample(|s| {
                let sample = s.pull_sample().map_err(|_| gst::FlowError::Eos)?;
                let buf = sample.buffer().ok_or(gst::FlowError::Error)?;
                for m in buf.iter_meta::<VideoRegionOfInterestMeta>() {
                    let Some(p) = m.param("sparsetracker") else {
                        continue;
                    };
                    let (x, y, w, h) = m.rect();
                    let line = Line {
                        pts_ns: buf.pts().map(|t| t.nseconds()),
                        roi_type: m.roi_type(),
                        track_id: m.id(),
                        x,
                        y,
                        w,
                        h,
                        confidence: p.get("confidence").unwrap_or(f64::NAN),
                        occlusion: p.get("occlusion").unwrap_or(f64::NAN),
                    };
                    println!("{}", serde_json::to_string(&line).unwrap());
                }
                Ok(gst::FlowSuccess::Ok)
            })
            .build(),
    );

    let bus = pipeline.bus().ok_or("no bus")?;
    pipeline.set_state(gst::State::Playing)?;
    let mut last_box = None;
    for msg in bus.iter_timed(gst::ClockTime::NONE) {
        match msg.view() {
            gst::MessageView::Eos(_) => break,
            gst::MessageView::Error(e) => {
                pipeline.set_state(gst::State::Null)?;
                return Err(format!("{} ({:?})", e.error(), e.debug()).into());
            }
            gst::MessageView::Element(e) => {
                let Some(ev) = e.structure().and_then(|s| TrackerEvent::try_from(s).ok()) else {
                    continue;
                };
                let name = ev.kind.structure_name();
                println!(
                    "{}",
                    serde_json::to_string(&EventLine {
                        event: name,
                        frame: ev.frame,
                        track_id: ev.track_id
                    })?
                );
                match ev.kind {
                    TrackerEventKind::Acquired | TrackerEventKind::Reacquired => last_box = ev.bbox,
                    // an application policy: when lost, re-target at the last known box once
                    TrackerEventKind::Lost => {
                        if let Some(b) = last_box.take() {
                            tracker.emit_by_name::<()>(
                                "set-target",
                                &[&b.x, &b.y, &b.width, &b.height],
                            );
                        }
                    }
                    _ => (),
                }
            }
            _ => (),
        }
    }
    pipeline.set_state(gst::State::Null)?;
    Ok(())
}
