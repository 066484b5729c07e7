// SPDX-License-Identifier: MIT OR Apache-2.0
//! Tracking between sparse detections, on the core (no GStreamer): a "detector" that replays
//! the ground-truth box every N frames feeds the multi-target manager, which tracks in between
//! and lets each detection correct a drifting or lost track. Prints, per sequence and detector
//! rate, the OTB scores, how many ids the target got (1 = it kept its id) and how many times a
//! detection re-centred the track.
//!
//! ```text
//! cargo run --release --example detector -- [--every 0,10,30] [--seed 1] SEQ_DIR...
//! ```
//!
//! `--every 0` is the tracker alone (initialised from the first box). The same replay through
//! the element (`sparsetracker max-targets=4`, the box attached upstream as a region-of-interest
//! meta) is `examples/detector_replay.rs`, run by `pipelines/detector-replay.sh`.

use std::collections::BTreeSet;
use std::path::PathBuf;

use gstsparsetrack::eval::{load_grey, summarize, Sequence};
use gstsparsetrack::tracking::targets::{
    Detection, FrameTimes, TargetState, Targets, TargetsConfig,
};
use gstsparsetrack::tracking::{BBox, LumaView, TrackerParams};

const FRAME_NS: u64 = 33_333_333;

struct Run {
    boxes: Vec<Option<BBox>>,
    ids: BTreeSet<u64>,
    corrections: usize,
}

fn run(seq: &Sequence, every: usize, seed: u64) -> Run {
    let params = TrackerParams {
        seed,
        ..TrackerParams::default()
    };
    let config = TargetsConfig {
        max_targets: 4,
        // the replayed truth never misses: a track it does not confirm twice has drifted
        max_missed_detections: Some(2),
        ..TargetsConfig::default()
    };
    let mut targets = Targets::new(params, config).expect("valid parameters");
    let mut out = Run {
        boxes: Vec::new(),
        ids: BTreeSet::new(),
        corrections: 0,
    };
    if let Some(first) = seq.init_box() {
        targets.add_target(first).expect("room");
    }
    for (k, path) in seq.frames.iter().enumerate() {
        let f = &load_grey(std::slice::from_ref(path))[0];
        let view = LumaView::from_u8(&f.data, f.width, f.height, f.width).expect("packed frame");
        let dets: Vec<Detection> = match seq.groundtruth.get(k).copied().flatten() {
            Some(r) if every > 0 && k > 0 && k.is_multiple_of(every) => {
                vec![Detection::new(r, 1.0)]
            }
            _ => Vec::new(),
        };
        let t = k as u64 * FRAME_NS;
        let report = targets.update(
            &view,
            &dets,
            FrameTimes {
                stream_time: Some(t),
                running_time: Some(t),
            },
        );
        let tracked = report
            .tracks
            .iter()
            .filter(|t| t.state == TargetState::Tracking)
            .min_by_key(|t| t.id);
        out.ids.extend(
            report
                .tracks
                .iter()
                .filter(|t| t.state != TargetState::Tentative)
                .map(|t| t.id),
        );
        out.corrections += report
            .tracks
            .iter()
            .filter(|t| t.corrected && k > 0)
            .count();
        out.boxes.push(tracked.map(|t| t.bbox));
    }
    out
}

fn main() {
    let mut every = vec![0usize, 10, 30];
    let mut seed = 1u64;
    let mut dirs = Vec::new();
    let mut args = std::env::args().skip(1);
    while let Some(a) = args.next() {
        match a.as_str() {
            "--every" => {
                every = args
                    .next()
                    .unwrap_or_default()
                    .split(',')
                    .map(|s| s.parse().expect("--every N,N,..."))
                    .collect()
            }
            "--seed" => seed = args.next().unwrap_or_default().parse().expect("--seed N"),
            "-h" | "--help" => {
                println!("usage: detector [--every 0,10,30] [--seed 1] SEQ_DIR...");
                return;
            }
            _ => dirs.push(PathBuf::from(a)),
        }
    }
    if dirs.is_empty() {
        eprintln!("usage: detector [--every 0,10,30] [--seed 1] SEQ_DIR...");
        std::process::exit(2);
    }
    println!("| sequence | detector | centre err px | prec@20 | AUC | ids | corrections |");
    println!("|---|---|---|---|---|---|---|");
    for dir in dirs {
        let seq = match Sequence::open(&dir) {
            Ok(s) => s,
            Err(e) => {
                eprintln!("{}: {e}", dir.display());
                continue;
            }
        };
        for &n in &every {
            let r = run(&seq, n, seed);
            let s = summarize(&r.boxes, &seq.groundtruth);
            let label = if n == 0 {
                "none".to_string()
            } else {
                format!("every {n}")
            };
            println!(
                "| {} | {label} | {:.1} | {:.2} | {:.3} | {} | {} |",
                seq.name,
                s.mean_centre_error,
                s.precision_20,
                s.auc,
                r.ids.len(),
                r.corrections
            );
        }
    }
}
