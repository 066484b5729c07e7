// SPDX-License-Identifier: MIT OR Apache-2.0
//! The `evaluate` tool: runs trackers on sequences, writes boxes, tables, JSON and plots.
//!
//! Shared with `tests/evaluate.rs` through `#[path]`, so every module is named by path.

#[path = "cli.rs"]
pub mod cli;
#[path = "pipeline.rs"]
pub mod pipeline;
#[path = "plot.rs"]
pub mod plot;
#[path = "profile.rs"]
pub mod profile;
#[path = "report.rs"]
pub mod report;

use std::fs;
use std::io::IsTerminal;
use std::path::{Path, PathBuf};

use gstsparsetrack::eval::{
    precision_curve, precision_thresholds, score_frames, success_curve, success_thresholds,
    summarize, write_boxes, BBox, Sequence, Summary,
};
use indicatif::{ProgressBar, ProgressDrawTarget, ProgressStyle};

use cli::{Command, Options, TrackerSpec};
use report::{Cell, Run, SeqResult};

/// Everything a run produced (also what the tests look at).
#[derive(Debug)]
#[allow(dead_code)] // read by tests/evaluate.rs
pub struct Outcome {
    pub sequences: Vec<SeqResult>,
    pub averages: Vec<report::Average>,
    pub markdown: String,
    pub profile: Option<String>,
}

/// Entry point of the binary: exit code 0 on success, 2 on bad usage, 1 on failure.
pub fn main_with_args(args: Vec<String>) -> i32 {
    match cli::parse_args(args) {
        Ok(Command::Help) => {
            print!("{}", cli::HELP);
            0
        }
        Ok(Command::Run(opts)) => match run(&opts) {
            Ok(out) => {
                print!("{}", out.markdown);
                if let Some(p) = out.profile {
                    print!("\n{p}");
                }
                println!(
                    "\nwrote {}/results.md, results.json{}",
                    opts.out.display(),
                    if opts.plots { ", plots/" } else { "" }
                );
                0
            }
            Err(e) => {
                eprintln!("error: {e}");
                1
            }
        },
        Err(e) => {
            eprintln!("error: {e}");
            2
        }
    }
}

fn command_line(opts: &Options) -> String {
    let _ = opts;
    let args: Vec<String> = std::env::args().skip(1).collect();
    let quoted: Vec<String> = args
        .iter()
        .map(|a| {
            if a.chars()
                .all(|c| c.is_ascii_alphanumeric() || "-_./:@,=+".contains(c))
            {
                a.clone()
            } else {
                format!("'{a}'")
            }
        })
        .collect();
    format!(
        "cargo run --release --example evaluate -- {}",
        quoted.join(" ")
    )
}

fn progress(opts: &Options, n: usize, prefix: String) -> ProgressBar {
    if opts.quiet || !std::io::stderr().is_terminal() {
        return ProgressBar::hidden();
    }
    let bar = ProgressBar::with_draw_target(Some(n as u64), ProgressDrawTarget::stderr());
    bar.set_style(
        ProgressStyle::with_template(
            "{prefix:<28} [{bar:30}] {pos:>4}/{len:4} {per_sec:>12} eta {eta}",
        )
        .expect("valid template")
        .progress_chars("=> "),
    );
    bar.set_prefix(prefix);
    bar
}

