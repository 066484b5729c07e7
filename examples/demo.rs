// SPDX-License-Identifier: MIT OR Apache-2.0
//! The README's main job: run `sparsetracker` on the short clip bundled in
//! `tests/data/carchase2` (80 frames of TinyTLP's CarChase2 at 640x360), write an annotated
//! MP4 and the results CSV, score the run against the bundled ground truth and print where
//! everything is.
//!
//! `cargo run --release --example demo [-- OTB_DIR [OUT_DIR]]`

use std::path::{Path, PathBuf};

use gst::prelude::*;
use gstsparsetrack::eval::metrics::summarize;
use gstsparsetrack::eval::otb::{read_boxes, read_results_csv};
use gstsparsetrack::sparsetracker::{TrackerEvent, TrackerEventKind};

fn main() -> Result<(), Box<dyn std::error::Error>> {
    let mut args = std::env::args().skip(1);
    let root = Path::new(env!("CARGO_MANIFEST_DIR"));
    let seq: PathBuf = args
        .next()
        .map(PathBuf::from)
        .unwrap_or_else(|| root.join("tests/data/carchase2"));
    let out_dir: PathBuf = args
        .next()
        .map(PathBuf::from)
        .unwrap_or_else(|| root.join("target/demo"));
    std::fs::create_dir_all(&out_dir)?;

    gst::init()?;
    gstsparsetrack::plugin_register_static()?;

    let truth = read_boxes(&seq.join("groundtruth_rect.txt"))?;
    let init = truth
        .first()
        .copied()
        .flatten()
        .ok_or("no initial box in groundtruth_rect.txt")?;
    let name = seq
        .file_name()
        .unwrap_or_default()
        .to_string_lossy()
        .to_string();
    let video = out_dir.join(format!("{name}.mp4"));
    let csv = out_dir.join(format!("{name}.csv"));
    let first = std::fs::read_dir(seq.join("img"))?
        .filter_map(|e| e.ok())
        .map(|e| e.file_name().to_string_lossy().to_string())
        .filter(|n| n.ends_with(".jpg"))
        .min()
        .ok_or("no img/*.jpg")?;
    // OTB names frames 0001.jpg or 00001.jpg: use the same number of digits
    let digits = first.trim_end_matches(".jpg").len();

    let launch = format!(
        "multifilesrc location={img}/%0{digits}d.jpg index=1 caps=image/jpeg,framerate=30/1 \
         ! jpegdec ! sparsetracker name=tracker init-box={x},{y},{w},{h} draw=true draw-mask=true \
         results-location={csv} post-messages=false \
         ! videoconvert ! x264enc speed-preset=veryfast tune=zerolatency ! mp4mux \
         ! filesink location={video}",
        img = seq.join("img").display(),
        x = init.x,
        y = init.y,
        w = init.w,
        h = init.h,
        csv = csv.display(),
        video = video.display(),
    );
    println!("pipeline: gst-launch-1.0 {launch}");
    let pipeline = gst::parse::launch(&launch)?
        .downcast::<gst::Pipeline>()
        .map_err(|_| "not a pipeline")?;
    let bus = pipeline.bus().ok_or("no bus")?;
    let t0 = std::time::Instant::now();
    pipeline.set_state(gst::State::Playing)?;
    for msg in bus.iter_timed(gst::ClockTime::NONE) {
        match msg.view() {
            gst::MessageView::Eos(_) => break,
            gst::MessageView::Error(e) => {
                pipeline.set_state(gst::State::Null)?;
                return Err(format!("{} ({:?})", e.error(), e.debug()).into());
            }
            gst::MessageView::Element(e) => {
                if let Some(ev) = e.structure().and_then(|s| TrackerEvent::try_from(s).ok()) {
                    if ev.kind != TrackerEventKind::Acquired || ev.frame > 1 {
                        println!("frame {}: {}", ev.frame, ev.kind.structure_name());
                    }
                }
            }
            _ => (),
        }
    }
    pipeline.set_state(gst::State::Null)?;
    let elapsed = t0.elapsed();

    // score the CSV against the ground truth
    let results = read_results_csv(&csv)?;
    let n = results.len();
    let s = summarize(&results, &truth[..n.min(truth.len())]);
    println!(
        "{n} frames in {:.2} s ({:.1} frames/s, including H.264 encoding)",
        elapsed.as_secs_f64(),
        n as f64 / elapsed.as_secs_f64()
    );
    println!(
        "scores: mean centre error {:.1} px, precision@20px {:.2}, success@0.5 {:.2}, AUC {:.3}",
        s.mean_centre_error, s.precision_20, s.success_50, s.auc
    );
    println!("annotated video: {}", video.display());
    println!("results CSV:     {}", csv.display());
    Ok(())
}
