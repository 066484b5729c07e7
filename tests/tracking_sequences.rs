// SPDX-License-Identifier: MIT OR Apache-2.0
//! Accuracy of the tracker core against ground truth on the eleven shared OTB-layout sequences
//! (`../shared/data/sequences`, or `$SPARSETRACK_SEQUENCES`). Skipped, with a message, when the
//! sequences are absent; CI always has them.
//!
//! The frames are decoded by GStreamer as in the pipeline and the boxes are reported as the
//! element reports them, so these scores are the pipeline's. Runs the default (`uav`) preset
//! on every sequence and the paper preset's Model A on the three with the floors (Car4,
//! CarChase2, horse), over seeds 1-3; prints AUC per seed, the 3-seed mean and the seed
//! spread, and asserts floors on the 3-seed means: the for Model A, and for the
//! default preset a margin below what it reaches (docs/RESULTS.md). Models B-D and Model A on
//! the other sequences are measured by `scripts/results.sh`, not here (CI time).
//!
//! The default preset is also held to floors on the nine validation sequences
//! (`../shared/data/validation`, or `$SPARSETRACK_VALIDATION` for the seven that
//! `../shared/tools/extract-validation.sh` builds); those absent are skipped with a message.

use gstsparsetrack::eval::{summarize, Sequence, Summary};
use gstsparsetrack::tracking::{LumaView, Preset, TrackerParams};
use rayon::prelude::*;

mod common;
use common::frames::{self, Pacing};

const SEEDS: [u64; 3] = [1, 2, 3];

/// Every shared sequence with the default preset's floor on its 3-seed mean AUC: a margin below
/// what it reaches (Car4 0.856, jogging 0.746, CarChase2 0.907, person11 0.418, truck2 0.697,
/// S0601 0.682, horse 0.710, Gull1 0.378, boat1 0.798, truck4_2 0.695, wakeboard4 0.399), wider
/// where the seeds disagree (Gull1: 0.32, 0.35, 0.46). The floors
/// guard what each part earns: the filter's weight of 8 raised truck4_2 (0.254 at weight 5);
/// the scale filter's size
/// gate keeps truck4_2 (0.28 without it), its verification boat1 (0.60 without it);
/// re-detection while the filter doubts keeps S0601's third seed (0.29 without it); the exact
/// coding's ridge keeps boat1 (0.648 without it); predicting in the picture where the camera
/// follows its target keeps wakeboard4 (0.261 without it); the filter's second peak keeps
/// truck4_2's truck when it comes out from behind the palm tree that the filter learnt at
/// frame 41 (0.435 without it: seed 3 stays on the tree, 0.12); the centre moved halfway to
/// the filter's peak raises jogging, horse, Gull1 and wakeboard4 (0.706, 0.680, 0.374, 0.338
/// without it); and a jump while tracking that waits a frame keeps S0601's seed 2 (0.577
/// without it: the search takes a queued look-alike a frame before the target comes out from
/// behind the gantry sign); the small truck's initial views jittered within a fifth of its
/// side keep truck4_2's seed 2 (0.661, seeds 0.69, 0.54, 0.75, with them 4 px off: update
/// 20). These floors record where the tracker is, they do not claim the
/// issue's targets (docs/RESULTS.md, update 11).
const SEQUENCES: [(&str, f64); 11] = [
    ("Car4", 0.80),
    ("jogging", 0.68),
    ("CarChase2", 0.87),
    ("person11", 0.38),
    ("truck2", 0.65),
    ("S0601", 0.65),
    ("horse", 0.65),
    ("Gull1", 0.33),
    ("boat1", 0.73),
    ("truck4_2", 0.67),
    ("wakeboard4", 0.34),
];

/// The floors for the paper's full model (Model A, Table III).
const PAPER_FLOORS: [(&str, f64); 3] = [("Car4", 0.60), ("CarChase2", 0.80), ("horse", 0.55)];

fn track(
    params: &TrackerParams,
    pacing: Pacing,
    frames: &[frames::GreyFrame],
    seq: &Sequence,
) -> Summary {
    let init = seq.init_box().expect("first box");
    let run = frames::track_like_element(params, frames, &init, pacing);
    let mut s = summarize(&run.boxes, &seq.groundtruth);
    s.failures = run.failures;
    s
}

