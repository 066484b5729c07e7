// SPDX-License-Identifier: MIT OR Apache-2.0
//! The element's settings: property specs, defaults, the explicit overrides of the preset,
//! and reading/writing the plain (non-stream) properties. `imp.rs` keeps the streaming side.

use std::sync::LazyLock;

use gst::glib;
use gst::prelude::*;

use super::{SparseTrackerModel, SparseTrackerPreset, SparseTrackerState};
use crate::tracking::{BBox, Model, Preset, TrackerParams};

/// Defaults of the tracker parameters: the default preset's values.
static DEFAULTS: LazyLock<TrackerParams> = LazyLock::new(TrackerParams::default);

const DEFAULT_DRAW: bool = false;
const DEFAULT_DRAW_MASK: bool = false;
const DEFAULT_POST_MESSAGES: bool = true;
const DEFAULT_LABEL: &str = "object";
const DEFAULT_SEED_ROI_TYPE: &str = "";

/// Tracker parameters the user set explicitly; they win over the preset whatever the order
/// the properties were set in.
macro_rules! overrides {
    ($($name:ident : $ty:ty => $($path:ident).+;)*) => {
        #[derive(Debug, Clone, Default)]
        struct Overrides {
            $($name: Option<$ty>,)*
        }

        impl Overrides {
            fn apply(&self, p: &mut TrackerParams) {
                $(if let Some(v) = self.$name {
                    p.$($path).+ = v;
                })*
            }
        }
    };
}

overrides! {
    model: Model => model;
    particles: usize => particles;
    lambda: f32 => lambda;
    gamma: f32 => gamma;
    tau: f32 => tau_deg;
    xi: f32 => xi;
    omega: f32 => omega;
    r1: f32 => r1;
    r2: f32 => r2;
    r3: f32 => r3;
    positive_templates: usize => positive_templates;
    negative_templates: usize => negative_templates;
    beta: f32 => beta;
    kappa: f32 => kappa;
    template_size: usize => template_size;
    motion_translation: f32 => motion.translation;
    motion_translation_rel: f32 => motion.translation_rel;
    motion_scale: f32 => motion.scale;
    motion_aspect: f32 => motion.aspect;
    motion_rotation: f32 => motion.rotation;
    motion_skew: f32 => motion.skew;
    seed: u64 => seed;
    threads: usize => threads;
    lost_confidence: f32 => lost_confidence;
    lost_frames: u32 => lost_frames;
    reacquire_confidence: f32 => reacquire_confidence;
    lost_relative: f32 => lost_relative;
    min_size: f32 => min_box_size;
    occlusion_candidates: usize => occlusion_candidates;
    antialias: bool => antialias;
    velocity_gain: f32 => extensions.velocity_gain;
    wide_fraction: f32 => extensions.wide_fraction;
    wide_factor: f32 => extensions.wide_factor;
    lost_widen: f32 => extensions.lost_widen;
    freeze_when_lost: bool => extensions.freeze_when_lost;
    relative_radii: bool => extensions.relative_radii;
    estimate_top: usize => extensions.estimate_top;
    scale_prior: f32 => extensions.scale_prior;
    wide_after: u32 => extensions.wide_after;
    structure_weight: f32 => extensions.structure_weight;
    refine_particles: usize => extensions.refine_particles;
    position_prior: f32 => extensions.position_prior;
}

#[derive(Debug, Clone)]
pub(super) struct Settings {
    pub(super) init_box: Option<BBox>,
    pub(super) preset: SparseTrackerPreset,
    overrides: Overrides,
    pub(super) draw: bool,
    pub(super) draw_mask: bool,
    pub(super) results_location: Option<String>,
    pub(super) post_messages: bool,
    pub(super) label: String,
    pub(super) seed_roi_type: String,
    /// `tracker-params`: core parameters by name, applied over the preset and the overrides.
    pub(super) tracker_params: gst::Structure,
    /// Test-only: frames at which the tracker is made to panic (`fault-frames`).
    #[cfg(feature = "fault-injection")]
    pub(super) fault_frames: Vec<u64>,
}

/// Name of the `tracker-params` structure.
pub(super) const TRACKER_PARAMS_NAME: &str = "params";

