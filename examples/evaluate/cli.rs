// SPDX-License-Identifier: MIT OR Apache-2.0
//! Command-line options of the `evaluate` example.

use std::fmt;
use std::path::PathBuf;

pub const HELP: &str = "\
evaluate: OTB-style one-pass evaluation of sparsetracker and GStreamer's cvtracker through real
pipelines (appsrc ! jpegdec ! TRACKER ! appsink), with tables, JSON, plots, ablation and profile.

USAGE:
    cargo run --release --example evaluate -- [OPTIONS] SEQ_DIR...

Each SEQ_DIR is an OTB-layout folder: img/*.jpg (sorted name = frame order) and
groundtruth_rect.txt (x,y,w,h per frame). The tracker starts from the first box (rounded).

TRACKER SPECS (--tracker, repeatable; run in the order given):
    [LABEL=]sparse[:MODEL][@PRESET][,PROP=VALUE...]
        sparsetracker with model MODEL (full, l1, temporal, occlusion, or the paper's
        names A, B, C, D; default full), preset PRESET (e.g. paper; applied first) and any
        element properties (set_property_from_str), e.g.
            --tracker sparse:full@paper
            --tracker fast=sparse:l1,particles=200,lambda=0.01
    [LABEL=]cv:ALGORITHM[,PROP=VALUE...]
        cvtracker (Boosting, CSRT, KCF, MedianFlow, MIL, MOSSE, TLD) after
        videoconvert ! video/x-raw,format=RGB; draw-rect=false, qos=false.
    LABEL names the tracker in tables, plots and the output folder (default: the spec).

OPTIONS:
    --tracker SPEC        add a tracker (see above); default: sparse:full and cv:KCF
    --label NAME          rename the tracker added by the preceding --tracker
    --ablation            add Models A-D: sparse:full, sparse:l1, sparse:temporal,
                          sparse:occlusion (labelled \"A (full)\" ... \"D (occlusion)\")
    --cv-baselines        add cv:CSRT, cv:KCF, cv:MOSSE, cv:MedianFlow
    --peer LABEL=DIR      add the stored results of another tracker: DIR/NAME.txt per
                          sequence (OTB result format, one box a line, the first = the
                          initial box), scored like the others (no frames/s); repeatable
    --set NAME=VALUE      set a sparsetracker property on every sparse tracker (repeatable;
                          applied after the spec's own properties)
    --seeds LIST          seeds for sparse trackers, e.g. 1,2,3 (default 1); scores are the
                          mean over seeds; cvtracker is deterministic and runs once
    --out DIR             output folder (default out/eval)
    --max-frames N        use only the first N frames of each sequence
    --fps N               frame rate of the pipeline's caps and timestamps (default 30;
                          sparsetracker adapts its motion to it, e.g. 10 for a
                          sequence of every third frame)
    --roi-type NAME       ROI meta type to read (default object)
    --decoder NAME        JPEG decoder element (default: jpegdec; avdec_mjpeg for grey
                          JPEGs with subsampled luma, e.g. OTB Car4, which jpegdec 1.22
                          cannot decode)
    --profile             also run the tracker core directly on decoded frames (no
                          GStreamer) and print core frames/s, pipeline frames/s and the share
                          of time in warping, APG, graph cut, likelihood and template update
    --profile-frames N    frames per sequence for the core profile (default 100; 0 = all)
    --no-plots            skip the PNG plots
    --quiet               no progress bars
    -h, --help            this text

OUTPUT (in --out):
    TRACKER/NAME.txt      boxes per frame, OTB format (first seed; NAME.seedS.txt per seed
                          when several seeds are given)
    results.md            a table per sequence and the average table (also printed)
    results.json          the same numbers
    plots/NAME_precision.png, plots/NAME_success.png, plots/overall_*.png
                          OTB-style precision and success plots (precision@20 / AUC in legend)

A frame where a tracker reports no box keeps its previous box and counts as a failure
(cvtracker's first frame carries no box: the initial box is used, not a failure).

EXAMPLES:
    # the paper's Table VII/VIII ablation (Models A-D) over 3 seeds
    cargo run --release --example evaluate -- --ablation --seeds 1,2,3 \\
        --out out/ablation ../shared/data/sequences/*/
    # sparsetracker against cvtracker
    cargo run --release --example evaluate -- --tracker sparse:full@paper \\
        --tracker cv:CSRT --tracker cv:KCF SEQ_DIR...
";

/// Which element a tracker spec runs.
#[derive(Debug, Clone, PartialEq, Eq)]
pub enum Kind {
    /// sparsetracker with this `model` nick.
    Sparse { model: String },
    /// cvtracker with this `algorithm` nick.
    Cv { algorithm: String },
}