#[test]
fn accuracy_on_shared_sequences() {
    let Some(dir) = frames::sequences_dir() else {
        println!("SKIPPED accuracy_on_shared_sequences: no shared sequences (../shared/data/sequences or $SPARSETRACK_SEQUENCES)");
        return;
    };
    let configs = [
        (
            "paper-A",
            TrackerParams::preset(Preset::Paper),
            Pacing::Fixed,
        ),
        ("default", TrackerParams::default(), Pacing::Rate),
    ];
    // auc[config][sequence][seed]
    let mut auc = vec![vec![Vec::new(); SEQUENCES.len()]; configs.len()];
    for (si, (name, _)) in SEQUENCES.iter().enumerate() {
        let seq = Sequence::open(&dir.join(name)).unwrap_or_else(|e| panic!("{e}"));
        let frames = frames::load_grey(&seq.frames);
        // one tracker per (config, seed), single-threaded each, in parallel: the boxes do not
        // depend on the thread count
        // Model A only where it has a floor (CI time)
        let paper = PAPER_FLOORS.iter().any(|(s, _)| s == name);
        let jobs: Vec<(usize, u64)> = (0..configs.len())
            .filter(|&c| c > 0 || paper)
            .flat_map(|c| SEEDS.iter().map(move |&s| (c, s)))
            .collect();
        let runs: Vec<(usize, u64, Summary)> = jobs
            .par_iter()
            .map(|&(ci, seed)| {
                let p = TrackerParams {
                    seed,
                    threads: 1,
                    ..configs[ci].1.clone()
                };
                (ci, seed, track(&p, configs[ci].2, &frames, &seq))
            })
            .collect();
        for (ci, seed, s) in runs {
            println!(
                "{name:10} {:8} seed {seed}: CLE {:7.1}  P@20 {:.3}  IoU {:.3}  AUC {:.3}",
                configs[ci].0, s.mean_centre_error, s.precision_20, s.mean_iou, s.auc
            );
            auc[ci][si].push(s.auc);
        }
    }
    let mean = |v: &[f64]| v.iter().sum::<f64>() / v.len().max(1) as f64;
    let spread = |v: &[f64]| {
        v.iter().cloned().fold(f64::MIN, f64::max) - v.iter().cloned().fold(f64::MAX, f64::min)
    };
    println!(
        "\n3-seed mean AUC (spread) {}",
        SEQUENCES
            .iter()
            .map(|(s, _)| format!("{s:>14}"))
            .collect::<String>()
    );
    for (ci, (cname, _, _)) in configs.iter().enumerate() {
        let row: String = auc[ci]
            .iter()
            .map(|v| {
                if v.is_empty() {
                    format!("{:>14}", "–")
                } else {
                    format!("{:>7.3} ({:.2})", mean(v), spread(v))
                }
            })
            .collect();
        let run: Vec<&Vec<f64>> = auc[ci].iter().filter(|v| !v.is_empty()).collect();
        let avg = run.iter().map(|v| mean(v)).sum::<f64>() / run.len().max(1) as f64;
        println!(
            "{cname:24} {row}   mean {avg:.3} over {} sequences",
            run.len()
        );
    }
    let idx = |seq: &str| SEQUENCES.iter().position(|(s, _)| *s == seq).unwrap();
    let mut failures = Vec::new();
    for (seq, floor) in PAPER_FLOORS {
        let m = mean(&auc[0][idx(seq)]);
        if m < floor {
            failures.push(format!("paper Model A on {seq}: AUC {m:.3} < {floor}"));
        }
    }
    for (si, (seq, floor)) in SEQUENCES.iter().enumerate() {
        let m = mean(&auc[1][si]);
        if m < *floor {
            failures.push(format!("default preset on {seq}: AUC {m:.3} < {floor}"));
        }
    }
    assert!(failures.is_empty(), "{failures:#?}");
}

