// SPDX-License-Identifier: MIT OR Apache-2.0
//! Runs the tracker core (no GStreamer in the loop) over OTB sequences for several models and
//! seeds and prints the OTB scores: the quick loop for measuring a core change. Frames are
//! decoded by the same GStreamer decoder as the evaluate pipeline and boxes are reported as the
//! element reports them, so the scores equal the pipeline's.
//!
//! ```text
//! cargo run --release --example track_core -- [--preset paper|uav] [--models full,l1,temporal,occlusion]
//!     [--seeds 1,2,3] [--set name=value]... [--threads N] [--jobs N] [--boxes DIR]
//!     [--table FILE --label NAME] SEQ_DIR...
//! ```
//!
//! `--jobs` runs that many (sequence, seed) runs at once (default 2, each with `--threads`,
//! default 1); `--boxes` writes every run's boxes as `DIR/NAME.seedS.txt` (OTB format, as the
//! evaluate tool does); `--table` appends one markdown row per model (3-seed mean AUC per
//! sequence and their mean).

use std::path::PathBuf;
use std::time::Instant;

use gstsparsetrack::core_run::{track_like_element, Pacing};
use gstsparsetrack::eval::{load_grey, summarize, write_boxes, Sequence, Summary};
use gstsparsetrack::tracking::{Model, Preset, TrackState, TrackerParams};
use rayon::prelude::*;

const USAGE: &str = "\
usage: track_core [--preset paper|uav] [--models full,l1,temporal,occlusion] [--seeds 1,2,3]
                  [--set name=value]... [--threads N] [--jobs N] [--boxes DIR]
                  [--table FILE --label NAME] SEQ_DIR...