impl Default for Settings {
    fn default() -> Self {
        Settings {
            init_box: None,
            preset: Preset::default().into(),
            overrides: Overrides::default(),
            draw: DEFAULT_DRAW,
            draw_mask: DEFAULT_DRAW_MASK,
            results_location: None,
            post_messages: DEFAULT_POST_MESSAGES,
            label: DEFAULT_LABEL.to_string(),
            seed_roi_type: DEFAULT_SEED_ROI_TYPE.to_string(),
            tracker_params: gst::Structure::new_empty(TRACKER_PARAMS_NAME),
            #[cfg(feature = "fault-injection")]
            fault_frames: Vec::new(),
        }
    }
}

impl Settings {
    /// The preset with the explicitly set properties over it (without `tracker-params`).
    pub(super) fn base_params(&self) -> TrackerParams {
        let mut p = TrackerParams::preset(self.preset.into());
        self.overrides.apply(&mut p);
        p
    }

    pub(super) fn params(&self) -> TrackerParams {
        let mut p = self.base_params();
        // checked when set (`apply_tracker_params`), so this cannot fail
        let _ = apply_tracker_params(&mut p, &self.tracker_params);
        p
    }
}

/// Sets every field of a `tracker-params` structure on `p` by name
/// ([`TrackerParams::set`]), then validates the whole; the first problem is returned.
pub(super) fn apply_tracker_params(
    p: &mut TrackerParams,
    s: &gst::StructureRef,
) -> Result<(), String> {
    for (name, value) in s.iter() {
        let text = match value.get::<String>() {
            Ok(v) => v,
            Err(_) => value
                .serialize()
                .map_err(|_| format!("tracker-params: field {name} has an unusable value"))?
                .to_string(),
        };
        p.set(name, &text)
            .map_err(|e| format!("tracker-params: {e}"))?;
    }
    p.validate().map_err(|e| format!("tracker-params: {e}"))
}

/// Parses "x,y,w,h" (commas and/or spaces; numbers may be fractional). Empty = no box.
pub(super) fn parse_box(s: &str) -> Result<Option<BBox>, String> {
    let s = s.trim();
    if s.is_empty() {
        return Ok(None);
    }
    let v: Vec<f32> = s
        .split(|c: char| c == ',' || c.is_whitespace())
        .filter(|t| !t.is_empty())
        .map(|t| t.parse::<f32>().map_err(|e| format!("{t:?}: {e}")))
        .collect::<Result<_, _>>()?;
    match v[..] {
        [x, y, w, h] if v.iter().all(|v| v.is_finite()) => Ok(Some(BBox::new(x, y, w, h))),
        _ => Err(format!(
            "expected four finite numbers \"x,y,w,h\", got {s:?}"
        )),
    }
}

pub(super) fn format_box(b: &Option<BBox>) -> String {
    match b {
        Some(b) => format!("{},{},{},{}", b.x, b.y, b.w, b.h),
        None => String::new(),
    }
}

fn double(
    name: &str,
    nick: &str,
    blurb: &str,
    min: f64,
    max: f64,
    default: f32,
) -> glib::ParamSpec {
    glib::ParamSpecDouble::builder(name)
        .nick(nick)
        .blurb(blurb)
        .minimum(min)
        .maximum(max)
        .default_value(default as f64)
        .mutable_playing()
        .build()
}

fn uint(name: &str, nick: &str, blurb: &str, min: u32, max: u32, default: u32) -> glib::ParamSpec {
    glib::ParamSpecUInt::builder(name)
        .nick(nick)
        .blurb(blurb)
        .minimum(min)
        .maximum(max)
        .default_value(default)
        .mutable_playing()
        .build()
}

fn boolean(name: &str, nick: &str, blurb: &str, default: bool) -> glib::ParamSpec {
    glib::ParamSpecBoolean::builder(name)
        .nick(nick)
        .blurb(blurb)
        .default_value(default)
        .mutable_playing()
        .build()
}

const NEXT_INIT: &str = "(takes effect at the next (re)initialisation)";

/// Every property of the element, in gst-inspect order.
pub(super) fn specs() -> Vec<glib::ParamSpec> {
    #[allow(unused_mut)] // pushed to only in test builds
    let mut v = plain_specs();
    #[cfg(feature = "fault-injection")]
    v.push(
        glib::ParamSpecString::builder("fault-frames")
            .nick("Fault frames")
            .blurb("Test builds only: frame numbers (comma-separated) at which the tracker panics")
            .mutable_playing()
            .build(),
    );
    v
}