/// The validation set (`../shared/data/validation/README.md`): nine UAV sequences the default
/// was not tuned on, with the default preset's floor on each 3-seed mean AUC, a margin below
/// what it reaches through the pipeline (docs/RESULTS.md, update 25: wakeboard7 0.508,
/// wakeboard10 0.265, group1_4 0.595, group3_2 0.313, wakeboard3 0.403, Surfing06 0.636,
/// air_conditioning_box1 0.741, Yacht2 0.775, Animal1 0.462), wider where the seeds disagree
/// (group1_4 0.61, 0.64, 0.54; group3_2 0.14, 0.38, 0.41: group3_2's floor guards
/// `redetect-reconstruct`, 0.144 without it). group1_4's and wakeboard3's floors guard coasting only on
/// frames that count towards loss (0.409 and 0.297 when a dip above the loss threshold also
/// coasts), group1_4's also the templates learnt while the confidence is low
/// (`freeze-when-lost` off). These record
/// where the default stands on video it was not tuned on; they do not claim issue 34's
/// targets. Two sequences are
/// in `../shared/data/validation`; the other seven are built by
/// `../shared/tools/extract-validation.sh` and found in `$SPARSETRACK_VALIDATION` (the folder
/// it wrote); one found in neither place is skipped with a message.
const VALIDATION: [(&str, f64); 9] = [
    ("wakeboard7", 0.45),
    ("wakeboard10", 0.24),
    ("group1_4", 0.50),
    ("group3_2", 0.22),
    ("wakeboard3", 0.36),
    ("Surfing06", 0.60),
    ("air_conditioning_box1", 0.70),
    ("Yacht2", 0.72),
    ("Animal1", 0.42),
];

/// Where the validation sequence `name` is: `$SPARSETRACK_VALIDATION/name`, else
/// `../shared/data/validation/name`; `None` when it is in neither.
fn validation_dir(name: &str) -> Option<std::path::PathBuf> {
    let shared = std::path::Path::new(env!("CARGO_MANIFEST_DIR")).join("../shared/data/validation");
    std::env::var_os("SPARSETRACK_VALIDATION")
        .map(std::path::PathBuf::from)
        .into_iter()
        .chain([shared])
        .map(|d| d.join(name))
        .find(|d| d.join("groundtruth_rect.txt").is_file())
}

#[test]
fn accuracy_on_validation_sequences() {
    let mut failures = Vec::new();
    let mut measured = 0;
    for (name, floor) in VALIDATION {
        let Some(dir) = validation_dir(name) else {
            println!(
                "SKIPPED {name}: not in $SPARSETRACK_VALIDATION nor ../shared/data/validation \
                 (build it with ../shared/tools/extract-validation.sh)"
            );
            continue;
        };
        let seq = Sequence::open(&dir).unwrap_or_else(|e| panic!("{e}"));
        let frames = frames::load_grey(&seq.frames);
        let auc = default_aucs(|p| track(p, Pacing::Rate, &frames, &seq).auc);
        let mean = auc.iter().sum::<f64>() / auc.len() as f64;
        println!("{name:22} default, seeds 1-3: AUC {auc:.3?}, mean {mean:.3}");
        measured += 1;
        if mean < floor {
            failures.push(format!("default preset on {name}: AUC {mean:.3} < {floor}"));
        }
    }
    println!(
        "{measured} of {} validation sequences measured",
        VALIDATION.len()
    );
    assert!(failures.is_empty(), "{failures:#?}");
}

/// `run`'s AUC for the default preset on each of seeds 1-3 (one thread each, in parallel).
fn default_aucs(run: impl Fn(&TrackerParams) -> f64 + Sync) -> Vec<f64> {
    SEEDS
        .par_iter()
        .map(|&seed| {
            run(&TrackerParams {
                seed,
                threads: 1,
                ..TrackerParams::default()
            })
        })
        .collect()
}

