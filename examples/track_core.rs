// SPDX-License-Identifier: MIT OR Apache-2.0
//! Runs the tracker core (no GStreamer) over OTB sequences for several models and seeds and
//! prints the OTB scores: the quick loop for measuring a core change.
//!
//! ```text
//! cargo run --release --example track_core -- [--preset paper|uav] [--models full,l1,temporal,occlusion]
//!     [--seeds 1,2,3] [--set name=value]... [--threads N] [--table FILE --label NAME] SEQ_DIR...
//! ```
//!
//! `--table` appends one markdown row per model (3-seed mean AUC per sequence and their mean).

use std::path::PathBuf;
use std::time::Instant;

use gstsparsetrack::eval::{summarize, Rect, Sequence, Summary};
use gstsparsetrack::tracking::{BBox, LumaView, Model, Preset, Tracker, TrackerParams};

#[path = "../tests/common/frames.rs"]
mod frames;

fn parse_model(s: &str) -> Model {
    match s {
        "full" | "A" => Model::Full,
        "l1" | "B" => Model::L1,
        "temporal" | "C" => Model::Temporal,
        "occlusion" | "D" => Model::Occlusion,
        _ => panic!("unknown model {s}"),
    }
}

fn main() {
    let mut preset = Preset::default();
    let mut models = vec![Model::Full];
    let mut seeds = vec![1u64, 2, 3];
    let mut sets: Vec<(String, String)> = Vec::new();
    let mut threads = 0;
    let mut dirs = Vec::new();
    let mut table: Option<PathBuf> = None;
    let mut label = String::new();
    let mut args = std::env::args().skip(1);
    while let Some(a) = args.next() {
        match a.as_str() {
            "--preset" => preset = frames::parse_preset(&args.next().expect("--preset value")),
            "--models" => {
                models = args
                    .next()
                    .expect("--models value")
                    .split(',')
                    .map(parse_model)
                    .collect()
            }
            "--seeds" => {
                seeds = args
                    .next()
                    .expect("--seeds value")
                    .split(',')
                    .map(|s| s.parse().expect("seed"))
                    .collect()
            }
            "--set" => {
                let kv = args.next().expect("--set name=value");
                let (k, v) = kv.split_once('=').expect("--set name=value");
                sets.push((k.to_string(), v.to_string()));
            }
            "--threads" => threads = args.next().expect("--threads N").parse().expect("N"),
            "--table" => table = Some(PathBuf::from(args.next().expect("--table FILE"))),
            "--label" => label = args.next().expect("--label NAME"),
            _ => dirs.push(PathBuf::from(a)),
        }
    }
    let mut means: Vec<(Model, Vec<Summary>)> = models.iter().map(|&m| (m, Vec::new())).collect();
    let mut total_frames = 0usize;
    let mut total_time = 0.0f64;
    for dir in &dirs {
        let seq = Sequence::open(dir).unwrap_or_else(|e| panic!("{e}"));
        let t0 = Instant::now();
        let frames = frames::load_grey(&seq.frames);
        eprintln!(
            "{}: {} frames {}x{} decoded in {:.1}s",
            seq.name,
            frames.len(),
            frames[0].width,
            frames[0].height,
            t0.elapsed().as_secs_f64()
        );
        for (model, acc) in means.iter_mut() {
            let mut per_seed = Vec::new();
            for &seed in &seeds {
                let mut params = TrackerParams::preset(preset);
                params.model = *model;
                params.seed = seed;
                params.threads = threads;
                for (k, v) in &sets {
                    frames::set_param(&mut params, k, v);
                }
                let init = seq.init_box().expect("init box");
                let init = BBox::new(init.x as f32, init.y as f32, init.w as f32, init.h as f32);
                let view = |i: usize| {
                    let f = &frames[i];
                    LumaView::from_u8(&f.data, f.width, f.height, f.width).unwrap()
                };
                let t = Instant::now();
                let mut tracker = Tracker::new(params, &view(0), init).expect("init");
                let mut boxes = vec![Some(Rect::new(
                    init.x as f64,
                    init.y as f64,
                    init.w as f64,
                    init.h as f64,
                ))];
                let mut prof = gstsparsetrack::tracking::StepProfile::default();
                let mut updates = 0;
                let mut lost = 0;
                for i in 1..frames.len() {
                    let out = tracker.step(&view(i));
                    updates += out.templates_updated as usize;
                    prof += out.profile;
                    lost += (out.track_state != gstsparsetrack::tracking::TrackState::Tracking)
                        as usize;
                    let b = out.state.to_box(init.w, init.h);
                    boxes.push(Some(Rect::new(
                        b.x as f64, b.y as f64, b.w as f64, b.h as f64,
                    )));
                    if std::env::var_os("TRACE").is_some() {
                        eprintln!(
                            "{} {:.1},{:.1},{:.1},{:.1} conf {:.3} occ {:.3} eps {:.3}/{:.3} {:?}",
                            i,
                            b.x,
                            b.y,
                            b.w,
                            b.h,
                            out.confidence,
                            out.occlusion,
                            out.eps_p,
                            out.eps_n,
                            out.track_state
                        );
                    }
                }
                let secs = t.elapsed().as_secs_f64();
                total_frames += frames.len() - 1;
                total_time += secs;
                let s = summarize(&boxes, &seq.groundtruth);
                println!(
                    "{:10} {:10} seed {:2}: AUC {:.3} P@20 {:.3} IoU {:.3} CLE {:7.1} | {:5.1} fps, {} updates, {} lost frames",
                    seq.name,
                    format!("{model:?}"),
                    seed,
                    s.auc,
                    s.precision_20,
                    s.mean_iou,
                    s.mean_centre_error,
                    (frames.len() - 1) as f64 / secs,
                    updates,
                    lost
                );
                if std::env::var_os("PROFILE").is_some() {
                    eprintln!("  profile: {prof:?}");
                }
                per_seed.push(s);
            }
            let m = Summary::mean(&per_seed);
            println!(
                "{:10} {:10} mean   : AUC {:.3} P@20 {:.3} IoU {:.3} CLE {:7.1}",
                seq.name,
                format!("{model:?}"),
                m.auc,
                m.precision_20,
                m.mean_iou,
                m.mean_centre_error
            );
            acc.push(m);
        }
    }
    if let Some(path) = &table {
        // one markdown row per model: 3-seed mean AUC per sequence, then the mean
        use std::io::Write;
        let mut f = std::fs::OpenOptions::new()
            .create(true)
            .append(true)
            .open(path)
            .expect("table file");
        for (model, acc) in &means {
            let cells: String = acc.iter().map(|m| format!(" {:.3} |", m.auc)).collect();
            let mean = acc.iter().map(|m| m.auc).sum::<f64>() / acc.len().max(1) as f64;
            let name = if label.is_empty() {
                format!("{model:?}")
            } else {
                label.clone()
            };
            writeln!(f, "| {name} |{cells} **{mean:.3}** |").expect("write table");
        }
    }
    for (model, acc) in &means {
        let m = Summary::mean(acc);
        println!(
            "ALL        {:10} mean   : AUC {:.3} P@20 {:.3} IoU {:.3} CLE {:7.1}",
            format!("{model:?}"),
            m.auc,
            m.precision_20,
            m.mean_iou,
            m.mean_centre_error
        );
    }
    println!(
        "core speed: {:.1} frames/s over {} frames",
        total_frames as f64 / total_time,
        total_frames
    );
}
