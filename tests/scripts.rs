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
    assert!(cmd.contains("sparsetracker strict=true draw=true"), "{cmd}");
    let o = s.run(
        "network-stream.sh",
        &["rtsp://camera/main", "10,20,30,40"],
        &[("DRY_RUN", "1")],
    );
    let cmd = String::from_utf8_lossy(&o.stdout);
    assert!(
        cmd.contains("sparsetracker strict=true init-box=10,20,30,40 draw=true"),
        "{cmd}"
    );
}

#[test]
fn live_preview_without_a_display_falls_back_to_fakesink_and_takes_a_box_and_a_csv() {
    let s = sandbox();
    let mut c = Command::new(repo().join("pipelines/live-preview.sh"));
    c.args(["60,40,40,40", "out/live.csv"])
        .current_dir(s.path())
        .env("GST_PLUGIN_PATH", &s.plugins)
        .env("GST_REGISTRY", s.path().join(".registry.bin"))
        .env("SOURCE", "videotestsrc pattern=ball num-buffers=10")
        .env_remove("DISPLAY")
        .env_remove("WAYLAND_DISPLAY")
        .env_remove("SINK")
        .env_remove("DRY_RUN");
    let o = c.output().unwrap();
    assert!(o.status.success(), "{}", text(&o));
    assert!(
        String::from_utf8_lossy(&o.stderr).contains("frames go to fakesink"),
        "{}",
        text(&o)
    );
    assert_eq!(csv_rows(&s.path().join("out/live.csv")), 10);
    assert!(String::from_utf8_lossy(&o.stdout).contains("results: out/live.csv"));
}

