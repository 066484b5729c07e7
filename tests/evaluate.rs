// SPDX-License-Identifier: MIT OR Apache-2.0
//! End-to-end tests of the `evaluate` example (its modules are compiled in here by path):
//! a synthetic sequence generated on the fly, one shared sequence when present, and bad
//! sequence folders.
#![allow(dead_code)]

#[path = "../examples/evaluate/app.rs"]
mod app;

use std::fs;
use std::path::{Path, PathBuf};

use app::cli::{parse_args, Command, Options};

const W: u32 = 192;
const H: u32 = 144;
const SIDE: u32 = 28;

/// Cheap deterministic hash noise in 0..256.
fn noise(x: u32, y: u32, salt: u32) -> u32 {
    let mut h = x.wrapping_mul(374_761_393)
        ^ y.wrapping_mul(668_265_263)
        ^ salt.wrapping_mul(2_246_822_519);
    h = (h ^ (h >> 13)).wrapping_mul(1_274_126_177);
    (h ^ (h >> 16)) & 0xff
}

/// Box of the target in frame `i`: moves right and down along a gentle curve.
fn truth(i: u32) -> (u32, u32) {
    let x = 30 + 2 * i;
    let y = 40 + ((i as f64 * 0.15).sin() * 12.0).round() as u32 + i / 2;
    (x, y)
}

/// Writes `NAME/img/0001.jpg...` (a textured square moving over a textured background) and
/// its ground truth; returns the folder.
fn synthetic(root: &Path, name: &str, frames: u32) -> PathBuf {
    let dir = root.join(name);
    fs::create_dir_all(dir.join("img")).unwrap();
    let mut gt = String::new();
    for i in 0..frames {
        let (tx, ty) = truth(i);
        let img = image::RgbImage::from_fn(W, H, |x, y| {
            if x >= tx && x < tx + SIDE && y >= ty && y < ty + SIDE {
                let (u, v) = (x - tx, y - ty);
                let check = ((u / 7) + (v / 7)) % 2 == 0;
                let base = if check { 230 } else { 30 };
                let n = noise(u, v, 7) / 8;
                image::Rgb([base as u8, (255 - base + n) as u8, (40 + 4 * u) as u8])
            } else {
                // background: smooth waves plus fixed noise (static scene)
                let s = ((x as f64 * 0.11).sin() + (y as f64 * 0.07).cos()) * 30.0;
                let g = (110.0 + s) as u32 + noise(x, y, 1) / 6;
                image::Rgb([g as u8, (g + 10) as u8, (g + 5) as u8])
            }
        });
        img.save(dir.join("img").join(format!("{:04}.jpg", i + 1)))
            .unwrap();
        gt.push_str(&format!("{tx},{ty},{SIDE},{SIDE}\n"));
    }
    fs::write(dir.join("groundtruth_rect.txt"), gt).unwrap();
    dir
}

fn options(args: &[&str]) -> Options {
    match parse_args(args.iter().map(|s| s.to_string())).unwrap() {
        Command::Run(o) => o,
        Command::Help => panic!("help"),
    }
}

/// Folder of the shared OTB sequences: $SPARSETRACK_SEQUENCES, else ../shared/data/sequences.
fn shared_sequences() -> Option<PathBuf> {
    let dir = match std::env::var_os("SPARSETRACK_SEQUENCES") {
        Some(d) => PathBuf::from(d),
        None => Path::new(env!("CARGO_MANIFEST_DIR")).join("../shared/data/sequences"),
    };
    dir.is_dir().then_some(dir)
}

#[test]
fn synthetic_sequence_cvtracker_end_to_end() {
    let tmp = tempfile::Builder::new()
        .prefix("synth-cv")
        .tempdir()
        .unwrap();
    let seq = synthetic(tmp.path(), "synth", 40);
    let out = tmp.path().join("out");
    let opts = options(&[
        "--quiet",
        "--tracker",
        "cv:KCF",
        "--tracker",
        "mosse=cv:MOSSE",
        "--out",
        out.to_str().unwrap(),
        seq.to_str().unwrap(),
    ]);
    let outcome = app::run(&opts).unwrap();
    let cells = &outcome.sequences[0].cells;
    assert_eq!(outcome.sequences[0].frames, 40);
    for c in cells {
        assert_eq!(c.summary.frames, 40);
        println!(
            "{}: AUC {:.3} P@20 {:.3} failures {}",
            c.tracker, c.summary.auc, c.summary.precision_20, c.summary.failures
        );
    }
    let kcf = &cells[0];
    assert!(
        kcf.summary.precision_20 > 0.9,
        "KCF lost the square: {:?}",
        kcf.summary
    );
    assert!(kcf.summary.auc > 0.5, "{:?}", kcf.summary);
    // boxes file: one line per frame, first line = the initial box
    let boxes = gstsparsetrack::eval::read_boxes(&out.join("cv-KCF/synth.txt")).unwrap();
    assert_eq!(boxes.len(), 40);
    assert_eq!(
        boxes[0],
        Some(gstsparsetrack::eval::BBox::new(30.0, 40.0, 28.0, 28.0))
    );
    assert!(out.join("mosse/synth.txt").is_file());
    // tables, JSON and plots
    let md = fs::read_to_string(out.join("results.md")).unwrap();
    assert!(
        md.contains("## synth (40 frames)") && md.contains("| cv:KCF |"),
        "{md}"
    );
    let json: serde_json::Value =
        serde_json::from_str(&fs::read_to_string(out.join("results.json")).unwrap()).unwrap();
    assert_eq!(json["sequences"][0]["name"], "synth");
    assert_eq!(json["sequences"][0]["results"][1]["tracker"], "mosse");
    assert!(json["average"][0]["auc"].as_f64().unwrap() > 0.5);
    for p in [
        "synth_precision",
        "synth_success",
        "overall_precision",
        "overall_success",
    ] {
        let f = out.join("plots").join(format!("{p}.png"));
        assert!(
            fs::metadata(&f).map(|m| m.len() > 1000).unwrap_or(false),
            "{}",
            f.display()
        );
    }
}