Runs the tracker core over OTB sequences (SEQ_DIR/img/*.jpg, SEQ_DIR/groundtruth_rect.txt) and
prints the OTB scores per sequence, model and seed.
  --preset   parameter preset (default uav)
  --models   ablation models, by name or letter A-D (default full)
  --seeds    comma-separated seeds (default 1,2,3)
  --set      a tracker parameter by its tracker-params name, e.g. --set cf-weight=0
  --threads  threads per run (default 1)
  --jobs     runs at once (default 2)
  --boxes    write each run's boxes to DIR/NAME.seedS.txt
  --table    append one markdown row per model to FILE, labelled --label
  -h, --help this text";

/// A model by name or by the paper's letter (A-D, in [`Model::ALL`] order).
fn parse_model(s: &str) -> Result<Model, String> {
    let by_letter = ["A", "B", "C", "D"]
        .iter()
        .position(|l| *l == s)
        .map(|i| Model::ALL[i]);
    Model::from_name(s).or(by_letter).ok_or(format!(
        "unknown model '{s}' (full, l1, temporal, occlusion or A-D)"
    ))
}

struct Args {
    preset: Preset,
    models: Vec<Model>,
    seeds: Vec<u64>,
    sets: Vec<(String, String)>,
    threads: usize,
    jobs: usize,
    dirs: Vec<PathBuf>,
    table: Option<PathBuf>,
    boxes_dir: Option<PathBuf>,
    label: String,
}

/// `Ok(None)` for `--help`.
fn parse_args(mut args: impl Iterator<Item = String>) -> Result<Option<Args>, String> {
    let mut a = Args {
        preset: Preset::default(),
        models: vec![Model::Full],
        seeds: vec![1, 2, 3],
        sets: Vec::new(),
        threads: 1,
        jobs: 2,
        dirs: Vec::new(),
        table: None,
        boxes_dir: None,
        label: String::new(),
    };
    while let Some(arg) = args.next() {
        let mut value = || args.next().ok_or(format!("{arg} needs a value"));
        let number = |v: String| {
            v.parse::<usize>()
                .map_err(|_| format!("{arg} takes a whole number, not '{v}'"))
        };
        match arg.as_str() {
            "-h" | "--help" => return Ok(None),
            "--preset" => {
                let v = value()?;
                a.preset =
                    Preset::from_name(&v).ok_or(format!("unknown preset '{v}' (paper or uav)"))?
            }
            "--models" => {
                a.models = value()?
                    .split(',')
                    .map(parse_model)
                    .collect::<Result<_, _>>()?
            }
            "--seeds" => {
                a.seeds = value()?
                    .split(',')
                    .map(|s| s.parse().map_err(|_| format!("'{s}' is not a seed")))
                    .collect::<Result<_, _>>()?
            }
            "--set" => {
                let kv = value()?;
                let (k, v) = kv
                    .split_once('=')
                    .ok_or(format!("--set takes name=value, not '{kv}'"))?;
                let mut probe = TrackerParams::default();
                probe.set(k, v).map_err(|e| format!("--set {kv}: {e}"))?;
                a.sets.push((k.to_string(), v.to_string()));
            }
            "--threads" => a.threads = number(value()?)?,
            "--jobs" => a.jobs = number(value()?)?,
            "--table" => a.table = Some(PathBuf::from(value()?)),
            "--boxes" => a.boxes_dir = Some(PathBuf::from(value()?)),
            "--label" => a.label = value()?,
            s if s.starts_with('-') => return Err(format!("unknown option {s}")),
            _ => a.dirs.push(PathBuf::from(arg)),
        }
    }
    if a.dirs.is_empty() {
        return Err("no sequence directory given".into());
    }
    Ok(Some(a))
}

struct RunOut {
    seq: usize,
    model: usize,
    seed: u64,
    summary: Summary,
    frames: usize,
    seconds: f64,
    updates: usize,
    lost: usize,
    profile: gstsparsetrack::tracking::StepProfile,
}

fn main() {
    let Args {
        preset,
        models,
        seeds,
        sets,
        threads,
        jobs,
        dirs,
        table,
        boxes_dir,
        label,
    } = match parse_args(std::env::args().skip(1)) {
        Ok(Some(a)) => a,
        Ok(None) => {
            println!("{USAGE}");
            return;
        }
        Err(e) => {
            eprintln!("track_core: {e}\n\n{USAGE}");
            std::process::exit(2);
        }
    };
    let trace = std::env::var_os("TRACE").is_some();
    let t_all = Instant::now();
    let seqs: Vec<Sequence> = dirs
        .iter()
        .map(|d| {
            Sequence::open(d).unwrap_or_else(|e| {
                eprintln!("track_core: {e}");
                std::process::exit(1)
            })
        })
        .collect();
    let pool = rayon::ThreadPoolBuilder::new()
        .num_threads(jobs.max(1))
        .build()
        .expect("pool");
    let mut results: Vec<RunOut> = Vec::new();
    for (si, seq) in seqs.iter().enumerate() {
        let t0 = Instant::now();
        let frames = load_grey(&seq.frames);
        eprintln!(
            "{}: {} frames {}x{} decoded in {:.1}s",
            seq.name,
            frames.len(),
            frames[0].width,
            frames[0].height,
            t0.elapsed().as_secs_f64()
        );
        let runs: Vec<(usize, u64)> = (0..models.len())
            .flat_map(|m| seeds.iter().map(move |&s| (m, s)))
            .collect();
        let init = seq.init_box().expect("init box");
        let mut out: Vec<RunOut> = pool.install(|| {
            runs.par_iter()
                .map(|&(mi, seed)| {
                    let mut params = TrackerParams::preset(preset);
                    params.model = models[mi];
                    params.seed = seed;
                    params.threads = threads;
                    for (k, v) in &sets {
                        // checked by parse_args
                        params.set(k, v).unwrap_or_else(|e| panic!("{e}"));
                    }
                    // the element's pacing: a frame-interval given by hand is kept as it is
                    let by_hand = sets.iter().any(|(k, _)| k == "frame-interval");
                    let pacing = Pacing::of(preset, by_hand);
                    let run = track_like_element(&params, &frames, &init, pacing);
                    if trace {
                        for (i, out) in run.outputs.iter().enumerate().skip(1) {
                            let b = out.bbox;
                            eprintln!(
                                "{} s{} {} {:.1},{:.1},{:.1},{:.1} conf {:.3} occ {:.3} eps {:.3}/{:.3} psr {:.1} cam {:.1},{:.1} {:?}",
                                seq.name, seed, i, b.x, b.y, b.w, b.h, out.confidence,
                                out.occlusion, out.eps_p, out.eps_n, out.cf_psr,
                                out.camera_shift.0, out.camera_shift.1, out.state
                            );
                        }
                    }
                    if let Some(d) = &boxes_dir {
                        std::fs::create_dir_all(d).expect("boxes dir");
                        let p = d.join(format!("{}.seed{seed}.txt", seq.name));
                        write_boxes(&p, &run.boxes).expect("write boxes");
                    }
                    let mut summary = summarize(&run.boxes, &seq.groundtruth);
                    summary.failures = run.failures;
                    let mut profile = gstsparsetrack::tracking::StepProfile::default();
                    for o in &run.outputs[1..] {
                        profile += o.profile;
                    }
                    RunOut {
                        seq: si,
                        model: mi,
                        seed,
                        summary,
                        frames: frames.len() - 1,
                        seconds: run.seconds,
                        updates: run.outputs.iter().filter(|o| o.templates_updated).count(),
                        lost: run
                            .outputs
                            .iter()
                            .filter(|o| o.state != TrackState::Tracking)
                            .count(),
                        profile,
                    }
                })
                .collect()
        });
        for r in &out {
            let s = &r.summary;
            println!(
                "{:10} {:10} seed {:2}: AUC {:.3} P@20 {:.3} IoU {:.3} CLE {:7.1} | {:5.1} fps, {} updates, {} lost frames",
                seq.name,
                format!("{:?}", models[r.model]),
                r.seed,
                s.auc,
                s.precision_20,
                s.mean_iou,
                s.mean_centre_error,
                r.frames as f64 / r.seconds.max(1e-9),
                r.updates,
                r.lost
            );
            if std::env::var_os("PROFILE").is_some() {
                eprintln!("  profile: {:?}", r.profile);
            }
        }
        results.append(&mut out);
    }

    // per model: a row per sequence with the seeds, their mean and spread
    let mut rows_for_table = Vec::new();
    for (mi, model) in models.iter().enumerate() {
        println!(
            "\n{model:?} ({}):\n{:10} {:>7} {:>7} {}",
            preset.name(),
            "sequence",
            "mean",
            "spread",
            seeds
                .iter()
                .map(|s| format!("{:>7}", format!("s{s}")))
                .collect::<String>()
        );
        let mut means = Vec::new();
        let mut worst_spread = 0.0f64;
        for (si, seq) in seqs.iter().enumerate() {
            let per: Vec<f64> = seeds
                .iter()
                .map(|&s| {
                    results
                        .iter()
                        .find(|r| r.seq == si && r.model == mi && r.seed == s)
                        .expect("run")
                        .summary
                        .auc
                })
                .collect();
            let mean = per.iter().sum::<f64>() / per.len() as f64;
            let spread = per.iter().cloned().fold(f64::MIN, f64::max)
                - per.iter().cloned().fold(f64::MAX, f64::min);
            worst_spread = worst_spread.max(spread);
            println!(
                "{:10} {:7.3} {:7.3} {}",
                seq.name,
                mean,
                spread,
                per.iter().map(|a| format!("{a:7.3}")).collect::<String>()
            );
            means.push(mean);
        }
        let avg = means.iter().sum::<f64>() / means.len().max(1) as f64;
        let below = means.iter().filter(|&&m| m < 0.25).count();
        println!(
            "ALL        {avg:7.3}  worst spread {worst_spread:.3}, {below} sequences below 0.25"
        );
        rows_for_table.push((*model, means, avg));
    }
    if let Some(path) = &table {
        use std::io::Write;
        let mut f = std::fs::OpenOptions::new()
            .create(true)
            .append(true)
            .open(path)
            .expect("table file");
        for (model, means, avg) in &rows_for_table {
            let cells: String = means.iter().map(|m| format!(" {m:.3} |")).collect();
            let name = if label.is_empty() {
                format!("{model:?}")
            } else {
                label.clone()
            };
            writeln!(f, "| {name} |{cells} **{avg:.3}** |").expect("write table");
        }
    }
    let frames: usize = results.iter().map(|r| r.frames).sum();
    let secs: f64 = results.iter().map(|r| r.seconds).sum();
    println!(
        "core speed: {:.1} frames/s per run over {} frames ({} threads per run, {} jobs); wall {:.0}s",
        frames as f64 / secs.max(1e-9),
        frames,
        threads,
        jobs,
        t_all.elapsed().as_secs_f64()
    );
}
