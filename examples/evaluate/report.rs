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
                // stored peer results have no time
                fps: if secs > 0.0 {
                    frames as f64 / secs
                } else {
                    f64::NAN
                },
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
    md.push_str(&auc_table(seqs, avg));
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
        md.push_str(&seed_table(&s.cells));
    }
    md
}

/// Max minus min of the per-run AUCs (0 for one run).
pub fn auc_spread(c: &Cell) -> f64 {
    let aucs = c.runs.iter().map(|r| r.summary.auc);
    let max = aucs.clone().fold(f64::NEG_INFINITY, f64::max);
    let min = aucs.fold(f64::INFINITY, f64::min);
    if max >= min {
        max - min
    } else {
        0.0
    }
}

/// Success AUC per tracker and sequence (mean over seeds; the seed spread, max − min, in
/// brackets where there are several seeds), and the mean over sequences.
fn auc_table(seqs: &[SeqResult], avg: &[Average]) -> String {
    let mut md = String::from(
        "Success AUC per sequence: mean over seeds, (seed spread = max − min) where there are \
         several seeds.\n\n| tracker |",
    );
    for s in seqs {
        md.push_str(&format!(" {} |", s.name));
    }
    md.push_str(" mean |\n|---|");
    md.push_str(&"---:|".repeat(seqs.len() + 1));
    md.push('\n');
    for (t, a) in avg.iter().enumerate() {
        md.push_str(&format!("| {} |", a.tracker));
        for s in seqs {
            let c = &s.cells[t];
            if c.runs.len() > 1 {
                md.push_str(&format!(
                    " {} ({}) |",
                    f(c.summary.auc, 3),
                    f(auc_spread(c), 2)
                ));
            } else {
                md.push_str(&format!(" {} |", f(c.summary.auc, 3)));
            }
        }
        md.push_str(&format!(" **{}** |\n", f(a.summary.auc, 3)));
    }
    md.push('\n');
    md
}

/// AUC of each seed, their mean and spread, for the trackers run with several seeds.
fn seed_table(cells: &[Cell]) -> String {
    let multi: Vec<&Cell> = cells.iter().filter(|c| c.runs.len() > 1).collect();
    let Some(first) = multi.first() else {
        return String::new();
    };
    let mut md = String::from("| tracker | AUC mean | spread |");
    for r in &first.runs {
        md.push_str(&format!(" seed {} |", r.seed.unwrap_or(0)));
    }
    md.push_str("\n|---|---:|---:|");
    md.push_str(&"---:|".repeat(first.runs.len()));
    md.push('\n');
    for c in multi {
        md.push_str(&format!(
            "| {} | {} | {} |",
            c.tracker,
            f(c.summary.auc, 3),
            f(auc_spread(c), 3)
        ));
        for r in &c.runs {
            md.push_str(&format!(" {} |", f(r.summary.auc, 3)));
        }
        md.push('\n');
    }
    md.push('\n');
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
    /// Max − min of the per-seed AUCs.
    auc_spread: f64,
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
                        auc_spread: auc_spread(c),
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