/// A radiometric thermal camera's raw output is a narrow band of counts in a 16-bit word (a
/// 14-bit core sees a few hundred counts across a scene). The core takes them as they are,
/// without a stretch to the full range: horse (thermal) as counts 7000 + 2·v, a 510-count
/// band, keeps its rider. Measured 0.757 / 0.757 / 0.767 against 0.699 / 0.702 / 0.709 for the
/// same frames as v·257 (docs/RESULTS.md, update 16; not the same boxes: the unit-norm
/// patches keep the offset, which flattens the sparse term against the filter's).
#[test]
fn raw_sixteen_bit_counts_are_tracked_without_a_stretch() {
    let Some(dir) = frames::sequences_dir() else {
        println!("SKIPPED raw_sixteen_bit_counts_are_tracked_without_a_stretch: no shared sequences (../shared/data/sequences or $SPARSETRACK_SEQUENCES)");
        return;
    };
    let seq = Sequence::open(&dir.join("horse")).unwrap_or_else(|e| panic!("{e}"));
    let grey = frames::load_grey(&seq.frames);
    let raw: Vec<Vec<u16>> = grey
        .iter()
        .map(|g| g.data.iter().map(|&v| 7000 + 2 * v as u16).collect())
        .collect();
    let (w, h) = (grey[0].width, grey[0].height);
    let init = seq.init_box().expect("first box");
    let auc = default_aucs(|p| {
        let view = |i: usize| LumaView::from_u16(&raw[i], w, h, w).expect("packed frame");
        let run = frames::track_views_like_element(p, raw.len(), view, &init, Pacing::Rate);
        summarize(&run.boxes, &seq.groundtruth).auc
    });
    println!("horse as raw counts 7000 + 2v, seeds 1-3: AUC {auc:.3?}");
    let mean = auc.iter().sum::<f64>() / auc.len() as f64;
    // the floor of the 8-bit frames (SEQUENCES)
    assert!(mean >= 0.65, "{auc:?}");
}

/// Extension `redetect-reconstruct` on real frames: on Gull1, seed 1, the gull changes shape
/// as it turns and the track counts towards loss from frame 63 while still on it. A second
/// gull 250 px away then scores a higher sparse confidence (0.58 against 0.3-0.5), and without
/// the extension the search moves there at frame 70 (docs/RESULTS.md, update 25). Its patch
/// is reconstructed worse by the target's templates than where the track is, so with the
/// extension the track stays on the gull through frame 85.
#[test]
fn on_gull1_a_second_gull_is_not_taken_for_the_target_while_it_is_doubted() {
    let Some(dir) = frames::sequences_dir() else {
        println!("SKIPPED on_gull1_a_second_gull_is_not_taken_for_the_target_while_it_is_doubted: no shared sequences");
        return;
    };
    let seq = Sequence::open(&dir.join("Gull1")).unwrap_or_else(|e| panic!("{e}"));
    // frames 1-85 (index 84 is frame 85)
    let frames = frames::load_grey(&seq.frames[..85]);
    let init = seq.init_box().expect("first box");
    let on = TrackerParams {
        seed: 1,
        threads: 1,
        ..TrackerParams::default()
    };
    assert!(
        on.extensions.redetect_reconstruct,
        "off in the default preset"
    );
    let mut off = on.clone();
    off.extensions.redetect_reconstruct = false;
    // the centre error of the core's estimate on each frame (reported or not: the state is
    // lost for much of the stretch), indexed by frame number - 1
    let error = |params: &TrackerParams| -> Vec<f32> {
        let run = frames::track_like_element(params, &frames, &init, Pacing::Rate);
        let mut e = vec![f32::INFINITY; frames.len()];
        for o in &run.outputs {
            let i = o.frame as usize - 1;
            if let (Some(slot), Some(Some(t))) = (e.get_mut(i), seq.groundtruth.get(i)) {
                *slot = o.bbox.centre_distance(t);
            }
        }
        e
    };
    let (with, without) = (error(&on), error(&off));
    // the case: without the check the track is on the other gull from frame 71 on
    assert!(
        without[70..].iter().all(|&e| e > 150.0),
        "without redetect-reconstruct the track did not move to the second gull: {:?}",
        &without[60..]
    );
    // with it, the track is on the gull (about 70 x 50 px) to frame 85
    assert!(
        with[1..].iter().all(|&e| e < 40.0),
        "with redetect-reconstruct the track left the gull: {with:?}"
    );
}