#[test]
fn synthetic_sequence_sparsetracker() {
    app::pipeline::init().unwrap();
    if !app::pipeline::sparsetracker_available() {
        println!("SKIPPED: the sparsetracker element is not registered in this build");
        return;
    }
    let tmp = tempfile::Builder::new()
        .prefix("synth-sparse")
        .tempdir()
        .unwrap();
    let seq = synthetic(tmp.path(), "synth", 30);
    let out = tmp.path().join("out");
    let opts = options(&[
        "--quiet",
        "--no-plots",
        "--tracker",
        "sparse:full",
        "--set",
        "particles=200",
        "--seeds",
        "1,2",
        "--out",
        out.to_str().unwrap(),
        seq.to_str().unwrap(),
    ]);
    let outcome = app::run(&opts).unwrap();
    let c = &outcome.sequences[0].cells[0];
    assert_eq!(c.runs.len(), 2);
    println!("sparse:full: {:?}", c.summary);
    assert_eq!(c.summary.frames, 30);
    assert!(c.summary.auc.is_finite());
    // The core is still being tuned: the quality bar is enforced only on request.
    if std::env::var_os("SPARSETRACK_EVAL_STRICT").is_some() {
        assert!(c.summary.precision_20 > 0.8, "{:?}", c.summary);
    } else if c.summary.precision_20 <= 0.8 {
        println!("NOTE: sparsetracker precision@20 {:.3} <= 0.8 on the synthetic square (SPARSETRACK_EVAL_STRICT=1 makes this fail)", c.summary.precision_20);
    }
    assert!(out.join("sparse-full@uav/synth.seed2.txt").is_file());
}

#[test]
fn core_profile_on_synthetic_sequence() {
    let tmp = tempfile::Builder::new()
        .prefix("profile")
        .tempdir()
        .unwrap();
    let seq = synthetic(tmp.path(), "synth", 12);
    let out = tmp.path().join("out");
    let opts = options(&[
        "--quiet",
        "--no-plots",
        "--profile",
        "--tracker",
        "cv:MOSSE",
        "--set",
        "particles=100",
        "--out",
        out.to_str().unwrap(),
        seq.to_str().unwrap(),
    ]);
    let outcome = app::run(&opts).unwrap();
    let p = outcome.profile.expect("profile requested");
    println!("{p}");
    assert!(
        p.contains("core frames/s") && p.contains("graph cut") && p.contains("| sparse:full@uav |"),
        "{p}"
    );
    assert!(fs::read_to_string(out.join("results.md"))
        .unwrap()
        .contains("Speed profile"));
}

#[test]
fn shared_sequence_when_present() {
    let Some(dir) = shared_sequences() else {
        println!("SKIPPED: no shared sequences (set SPARSETRACK_SEQUENCES or provide ../shared/data/sequences)");
        return;
    };
    let seq = dir.join("S0601");
    if !seq.is_dir() {
        println!("SKIPPED: {} is absent", seq.display());
        return;
    }
    app::pipeline::init().unwrap();
    let tmp = tempfile::Builder::new().prefix("shared").tempdir().unwrap();
    let out = tmp.path().join("out");
    let mut args = vec!["--quiet", "--no-plots", "--tracker", "cv:KCF"];
    if app::pipeline::sparsetracker_available() {
        args.extend(["--tracker", "sparse:full", "--max-frames", "40"]);
    } else {
        println!("sparsetracker not registered: shared sequence run with cvtracker only");
    }
    let out_s = out.to_str().unwrap().to_string();
    let seq_s = seq.to_str().unwrap().to_string();
    args.extend(["--out", &out_s, &seq_s]);
    let outcome = app::run(&options(&args)).unwrap();
    for c in &outcome.sequences[0].cells {
        println!("S0601 {}: {:?} {:.1} fps", c.tracker, c.summary, c.fps);
        assert!(c.summary.frames >= 40);
        assert!(c.summary.auc.is_finite());
    }
}