/// Runs everything `opts` asks for.
pub fn run(opts: &Options) -> Result<Outcome, String> {
    pipeline::init()?;
    if opts.trackers.iter().any(TrackerSpec::is_sparse) && !pipeline::sparsetracker_available() {
        return Err(
            "the sparsetracker element is not available (not registered by this build); \
             run cvtracker specs only (--tracker cv:ALGO) or build the element"
                .into(),
        );
    }
    if opts.trackers.iter().any(|t| !t.is_sparse())
        && gst::ElementFactory::find("cvtracker").is_none()
    {
        return Err("the cvtracker element is missing: install gstreamer1.0-opencv".into());
    }
    // Open every sequence first so a bad folder fails before hours of work.
    let mut seqs = Vec::new();
    for dir in &opts.sequences {
        let seq = Sequence::open(dir).map_err(|e| e.to_string())?;
        let n = opts.max_frames.map_or(seq.len(), |m| m.min(seq.len()));
        pipeline::check_frames(&seq.frames[..n])?;
        let decoder = pipeline::choose_decoder(&seq.frames[0], opts.decoder.as_deref())?;
        seqs.push((seq, n, decoder));
    }
    {
        let mut names = std::collections::HashSet::new();
        for (s, _, _) in &seqs {
            if !names.insert(s.name.clone()) {
                return Err(format!(
                    "two sequences are named `{}`: output files would collide",
                    s.name
                ));
            }
        }
    }
    fs::create_dir_all(&opts.out).map_err(|e| format!("{}: {e}", opts.out.display()))?;

    let pt = precision_thresholds();
    let st = success_thresholds();
    let mut results = Vec::new();
    for (seq, n, decoder) in &seqs {
        let truth = &seq.groundtruth[..*n];
        let mut cells = Vec::new();
        for spec in &opts.trackers {
            let seeds: Vec<Option<u64>> = if spec.is_sparse() {
                opts.seeds.iter().map(|s| Some(*s)).collect()
            } else {
                vec![None]
            };
            let dir = opts.out.join(spec.dir_name());
            fs::create_dir_all(&dir).map_err(|e| format!("{}: {e}", dir.display()))?;
            let mut runs = Vec::new();
            let mut pcurves = Vec::new();
            let mut scurves = Vec::new();
            for (k, seed) in seeds.iter().enumerate() {
                let prefix = match seed {
                    Some(s) if seeds.len() > 1 => format!("{} {} s{s}", seq.name, spec.label),
                    _ => format!("{} {}", seq.name, spec.label),
                };
                let bar = progress(opts, *n, prefix);
                let r = pipeline::run(
                    seq,
                    *n,
                    spec,
                    seed.unwrap_or(0),
                    &pipeline::RunSettings {
                        global_props: &opts.global_props,
                        roi_type: &opts.roi_type,
                        decoder,
                        fps: opts.fps,
                    },
                    &bar,
                )?;
                bar.finish_and_clear();
                let write = |p: PathBuf| {
                    write_boxes(&p, &r.boxes).map_err(|e| format!("{}: {e}", p.display()))
                };
                if k == 0 {
                    write(dir.join(format!("{}.txt", seq.name)))?;
                }
                if let (Some(s), true) = (seed, seeds.len() > 1) {
                    write(dir.join(format!("{}.seed{s}.txt", seq.name)))?;
                }
                let mut summary = summarize(&r.boxes, truth);
                summary.failures = r.failures;
                let scores = score_frames(&r.boxes, truth);
                pcurves.push(precision_curve(&scores, &pt));
                scurves.push(success_curve(&scores, &st));
                if !opts.quiet {
                    eprintln!(
                        "{:<10} {:<24}{} AUC {:.3} P@20 {:.3} {:6.1} fps, {} failures",
                        seq.name,
                        spec.label,
                        seed.map_or(String::new(), |s| format!(" seed {s}")),
                        summary.auc,
                        summary.precision_20,
                        r.fps(),
                        r.failures
                    );
                }
                runs.push(Run {
                    seed: *seed,
                    summary,
                    fps: r.fps(),
                    frames: r.boxes.len(),
                    seconds: r.elapsed.as_secs_f64(),
                });
            }
            let sums: Vec<Summary> = runs.iter().map(|r| r.summary).collect();
            cells.push(Cell {
                tracker: spec.label.clone(),
                summary: Summary::mean(&sums),
                fps: runs.iter().map(|r| r.fps).sum::<f64>() / runs.len() as f64,
                precision_curve: report::mean_curves(
                    &pcurves.iter().map(Vec::as_slice).collect::<Vec<_>>(),
                ),
                success_curve: report::mean_curves(
                    &scurves.iter().map(Vec::as_slice).collect::<Vec<_>>(),
                ),
                runs,
            });
        }
        for (label, dir) in &opts.peers {
            cells.push(peer_cell(label, dir, seq, *n, &pt, &st)?);
        }
        results.push(SeqResult {
            name: seq.name.clone(),
            frames: *n,
            decoder: decoder.clone(),
            cells,
        });
    }

    let labels: Vec<String> = opts
        .trackers
        .iter()
        .map(|t| t.label.clone())
        .chain(opts.peers.iter().map(|(l, _)| l.clone()))
        .collect();
    let averages = report::averages(&labels, &results);
    let command = command_line(opts);
    let markdown = report::markdown(&results, &averages, &opts.seeds, &command);
    let peers_json = opts.peers.iter().map(|(label, dir)| report::JsonTracker {
        label: label.clone(),
        spec: format!("stored results in {}", dir.display()),
        element: "none (stored boxes)".into(),
        properties: Vec::new(),
    });
    let trackers_json: Vec<report::JsonTracker> = opts
        .trackers
        .iter()
        .map(|t| report::JsonTracker {
            label: t.label.clone(),
            spec: t.spec_string(),
            element: if t.is_sparse() {
                "sparsetracker".into()
            } else {
                "cvtracker".into()
            },
            properties: if t.is_sparse() {
                t.props.iter().chain(&opts.global_props).cloned().collect()
            } else {
                t.props.clone()
            },
        })
        .chain(peers_json)
        .collect();
    let json = report::json(&results, &averages, &opts.seeds, &trackers_json, &command);
    let write = |name: &str, text: &str| {
        let p = opts.out.join(name);
        fs::write(&p, text).map_err(|e| format!("{}: {e}", p.display()))
    };
    write("results.json", &json)?;

    if opts.plots {
        write_plots(&opts.out.join("plots"), &results, &averages)?;
    }

    let profile = if opts.profile {
        Some(run_profile(opts, &seqs, &averages)?)
    } else {
        None
    };
    let mut md = markdown.clone();
    if let Some(p) = &profile {
        md.push('\n');
        md.push_str(p);
    }
    write("results.md", &md)?;

    Ok(Outcome {
        sequences: results,
        averages,
        markdown,
        profile,
    })
}