/// One tracker configuration to evaluate.
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct TrackerSpec {
    /// Name in tables, plots and the output folder.
    pub label: String,
    pub kind: Kind,
    /// sparsetracker `preset` nick, applied before every other property.
    pub preset: Option<String>,
    /// Element properties `name=value`, applied in order after the preset and model.
    pub props: Vec<(String, String)>,
}

impl TrackerSpec {
    pub fn is_sparse(&self) -> bool {
        matches!(self.kind, Kind::Sparse { .. })
    }

    /// File-system name derived from the label.
    pub fn dir_name(&self) -> String {
        sanitize(&self.label)
    }

    /// Canonical spec text (without the label), as it would be written on the command line.
    pub fn spec_string(&self) -> String {
        let mut s = match &self.kind {
            Kind::Sparse { model } => format!("sparse:{model}"),
            Kind::Cv { algorithm } => format!("cv:{algorithm}"),
        };
        if let Some(p) = &self.preset {
            s.push('@');
            s.push_str(p);
        }
        for (k, v) in &self.props {
            s.push_str(&format!(",{k}={v}"));
        }
        s
    }

    /// The spec text with the preset always named (`sparse:full` is labelled
    /// `sparse:full@uav`), so a plot never hides which preset a curve is.
    fn default_label(&self) -> String {
        if self.is_sparse() && self.preset.is_none() {
            let mut named = self.clone();
            named.preset = Some(
                gstsparsetrack::tracking::Preset::default()
                    .name()
                    .to_string(),
            );
            named.spec_string()
        } else {
            self.spec_string()
        }
    }

    /// Parses `[LABEL=]KIND[:ARG][@PRESET][,PROP=VALUE...]`.
    pub fn parse(text: &str) -> Result<TrackerSpec, CliError> {
        let bad = |msg: &str| CliError(format!("bad tracker spec `{text}`: {msg}"));
        let head_end = text.find([':', ',']).unwrap_or(text.len());
        let (label, rest) = match text[..head_end].find('=') {
            Some(i) => (Some(text[..i].trim().to_string()), &text[i + 1..]),
            None => (None, text),
        };
        if label.as_deref() == Some("") {
            return Err(bad("empty label before `=`"));
        }
        let mut parts = rest.split(',');
        let main = parts.next().unwrap_or("").trim();
        let mut props = Vec::new();
        for p in parts {
            props.push(parse_kv(p).map_err(|e| bad(&e.0))?);
        }
        let (main, preset) = match main.split_once('@') {
            Some((m, p)) if !p.trim().is_empty() => (m.trim(), Some(p.trim().to_string())),
            Some(_) => return Err(bad("empty preset after `@`")),
            None => (main, None),
        };
        let (kind, arg) = match main.split_once(':') {
            Some((k, a)) => (k.trim(), Some(a.trim())),
            None => (main, None),
        };
        let kind = match kind.to_ascii_lowercase().as_str() {
            "sparse" | "sparsetracker" => Kind::Sparse {
                model: model_nick(arg.unwrap_or("full")).map_err(|e| bad(&e.0))?,
            },
            "cv" | "cvtracker" => {
                if preset.is_some() {
                    return Err(bad("cvtracker has no presets"));
                }
                Kind::Cv {
                    algorithm: cv_algorithm(
                        arg.ok_or_else(|| bad("cv needs an algorithm, e.g. cv:KCF"))?,
                    )
                    .map_err(|e| bad(&e.0))?,
                }
            }
            other => {
                return Err(bad(&format!(
                    "unknown tracker kind `{other}` (sparse or cv)"
                )))
            }
        };
        let mut spec = TrackerSpec {
            label: String::new(),
            kind,
            preset,
            props,
        };
        spec.label = label.unwrap_or_else(|| spec.default_label());
        Ok(spec)
    }
}

/// Model nick from a nick or the paper's letter.
fn model_nick(s: &str) -> Result<String, CliError> {
    let nick = match s.to_ascii_lowercase().as_str() {
        "a" | "full" => "full",
        "b" | "l1" => "l1",
        "c" | "temporal" => "temporal",
        "d" | "occlusion" => "occlusion",
        _ => {
            return Err(CliError(format!(
                "unknown model `{s}` (full, l1, temporal, occlusion or A-D)"
            )))
        }
    };
    Ok(nick.to_string())
}

pub const CV_ALGORITHMS: [&str; 7] = [
    "Boosting",
    "CSRT",
    "KCF",
    "MedianFlow",
    "MIL",
    "MOSSE",
    "TLD",
];

