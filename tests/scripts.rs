// SPDX-License-Identifier: MIT OR Apache-2.0
//! The pipeline scripts in `pipelines/`, run as a user would: from another directory, with
//! relative paths. Outputs land where the user is, never in the repository; OTB folders with
//! 4- or 5-digit names and grey JPEGs work; bad input says what is wrong. The plugin is the one
//! this test build produced (copied next to a private registry, so nothing else is scanned).

use std::path::{Path, PathBuf};
use std::process::{Command, Output};

fn repo() -> &'static Path {
    Path::new(env!("CARGO_MANIFEST_DIR"))
}

/// A temporary working directory and a plugin folder holding this build's sparsetracker.
struct Sandbox {
    dir: tempfile::TempDir,
    plugins: PathBuf,
}

fn sandbox() -> Sandbox {
    let dir = tempfile::tempdir().unwrap();
    let plugins = dir.path().join(".plugins");
    std::fs::create_dir_all(&plugins).unwrap();
    // tests run from target/<profile>/deps, where cargo also leaves the cdylib
    let deps = std::env::current_exe()
        .unwrap()
        .parent()
        .unwrap()
        .to_path_buf();
    let lib = deps.join("libgstsparsetrack.so");
    assert!(lib.exists(), "no {} (built with the tests)", lib.display());
    std::fs::copy(&lib, plugins.join("libgstsparsetrack.so")).unwrap();
    Sandbox { dir, plugins }
}

impl Sandbox {
    fn path(&self) -> &Path {
        self.dir.path()
    }

    fn run(&self, script: &str, args: &[&str], env: &[(&str, &str)]) -> Output {
        let mut c = Command::new(repo().join("pipelines").join(script));
        c.args(args)
            .current_dir(self.path())
            .env("GST_PLUGIN_PATH", &self.plugins)
            .env("GST_REGISTRY", self.path().join(".registry.bin"))
            .env_remove("DRY_RUN");
        for (k, v) in env {
            c.env(k, v);
        }
        c.output().unwrap()
    }
}

fn text(o: &Output) -> String {
    format!(
        "status {:?}\nstdout: {}\nstderr: {}",
        o.status,
        String::from_utf8_lossy(&o.stdout),
        String::from_utf8_lossy(&o.stderr)
    )
}

fn csv_rows(p: &Path) -> usize {
    std::fs::read_to_string(p)
        .unwrap_or_else(|e| panic!("{}: {e}", p.display()))
        .lines()
        .count()
        - 1
}

#[test]
fn otb_to_csv_writes_where_the_user_is_and_strips_an_extension_from_the_prefix() {
    let s = sandbox();
    // default input (the bundled clip), default output prefix: ./carchase2.{csv,mp4}
    let o = s.run("otb-to-csv.sh", &[], &[]);
    assert!(o.status.success(), "{}", text(&o));
    assert_eq!(csv_rows(&s.path().join("carchase2.csv")), 80);
    assert!(s.path().join("carchase2.mp4").metadata().unwrap().len() > 1000);
    assert!(!repo().join("carchase2.csv").exists());
    // a relative prefix given with an extension: out/run.csv -> out/run.csv + out/run.mp4
    let clip = repo().join("tests/data/carchase2");
    let o = s.run(
        "otb-to-csv.sh",
        &[clip.to_str().unwrap(), "out/run.csv"],
        &[],
    );
    assert!(o.status.success(), "{}", text(&o));
    assert_eq!(csv_rows(&s.path().join("out/run.csv")), 80);
    assert!(s.path().join("out/run.mp4").exists());
    assert!(!s.path().join("out/run.csv.csv").exists());
}

/// A small OTB folder: the bundled clip's first `n` frames under `digits`-digit names.
fn otb_copy(dir: &Path, n: usize, digits: usize, truth: bool) -> PathBuf {
    let seq = dir.join(format!("seq{digits}"));
    std::fs::create_dir_all(seq.join("img")).unwrap();
    let clip = repo().join("tests/data/carchase2");
    for i in 1..=n {
        std::fs::copy(
            clip.join(format!("img/{i:04}.jpg")),
            seq.join(format!("img/{i:0digits$}.jpg")),
        )
        .unwrap();
    }
    if truth {
        let gt = std::fs::read_to_string(clip.join("groundtruth_rect.txt")).unwrap();
        std::fs::write(seq.join("groundtruth_rect.txt"), gt).unwrap();
    }
    seq
}

