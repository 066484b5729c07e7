// SPDX-License-Identifier: MIT OR Apache-2.0
//! A "detector" upstream of the element: an OTB folder's frames through `appsrc !
//! sparsetracker max-targets=N ! fakesink`, its ground-truth box attached as a
//! `GstVideoRegionOfInterestMeta` (type `object`, id 1, `detection, confidence=1.0`) on every
//! N-th frame, so the element tracks in between and each detection corrects the track. Writes
//! the MOT Challenge CSV and prints the ids, losses, reacquisitions and corrections seen on the
//! bus. `pipelines/detector-replay.sh` runs it.
//!
//! ```text
//! cargo run --release --example detector_replay -- SEQ_DIR [--every 10] [--out mot.txt]
//!     [--max-targets 4] [--frames N]
//! ```

use std::collections::BTreeSet;
use std::path::PathBuf;

use gst::prelude::*;
use gstsparsetrack::eval::{try_load_grey, Sequence};
use gstsparsetrack::sparsetracker::{TrackerEvent, TrackerEventKind};

fn main() {
    if let Err(e) = run() {
        eprintln!("detector_replay: {e}");
        std::process::exit(1);
    }
}

fn run() -> Result<(), Box<dyn std::error::Error>> {
    let mut args = std::env::args().skip(1);
    let (mut dir, mut every, mut out) = (None, 10usize, PathBuf::from("mot.txt"));
    let (mut max_targets, mut limit) = (4u32, usize::MAX);
    while let Some(a) = args.next() {
        let mut value = || args.next().ok_or(format!("{a} needs a value"));
        match a.as_str() {
            "--every" => every = value()?.parse()?,
            "--out" => out = PathBuf::from(value()?),
            "--max-targets" => max_targets = value()?.parse()?,
            "--frames" => limit = value()?.parse()?,
            "-h" | "--help" => {
                println!("usage: detector_replay SEQ_DIR [--every 10] [--out mot.txt] [--max-targets 4] [--frames N]");
                return Ok(());
            }
            _ => dir = Some(PathBuf::from(&a)),
        }
    }
    let dir = dir.ok_or("no sequence folder given (SEQ_DIR with img/ and groundtruth_rect.txt)")?;
    if every == 0 {
        return Err("--every must be at least 1".into());
    }
    if max_targets < 2 {
        return Err("--max-targets must be at least 2 (1 is the single-target element)".into());
    }
    let seq = Sequence::open(&dir).map_err(|e| format!("{}: {e}", dir.display()))?;
    let n = seq.len().min(limit);
    let first = try_load_grey(&seq.frames[..1])?;
    let (w, h) = (first[0].width, first[0].height);

    gst::init()?;
    gstsparsetrack::plugin_register_static()?;
    let pipeline = gst::parse::launch(&format!(
        "appsrc name=src format=time block=true max-buffers=4 \
           caps=video/x-raw,format=GRAY8,width={w},height={h},framerate=30/1 \
         ! sparsetracker name=t max-targets={max_targets} max-missed-detections=2 \
           post-messages=false results-location=\"{}\" ! fakesink sync=false",
        out.display()
    ))?
    .downcast::<gst::Pipeline>()
    .map_err(|_| "not a pipeline")?;
    let src = pipeline
        .by_name("src")
        .and_then(|e| e.downcast::<gst_app::AppSrc>().ok())
        .ok_or("no appsrc")?;
    pipeline.set_state(gst::State::Playing)?;
    let mut replayed = 0usize;
    // decoded 50 at a time: one decoding pipeline per chunk, a bounded memory
    let mut chunk = Vec::new();
    for k in 0..n {
        if k % 50 == 0 {
            chunk = try_load_grey(&seq.frames[k..(k + 50).min(n)])?;
        }
        let f = chunk.get(k % 50).ok_or("a frame did not decode")?;
        if (f.width, f.height) != (w, h) {
            return Err(format!("frame {} is {}x{}, not {w}x{h}", k + 1, f.width, f.height).into());
        }
        let mut buf = gst::Buffer::from_mut_slice(f.data.clone());
        {
            let b = buf.get_mut().ok_or("buffer not writable")?;
            b.set_pts(gst::ClockTime::from_nseconds(k as u64 * 33_333_333));
            if k % every == 0 {
                if let Some(r) = seq.groundtruth.get(k).copied().flatten() {
                    // ROI rectangles are unsigned: a truth box partly left of or above the
                    // frame is cut there
                    let (x0, y0) = (r.x.max(0.0), r.y.max(0.0));
                    let (x1, y1) = ((r.x + r.w).max(0.0), (r.y + r.h).max(0.0));
                    let mut m = gst_video::VideoRegionOfInterestMeta::add(
                        b,
                        "object",
                        (
                            x0.round() as u32,
                            y0.round() as u32,
                            (x1 - x0).round() as u32,
                            (y1 - y0).round() as u32,
                        ),
                    );
                    m.set_id(1);
                    m.add_param(
                        gst::Structure::builder("detection")
                            .field("confidence", 1.0f64)
                            .build(),
                    );
                    replayed += 1;
                }
            }
        }
        src.push_buffer(buf)?;
    }
    src.end_of_stream()?;
    let bus = pipeline.bus().ok_or("no bus")?;
    let (mut ids, mut lost, mut reacquired) = (BTreeSet::new(), 0, 0);
    for m in bus.iter_timed(gst::ClockTime::NONE) {
        match m.view() {
            gst::MessageView::Eos(_) => break,
            gst::MessageView::Error(e) => return Err(e.error().to_string().into()),
            gst::MessageView::Element(e) => {
                if let Some(ev) = e.structure().and_then(|s| TrackerEvent::try_from(s).ok()) {
                    match ev.kind {
                        TrackerEventKind::Acquired => {
                            ids.insert(ev.track_id);
                        }
                        TrackerEventKind::Lost => lost += 1,
                        TrackerEventKind::Reacquired => reacquired += 1,
                        _ => (),
                    }
                }
            }
            _ => (),
        }
    }
    pipeline.set_state(gst::State::Null)?;
    println!(
        "{}: {n} frames, {replayed} detections (every {every}), ids {ids:?}, {lost} lost, {reacquired} reacquired; MOT rows in {}",
        seq.name,
        out.display()
    );
    Ok(())
}