fn cv_algorithm(s: &str) -> Result<String, CliError> {
    CV_ALGORITHMS
        .iter()
        .find(|a| a.eq_ignore_ascii_case(s))
        .map(|a| a.to_string())
        .ok_or_else(|| {
            CliError(format!(
                "unknown cvtracker algorithm `{s}` ({})",
                CV_ALGORITHMS.join(", ")
            ))
        })
}

fn parse_kv(s: &str) -> Result<(String, String), CliError> {
    match s.split_once('=') {
        Some((k, v)) if !k.trim().is_empty() => Ok((k.trim().to_string(), v.trim().to_string())),
        _ => Err(CliError(format!("expected NAME=VALUE, got `{s}`"))),
    }
}

/// Keeps `[A-Za-z0-9._@+-]`, maps runs of anything else to one `-`.
pub fn sanitize(s: &str) -> String {
    let mut out = String::new();
    for c in s.chars() {
        if c.is_ascii_alphanumeric() || "._@+".contains(c) {
            out.push(c);
        } else if !out.ends_with('-') {
            out.push('-');
        }
    }
    let out = out.trim_matches('-').to_string();
    if out.is_empty() {
        "tracker".into()
    } else {
        out
    }
}

/// Everything the command line chose.
#[derive(Debug, Clone)]
pub struct Options {
    pub trackers: Vec<TrackerSpec>,
    /// Stored results of other trackers: (label, folder of NAME.txt files).
    pub peers: Vec<(String, PathBuf)>,
    pub global_props: Vec<(String, String)>,
    pub seeds: Vec<u64>,
    pub out: PathBuf,
    pub max_frames: Option<usize>,
    /// Frame rate given to the pipeline's caps and timestamps.
    pub fps: u32,
    pub roi_type: String,
    pub decoder: Option<String>,
    pub profile: bool,
    pub profile_frames: usize,
    pub plots: bool,
    pub quiet: bool,
    pub sequences: Vec<PathBuf>,
}

impl Default for Options {
    fn default() -> Self {
        Options {
            trackers: Vec::new(),
            peers: Vec::new(),
            global_props: Vec::new(),
            seeds: vec![1],
            out: PathBuf::from("out/eval"),
            max_frames: None,
            fps: crate::app::pipeline::FPS_N as u32,
            roi_type: "object".into(),
            decoder: None,
            profile: false,
            profile_frames: 100,
            plots: true,
            quiet: false,
            sequences: Vec::new(),
        }
    }
}

#[derive(Debug, Clone, PartialEq, Eq)]
pub struct CliError(pub String);

impl fmt::Display for CliError {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        f.write_str(&self.0)
    }
}

impl std::error::Error for CliError {}

/// What the command line asks for.
#[derive(Debug)]
// parsed once per run: the size of the options does not matter
#[allow(clippy::large_enum_variant)]
pub enum Command {
    Help,
    Run(Options),
}

pub fn ablation_specs() -> Vec<TrackerSpec> {
    [
        ("A", "full"),
        ("B", "l1"),
        ("C", "temporal"),
        ("D", "occlusion"),
    ]
    .iter()
    .map(|(letter, model)| TrackerSpec {
        label: format!("{letter} ({model})"),
        kind: Kind::Sparse {
            model: model.to_string(),
        },
        preset: None,
        props: Vec::new(),
    })
    .collect()
}

pub fn cv_baseline_specs() -> Vec<TrackerSpec> {
    ["CSRT", "KCF", "MOSSE", "MedianFlow"]
        .iter()
        .map(|a| TrackerSpec::parse(&format!("cv:{a}")).expect("valid spec"))
        .collect()
}