#[test]
fn otb_to_csv_reads_five_digit_names_and_says_when_the_truth_is_missing() {
    let s = sandbox();
    otb_copy(s.path(), 6, 5, true);
    let o = s.run("otb-to-csv.sh", &["seq5", "five"], &[]);
    assert!(o.status.success(), "{}", text(&o));
    assert_eq!(csv_rows(&s.path().join("five.csv")), 6);

    otb_copy(s.path(), 3, 4, false);
    let o = s.run("otb-to-csv.sh", &["seq4"], &[]);
    assert!(!o.status.success(), "{}", text(&o));
    assert!(
        String::from_utf8_lossy(&o.stderr).contains("groundtruth_rect.txt is missing"),
        "{}",
        text(&o)
    );
    // BOX= gives the box instead
    let o = s.run("otb-to-csv.sh", &["seq4"], &[("BOX", "269,126,177,127")]);
    assert!(o.status.success(), "{}", text(&o));
    assert_eq!(csv_rows(&s.path().join("seq4.csv")), 3);
}

#[test]
fn grey_jpegs_that_jpegdec_drops_get_a_decoder_that_reads_them() {
    let Some(car4) = std::env::var_os("SPARSETRACK_SEQUENCES")
        .map(PathBuf::from)
        .or_else(|| Some(repo().join("../shared/data/sequences")))
        .map(|d| d.join("Car4"))
        .filter(|d| d.is_dir())
    else {
        println!(
            "SKIPPED grey_jpegs_that_jpegdec_drops_get_a_decoder_that_reads_them: no shared Car4"
        );
        return;
    };
    let s = sandbox();
    let o = s.run(
        "otb-to-csv.sh",
        &[car4.to_str().unwrap(), "car4"],
        &[("DRY_RUN", "1")],
    );
    assert!(o.status.success(), "{}", text(&o));
    let cmd = String::from_utf8_lossy(&o.stdout);
    assert!(cmd.contains("! avdec_mjpeg !"), "{cmd}");
    assert!(cmd.contains("%04d.jpg"), "{cmd}");
}

#[test]
fn network_stream_without_a_box_does_not_pass_an_empty_init_box() {
    let s = sandbox();
    let o = s.run(
        "network-stream.sh",
        &["rtsp://camera/main"],
        &[("DRY_RUN", "1")],
    );
    assert!(o.status.success(), "{}", text(&o));
    let cmd = String::from_utf8_lossy(&o.stdout);
    assert!(!cmd.contains("init-box"), "{cmd}");
    assert!(cmd.contains("sparsetracker draw=true"), "{cmd}");
    let o = s.run(
        "network-stream.sh",
        &["rtsp://camera/main", "10,20,30,40"],
        &[("DRY_RUN", "1")],
    );
    let cmd = String::from_utf8_lossy(&o.stdout);
    assert!(
        cmd.contains("sparsetracker init-box=10,20,30,40 draw=true"),
        "{cmd}"
    );
}

#[test]
fn live_preview_without_a_display_asks_for_a_sink_and_runs_with_one() {
    let s = sandbox();
    let mut c = Command::new(repo().join("pipelines/live-preview.sh"));
    c.current_dir(s.path())
        .env("GST_PLUGIN_PATH", &s.plugins)
        .env("GST_REGISTRY", s.path().join(".registry.bin"))
        .env_remove("DISPLAY")
        .env_remove("WAYLAND_DISPLAY")
        .env_remove("SINK");
    let o = c.output().unwrap();
    assert!(!o.status.success());
    assert!(
        String::from_utf8_lossy(&o.stderr).contains("set SINK"),
        "{}",
        text(&o)
    );
    let o = s.run(
        "live-preview.sh",
        &[],
        &[
            ("SOURCE", "videotestsrc pattern=ball num-buffers=10"),
            ("SINK", "fakesink"),
        ],
    );
    assert!(o.status.success(), "{}", text(&o));
}

