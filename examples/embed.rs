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
    track_id: u64,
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
    track_id: u64,
}

fn main() -> Result<(), Box<dyn std::error::Error>> {
    let seq: PathBuf = std::env::args()
        .nth(1)
        .map(PathBuf::from)
        .unwrap_or_else(|| Path::new(env!("CARGO_MANIFEST_DIR")).join("tests/data/carchase2"));
    gst::init()?;
    gstsparsetrack::plugin_register_static()?;

    // OTB names frames 0001.jpg or 00001.jpg: use the digits of the first file
    let first_name = std::fs::read_dir(seq.join("img"))?
        .filter_map(|e| e.ok())
        .map(|e| e.file_name().to_string_lossy().to_string())
        .filter(|n| n.ends_with(".jpg"))
        .min()
        .ok_or("no img/*.jpg")?;
    let digits = first_name.trim_end_matches(".jpg").len();
    let pipeline = gst::Pipeline::new();
    let src = gst::ElementFactory::make("multifilesrc")
        .property(
            "location",
            seq.join(format!("img/%0{digits}d.jpg"))
                .to_str()
                .ok_or("path")?,
        )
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

    // the last box the tracker reported, kept by the appsink callback (streaming thread)
    let last_tracked = std::sync::Arc::new(std::sync::Mutex::new(None::<(u32, u32, u32, u32)>));
    let last = last_tracked.clone();
    sink.set_callbacks(
        gst_app::AppSinkCallbacks::builder()
            .new_sample(move |s| {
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
                        track_id: p.get::<u64>("track-id").unwrap_or(0),
                        x,
                        y,
                        w,
                        h,
                        confidence: p.get("confidence").unwrap_or(f64::NAN),
                        occlusion: p.get("occlusion").unwrap_or(f64::NAN),
                    };
                    *last.lock().unwrap() = Some((x, y, w, h));
                    println!("{}", serde_json::to_string(&line).unwrap());
                }
                Ok(gst::FlowSuccess::Ok)
            })
            .build(),
    );

    let bus = pipeline.bus().ok_or("no bus")?;
    pipeline.set_state(gst::State::Playing)?;
    let mut retargeted = false;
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
                // an application policy: when lost, re-target once at the last tracked box
                // (set-target starts a new track, so the id changes)
                if ev.kind == TrackerEventKind::Lost && !retargeted {
                    if let Some((x, y, w, h)) = *last_tracked.lock().unwrap() {
                        let v = [x as f64, y as f64, w as f64, h as f64];
                        tracker.emit_by_name::<()>("set-target", &[&v[0], &v[1], &v[2], &v[3]]);
                        retargeted = true;
                    }
                }
            }
            _ => (),
        }
    }
    pipeline.set_state(gst::State::Null)?;
    Ok(())
}