/// Parses the arguments after the program name.
pub fn parse_args<I: IntoIterator<Item = String>>(args: I) -> Result<Command, CliError> {
    let mut o = Options::default();
    let mut args = args.into_iter();
    let mut seeds_given = false;
    let value = |args: &mut dyn Iterator<Item = String>, name: &str| {
        args.next()
            .ok_or_else(|| CliError(format!("{name} needs a value")))
    };
    while let Some(a) = args.next() {
        // --opt=value is accepted too
        let (name, inline) = match a.split_once('=') {
            Some((n, v)) if n.starts_with("--") => (n.to_string(), Some(v.to_string())),
            _ => (a.clone(), None),
        };
        let take = |args: &mut dyn Iterator<Item = String>| match inline.clone() {
            Some(v) => Ok(v),
            None => value(args, &name),
        };
        match name.as_str() {
            "-h" | "--help" => return Ok(Command::Help),
            "--tracker" => o.trackers.push(TrackerSpec::parse(&take(&mut args)?)?),
            "--label" => {
                let l = take(&mut args)?;
                let t = o
                    .trackers
                    .last_mut()
                    .ok_or_else(|| CliError("--label must follow a --tracker".into()))?;
                if l.trim().is_empty() {
                    return Err(CliError("--label needs a non-empty name".into()));
                }
                t.label = l;
            }
            "--ablation" => o.trackers.extend(ablation_specs()),
            "--cv-baselines" => o.trackers.extend(cv_baseline_specs()),
            "--peer" => {
                let (label, dir) = parse_kv(&take(&mut args)?)?;
                o.peers.push((label, PathBuf::from(dir)));
            }
            "--set" => o.global_props.push(parse_kv(&take(&mut args)?)?),
            "--seeds" => {
                let v = take(&mut args)?;
                o.seeds = v
                    .split(',')
                    .filter(|s| !s.trim().is_empty())
                    .map(|s| {
                        s.trim()
                            .parse::<u64>()
                            .map_err(|_| CliError(format!("bad seed `{s}` in --seeds {v}")))
                    })
                    .collect::<Result<_, _>>()?;
                if o.seeds.is_empty() {
                    return Err(CliError("--seeds needs at least one seed".into()));
                }
                seeds_given = true;
            }
            "--out" => o.out = PathBuf::from(take(&mut args)?),
            "--max-frames" => {
                let v = take(&mut args)?;
                let n: usize = v
                    .parse()
                    .map_err(|_| CliError(format!("bad --max-frames `{v}`")))?;
                if n < 2 {
                    return Err(CliError("--max-frames must be at least 2".into()));
                }
                o.max_frames = Some(n);
            }
            "--fps" => {
                let v = take(&mut args)?;
                o.fps = match v.parse::<u32>() {
                    Ok(n) if (1..=1000).contains(&n) => n,
                    _ => return Err(CliError(format!("bad --fps `{v}` (1-1000)"))),
                };
            }
            "--roi-type" => o.roi_type = take(&mut args)?,
            "--decoder" => o.decoder = Some(take(&mut args)?),
            "--profile" => o.profile = true,
            "--profile-frames" => {
                let v = take(&mut args)?;
                o.profile_frames = v
                    .parse()
                    .map_err(|_| CliError(format!("bad --profile-frames `{v}`")))?;
            }
            "--no-plots" => o.plots = false,
            "--quiet" => o.quiet = true,
            s if s.starts_with('-') && s.len() > 1 => {
                return Err(CliError(format!("unknown option `{s}` (see --help)")))
            }
            _ => o.sequences.push(PathBuf::from(a)),
        }
    }
    let _ = seeds_given;
    if o.sequences.is_empty() {
        return Err(CliError("no sequence folder given (see --help)".into()));
    }
    if o.trackers.is_empty() && o.peers.is_empty() {
        o.trackers
            .push(TrackerSpec::parse("sparse:full").expect("valid"));
        o.trackers
            .push(TrackerSpec::parse("cv:KCF").expect("valid"));
    }
    // Labels must be unique: they name output folders.
    let mut seen = std::collections::HashSet::new();
    let labels = o
        .trackers
        .iter()
        .map(|t| t.dir_name())
        .chain(o.peers.iter().map(|(l, _)| sanitize(l)));
    for name in labels {
        if !seen.insert(name.clone()) {
            return Err(CliError(format!(
                "two trackers would share the label/folder `{name}`; give one a --label"
            )));
        }
    }
    Ok(Command::Run(o))
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn spec_syntax() {
        let s = TrackerSpec::parse("sparse:full@paper").unwrap();
        assert_eq!(
            s.kind,
            Kind::Sparse {
                model: "full".into()
            }
        );
        assert_eq!(s.preset.as_deref(), Some("paper"));
        assert_eq!(s.label, "sparse:full@paper");
        let s = TrackerSpec::parse("sparse:l1,particles=200").unwrap();
        assert_eq!(s.label, "sparse:l1@uav,particles=200");
        assert_eq!(s.spec_string(), "sparse:l1,particles=200");
        let s = TrackerSpec::parse("fast=sparse:B,particles=200,lambda=0.01").unwrap();
        assert_eq!(s.label, "fast");
        assert_eq!(s.kind, Kind::Sparse { model: "l1".into() });
        assert_eq!(s.props.len(), 2);
        let s = TrackerSpec::parse("cv:csrt").unwrap();
        assert_eq!(
            s.kind,
            Kind::Cv {
                algorithm: "CSRT".into()
            }
        );
        assert_eq!(s.dir_name(), "cv-CSRT");
        assert!(TrackerSpec::parse("cv").is_err());
        assert!(TrackerSpec::parse("sparse:X").is_err());
        assert!(TrackerSpec::parse("foo:bar").is_err());
        assert!(TrackerSpec::parse("sparse,particles").is_err());
    }
}