fn plain_specs() -> Vec<glib::ParamSpec> {
    let d = &*DEFAULTS;
    let b = |s: &str| format!("{s} {NEXT_INIT}");
    vec![
        glib::ParamSpecString::builder("init-box")
            .nick("Initial box")
            .blurb("Target box \"x,y,w,h\" in frame pixels (top-left origin); setting it while PLAYING re-targets on the next frame; empty = none")
            .mutable_playing()
            .build(),
        glib::ParamSpecEnum::builder_with_default("preset", SparseTrackerPreset::from(Preset::default()))
            .nick("Preset")
            .blurb(&b("Parameter preset; properties set explicitly override it whatever the order"))
            .mutable_playing()
            .build(),
        glib::ParamSpecEnum::builder_with_default("model", SparseTrackerModel::from(d.model))
            .nick("Model")
            .blurb(&b("Appearance model: the paper's Models A-D"))
            .mutable_playing()
            .build(),
        uint("particles", "Particles", &b("Particle count P"), 1, 100_000, d.particles as u32),
        double("lambda", "Lambda", &b("L1 weight of the sparse coding (eq. 17)"), 0.0, 100.0, d.lambda),
        double("gamma", "Gamma", &b("Temporal-consistency weight (eq. 9)"), 0.0, 100.0, d.gamma),
        double("tau", "Tau", &b("Template-update angle threshold in degrees (eq. 28)"), 0.0, 90.0, d.tau_deg),
        double("xi", "Xi", &b("Occluded fraction above which templates are not updated"), 0.0, 1.0, d.xi),
        double("omega", "Omega", &b("Maximum template weight; omega * positive-templates must be >= 1"), 1e-6, 1.0, d.omega),
        double("r1", "R1", &b("Positive sampling radius in pixels (eq. 3)"), 0.0, 1000.0, d.r1),
        double("r2", "R2", &b("Inner radius of the negative sampling annulus in pixels (eq. 5)"), 0.0, 1000.0, d.r2),
        double("r3", "R3", &b("Outer radius of the negative sampling annulus in pixels, > r2"), 0.0, 1000.0, d.r3),
        uint("positive-templates", "Positive templates", &b("Number of positive templates Np"), 1, 64, d.positive_templates as u32),
        uint("negative-templates", "Negative templates", &b("Number of negative templates Nn"), 0, 64, d.negative_templates as u32),
        double("beta", "Beta", &b("Likelihood sharpness of eq. 26"), 1e-6, 1e6, d.beta),
        double("kappa", "Kappa", &b("Weight of the negative reconstruction error in eq. 26"), 0.0, 100.0, d.kappa),
        uint("template-size", "Template size", &b("Template side in pixels"), 4, 64, d.template_size as u32),
        double("motion-translation", "Motion translation", &b("Translation spread of the particles in pixels"), 0.0, 1000.0, d.motion.translation),
        double("motion-translation-rel", "Motion translation relative", &b("Translation spread as a fraction of sqrt(w*h); 0 = off"), 0.0, 10.0, d.motion.translation_rel),
        double("motion-scale", "Motion scale", &b("Spread of log(scale)"), 0.0, 10.0, d.motion.scale),
        double("motion-aspect", "Motion aspect", &b("Spread of log(aspect)"), 0.0, 10.0, d.motion.aspect),
        double("motion-rotation", "Motion rotation", &b("Spread of the rotation in radians"), 0.0, 10.0, d.motion.rotation),
        double("motion-skew", "Motion skew", &b("Spread of the skew"), 0.0, 10.0, d.motion.skew),
        glib::ParamSpecUInt64::builder("seed")
            .nick("Seed")
            .blurb(&b("Seed of the tracker's random numbers; same seed, same input -> same boxes"))
            .default_value(d.seed)
            .mutable_playing()
            .build(),
        uint("threads", "Threads", &b("Worker threads for particle scoring; 0 = the shared rayon pool"), 0, 256, d.threads as u32),
        uint("occlusion-candidates", "Occlusion candidates", &b("Run the occlusion (graph-cut) step only for this many most likely particles; 0 = all, as the paper"), 0, 100_000, d.occlusion_candidates as u32),
        boolean("antialias", "Anti-alias", &b("Block-average the frame before warping boxes much larger than the template"), d.antialias),
        double("velocity-gain", "Velocity gain", &b("Extension: constant-velocity prediction, gain of the smoothed velocity; 0 = off"), 0.0, 1.0, d.extensions.velocity_gain),
        double("wide-fraction", "Wide fraction", &b("Extension: fraction of particles searching with a wider translation spread; 0 = off"), 0.0, 1.0, d.extensions.wide_fraction),
        double("wide-factor", "Wide factor", &b("Extension: spread multiplier of the wide particles"), 1.0, 100.0, d.extensions.wide_factor),
        double("lost-widen", "Lost widen", &b("Extension: translation spread multiplier while the target is lost; 1 = off"), 1.0, 100.0, d.extensions.lost_widen),
        boolean("freeze-when-lost", "Freeze when lost", &b("Extension: no template update while confidence is below lost-confidence"), d.extensions.freeze_when_lost),
        boolean("relative-radii", "Relative radii", &b("Extension: scale r1, r2, r3 by sqrt(w*h)/32 of the initial box"), d.extensions.relative_radii),
        uint("estimate-top", "Estimate top", &b("Extension: report the weighted mean of the best N particles; 0 = the MAP particle (paper)"), 0, 100_000, d.extensions.estimate_top as u32),
        double("scale-prior", "Scale prior", &b("Extension: std-dev of a Gaussian prior on the per-frame log-scale change; 0 = off"), 0.0, 10.0, d.extensions.scale_prior),
        uint("wide-after", "Wide after", &b("Extension: use the wide particles only after this many consecutive low-confidence frames (and while lost); 0 = every frame"), 0, 100_000, d.extensions.wide_after),
        double("structure-weight", "Structure weight", &b("Extension: weight of a zero-mean correlation term in the likelihood that rejects flat candidates; 0 = off"), 0.0, 100.0, d.extensions.structure_weight),
        uint("refine-particles", "Refine particles", &b("Extension: particles of a second, fine search around the best particle; 0 = off"), 0, 100_000, d.extensions.refine_particles as u32),
        double("position-prior", "Position prior", &b("Extension: std-dev of a Gaussian prior on the distance from the predicted centre, in translation spreads; 0 = off"), 0.0, 1000.0, d.extensions.position_prior),
        glib::ParamSpecBoolean::builder("draw")
            .nick("Draw")
            .blurb("Draw the tracked box (and the mouse selection) into the picture")
            .default_value(DEFAULT_DRAW)
            .mutable_playing()
            .build(),
        glib::ParamSpecBoolean::builder("draw-mask")
            .nick("Draw occlusion")
            .blurb("With draw, also paint the occluded template cells (the occlusion mask S) in red, and the occluded fraction as a red gauge inside the top edge of the box")
            .default_value(DEFAULT_DRAW_MASK)
            .mutable_playing()
            .build(),
        glib::ParamSpecString::builder("results-location")
            .nick("Results location")
            .blurb("CSV file written with one row per buffer (frame,pts_ns,x,y,w,h,confidence,occlusion,state); empty = none")
            .mutable_ready()
            .build(),
        glib::ParamSpecBoolean::builder("post-messages")
            .nick("Post messages")
            .blurb("Post a sparsetracker element message for every buffer (state changes are always posted)")
            .default_value(DEFAULT_POST_MESSAGES)
            .mutable_playing()
            .build(),
        glib::ParamSpecString::builder("label")
            .nick("Label")
            .blurb("roi_type of the region-of-interest meta added to tracked buffers")
            .default_value(Some(DEFAULT_LABEL))
            .mutable_playing()
            .build(),
        glib::ParamSpecString::builder("seed-roi-type")
            .nick("Seed ROI type")
            .blurb("roi_type of an upstream region-of-interest meta that starts tracking while idle; empty = any")
            .default_value(Some(DEFAULT_SEED_ROI_TYPE))
            .mutable_playing()
            .build(),
        double("lost-confidence", "Lost confidence", &b("Absolute floor of the loss threshold: a frame whose confidence is below max(lost-confidence, lost-relative x typical confidence) counts towards losing the target"), 0.0, 1.0, d.lost_confidence),
        double("lost-relative", "Lost relative", &b("Loss threshold as a fraction of the running typical confidence while tracking; 0 = absolute threshold only"), 0.0, 1.0, d.lost_relative),
        uint("lost-frames", "Lost frames", &b("Consecutive low-confidence frames before the target is lost"), 1, 100_000, d.lost_frames),
        double("reacquire-confidence", "Reacquire confidence", &b("Floor of the confidence at which a lost target is reacquired (the loss threshold + 0.1 at least)"), 0.0, 1.0, d.reacquire_confidence),
        double("min-size", "Minimum size", &b("Smallest box side in pixels accepted or reported as tracked"), 1.0, 65536.0, d.min_box_size),
        glib::ParamSpecBoxed::builder::<gst::Structure>("tracker-params")
            .nick("Tracker parameters")
            .blurb(&b("Tracker parameters by name over the preset, e.g. \"params, particles=300, velocity-gain=0.5\""))
            .mutable_playing()
            .build(),
        glib::ParamSpecEnum::builder_with_default("state", SparseTrackerState::Idle)
            .nick("State")
            .blurb("What the tracker is doing (notified on change)")
            .read_only()
            .build(),
        glib::ParamSpecInt::builder("track-id")
            .nick("Track id")
            .blurb("Id of the current track, counted from 1 since the element started; 0 = none (notified on change)")
            .minimum(0)
            .maximum(i32::MAX)
            .default_value(0)
            .read_only()
            .build(),
    ]
}