/// Scores the stored boxes `dir/NAME.txt` of another tracker on the first `n` frames of `seq`.
fn peer_cell(
    label: &str,
    dir: &Path,
    seq: &Sequence,
    n: usize,
    pt: &[f64],
    st: &[f64],
) -> Result<Cell, String> {
    let path = dir.join(format!("{}.txt", seq.name));
    let mut boxes = gstsparsetrack::eval::read_boxes(&path)
        .map_err(|e| format!("peer {label}: {}: {e}", path.display()))?;
    if boxes.len() < n {
        return Err(format!(
            "peer {label}: {} has {} boxes for {n} frames",
            path.display(),
            boxes.len()
        ));
    }
    boxes.truncate(n);
    let truth = &seq.groundtruth[..n];
    let summary = summarize(&boxes, truth);
    let scores = score_frames(&boxes, truth);
    Ok(Cell {
        tracker: label.to_string(),
        summary,
        fps: f64::NAN,
        precision_curve: precision_curve(&scores, pt),
        success_curve: success_curve(&scores, st),
        runs: vec![Run {
            seed: None,
            summary,
            fps: f64::NAN,
            frames: n,
            seconds: 0.0,
        }],
    })
}

fn write_plots(
    dir: &Path,
    results: &[SeqResult],
    averages: &[report::Average],
) -> Result<(), String> {
    fs::create_dir_all(dir).map_err(|e| format!("{}: {e}", dir.display()))?;
    let pt = precision_thresholds();
    let st = success_thresholds();
    let one = |name: &str, cells: Vec<(&str, &Summary, &[f64], &[f64])>| {
        let file = plot_name(name);
        let prec: Vec<plot::Curve> = cells
            .iter()
            .map(|(l, s, p, _)| plot::Curve {
                label: l,
                score: s.precision_20,
                ys: p,
            })
            .collect();
        plot::draw(
            &dir.join(format!("{file}_precision.png")),
            &format!("Precision plots of OPE - {name}"),
            "Location error threshold (px)",
            "Precision",
            &pt,
            &prec,
        )?;
        let succ: Vec<plot::Curve> = cells
            .iter()
            .map(|(l, s, _, c)| plot::Curve {
                label: l,
                score: s.auc,
                ys: c,
            })
            .collect();
        plot::draw(
            &dir.join(format!("{file}_success.png")),
            &format!("Success plots of OPE - {name}"),
            "Overlap threshold",
            "Success rate",
            &st,
            &succ,
        )
    };
    for s in results {
        one(
            &s.name,
            s.cells
                .iter()
                .map(|c| {
                    (
                        c.tracker.as_str(),
                        &c.summary,
                        c.precision_curve.as_slice(),
                        c.success_curve.as_slice(),
                    )
                })
                .collect(),
        )?;
    }
    if !results.is_empty() {
        one(
            "overall",
            averages
                .iter()
                .map(|a| {
                    (
                        a.tracker.as_str(),
                        &a.summary,
                        a.precision_curve.as_slice(),
                        a.success_curve.as_slice(),
                    )
                })
                .collect(),
        )?;
    }
    Ok(())
}

fn plot_name(name: &str) -> String {
    cli::sanitize(name)
}

fn run_profile(
    opts: &Options,
    seqs: &[(Sequence, usize, String)],
    averages: &[report::Average],
) -> Result<String, String> {
    let mut specs: Vec<(TrackerSpec, Option<f64>)> = opts
        .trackers
        .iter()
        .zip(averages)
        .filter(|(t, _)| t.is_sparse())
        .map(|(t, a)| (t.clone(), Some(a.fps)))
        .collect();
    if specs.is_empty() {
        specs.push((TrackerSpec::parse("sparse:full").expect("valid"), None));
    }
    let mut pipeline_rows = String::new();
    for (t, a) in opts.trackers.iter().zip(averages) {
        if !t.is_sparse() {
            pipeline_rows.push_str(&format!("| {} | {:.1} |\n", t.label, a.fps));
        }
    }
    let seed = opts.seeds[0];
    let limit = |n: usize| match opts.profile_frames {
        0 => n,
        p => n.min(p.max(2)),
    };
    let mut profiles = Vec::new();
    for (spec, pipe_fps) in specs {
        let (params, ignored) = profile::params_for(&spec, seed, &opts.global_props)?;
        let mut acc = profile::CoreProfile {
            tracker: spec.label.clone(),
            ignored,
            ..Default::default()
        };
        for (seq, n, _) in seqs {
            let init = pipeline::rounded_init(&seq.init_box().expect("checked on open"));
            let bbox = BBox::new(init.0 as f32, init.1 as f32, init.2 as f32, init.3 as f32);
            profile::run_core(params.clone(), seq, limit(*n), bbox, &mut acc)
                .map_err(|e| format!("core profile on {}: {e}", seq.name))?;
        }
        profiles.push((acc, pipe_fps));
    }
    let mut s = profile::format(&profiles);
    if !pipeline_rows.is_empty() {
        s.push_str("\nPipeline frames/s of the other trackers:\n\n| tracker | pipeline frames/s |\n|---|---:|\n");
        s.push_str(&pipeline_rows);
    }
    Ok(s)
}
