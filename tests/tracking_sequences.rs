// SPDX-License-Identifier: MIT OR Apache-2.0
//! Accuracy of the tracker core against ground truth on the shared OTB-layout sequences
//! (`../shared/data/sequences`, or `$SPARSETRACK_SEQUENCES`). Skipped, with a message, when the
//! sequences are absent; CI always has them.
//!
//! Prints centre error, precision@20, mean IoU and AUC for the paper preset's Models A-D and for
//! the default preset, per seed and as 3-seed means, and asserts floors on 3-seed means.

use gstsparsetrack::eval::{summarize, Sequence, Summary};
use gstsparsetrack::tracking::{Model, Preset, TrackerParams};

mod common;
use common::frames;

const SEEDS: [u64; 3] = [1, 2, 3];
const SEQUENCES: [&str; 7] = [
    "Car4",
    "jogging",
    "CarChase2",
    "person11",
    "truck2",
    "S0601",
    "horse",
];

fn track(params: &TrackerParams, frames: &[frames::GreyFrame], seq: &Sequence) -> Summary {
    let init = seq.init_box().expect("first box");
    let run = frames::track_like_element(params, frames, &init);
    let mut s = summarize(&run.boxes, &seq.groundtruth);
    s.failures = run.failures;
    s
}

fn configs() -> Vec<(String, TrackerParams)> {
    let mut v = Vec::new();
    for (name, model) in [
        ("A", Model::Full),
        ("B", Model::L1),
        ("C", Model::Temporal),
        ("D", Model::Occlusion),
    ] {
        let p = TrackerParams {
            model,
            ..TrackerParams::preset(Preset::Paper)
        };
        v.push((format!("paper-{name}"), p));
    }
    v.push(("default".to_string(), TrackerParams::default()));
    v
}

#[test]
fn accuracy_on_shared_sequences() {
    let Some(dir) = frames::sequences_dir() else {
        println!("SKIPPED accuracy_on_shared_sequences: no shared sequences (../shared/data/sequences or $SPARSETRACK_SEQUENCES)");
        return;
    };
    let configs = configs();
    // means[config][sequence]
    let mut means: Vec<Vec<Summary>> = vec![Vec::new(); configs.len()];
    for name in SEQUENCES {
        let seq = Sequence::open(&dir.join(name)).unwrap_or_else(|e| panic!("{e}"));
        let frames = frames::load_grey(&seq.frames);
        for (ci, (cname, base)) in configs.iter().enumerate() {
            let runs: Vec<Summary> = SEEDS
                .iter()
                .map(|&seed| {
                    let p = TrackerParams {
                        seed,
                        ..base.clone()
                    };
                    let s = track(&p, &frames, &seq);
                    println!(
                        "{name:10} {cname:8} seed {seed}: CLE {:7.1}  P@20 {:.3}  IoU {:.3}  AUC {:.3}",
                        s.mean_centre_error, s.precision_20, s.mean_iou, s.auc
                    );
                    s
                })
                .collect();
            let m = Summary::mean(&runs);
            println!(
                "{name:10} {cname:8} mean  : CLE {:7.1}  P@20 {:.3}  IoU {:.3}  AUC {:.3}",
                m.mean_centre_error, m.precision_20, m.mean_iou, m.auc
            );
            means[ci].push(m);
        }
    }
    println!(
        "\n3-seed mean AUC     {}",
        SEQUENCES.map(|s| format!("{s:>9}")).join("")
    );
    for (ci, (cname, _)) in configs.iter().enumerate() {
        let row: String = means[ci].iter().map(|m| format!("{:9.3}", m.auc)).collect();
        let avg = means[ci].iter().map(|m| m.auc).sum::<f64>() / means[ci].len() as f64;
        println!("{cname:19} {row}   mean {avg:.3}");
    }
    let auc =
        |ci: usize, seq: &str| means[ci][SEQUENCES.iter().position(|s| *s == seq).unwrap()].auc;
    // issue floors for the paper's full model (Model A, Table III)
    let mut failures = Vec::new();
    for (seq, floor) in [("Car4", 0.60), ("CarChase2", 0.80), ("horse", 0.55)] {
        if auc(0, seq) < floor {
            failures.push(format!(
                "paper Model A on {seq}: AUC {:.3} < {floor}",
                auc(0, seq)
            ));
        }
    }
    assert!(failures.is_empty(), "{failures:#?}");
}