/// Headless, the stream goes to fakesink, never to a window sink that would crash.
#[test]
fn network_stream_without_a_display_uses_fakesink() {
    let s = sandbox();
    let mut c = Command::new(repo().join("pipelines/network-stream.sh"));
    c.args(["rtsp://camera/main", "10,20,30,40", "net.csv"])
        .current_dir(s.path())
        .env("GST_PLUGIN_PATH", &s.plugins)
        .env("GST_REGISTRY", s.path().join(".registry.bin"))
        .env("DRY_RUN", "1")
        .env_remove("DISPLAY")
        .env_remove("WAYLAND_DISPLAY")
        .env_remove("SINK");
    let o = c.output().unwrap();
    assert!(o.status.success(), "{}", text(&o));
    let cmd = String::from_utf8_lossy(&o.stdout);
    assert!(cmd.contains("! fakesink sync=false"), "{cmd}");
    assert!(!cmd.contains("autovideosink"), "{cmd}");
    assert!(cmd.contains("results-location=net.csv"), "{cmd}");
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
        "no {} (run `cargo build --release --example detector_replay` first, or the whole `cargo test --release`)",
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

/// Every script in pipelines/ and scripts/ (common.sh is sourced, not run).
fn all_scripts() -> Vec<PathBuf> {
    let mut v = Vec::new();
    for dir in ["pipelines", "scripts"] {
        for e in std::fs::read_dir(repo().join(dir)).unwrap() {
            let p = e.unwrap().path();
            if p.extension().is_some_and(|x| x == "sh") && !p.ends_with("common.sh") {
                v.push(p);
            }
        }
    }
    v.sort();
    v
}

/// A PATH whose first directory holds stand-ins for the programs a script could start (a
/// pipeline, a build, a package install): each only leaves a mark, so a run that reached any of
/// them is seen.
fn tripwire_path(dir: &Path) -> (std::ffi::OsString, PathBuf) {
    let bin = dir.join("tripwire");
    std::fs::create_dir_all(&bin).unwrap();
    let mark = dir.join("started");
    for prog in [
        "gst-launch-1.0",
        "gst-inspect-1.0",
        "cargo",
        "sudo",
        "apt-get",
        "debootstrap",
        "unshare",
    ] {
        let p = bin.join(prog);
        std::fs::write(
            &p,
            format!(
                "#!/bin/sh\necho {prog} \"$@\" >> '{}'\nexit 1\n",
                mark.display()
            ),
        )
        .unwrap();
        use std::os::unix::fs::PermissionsExt;
        std::fs::set_permissions(&p, std::fs::Permissions::from_mode(0o755)).unwrap();
    }
    let path = std::env::join_paths(
        std::iter::once(bin).chain(std::env::split_paths(&std::env::var_os("PATH").unwrap())),
    )
    .unwrap();
    (path, mark)
}

#[test]
fn every_script_answers_help_with_a_usage_line_and_starts_nothing() {
    let s = sandbox();
    let (path, mark) = tripwire_path(s.path());
    let scripts = all_scripts();
    assert!(scripts.len() >= 15, "{scripts:?}");
    for script in &scripts {
        let name = script.file_name().unwrap().to_str().unwrap();
        for flag in ["--help", "-h"] {
            let o = Command::new(script)
                .arg(flag)
                .current_dir(s.path())
                .env("PATH", &path)
                .env_remove("DRY_RUN")
                .output()
                .unwrap();
            assert!(o.status.success(), "{name} {flag}: {}", text(&o));
            let out = String::from_utf8_lossy(&o.stdout);
            assert!(
                out.starts_with("usage: ") && out.lines().next().unwrap().contains(name),
                "{name} {flag}: {}",
                text(&o)
            );
            assert!(
                !mark.exists(),
                "{name} {flag} started {}",
                std::fs::read_to_string(&mark).unwrap()
            );
        }
    }
}

#[test]
fn file_to_mp4_without_arguments_prints_its_usage_not_the_shell_s() {
    let s = sandbox();
    for args in [&[][..], &["clip.mp4"]] {
        let o = s.run("file-to-mp4.sh", args, &[]);
        assert!(!o.status.success(), "{}", text(&o));
        let err = String::from_utf8_lossy(&o.stderr);
        assert!(
            err.contains("usage: pipelines/file-to-mp4.sh IN"),
            "{}",
            text(&o)
        );
        assert!(!err.contains("not set"), "{}", text(&o));
    }
    let o = s.run("network-stream.sh", &["--bogus"], &[]);
    assert_eq!(o.status.code(), Some(2), "{}", text(&o));
    // the output over the input would truncate it while it is read: refused, the file kept
    std::fs::write(s.path().join("same.mp4"), b"not empty").unwrap();
    let o = s.run(
        "file-to-mp4.sh",
        &["same.mp4", "1,2,3,4", "./same.mp4"],
        &[],
    );
    assert_eq!(o.status.code(), Some(2), "{}", text(&o));
    assert_eq!(
        std::fs::read(s.path().join("same.mp4")).unwrap(),
        b"not empty"
    );
}

/// A small H.264 file of a moving ball, 160x120, made in the sandbox.
fn ball_mp4(s: &Sandbox, frames: u32) {
    let made = Command::new("gst-launch-1.0")
        .args(["-q", "videotestsrc", "pattern=ball"])
        .arg(format!("num-buffers={frames}"))
        .args([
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
}

#[test]
fn a_bad_box_fails_file_to_mp4_without_claiming_results() {
    let s = sandbox();
    ball_mp4(&s, 10);
    // not a box, and a box outside the 160x120 frame: strict=true makes either an error
    for bad in ["10;10;50;50", "900,10,50,50"] {
        let o = s.run("file-to-mp4.sh", &["in.mp4", bad, "bad.mp4"], &[]);
        assert!(!o.status.success(), "{bad}: {}", text(&o));
        assert!(
            !String::from_utf8_lossy(&o.stdout).contains("results:"),
            "{bad}: {}",
            text(&o)
        );
    }
    // the same file with a good box succeeds and says where its results are
    let o = s.run(
        "file-to-mp4.sh",
        &["in.mp4", "60,40,40,40", "good.mp4"],
        &[],
    );
    assert!(o.status.success(), "{}", text(&o));
    assert!(String::from_utf8_lossy(&o.stdout).contains("results: good.csv"));
}

#[test]
fn dry_runs_are_shell_quoted_and_the_videos_carry_labels() {
    let s = sandbox();
    let o = s.run(
        "file-to-mp4.sh",
        &["my clip.mp4", "1,2,3,4", "out dir/x.mp4"],
        &[("DRY_RUN", "1")],
    );
    assert!(o.status.success(), "{}", text(&o));
    let cmd = String::from_utf8_lossy(&o.stdout).trim().to_string();
    assert!(cmd.contains(r"location=my\ clip.mp4"), "{cmd}");
    // the printed line, run through a shell, gives back the same words
    let words = Command::new("bash")
        .arg("-c")
        .arg(format!(
            "set -- {}; printf '%s\\n' \"$@\"",
            cmd.trim_start_matches("gst-launch-1.0 ")
        ))
        .output()
        .unwrap();
    let words = String::from_utf8_lossy(&words.stdout);
    assert!(
        words.lines().any(|w| w == "location=my clip.mp4"),
        "{words}"
    );
    assert!(
        words.lines().any(|w| w == "location=out dir/x.mp4"),
        "{words}"
    );
    assert!(
        !s.path().join("out dir").exists(),
        "a dry run made a folder"
    );
    for (script, args) in [
        ("file-to-mp4.sh", &["in.mp4", "1,2,3,4"][..]),
        ("otb-to-csv.sh", &[]),
        ("infrared-gray16.sh", &[]),
        ("live-preview.sh", &["1,2,3,4"]),
        ("network-stream.sh", &["rtsp://camera/main"]),
    ] {
        let o = s.run(script, args, &[("DRY_RUN", "1"), ("SINK", "fakesink")]);
        assert!(o.status.success(), "{script}: {}", text(&o));
        let cmd = String::from_utf8_lossy(&o.stdout);
        for want in ["strict=true", "draw-label=true"] {
            assert!(cmd.contains(want), "{script}: no {want}: {cmd}");
        }
    }
}

/// The first ```bash or ```sh block of README.md that holds `needle`.
fn readme_block(needle: &str) -> String {
    let readme = std::fs::read_to_string(repo().join("README.md")).unwrap();
    let mut rest = readme.as_str();
    while let Some(i) = rest.find("```") {
        let after = &rest[i + 3..];
        let (lang, body) = after.split_once('\n').unwrap();
        let end = body
            .find("```")
            .expect("an unclosed code block in README.md");
        let block = &body[..end];
        if (lang.trim() == "bash" || lang.trim() == "sh") && block.contains(needle) {
            return block.to_string();
        }
        rest = &body[end + 3..];
    }
    panic!("README.md has no bash block with {needle}");
}

fn readme_first_pipeline() -> String {
    readme_block("gst-launch-1.0")
}

/// A README block run as written from the repository root, its outputs sent to the sandbox
/// through TMPDIR.
fn run_readme_block(s: &Sandbox, block: &str) -> Output {
    Command::new("sh")
        .arg("-c")
        .arg(block)
        .current_dir(repo())
        .env("GST_PLUGIN_PATH", &s.plugins)
        .env("GST_REGISTRY", s.path().join(".registry.bin"))
        .env("TMPDIR", s.path())
        .output()
        .unwrap()
}

#[test]
fn the_readme_s_detector_example_gives_two_ids_from_two_cvtrackers() {
    if Command::new("gst-inspect-1.0")
        .arg("cvtracker")
        .output()
        .map_or(true, |o| !o.status.success())
    {
        println!("SKIPPED the_readme_s_detector_example: no cvtracker (gstreamer1.0-opencv)");
        return;
    }
    let s = sandbox();
    let block = readme_block("cvtracker");
    let o = run_readme_block(&s, &block);
    assert!(o.status.success(), "{block}\n{}", text(&o));
    let mot = std::fs::read_to_string(s.path().join("two.mot.txt")).unwrap();
    let mut ids = std::collections::BTreeMap::<&str, usize>::new();
    for r in mot.lines() {
        *ids.entry(r.split(',').nth(1).unwrap()).or_default() += 1;
    }
    // the car and the watermark, each on nearly every one of the 80 frames
    assert_eq!(ids.keys().copied().collect::<Vec<_>>(), ["1", "2"], "{mot}");
    assert!(ids.values().all(|&n| n >= 70), "{ids:?}");
    // the uniq -c line the README promises, one per id
    let out = String::from_utf8_lossy(&o.stdout);
    let counts = out
        .lines()
        .filter(|l| {
            let w: Vec<&str> = l.split_whitespace().collect();
            w.len() == 2 && w.iter().all(|x| x.parse::<u64>().is_ok())
        })
        .count();
    assert_eq!(counts, 2, "{}", text(&o));
}

#[test]
fn the_readme_s_first_pipeline_runs_as_written_from_the_repository_root() {
    let s = sandbox();
    let block = readme_first_pipeline();
    // the README's first screen: within its first 40 lines
    let readme = std::fs::read_to_string(repo().join("README.md")).unwrap();
    let first = block.lines().next().unwrap();
    let line = readme.lines().position(|l| l == first).unwrap();
    assert!(line < 40, "the first pipeline is at line {}", line + 1);
    assert!(!block.contains("autovideosink"), "{block}");
    // as written, from the repository root; TMPDIR keeps its outputs in the sandbox
    let o = run_readme_block(&s, &block);
    assert!(o.status.success(), "{block}\n{}", text(&o));
    assert!(
        !String::from_utf8_lossy(&o.stderr).contains("WARNING"),
        "{}",
        text(&o)
    );
    assert_eq!(csv_rows(&s.path().join("carchase2.csv")), 80);
    let csv = std::fs::read_to_string(s.path().join("carchase2.csv")).unwrap();
    let tracked = csv.lines().filter(|l| l.contains(",tracking,")).count();
    assert_eq!(tracked, 80, "{csv}");
    assert!(s.path().join("carchase2.mp4").metadata().unwrap().len() > 10_000);
}

/// The sections a `readelf -S` lists.
fn sections(file: &Path) -> String {
    let o = Command::new("readelf")
        .args(["-S", "-W"])
        .arg(file)
        .output()
        .unwrap();
    assert!(o.status.success(), "{}", text(&o));
    String::from_utf8_lossy(&o.stdout).into_owned()
}

#[test]
fn install_puts_a_stripped_plugin_where_gstreamer_finds_it_without_a_plugin_path() {
    let s = sandbox();
    let data = s.path().join("xdg-data");
    let built = s.plugins.join("libgstsparsetrack.so");
    // the test build's plugin stands for the release one: install.sh only strips and copies it
    let o = Command::new(repo().join("scripts/install.sh"))
        .arg("--lib")
        .arg(&built)
        .current_dir(s.path())
        .env("XDG_DATA_HOME", &data)
        .env("GST_REGISTRY", s.path().join("install-registry.bin"))
        .env_remove("GST_PLUGIN_PATH")
        .env_remove("GST_PLUGIN_PATH_1_0")
        .output()
        .unwrap();
    assert!(o.status.success(), "{}", text(&o));
    let installed = data.join("gstreamer-1.0/plugins/libgstsparsetrack.so");
    let size = installed.metadata().unwrap().len();
    assert!(size <= 8 << 20, "{size} bytes");
    let secs = sections(&installed);
    assert!(!secs.contains(".debug_"), "{secs}");
    assert!(!secs.contains(".symtab"), "{secs}");
    // a new shell: no GST_PLUGIN_PATH, a registry of its own
    let o = Command::new("gst-inspect-1.0")
        .arg("sparsetracker")
        .env("XDG_DATA_HOME", &data)
        .env("GST_REGISTRY", s.path().join("fresh-registry.bin"))
        .env_remove("GST_PLUGIN_PATH")
        .env_remove("GST_PLUGIN_PATH_1_0")
        .output()
        .unwrap();
    assert!(o.status.success(), "{}", text(&o));
    let out = String::from_utf8_lossy(&o.stdout);
    assert!(out.contains(installed.to_str().unwrap()), "{out}");
}