#[test]
fn file_to_mp4_and_infrared_take_relative_paths() {
    let s = sandbox();
    let made = Command::new("gst-launch-1.0")
        .args([
            "-q",
            "videotestsrc",
            "pattern=ball",
            "num-buffers=20",
            "!",
            "video/x-raw,width=160,height=120",
            "!",
            "x264enc",
            "!",
            "mp4mux",
            "!",
            "filesink",
            "location=in.mp4",
        ])
        .current_dir(s.path())
        .output()
        .unwrap();
    assert!(made.status.success(), "{}", text(&made));
    let o = s.run(
        "file-to-mp4.sh",
        &["in.mp4", "60,40,40,40", "res/ball.mp4"],
        &[],
    );
    assert!(o.status.success(), "{}", text(&o));
    assert_eq!(csv_rows(&s.path().join("res/ball.csv")), 20);
    assert!(s.path().join("res/ball.mp4").exists());

    otb_copy(s.path(), 5, 4, true);
    let o = s.run("infrared-gray16.sh", &["seq4"], &[]);
    assert!(o.status.success(), "{}", text(&o));
    assert_eq!(csv_rows(&s.path().join("seq4-gray16.csv")), 5);
}

/// An example binary `cargo test` built beside this test (`target/<profile>/examples/`).
fn example(name: &str) -> PathBuf {
    let exe = std::env::current_exe().unwrap();
    exe.parent()
        .and_then(Path::parent)
        .unwrap()
        .join("examples")
        .join(name)
}

#[test]
fn track_core_explains_itself_and_refuses_bad_arguments_without_a_panic() {
    let tc = example("track_core");
    let help = Command::new(&tc).arg("--help").output().unwrap();
    assert!(help.status.success(), "{}", text(&help));
    assert!(String::from_utf8_lossy(&help.stdout).contains("usage: track_core"));
    for bad in [
        &["--bogus"][..],
        &["--seeds"],
        &["--models", "X", "/tmp"],
        &["--set", "cf-weight=x", "/tmp"],
        &["--jobs", "two", "/tmp"],
        &[],
        &["/nonexistent/sequence"],
    ] {
        let o = Command::new(&tc).args(bad).output().unwrap();
        let err = String::from_utf8_lossy(&o.stderr).to_string();
        assert!(!o.status.success(), "{bad:?} was accepted");
        assert!(!err.contains("panicked"), "{bad:?}: {err}");
        assert!(err.starts_with("track_core: "), "{bad:?}: {err}");
    }
}

#[test]
fn detector_replay_tracks_between_replayed_detections_and_writes_mot_rows() {
    let s = sandbox();
    // the replay program is an example: `cargo test` builds examples next to deps/
    let bin = std::env::current_exe()
        .unwrap()
        .parent()
        .unwrap()
        .parent()
        .unwrap()
        .join("examples/detector_replay");
    assert!(
        bin.exists(),
        "no {} (run the tests with plain `cargo test --release`, or `cargo build --release --examples` first)",
        bin.display()
    );
    let seq = otb_copy(s.path(), 30, 4, true);
    // one truth line per frame copied
    let gt = std::fs::read_to_string(seq.join("groundtruth_rect.txt")).unwrap();
    let gt: Vec<&str> = gt.lines().take(30).collect();
    std::fs::write(seq.join("groundtruth_rect.txt"), gt.join("\n") + "\n").unwrap();
    let o = s.run(
        "detector-replay.sh",
        &["seq4", "10", "out/replay.txt"],
        &[("DETECTOR_REPLAY", bin.to_str().unwrap())],
    );
    assert!(o.status.success(), "{}", text(&o));
    let stdout = String::from_utf8_lossy(&o.stdout);
    assert!(
        stdout.contains("30 frames, 3 detections (every 10), ids {1}"),
        "{}",
        text(&o)
    );
    let mot = std::fs::read_to_string(s.path().join("out/replay.txt")).unwrap();
    let rows: Vec<Vec<&str>> = mot.lines().map(|l| l.split(',').collect()).collect();
    // one object, tracked from its first detection on every frame (probation included)
    assert!(rows.len() >= 25, "{mot}");
    for r in &rows {
        assert_eq!(r.len(), 10, "{r:?}");
        assert_eq!(r[1], "1", "{r:?}");
        assert_eq!(&r[7..], &["-1", "-1", "-1"]);
    }
    // no truth file: says so
    otb_copy(s.path(), 3, 5, false);
    let o = s.run(
        "detector-replay.sh",
        &["seq5"],
        &[("DETECTOR_REPLAY", bin.to_str().unwrap())],
    );
    assert!(!o.status.success());
    assert!(
        String::from_utf8_lossy(&o.stderr).contains("groundtruth_rect.txt is missing"),
        "{}",
        text(&o)
    );
}