impl Settings {
    /// Writes a plain property (not `init-box`, which also re-targets).
    pub(super) fn set(&mut self, name: &str, value: &glib::Value) {
        let s = self;
        let o = &mut s.overrides;
        let f = || value.get::<f64>().expect("type checked upstream") as f32;
        let u = || value.get::<u32>().expect("type checked upstream");
        match name {
            "preset" => s.preset = value.get().expect("type checked upstream"),
            "model" => {
                o.model = Some(
                    value
                        .get::<SparseTrackerModel>()
                        .expect("type checked upstream")
                        .into(),
                )
            }
            "particles" => o.particles = Some(u() as usize),
            "lambda" => o.lambda = Some(f()),
            "gamma" => o.gamma = Some(f()),
            "tau" => o.tau = Some(f()),
            "xi" => o.xi = Some(f()),
            "omega" => o.omega = Some(f()),
            "r1" => o.r1 = Some(f()),
            "r2" => o.r2 = Some(f()),
            "r3" => o.r3 = Some(f()),
            "positive-templates" => o.positive_templates = Some(u() as usize),
            "negative-templates" => o.negative_templates = Some(u() as usize),
            "beta" => o.beta = Some(f()),
            "kappa" => o.kappa = Some(f()),
            "template-size" => o.template_size = Some(u() as usize),
            "motion-translation" => o.motion_translation = Some(f()),
            "motion-translation-rel" => o.motion_translation_rel = Some(f()),
            "motion-scale" => o.motion_scale = Some(f()),
            "motion-aspect" => o.motion_aspect = Some(f()),
            "motion-rotation" => o.motion_rotation = Some(f()),
            "motion-skew" => o.motion_skew = Some(f()),
            "seed" => o.seed = Some(value.get().expect("type checked upstream")),
            "threads" => o.threads = Some(u() as usize),
            "lost-confidence" => o.lost_confidence = Some(f()),
            "lost-frames" => o.lost_frames = Some(u()),
            "reacquire-confidence" => o.reacquire_confidence = Some(f()),
            "lost-relative" => o.lost_relative = Some(f()),
            "min-size" => o.min_size = Some(f()),
            "occlusion-candidates" => o.occlusion_candidates = Some(u() as usize),
            "antialias" => o.antialias = Some(value.get().expect("type checked upstream")),
            "velocity-gain" => o.velocity_gain = Some(f()),
            "wide-fraction" => o.wide_fraction = Some(f()),
            "wide-factor" => o.wide_factor = Some(f()),
            "lost-widen" => o.lost_widen = Some(f()),
            "freeze-when-lost" => {
                o.freeze_when_lost = Some(value.get().expect("type checked upstream"))
            }
            "relative-radii" => {
                o.relative_radii = Some(value.get().expect("type checked upstream"))
            }
            "estimate-top" => o.estimate_top = Some(u() as usize),
            "scale-prior" => o.scale_prior = Some(f()),
            "wide-after" => o.wide_after = Some(u()),
            "structure-weight" => o.structure_weight = Some(f()),
            "refine-particles" => o.refine_particles = Some(u() as usize),
            "position-prior" => o.position_prior = Some(f()),
            "draw" => s.draw = value.get().expect("type checked upstream"),
            "draw-mask" => s.draw_mask = value.get().expect("type checked upstream"),
            "results-location" => {
                s.results_location = value
                    .get::<Option<String>>()
                    .expect("type checked upstream")
                    .filter(|p| !p.is_empty())
            }
            "post-messages" => s.post_messages = value.get().expect("type checked upstream"),
            "label" => {
                s.label = value
                    .get::<Option<String>>()
                    .expect("type checked upstream")
                    .unwrap_or_default()
            }
            "seed-roi-type" => {
                s.seed_roi_type = value
                    .get::<Option<String>>()
                    .expect("type checked upstream")
                    .unwrap_or_default()
            }
            #[cfg(feature = "fault-injection")]
            "fault-frames" => {
                s.fault_frames = value
                    .get::<Option<String>>()
                    .expect("type checked upstream")
                    .unwrap_or_default()
                    .split(',')
                    .filter_map(|t| t.trim().parse().ok())
                    .collect()
            }
            _ => unimplemented!(),
        }
    }

