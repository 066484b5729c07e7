// SPDX-License-Identifier: MIT OR Apache-2.0
//! Results: markdown tables and JSON.

use gstsparsetrack::eval::Summary;
use serde::Serialize;

/// One tracker on one sequence, averaged over seeds.
#[derive(Debug, Clone)]
pub struct Cell {
    pub tracker: String,
    pub runs: Vec<Run>,
    /// `Summary::mean` over the runs, with `failures` = mean tracker-reported failures.
    pub summary: Summary,
    /// Mean pipeline frames/s over the runs.
    pub fps: f64,
    /// Mean precision curve (thresholds 0..=50 px) over runs.
    pub precision_curve: Vec<f64>,
    /// Mean success curve (thresholds 0, 0.05, .., 1) over runs.
    pub success_curve: Vec<f64>,
}

#[derive(Debug, Clone)]
pub struct Run {
    pub seed: Option<u64>,
    pub summary: Summary,
    pub fps: f64,
    pub frames: usize,
    pub seconds: f64,
}

#[derive(Debug, Clone)]
pub struct SeqResult {
    pub name: String,
    pub frames: usize,
    /// JPEG decoder element used.
    pub decoder: String,
    pub cells: Vec<Cell>,
}

/// Average over sequences for one tracker.
#[derive(Debug, Clone)]
pub struct Average {
    pub tracker: String,
    /// Mean of the per-sequence summaries; `failures` is the total over sequences, `frames`
    /// the total frames.
    pub summary: Summary,
    /// Total frames / total pipeline time.
    pub fps: f64,
    pub precision_curve: Vec<f64>,
    pub success_curve: Vec<f64>,
}

pub fn mean_curves(curves: &[&[f64]]) -> Vec<f64> {
    let Some(first) = curves.first() else {
        return Vec::new();
    };
    (0..first.len())
        .map(|i| curves.iter().map(|c| c[i]).sum::<f64>() / curves.len() as f64)
        .collect()
}

pub fn averages(trackers: &[String], seqs: &[SeqResult]) -> Vec<Average> {
    trackers
        .iter()
        .enumerate()
        .map(|(t, name)| {
            let cells: Vec<&Cell> = seqs.iter().map(|s| &s.cells[t]).collect();
            let sums: Vec<Summary> = cells.iter().map(|c| c.summary).collect();
            let mut summary = Summary::mean(&sums);
            summary.failures = sums.iter().map(|s| s.failures).sum();
            summary.frames = sums.iter().map(|s| s.frames).sum();
            let (frames, secs) = cells
                .iter()
                .flat_map(|c| c.runs.iter())
                .fold((0usize, 0f64), |(f, s), r| (f + r.frames, s + r.seconds));
            Average {
                tracker: name.clone(),
                summary,
                fps: frames as f64 / secs.max(1e-9),
                precision_curve: mean_curves(
                    &cells
                        .iter()
                        .map(|c| c.precision_curve.as_slice())
                        .collect::<Vec<_>>(),
                ),
                success_curve: mean_curves(
                    &cells
                        .iter()
                        .map(|c| c.success_curve.as_slice())
                        .collect::<Vec<_>>(),
                ),
            }
        })
        .collect()
}

fn f(v: f64, digits: usize) -> String {
    if v.is_finite() {
        format!("{v:.digits$}")
    } else {
        "–".into()
    }
}

const HEADER: &str = "| tracker | centre error (px) | precision@20 | mean IoU | success@0.5 | AUC | frames/s | failures |\n|---|---:|---:|---:|---:|---:|---:|---:|\n";

fn row(name: &str, s: &Summary, fps: f64) -> String {
    format!(
        "| {name} | {} | {} | {} | {} | {} | {} | {} |\n",
        f(s.mean_centre_error, 1),
        f(s.precision_20, 3),
        f(s.mean_iou, 3),
        f(s.success_50, 3),
        f(s.auc, 3),
        f(fps, 1),
        s.failures
    )
}

