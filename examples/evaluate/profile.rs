// SPDX-License-Identifier: MIT OR Apache-2.0
//! `--profile`: the tracker core alone on decoded frames, with the time per step part.

use std::time::{Duration, Instant};

use gstsparsetrack::eval::{try_load_grey, Sequence};
use gstsparsetrack::tracking::{
    BBox, Model, Preset, StepProfile, Tracker, TrackerError, TrackerParams,
};

use super::cli::{Kind, TrackerSpec};

/// Core timing of one tracker over the sequences.
#[derive(Debug, Clone, Default)]
pub struct CoreProfile {
    pub tracker: String,
    pub frames: usize,
    /// Wall time of the `step` calls.
    pub wall: Duration,
    pub parts: StepProfile,
    /// Properties that have no core counterpart here (ignored for the profile).
    pub ignored: Vec<String>,
}

impl CoreProfile {
    pub fn fps(&self) -> f64 {
        self.frames as f64 / self.wall.as_secs_f64().max(1e-9)
    }
}

/// Core parameters equivalent to the element configuration `spec` (+ global properties).
pub fn params_for(
    spec: &TrackerSpec,
    seed: u64,
    global: &[(String, String)],
) -> Result<(TrackerParams, Vec<String>), String> {
    let Kind::Sparse { model } = &spec.kind else {
        return Err("not a sparse tracker".into());
    };
    let preset = match spec.preset.as_deref() {
        None => Preset::default(),
        Some(name) => Preset::from_name(name)
            .ok_or_else(|| format!("preset `{name}` unknown to the core profile"))?,
    };
    let mut p = TrackerParams::preset(preset);
    p.model = Model::from_name(model).ok_or_else(|| format!("unknown model `{model}`"))?;
    p.seed = seed;
    let mut ignored = Vec::new();
    for (k, v) in spec.props.iter().chain(global) {
        match p.set(k, v) {
            Ok(()) => {}
            // element-only properties (draw, label, ...) do not concern the core
            Err(TrackerError::UnknownParameter(_)) => ignored.push(k.clone()),
            Err(e) => return Err(format!("{e} in the core profile")),
        }
    }
    Ok((p, ignored))
}

/// Runs the core on the first `n` frames of `seq` (decoded first by the same GStreamer
/// decoder as the pipeline, not timed), adding to `acc`.
pub fn run_core(
    params: TrackerParams,
    seq: &Sequence,
    n: usize,
    init: BBox,
    acc: &mut CoreProfile,
) -> Result<(), String> {
    let frames = try_load_grey(&seq.frames[..n])?;
    let mut tracker = Tracker::new(params, &frames[0].view(), init).map_err(|e| e.to_string())?;
    for f in &frames[1..] {
        let t0 = Instant::now();
        let out = tracker.step(&f.view());
        acc.wall += t0.elapsed();
        acc.parts += out.profile;
        acc.frames += 1;
    }
    Ok(())
}

/// The profile table.
pub fn format(profiles: &[(CoreProfile, Option<f64>)]) -> String {
    let mut s = String::from(
        "## Speed profile (tracker core alone on decoded frames, no GStreamer)\n\n\
         | tracker | core frames/s | pipeline frames/s | warp | APG | graph cut | likelihood | template update | camera motion | correlation filter | scale filter | prepare | other |\n\
         |---|---:|---:|---:|---:|---:|---:|---:|---:|---:|---:|---:|---:|\n",
    );
    for (p, pipe_fps) in profiles {
        let parts = p.parts;
        let named = [
            parts.warp,
            parts.apg,
            parts.graph_cut,
            parts.likelihood,
            parts.update,
            parts.camera,
            parts.cf,
            parts.scale,
            parts.prepare,
        ];
        let sum: Duration = named.iter().sum();
        // Particle parts are summed over threads, so they can exceed wall time: shares are
        // relative to the sum of the parts plus the unaccounted rest of `total`.
        let other = parts.total.saturating_sub(sum);
        let denom = (sum + other).as_secs_f64().max(1e-12);
        let pct = |d: Duration| format!("{:.1}%", 100.0 * d.as_secs_f64() / denom);
        s.push_str(&format!(
            "| {} | {:.1} | {} | {} | {} | {} | {} | {} | {} | {} | {} | {} | {} |\n",
            p.tracker,
            p.fps(),
            pipe_fps.map_or("–".into(), |f| format!("{f:.1}")),
            pct(parts.warp),
            pct(parts.apg),
            pct(parts.graph_cut),
            pct(parts.likelihood),
            pct(parts.update),
            pct(parts.camera),
            pct(parts.cf),
            pct(parts.scale),
            pct(parts.prepare),
            pct(other),
        ));
        if !p.ignored.is_empty() {
            s.push_str(&format!(
                "\n(properties not mapped to the core for {}: {})\n",
                p.tracker,
                p.ignored.join(", ")
            ));
        }
    }
    s.push_str(
        "\nShares: time per part of `Tracker::step` (StepProfile; per-particle parts summed over \
         threads) over the sum of all parts. Core frames/s: frames / wall time of `step`.\n",
    );
    s
}