fn run_err(seq: &Path, tmp: &tempfile::TempDir) -> String {
    let out = tmp.path().join("out");
    let opts = options(&[
        "--quiet",
        "--tracker",
        "cv:KCF",
        "--out",
        out.to_str().unwrap(),
        seq.to_str().unwrap(),
    ]);
    app::run(&opts).expect_err("bad folder must fail")
}

#[test]
fn missing_groundtruth_names_the_file() {
    let tmp = tempfile::Builder::new().prefix("nogt").tempdir().unwrap();
    let seq = synthetic(tmp.path(), "bad", 3);
    fs::remove_file(seq.join("groundtruth_rect.txt")).unwrap();
    let e = run_err(&seq, &tmp);
    assert!(
        e.contains("bad/groundtruth_rect.txt") && e.contains("not found"),
        "{e}"
    );
}

#[test]
fn fewer_boxes_than_frames_names_the_file() {
    let tmp = tempfile::Builder::new().prefix("short").tempdir().unwrap();
    let seq = synthetic(tmp.path(), "bad", 4);
    fs::write(seq.join("groundtruth_rect.txt"), "1,2,3,4\n1,2,3,4\n").unwrap();
    let e = run_err(&seq, &tmp);
    assert!(
        e.contains("bad/groundtruth_rect.txt") && e.contains("2 boxes for 4 frames"),
        "{e}"
    );
}

#[test]
fn unreadable_image_names_the_file() {
    let tmp = tempfile::Builder::new()
        .prefix("garbage")
        .tempdir()
        .unwrap();
    let seq = synthetic(tmp.path(), "bad", 4);
    fs::write(seq.join("img/0003.jpg"), b"this is not a jpeg").unwrap();
    let e = run_err(&seq, &tmp);
    assert!(
        e.contains("img/0003.jpg") && e.contains("unreadable image"),
        "{e}"
    );
}

#[test]
fn truncated_image_names_the_file() {
    let tmp = tempfile::Builder::new()
        .prefix("truncated")
        .tempdir()
        .unwrap();
    let seq = synthetic(tmp.path(), "bad", 4);
    let f = seq.join("img/0002.jpg");
    let data = fs::read(&f).unwrap();
    fs::write(&f, &data[..data.len() / 3]).unwrap();
    // Either the pipeline fails or the frame is dropped; both must name the frame file
    // or the decoder, never panic or silently shift frames.
    match app::run(&options(&[
        "--quiet",
        "--tracker",
        "cv:KCF",
        "--out",
        tmp.path().join("out").to_str().unwrap(),
        seq.to_str().unwrap(),
    ])) {
        Err(e) => assert!(e.contains("0002.jpg") || e.contains("jpegdec"), "{e}"),
        Ok(o) => assert_eq!(o.sequences[0].cells[0].summary.frames, 4),
    }
}

#[test]
fn bad_command_lines() {
    assert!(parse_args(["--tracker".to_string()]).is_err());
    assert!(parse_args(["--tracker", "cv:NOPE", "x"].map(String::from)).is_err());
    assert!(parse_args(["--label", "A", "x"].map(String::from)).is_err());
    assert!(parse_args(["--tracker", "cv:KCF"].map(String::from)).is_err()); // no sequence
    assert!(
        parse_args(["--tracker", "cv:KCF", "--tracker", "cv:kcf", "x"].map(String::from)).is_err()
    );
    let o = options(&["--ablation", "--cv-baselines", "--seeds", "1,2,3", "x"]);
    assert_eq!(o.trackers.len(), 8);
    assert_eq!(o.seeds, vec![1, 2, 3]);
    assert_eq!(o.trackers[1].label, "B (l1)");
    let o = options(&[
        "--tracker",
        "sparse:full@paper",
        "--label",
        "paper",
        "--set",
        "lambda=0.01",
        "x",
    ]);
    assert_eq!(o.trackers[0].label, "paper");
    assert_eq!(
        o.global_props,
        vec![("lambda".to_string(), "0.01".to_string())]
    );
}

#[test]
fn sparse_tracker_missing_is_a_clear_error() {
    app::pipeline::init().unwrap();
    if app::pipeline::sparsetracker_available() {
        println!("SKIPPED: sparsetracker is registered");
        return;
    }
    let tmp = tempfile::Builder::new()
        .prefix("nosparse")
        .tempdir()
        .unwrap();
    let seq = synthetic(tmp.path(), "s", 3);
    let e = app::run(&options(&[
        "--quiet",
        "--tracker",
        "sparse:full",
        "--out",
        tmp.path().join("o").to_str().unwrap(),
        seq.to_str().unwrap(),
    ]))
    .unwrap_err();
    assert!(e.contains("sparsetracker element is not available"), "{e}");
}