    /// Reads a plain property (not `state`/`track-id`, which live in the public state).
    pub(super) fn get(&self, name: &str) -> glib::Value {
        let s = self;
        let p = s.params();
        match name {
            "init-box" => format_box(&s.init_box).to_value(),
            "preset" => s.preset.to_value(),
            "model" => SparseTrackerModel::from(p.model).to_value(),
            "particles" => (p.particles as u32).to_value(),
            "lambda" => (p.lambda as f64).to_value(),
            "gamma" => (p.gamma as f64).to_value(),
            "tau" => (p.tau_deg as f64).to_value(),
            "xi" => (p.xi as f64).to_value(),
            "omega" => (p.omega as f64).to_value(),
            "r1" => (p.r1 as f64).to_value(),
            "r2" => (p.r2 as f64).to_value(),
            "r3" => (p.r3 as f64).to_value(),
            "positive-templates" => (p.positive_templates as u32).to_value(),
            "negative-templates" => (p.negative_templates as u32).to_value(),
            "beta" => (p.beta as f64).to_value(),
            "kappa" => (p.kappa as f64).to_value(),
            "template-size" => (p.template_size as u32).to_value(),
            "motion-translation" => (p.motion.translation as f64).to_value(),
            "motion-translation-rel" => (p.motion.translation_rel as f64).to_value(),
            "motion-scale" => (p.motion.scale as f64).to_value(),
            "motion-aspect" => (p.motion.aspect as f64).to_value(),
            "motion-rotation" => (p.motion.rotation as f64).to_value(),
            "motion-skew" => (p.motion.skew as f64).to_value(),
            "seed" => p.seed.to_value(),
            "threads" => (p.threads as u32).to_value(),
            "lost-confidence" => (p.lost_confidence as f64).to_value(),
            "lost-frames" => p.lost_frames.to_value(),
            "reacquire-confidence" => (p.reacquire_confidence as f64).to_value(),
            "lost-relative" => (p.lost_relative as f64).to_value(),
            "min-size" => (p.min_box_size as f64).to_value(),
            "occlusion-candidates" => (p.occlusion_candidates as u32).to_value(),
            "antialias" => p.antialias.to_value(),
            "velocity-gain" => (p.extensions.velocity_gain as f64).to_value(),
            "wide-fraction" => (p.extensions.wide_fraction as f64).to_value(),
            "wide-factor" => (p.extensions.wide_factor as f64).to_value(),
            "lost-widen" => (p.extensions.lost_widen as f64).to_value(),
            "freeze-when-lost" => p.extensions.freeze_when_lost.to_value(),
            "relative-radii" => p.extensions.relative_radii.to_value(),
            "estimate-top" => (p.extensions.estimate_top as u32).to_value(),
            "scale-prior" => (p.extensions.scale_prior as f64).to_value(),
            "wide-after" => p.extensions.wide_after.to_value(),
            "structure-weight" => (p.extensions.structure_weight as f64).to_value(),
            "refine-particles" => (p.extensions.refine_particles as u32).to_value(),
            "position-prior" => (p.extensions.position_prior as f64).to_value(),
            "draw" => s.draw.to_value(),
            "draw-mask" => s.draw_mask.to_value(),
            "results-location" => s.results_location.to_value(),
            "tracker-params" => s.tracker_params.to_value(),
            #[cfg(feature = "fault-injection")]
            "fault-frames" => s
                .fault_frames
                .iter()
                .map(|f| f.to_string())
                .collect::<Vec<_>>()
                .join(",")
                .to_value(),
            "post-messages" => s.post_messages.to_value(),
            "label" => s.label.to_value(),
            "seed-roi-type" => s.seed_roi_type.to_value(),
            _ => unimplemented!(),
        }
    }
}