/// The markdown report: one table per sequence, then the average table.
pub fn markdown(seqs: &[SeqResult], avg: &[Average], seeds: &[u64], command: &str) -> String {
    let mut md = String::new();
    md.push_str("# Evaluation results\n\n");
    md.push_str(&format!("Command: `{command}`\n\n"));
    md.push_str(&format!(
        "One-pass evaluation (start from the first ground-truth box). Sparse trackers: mean over \
         seeds {}; cvtracker: one run. frames/s = whole pipeline (read, jpegdec, convert, track). \
         failures = frames where the tracker reported no box (previous box kept).\n\n",
        seeds
            .iter()
            .map(|s| s.to_string())
            .collect::<Vec<_>>()
            .join(",")
    ));
    md.push_str(&format!("## Average over {} sequences\n\n", seqs.len()));
    md.push_str(
        "Scores: mean of the per-sequence scores; frames/s: total frames / total time; \
         failures: total.\n\n",
    );
    md.push_str(HEADER);
    for a in avg {
        md.push_str(&row(&a.tracker, &a.summary, a.fps));
    }
    md.push('\n');
    for s in seqs {
        if s.decoder == "jpegdec" {
            md.push_str(&format!("## {} ({} frames)\n\n", s.name, s.frames));
        } else {
            md.push_str(&format!(
                "## {} ({} frames, decoded with {})\n\n",
                s.name, s.frames, s.decoder
            ));
        }
        md.push_str(HEADER);
        for c in &s.cells {
            md.push_str(&row(&c.tracker, &c.summary, c.fps));
        }
        md.push('\n');
    }
    md
}

#[derive(Serialize)]
pub struct JsonSummary {
    pub frames: usize,
    pub mean_centre_error: Option<f64>,
    pub precision_20: Option<f64>,
    pub mean_iou: Option<f64>,
    pub success_50: Option<f64>,
    pub auc: Option<f64>,
    pub failures: usize,
    pub fps: Option<f64>,
}

fn num(v: f64) -> Option<f64> {
    v.is_finite().then_some(v)
}

impl JsonSummary {
    fn new(s: &Summary, fps: f64) -> Self {
        JsonSummary {
            frames: s.frames,
            mean_centre_error: num(s.mean_centre_error),
            precision_20: num(s.precision_20),
            mean_iou: num(s.mean_iou),
            success_50: num(s.success_50),
            auc: num(s.auc),
            failures: s.failures,
            fps: num(fps),
        }
    }
}

#[derive(Serialize)]
pub struct JsonTracker {
    pub label: String,
    pub spec: String,
    pub element: String,
    pub properties: Vec<(String, String)>,
}

#[derive(Serialize)]
struct JsonRun {
    seed: Option<u64>,
    #[serde(flatten)]
    summary: JsonSummary,
}

#[derive(Serialize)]
struct JsonCell {
    tracker: String,
    #[serde(flatten)]
    summary: JsonSummary,
    runs: Vec<JsonRun>,
    precision_curve: Vec<f64>,
    success_curve: Vec<f64>,
}

#[derive(Serialize)]
struct JsonSeq {
    name: String,
    frames: usize,
    decoder: String,
    results: Vec<JsonCell>,
}

#[derive(Serialize)]
struct JsonAverage {
    tracker: String,
    #[serde(flatten)]
    summary: JsonSummary,
    precision_curve: Vec<f64>,
    success_curve: Vec<f64>,
}

#[derive(Serialize)]
struct JsonReport<'a> {
    command: &'a str,
    seeds: &'a [u64],
    trackers: &'a [JsonTracker],
    precision_thresholds: Vec<f64>,
    success_thresholds: Vec<f64>,
    average: Vec<JsonAverage>,
    sequences: Vec<JsonSeq>,
}

fn clean(v: &[f64]) -> Vec<f64> {
    v.iter()
        .map(|x| if x.is_finite() { *x } else { 0.0 })
        .collect()
}

pub fn json(
    seqs: &[SeqResult],
    avg: &[Average],
    seeds: &[u64],
    trackers: &[JsonTracker],
    command: &str,
) -> String {
    let report = JsonReport {
        command,
        seeds,
        trackers,
        precision_thresholds: gstsparsetrack::eval::precision_thresholds(),
        success_thresholds: gstsparsetrack::eval::success_thresholds(),
        average: avg
            .iter()
            .map(|a| JsonAverage {
                tracker: a.tracker.clone(),
                summary: JsonSummary::new(&a.summary, a.fps),
                precision_curve: clean(&a.precision_curve),
                success_curve: clean(&a.success_curve),
            })
            .collect(),
        sequences: seqs
            .iter()
            .map(|s| JsonSeq {
                name: s.name.clone(),
                frames: s.frames,
                decoder: s.decoder.clone(),
                results: s
                    .cells
                    .iter()
                    .map(|c| JsonCell {
                        tracker: c.tracker.clone(),
                        summary: JsonSummary::new(&c.summary, c.fps),
                        runs: c
                            .runs
                            .iter()
                            .map(|r| JsonRun {
                                seed: r.seed,
                                summary: JsonSummary::new(&r.summary, r.fps),
                            })
                            .collect(),
                        precision_curve: clean(&c.precision_curve),
                        success_curve: clean(&c.success_curve),
                    })
                    .collect(),
            })
            .collect(),
    };
    serde_json::to_string_pretty(&report).expect("serialisable") + "\n"
}
