// SPDX-License-Identifier: MIT OR Apache-2.0
//! The element's settings: property specs, defaults, the parameters the user set over the
//! preset, and their validation. The tracker parameters come from the core's declaration
//! table (`tracking::PARAMS`): a few have a property of their own ([`NAMED_PARAMS`]), every
//! other one is a field of the `tracker-params` structure. `imp.rs` keeps the streaming side.

use std::collections::BTreeMap;
use std::sync::LazyLock;

use gst::glib;
use gst::prelude::*;

use super::{EnumNick, SparseTrackerModel, SparseTrackerPreset, SparseTrackerState};
use crate::tracking::params::{
    frame_interval_for, ParamDecl, ParamRange, ParamRule, ParamValue, PARAMS, RULES,
};
use crate::tracking::targets::{TargetsConfig, MAX_TARGETS};
use crate::tracking::{BBox, Preset, TrackerError, TrackerParams};

/// Defaults of the tracker parameters: the default preset's values.
static DEFAULTS: LazyLock<TrackerParams> = LazyLock::new(TrackerParams::default);

const DEFAULT_DRAW: bool = false;
const DEFAULT_DRAW_MASK: bool = false;
const DEFAULT_DRAW_LABEL: bool = false;
const DEFAULT_POST_MESSAGES: bool = false;
const DEFAULT_STRICT: bool = false;
const DEFAULT_SKIP_REPEATS: bool = true;
const DEFAULT_LABEL: &str = "object";
const DEFAULT_SEED_ROI_TYPE: &str = "";
/// On a live source, a buffer more than this late is passed on untracked.
const DEFAULT_MAX_LATENESS_NS: i64 = 100_000_000;
/// Multi-target defaults: the manager's (`TargetsConfig::default`), with one target = the
/// single-target element of before.
const DEFAULT_MAX_TARGETS: u32 = 1;
const DEFAULT_PROBATION_FRAMES: u32 = 5;
const DEFAULT_LOST_TIMEOUT_NS: i64 = 5_000_000_000;
const DEFAULT_MAX_MISSED_DETECTIONS: u32 = 0;
const DEFAULT_MIN_DETECTION_CONFIDENCE: f64 = 0.0;

/// The `tracker-params` field that the stream's frame rate sets unless the user does.
pub(super) const FRAME_INTERVAL: &str = "frame-interval";

/// Name of the `tracker-params` structure.
pub(super) const TRACKER_PARAMS_NAME: &str = "params";

/// Tracker parameters with a property of their own, in gst-inspect order: what to track with,
/// how hard to try and when the target counts as lost. Every other declared parameter is a
/// `tracker-params` field.
pub(super) const NAMED_PARAMS: &[(&str, &str)] = &[
    ("model", "Model"),
    ("particles", "Particles"),
    ("threads", "Threads"),
    ("seed", "Seed"),
    ("lost-confidence", "Lost confidence"),
    ("lost-frames", "Lost frames"),
];

fn is_named(name: &str) -> bool {
    NAMED_PARAMS.iter().any(|(n, _)| *n == name)
}

/// The declared parameters that are `tracker-params` fields.
pub(super) fn structure_params() -> impl Iterator<Item = &'static ParamDecl> {
    PARAMS.iter().filter(|d| !is_named(d.name))
}

#[derive(Debug, Clone)]
pub(super) struct Settings {
    /// `init-box`: one box, or several (`;`) with max-targets > 1.
    pub(super) init_box: Vec<BBox>,
    pub(super) preset: SparseTrackerPreset,
    /// Between [`settle`](Self::settle) at start and stop: writes are then checked alone.
    pub(super) started: bool,
    /// Named parameter properties the user set (they win over the preset whatever the order).
    named: BTreeMap<&'static str, ParamValue>,
    /// `tracker-params` as set, and its fields read into values.
    tracker_params: gst::Structure,
    structure_fields: Vec<(&'static ParamDecl, ParamValue)>,
    pub(super) draw: bool,
    pub(super) draw_mask: bool,
    pub(super) draw_label: bool,
    pub(super) results_location: Option<String>,
    pub(super) post_messages: bool,
    /// `strict`: what would be a warning (a refused box, setting or results file, a stream
    /// that ends with nothing tracked) is an element error.
    pub(super) strict: bool,
    pub(super) label: String,
    pub(super) seed_roi_type: String,
    /// `max-lateness`; `None` = track every buffer however late.
    pub(super) max_lateness: Option<gst::ClockTime>,
    pub(super) skip_repeats: bool,
    /// Multi-target settings, read when the element starts.
    pub(super) max_targets: u32,
    pub(super) probation_frames: u32,
    /// `None` = a lost track is kept until removed.
    pub(super) lost_timeout: Option<u64>,
    /// 0 = off.
    pub(super) max_missed_detections: u32,
    pub(super) min_detection_confidence: f64,
    /// `analytics-classes`: object-detection classes read as detections (all when empty).
    #[cfg(feature = "analytics")]
    pub(super) analytics_classes: Vec<glib::Quark>,
    /// Test-only: frames at which the tracker is made to panic (`fault-frames`).
    #[cfg(feature = "fault-injection")]
    pub(super) fault_frames: Vec<u64>,
}

impl Default for Settings {
    fn default() -> Self {
        Settings {
            init_box: Vec::new(),
            preset: Preset::default().into(),
            started: false,
            named: BTreeMap::new(),
            tracker_params: gst::Structure::new_empty(TRACKER_PARAMS_NAME),
            structure_fields: Vec::new(),
            draw: DEFAULT_DRAW,
            draw_mask: DEFAULT_DRAW_MASK,
            draw_label: DEFAULT_DRAW_LABEL,
            results_location: None,
            post_messages: DEFAULT_POST_MESSAGES,
            strict: DEFAULT_STRICT,
            label: DEFAULT_LABEL.to_string(),
            seed_roi_type: DEFAULT_SEED_ROI_TYPE.to_string(),
            max_lateness: Some(gst::ClockTime::from_nseconds(
                DEFAULT_MAX_LATENESS_NS as u64,
            )),
            skip_repeats: DEFAULT_SKIP_REPEATS,
            max_targets: DEFAULT_MAX_TARGETS,
            probation_frames: DEFAULT_PROBATION_FRAMES,
            lost_timeout: Some(DEFAULT_LOST_TIMEOUT_NS as u64),
            max_missed_detections: DEFAULT_MAX_MISSED_DETECTIONS,
            min_detection_confidence: DEFAULT_MIN_DETECTION_CONFIDENCE,
            #[cfg(feature = "analytics")]
            analytics_classes: Vec::new(),
            #[cfg(feature = "fault-injection")]
            fault_frames: Vec::new(),
        }
    }
}

impl Settings {
    /// Whether the element sets the frame interval from the stream, and the interval of the
    /// caps' frame rate ([`frame_interval_for`]). The engine takes the interval of the gap to
    /// the last tracked buffer's timestamp ([`frame_interval_for_gap`](crate::tracking::params::frame_interval_for_gap): frames dropped
    /// upstream, or skipped here as late, corrupted or repeated, widen it), or the rate's
    /// when there is no usable gap (no timestamps, a discontinuity, the first buffer of a
    /// segment). Not adapted (the parameter as set) when `tracker-params` sets it or the
    /// preset is `paper` (the paper's tracker as printed, whatever the rate).
    pub(super) fn interval_rule(&self, info: Option<&gst_video::VideoInfo>) -> (bool, Option<f32>) {
        let set_by_hand = self
            .structure_fields
            .iter()
            .any(|(d, _)| d.name == FRAME_INTERVAL);
        if self.preset == SparseTrackerPreset::Paper || set_by_hand {
            return (false, None);
        }
        let rate = info.and_then(|i| {
            let fps = i.fps();
            if fps.denom() <= 0 {
                return None;
            }
            frame_interval_for(f64::from(fps.numer()) / f64::from(fps.denom()))
        });
        (true, rate)
    }

    /// The preset, the named parameter properties over it, then the `tracker-params` fields.
    pub(super) fn params(&self) -> TrackerParams {
        let mut p = TrackerParams::preset(self.preset.into());
        for (name, v) in &self.named {
            let decl = ParamDecl::find(name).expect("a declared name");
            // values are converted from their own property type, so they always fit
            let _ = decl.set(&mut p, *v);
        }
        for (decl, v) in &self.structure_fields {
            let _ = decl.set(&mut p, *v);
        }
        p
    }

    /// The multi-target manager's configuration (used when `max-targets` > 1). A lost track is
    /// restarted where it was last tracked after a flush, as the single target always was.
    pub(super) fn targets_config(&self) -> TargetsConfig {
        let config = TargetsConfig {
            max_targets: (self.max_targets as usize).min(MAX_TARGETS),
            probation_frames: self.probation_frames,
            lost_timeout: self.lost_timeout,
            min_confidence: self.min_detection_confidence as f32,
            max_missed_detections: (self.max_missed_detections > 0)
                .then_some(self.max_missed_detections),
            restart_lost_on_reinit: true,
            ..TargetsConfig::default()
        };
        super::engine::Engine::targets_config(config)
    }

    /// Test-only fault injection (cargo feature `fault-injection`): whether the tracker is
    /// to panic on buffer `frame`, listed in the `fault-frames` property.
    pub(super) fn fault_at(&self, frame: u64) -> bool {
        #[cfg(feature = "fault-injection")]
        return self.fault_frames.contains(&frame);
        #[cfg(not(feature = "fault-injection"))]
        {
            let _ = frame;
            false
        }
    }

    /// Checks the parameters these settings give, naming the setting and the rule broken.
    pub(super) fn check(&self) -> Result<(), String> {
        let p = self.params();
        p.validate().map_err(|e| explain(&e, &p))
    }

    /// Applies a property write to a copy of the settings and returns it if the result is
    /// valid; otherwise the text of the refusal (the caller keeps the old settings).
    ///
    /// Before the element has started, a write that breaks a rule only together with another
    /// write (`particles=10` and `tracker-params="params, estimate-top=50"`) is kept: refusing
    /// it would refuse whichever of the two came last on the launch line, so [`settle`]
    /// (Self::settle) decides at start, the same way for either order.
    pub(super) fn with(&self, name: &str, value: &glib::Value) -> Result<Settings, String> {
        let mut s = self.clone();
        s.set(name, value)?;
        if s.touches_params(name) {
            if let Some(why) = s.refusal(name) {
                return Err(format!("{} refused: {why}", describe_write(name, value)));
            }
        }
        Ok(s)
    }

    /// Why the parameters are refused after a write of `name`: a value out of range, or a
    /// broken rule that is not left to [`settle`](Self::settle) (see [`with`](Self::with)).
    fn refusal(&self, name: &str) -> Option<String> {
        let p = self.params();
        let e = p.validate().err()?;
        let broken_rule = matches!(e, TrackerError::InvalidParameter { reason, .. }
            if RULES.iter().any(|r| r.text == reason));
        if !broken_rule {
            return Some(explain(&e, &p));
        }
        RULES
            .iter()
            .filter(|r| !(r.holds)(&p))
            .find(|r| self.started || !self.across_writes(r, name))
            .map(|r| r.explain(&p))
    }

    /// True when a side of `rule` comes from an earlier write than `name`'s (a side that no
    /// write gave is the preset's, which no write order changes).
    fn across_writes(&self, rule: &ParamRule, name: &str) -> bool {
        [rule.name, rule.other].into_iter().any(|side| {
            let in_structure = self.structure_fields.iter().any(|(d, _)| d.name == side);
            let by_property = self.named.contains_key(side);
            let by_this_write = if name == "tracker-params" {
                in_structure
            } else {
                side == name
            };
            (in_structure || by_property) && !by_this_write
        })
    }

    /// At start: settles each rule that two writes broke together (kept by [`with`]
    /// (Self::with)) by dropping the `tracker-params` fields of the rule, so the properties
    /// win whatever the order they were set in. Returns a warning per rule settled; `Err`
    /// when the parameters are still refused.
    pub(super) fn settle(&mut self) -> Result<Vec<String>, String> {
        let mut warnings = Vec::new();
        loop {
            let p = self.params();
            let Some(rule) = RULES.iter().find(|r| !(r.holds)(&p)) else {
                self.check()?;
                self.started = true;
                return Ok(warnings);
            };
            let dropped: Vec<_> = self
                .structure_fields
                .iter()
                .filter(|(d, _)| d.name == rule.name || d.name == rule.other)
                .map(|(d, _)| d.name)
                .collect();
            if dropped.is_empty() {
                return Err(rule.explain(&p));
            }
            self.structure_fields
                .retain(|(d, _)| !dropped.contains(&d.name));
            self.tracker_params = canonical_structure(&self.structure_fields);
            let preset = TrackerParams::preset(self.preset.into());
            let kept: Vec<_> = dropped
                .iter()
                .map(|n| {
                    let d = ParamDecl::find(n).expect("a declared name");
                    format!("{n}={}", d.get(&preset))
                })
                .collect();
            warnings.push(format!(
                "tracker-params {} refused: {}; the preset's {} is used",
                dropped.join(", "),
                rule.explain(&p),
                kept.join(", ")
            ));
        }
    }

    fn touches_params(&self, name: &str) -> bool {
        name == "preset" || name == "tracker-params" || is_named(name)
    }

    /// `tracker-params`: NULL is the preset's values; a structure is read field by field.
    fn set_tracker_params(&mut self, value: &glib::Value) -> Result<(), String> {
        self.structure_fields = match value
            .get::<Option<gst::Structure>>()
            .expect("type checked upstream")
        {
            Some(st) => read_structure(&st).map_err(|why| {
                format!("{} refused: {why}", describe_write("tracker-params", value))
            })?,
            None => Vec::new(),
        };
        // read back with the fields' own names and types (an alias gives its name)
        self.tracker_params = canonical_structure(&self.structure_fields);
        Ok(())
    }

    fn set_max_targets(&mut self, n: u32) -> Result<(), String> {
        // the spec's range is wide so that a count out of range reaches this check
        // (GLib would drop it with a bare warning and leave single-target mode on)
        if n == 0 {
            return Err(format!(
                "max-targets=0 refused: at least 1 (1 = one target, more = several); kept {}",
                self.max_targets
            ));
        }
        self.max_targets = n;
        Ok(())
    }

    fn set(&mut self, name: &str, value: &glib::Value) -> Result<(), String> {
        let s = self;
        let string = || {
            value
                .get::<Option<String>>()
                .expect("type checked upstream")
        };
        let boolean = || value.get::<bool>().expect("type checked upstream");
        match name {
            "preset" => s.preset = value.get().expect("type checked upstream"),
            "tracker-params" => s.set_tracker_params(value)?,
            n if is_named(n) => {
                let decl = ParamDecl::find(n).expect("a declared name");
                s.named.insert(decl.name, value_to_param(decl, value));
            }
            "draw" => s.draw = boolean(),
            "draw-mask" => s.draw_mask = boolean(),
            "draw-label" => s.draw_label = boolean(),
            "results-location" => s.results_location = string().filter(|p| !p.is_empty()),
            "post-messages" => s.post_messages = boolean(),
            "strict" => s.strict = boolean(),
            "label" => s.label = string().unwrap_or_default(),
            "seed-roi-type" => s.seed_roi_type = string().unwrap_or_default(),
            "max-lateness" => {
                let ns = value.get::<i64>().expect("type checked upstream");
                s.max_lateness = u64::try_from(ns).ok().map(gst::ClockTime::from_nseconds);
            }
            "skip-repeats" => s.skip_repeats = boolean(),
            "max-targets" => s.set_max_targets(value.get().expect("type checked upstream"))?,
            "probation-frames" => s.probation_frames = value.get().expect("type checked upstream"),
            "lost-timeout" => {
                let ns = value.get::<i64>().expect("type checked upstream");
                s.lost_timeout = u64::try_from(ns).ok();
            }
            "max-missed-detections" => {
                s.max_missed_detections = value.get().expect("type checked upstream")
            }
            "min-detection-confidence" => {
                s.min_detection_confidence = value.get().expect("type checked upstream")
            }
            #[cfg(feature = "analytics")]
            "analytics-classes" => {
                s.analytics_classes = comma_list(&string().unwrap_or_default())
                    .map(glib::Quark::from_str)
                    .collect()
            }
            #[cfg(feature = "fault-injection")]
            "fault-frames" => {
                s.fault_frames = comma_list(&string().unwrap_or_default())
                    .filter_map(|t| t.parse().ok())
                    .collect()
            }
            _ => unimplemented!("property {name}"),
        }
        Ok(())
    }

    /// What a write of property `name` that was taken had to clamp, in the user's words.
    pub(super) fn clamped(&self, name: &str) -> Option<String> {
        let n = self.max_targets;
        (name == "max-targets" && n as usize > MAX_TARGETS).then(|| {
            format!(
                "max-targets={n} is more than the {MAX_TARGETS} targets the element tracks at once: at most {MAX_TARGETS} are tracked"
            )
        })
    }

    /// Reads a property (not `init-box`, `state` or `track-id`, which the element keeps).
    pub(super) fn get(&self, name: &str) -> glib::Value {
        let s = self;
        match name {
            "preset" => s.preset.to_value(),
            "tracker-params" => s.tracker_params.to_value(),
            n if is_named(n) => {
                let decl = ParamDecl::find(n).expect("a declared name");
                param_to_value(decl, decl.get(&s.params()))
            }
            "draw" => s.draw.to_value(),
            "draw-mask" => s.draw_mask.to_value(),
            "draw-label" => s.draw_label.to_value(),
            "results-location" => s.results_location.to_value(),
            "post-messages" => s.post_messages.to_value(),
            "strict" => s.strict.to_value(),
            "label" => s.label.to_value(),
            "seed-roi-type" => s.seed_roi_type.to_value(),
            "max-lateness" => s
                .max_lateness
                .map_or(-1, |t| t.nseconds().min(i64::MAX as u64) as i64)
                .to_value(),
            "skip-repeats" => s.skip_repeats.to_value(),
            "max-targets" => s.max_targets.to_value(),
            "probation-frames" => s.probation_frames.to_value(),
            "lost-timeout" => s
                .lost_timeout
                .map_or(-1, |t| t.min(i64::MAX as u64) as i64)
                .to_value(),
            "max-missed-detections" => s.max_missed_detections.to_value(),
            "min-detection-confidence" => s.min_detection_confidence.to_value(),
            #[cfg(feature = "analytics")]
            "analytics-classes" => s
                .analytics_classes
                .iter()
                .map(|q| q.as_str().as_str())
                .collect::<Vec<_>>()
                .join(",")
                .to_value(),
            #[cfg(feature = "fault-injection")]
            "fault-frames" => s
                .fault_frames
                .iter()
                .map(|f| f.to_string())
                .collect::<Vec<_>>()
                .join(",")
                .to_value(),
            _ => unimplemented!("property {name}"),
        }
    }
}

/// "particles=5", "tracker-params \"params, r3=2\"" (as written, alias and all): for messages.
fn describe_write(name: &str, value: &glib::Value) -> String {
    if let Ok(Some(st)) = value.get::<Option<gst::Structure>>() {
        let fields: Vec<String> = st
            .iter()
            .map(|(f, v)| format!("{f}={}", plain(v)))
            .collect();
        return format!(
            "{name} \"{}\"",
            [st.name().as_str()]
                .into_iter()
                .chain(fields.iter().map(String::as_str))
                .collect::<Vec<_>>()
                .join(", ")
        );
    }
    format!("{name}={}", plain(value))
}

/// A value as a user would type it: 0.05, not (double)0.050000000000000003.
fn plain(v: &glib::Value) -> String {
    if let Ok(f) = v.get::<f64>() {
        return format!("{}", f as f32);
    }
    if let Ok(Some(s)) = v.get::<Option<String>>() {
        return s;
    }
    v.serialize().map(|s| s.to_string()).unwrap_or_default()
}

/// A validation error in the user's words: the setting, its value and the rule (a rule with
/// both sides' values, as `p` has them).
fn explain(e: &TrackerError, p: &TrackerParams) -> String {
    match e {
        TrackerError::InvalidParameter {
            name,
            value,
            reason,
        } => {
            if let Some(rule) = RULES.iter().find(|r| r.text == *reason) {
                return rule.explain(p);
            }
            match ParamDecl::find(name) {
                Some(d) => format!(
                    "{}={} is outside {}",
                    label(d),
                    *value as f32,
                    d.range.describe()
                ),
                None => format!("{reason} (it is {name}={})", *value as f32),
            }
        }
        other => other.to_string(),
    }
}

/// A field's name for messages, with the paper's symbol it is also known by: `update-angle
/// (tau)`.
fn label(d: &ParamDecl) -> String {
    if d.alias.is_empty() {
        d.name.to_string()
    } else {
        format!("{} ({})", d.name, d.alias)
    }
}

/// Why `text` is not a value of `d`: the number is negative, not whole or too large for a
/// count, or not a number at all.
fn bad_value(d: &ParamDecl, text: &str) -> String {
    let range = d.range.describe();
    let why = match d.range {
        ParamRange::Int { min, max } => match text.trim().parse::<f64>() {
            Ok(v) if v < 0.0 => format!("is negative: it must be at least {min} ({range})"),
            Ok(v) if v > max as f64 => format!("is too large: it must be at most {max}"),
            _ => format!("is not a whole number ({range})"),
        },
        ParamRange::Float { .. } => format!("is not a number ({range})"),
        ParamRange::Bool => "is not true or false".to_string(),
        ParamRange::Choice(_) => format!("is not one of {range}"),
    };
    format!("{}={text} {why}", label(d))
}

/// The structure `tracker-params` reads back: each field under its name (not the alias it
/// was set by) and as its type (double, uint, uint64, boolean, string).
fn canonical_structure(fields: &[(&'static ParamDecl, ParamValue)]) -> gst::Structure {
    let mut st = gst::Structure::new_empty(TRACKER_PARAMS_NAME);
    for (d, v) in fields {
        let value = match (d.range, *v) {
            (_, ParamValue::Float(f)) => f.to_send_value(),
            (ParamRange::Int { max, .. }, ParamValue::Int(i)) if max > u32::MAX as u64 => {
                i.to_send_value()
            }
            (_, ParamValue::Int(i)) => (i as u32).to_send_value(),
            (_, ParamValue::Bool(b)) => b.to_send_value(),
            (_, ParamValue::Choice(c)) => c.to_send_value(),
        };
        st.set_value(d.name, value);
    }
    st
}

/// Reads the fields of a `tracker-params` structure: refuses another structure name, a
/// structure without fields (what GStreamer leaves of "params; a=1"), unknown names,
/// parameters that have their own property, a field given twice, and values of the wrong
/// type. Each refusal says why in the user's words.
fn read_structure(st: &gst::StructureRef) -> Result<Vec<(&'static ParamDecl, ParamValue)>, String> {
    if st.name() != TRACKER_PARAMS_NAME {
        return Err(format!(
            "the structure is named {}, where {TRACKER_PARAMS_NAME} is expected (\"{TRACKER_PARAMS_NAME}, update-angle=30\")",
            st.name()
        ));
    }
    if st.n_fields() == 0 {
        return Err(format!(
            "it sets no field. Separate fields with ',' (\"{TRACKER_PARAMS_NAME}, update-angle=30, velocity-gain=0.5\"): a ';' ends the structure, and GStreamer drops what follows it. To go back to the preset's values, set tracker-params to NULL"
        ));
    }
    let mut out: Vec<(&'static ParamDecl, ParamValue)> = Vec::new();
    for (field, value) in st.iter() {
        let name = field.as_str();
        if is_named(name) {
            return Err(format!(
                "tracker-params field {name} has a property of its own: set {name}=... instead"
            ));
        }
        let decl = ParamDecl::find(name).ok_or_else(|| {
            let known: Vec<_> = structure_params().map(|d| d.name).collect();
            format!(
                "tracker-params has no field {name} (known fields: {})",
                known.join(", ")
            )
        })?;
        if out.iter().any(|(d, _)| d.name == decl.name) {
            return Err(format!("{} is given twice", label(decl)));
        }
        // numbers and booleans arrive typed, words as strings: read them all as text
        let text = match value.get::<String>() {
            Ok(v) => v,
            Err(_) => value
                .serialize()
                .map(|t| t.to_string())
                .map_err(|_| format!("tracker-params field {name} has an unusable value"))?,
        };
        let v = decl.parse(&text).ok_or_else(|| bad_value(decl, &text))?;
        out.push((decl, v));
    }
    Ok(out)
}

fn value_to_param(decl: &ParamDecl, value: &glib::Value) -> ParamValue {
    match decl.range {
        ParamRange::Float { .. } => ParamValue::Float(value.get().expect("type checked upstream")),
        ParamRange::Int { .. } => ParamValue::Int(
            value
                .get::<u64>()
                .or_else(|_| value.get::<u32>().map(u64::from))
                .expect("type checked upstream"),
        ),
        ParamRange::Bool => ParamValue::Bool(value.get().expect("type checked upstream")),
        ParamRange::Choice(names) => {
            let m = value
                .get::<SparseTrackerModel>()
                .expect("type checked upstream")
                .nick();
            ParamValue::Choice(names.iter().find(|n| **n == m).expect("model nicks"))
        }
    }
}

fn param_to_value(decl: &ParamDecl, v: ParamValue) -> glib::Value {
    match (decl.range, v) {
        (_, ParamValue::Float(f)) => f.to_value(),
        (ParamRange::Int { max, .. }, ParamValue::Int(i)) if max > u32::MAX as u64 => i.to_value(),
        (_, ParamValue::Int(i)) => (i as u32).to_value(),
        (_, ParamValue::Bool(b)) => b.to_value(),
        (_, ParamValue::Choice(c)) => SparseTrackerModel::from_nick(c)
            .expect("model nicks")
            .to_value(),
    }
}

/// The property of a named parameter, from its declaration: range, default (the default
/// preset's value) and blurb.
fn param_spec(name: &str, nick: &str) -> glib::ParamSpec {
    let d = ParamDecl::find(name).expect("a declared name");
    let blurb = format!("{} (applies at the next target, resize or flush)", d.doc);
    let default = d.get(&DEFAULTS);
    match (d.range, default) {
        (ParamRange::Float { min, max }, ParamValue::Float(v)) => {
            glib::ParamSpecDouble::builder(name)
                .minimum(min)
                .maximum(max)
                .default_value(v)
                .nick(nick)
                .blurb(&blurb)
                .mutable_playing()
                .build()
        }
        (ParamRange::Int { min, max }, ParamValue::Int(v)) if max > u32::MAX as u64 => {
            glib::ParamSpecUInt64::builder(name)
                .minimum(min)
                .maximum(max)
                .default_value(v)
                .nick(nick)
                .blurb(&blurb)
                .mutable_playing()
                .build()
        }
        (ParamRange::Int { min, max }, ParamValue::Int(v)) => glib::ParamSpecUInt::builder(name)
            .minimum(min as u32)
            .maximum(max as u32)
            .default_value(v as u32)
            .nick(nick)
            .blurb(&blurb)
            .mutable_playing()
            .build(),
        (ParamRange::Bool, ParamValue::Bool(v)) => glib::ParamSpecBoolean::builder(name)
            .default_value(v)
            .nick(nick)
            .blurb(&blurb)
            .mutable_playing()
            .build(),
        (ParamRange::Choice(_), ParamValue::Choice(c)) => {
            glib::ParamSpecEnum::builder_with_default(
                name,
                SparseTrackerModel::from_nick(c).expect("model nicks"),
            )
            .nick(nick)
            .blurb(&blurb)
            .mutable_playing()
            .build()
        }
        _ => unreachable!("declared default of {name} does not match its range"),
    }
}

/// The first line of the `tracker-params` blurb: what the structure is and how to write it.
pub(super) const TRACKER_PARAMS_SUMMARY: &str = "Fine-tuning of the tracker over the preset, e.g. \"params, update-angle=30.0, velocity-gain=0.5\" (fields separated by ','); checked as a whole when set; fields not given keep the preset's value; NULL = the preset's values (applies at the next target, resize or flush). A field marked with a paper symbol also takes that symbol's name (lambda, tau, r1, ...)";

/// Which few fields to turn first, by the kind of target (what docs/RESULTS.md measured).
pub(super) const WORTH_TURNING: &str = "Worth turning: small targets (under about 20 px): positive-radius-fraction (0.2 helped a 12 px truck; 0 = the paper's fixed radius), min-size; fast or jumping targets: motion-translation-rel and motion-translation (the search's reach), velocity-gain, wide-fraction with wide-after (the particles property: more candidates, slower); low frame rate: frame-interval (set from the caps or timestamps with the uav preset; give it when they are wrong, e.g. 3 for 10 frames/s announced as 30/1)";

/// The `tracker-params` blurb (what gst-inspect prints): the summary, the fields worth
/// turning, then one line per field with its meaning, range, default and paper symbol.
pub(super) fn tracker_params_blurb() -> String {
    let mut text = format!(
        "{TRACKER_PARAMS_SUMMARY}.\n{WORTH_TURNING}.\nFields (meaning; range; default; [the paper's symbol]):"
    );
    for d in structure_params() {
        text.push_str(&format!(
            "\n  {}: {}; {}; default {}",
            d.name,
            d.doc,
            d.range.describe(),
            d.get(&DEFAULTS)
        ));
        // the paper's symbol, and the alias it is set by where that is not the symbol itself
        let alias = (!d.alias.is_empty() && d.symbol() != Some(d.alias)).then_some(d.alias);
        match (d.symbol(), alias) {
            (Some(sym), Some(alias)) => text.push_str(&format!(" [{sym}, alias {alias}]")),
            (Some(sym), None) => text.push_str(&format!(" [{sym}]")),
            (None, Some(alias)) => text.push_str(&format!(" [alias {alias}]")),
            (None, None) => {}
        }
    }
    text
}

/// Every property of the element, in gst-inspect order.
pub(super) fn specs() -> Vec<glib::ParamSpec> {
    let mut v = vec![
        glib::ParamSpecString::builder("init-box")
            .nick("Initial box")
            .blurb("Target box \"x,y,w,h\" in frame pixels (top-left origin, fractions allowed); with max-targets > 1 several boxes separated by ';' (\"x,y,w,h;x,y,w,h\"), each a track from the first frame; a box partly outside the frame is clamped, with a warning; setting it while PLAYING re-targets on the next frame; leave it unset (or \"none\") for no box")
            .mutable_playing()
            .build(),
        glib::ParamSpecString::builder("seed-roi-type")
            .nick("Seed ROI type")
            .blurb("While idle, start tracking at an upstream region-of-interest meta of this type (with max-targets > 1: every such ROI is a detection that starts or corrects a track); empty = any type")
            .default_value(Some(DEFAULT_SEED_ROI_TYPE))
            .mutable_playing()
            .build(),
        glib::ParamSpecEnum::builder_with_default("preset", SparseTrackerPreset::from(Preset::default()))
            .nick("Preset")
            .blurb("Set of tracker parameters to start from: uav (the default: the paper's model with motion prediction, a correlation filter, re-detection and loss handling) or paper (the published tracker of Wan et al. as printed); parameters set explicitly win over it whatever the order (applies at the next target, resize or flush)")
            .mutable_playing()
            .build(),
    ];
    v.extend(NAMED_PARAMS.iter().map(|(n, nick)| param_spec(n, nick)));
    v.extend([
        glib::ParamSpecBoxed::builder::<gst::Structure>("tracker-params")
            .nick("Tracker parameters")
            .blurb(&tracker_params_blurb())
            .mutable_playing()
            .build(),
        glib::ParamSpecBoolean::builder("draw")
            .nick("Draw")
            .blurb("Draw the tracked box (dashed while the target is lost) and the mouse selection into the picture")
            .default_value(DEFAULT_DRAW)
            .mutable_playing()
            .build(),
        glib::ParamSpecBoolean::builder("draw-mask")
            .nick("Draw occlusion")
            .blurb("With draw, also paint the parts of the target found occluded in red, and the occluded fraction as a red bar inside the top edge of the box")
            .default_value(DEFAULT_DRAW_MASK)
            .mutable_playing()
            .build(),
        glib::ParamSpecBoolean::builder("draw-label")
            .nick("Draw label")
            .blurb("With draw, write the track id and the confidence above the box")
            .default_value(DEFAULT_DRAW_LABEL)
            .mutable_playing()
            .build(),
        glib::ParamSpecString::builder("label")
            .nick("Label")
            .blurb("Type (roi_type) of the region-of-interest meta added to tracked buffers")
            .default_value(Some(DEFAULT_LABEL))
            .mutable_playing()
            .build(),
        glib::ParamSpecString::builder("results-location")
            .nick("Results location")
            .blurb("CSV file with one row per buffer (frame,pts_ns,x,y,w,h,confidence,occlusion,state,skipped,track_id,loss_threshold: a tracking row whose confidence is under loss_threshold counts towards loss, lost-frames in a row make it lost), written as it goes; with max-targets > 1 the MOT Challenge layout instead (frame,id,x,y,w,h,conf,-1,-1,-1, a row per tracked target); changing it while PLAYING starts the new file at the next buffer; empty = none")
            .mutable_playing()
            .build(),
        glib::ParamSpecBoolean::builder("post-messages")
            .nick("Post messages")
            .blurb("Post a sparsetracker element message for every buffer, with the frame size, the boxes and the loss threshold (off by default: 30 a second would bury the rest of the bus; the state-change events are always posted)")
            .default_value(DEFAULT_POST_MESSAGES)
            .mutable_playing()
            .build(),
        glib::ParamSpecBoolean::builder("strict")
            .nick("Strict")
            .blurb("For batch jobs: an unusable box, setting or results file, or a stream that ends with nothing tracked, is an element error (the pipeline stops, gst-launch exits non-zero) instead of a warning")
            .default_value(DEFAULT_STRICT)
            .mutable_playing()
            .build(),
        glib::ParamSpecInt64::builder("max-lateness")
            .nick("Maximum lateness")
            .blurb("On a live source, pass on untracked any buffer that reaches the tracker more than this many nanoseconds late, so the tracker catches up instead of falling behind; -1 = track every buffer")
            .minimum(-1)
            .default_value(DEFAULT_MAX_LATENESS_NS)
            .mutable_playing()
            .build(),
        glib::ParamSpecBoolean::builder("skip-repeats")
            .nick("Skip repeats")
            .blurb("Pass on untracked a buffer whose picture is the last tracked one sample for sample, without the GAP flag (a stalled source, duplicated frames in a file): it carries the last tracked boxes (skipped=repeat), and the next picture's gap in time counts it, as for a GAP buffer; false = track it as a new frame")
            .default_value(DEFAULT_SKIP_REPEATS)
            .mutable_playing()
            .build(),
        glib::ParamSpecUInt::builder("max-targets")
            .nick("Maximum targets")
            .blurb("Most targets tracked at once (tentative, tracking and lost), each by its own tracker; above 1, upstream region-of-interest metas are detections that start and correct tracks on every frame, and add-target/remove-target manage targets (applies when the element starts); 1 = one target, seeded from an ROI only while idle; at most 1024 (more is clamped to 1024, with a warning; 0 is refused)")
            .minimum(0)
            .maximum(u32::MAX)
            .default_value(DEFAULT_MAX_TARGETS)
            .mutable_ready()
            .build(),
        glib::ParamSpecUInt::builder("probation-frames")
            .nick("Probation frames")
            .blurb("With max-targets > 1: frames a track started by a detection must be held by its tracker (or a second detection must match it) before it is reported; 0 = at once (applies when the element starts)")
            .maximum(1000)
            .default_value(DEFAULT_PROBATION_FRAMES)
            .mutable_ready()
            .build(),
        glib::ParamSpecInt64::builder("lost-timeout")
            .nick("Lost timeout")
            .blurb("With max-targets > 1: stream time in nanoseconds a lost track keeps searching (and its id waits for a detection) before it is terminated; -1 = until removed (applies when the element starts)")
            .minimum(-1)
            .default_value(DEFAULT_LOST_TIMEOUT_NS)
            .mutable_ready()
            .build(),
        glib::ParamSpecUInt::builder("max-missed-detections")
            .nick("Maximum missed detections")
            .blurb("With max-targets > 1: a track that this many consecutive frames with detections did not match is taken for a drifted one: it is lost and waits for a detection near it; 0 = the trackers alone decide (applies when the element starts)")
            .maximum(1_000_000)
            .default_value(DEFAULT_MAX_MISSED_DETECTIONS)
            .mutable_ready()
            .build(),
        glib::ParamSpecDouble::builder("min-detection-confidence")
            .nick("Minimum detection confidence")
            .blurb("With max-targets > 1: detections (region-of-interest metas) whose confidence param is below this are ignored; an ROI without one counts as confidence 1 (applies when the element starts)")
            .minimum(0.0)
            .maximum(1.0)
            .default_value(DEFAULT_MIN_DETECTION_CONFIDENCE)
            .mutable_ready()
            .build(),
        glib::ParamSpecEnum::builder_with_default("state", SparseTrackerState::Idle)
            .nick("State")
            .blurb("What the tracker is doing (notified on change)")
            .read_only()
            .build(),
        glib::ParamSpecUInt64::builder("track-id")
            .nick("Track id")
            .blurb("Id of the current track, counted from 1 since the element started; 0 = none (notified on change)")
            .default_value(0)
            .read_only()
            .build(),
        glib::ParamSpecUInt::builder("n-targets")
            .nick("Targets")
            .blurb("Targets reported now (tracking or lost, not tentative); with max-targets=1, 1 while a target is tracked or lost (notified on change)")
            .read_only()
            .build(),
    ]);
    #[cfg(feature = "analytics")]
    v.push(
        glib::ParamSpecString::builder("analytics-classes")
            .nick("Analytics classes")
            .blurb("GStreamer 1.24+ builds only: classes (comma-separated, e.g. \"car,truck\") of the upstream object-detection analytics metas read as detections, like region-of-interest metas; empty = every class")
            .mutable_playing()
            .build(),
    );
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

/// The boxes of `init-box` text ("x,y,w,h", or several separated by `;`), or why it is not
/// one. Empty text and `none` mean "no box" and are not errors.
pub(super) fn parse_boxes(s: &str) -> Result<Vec<BBox>, String> {
    let all = s.trim();
    if all.is_empty() || all.eq_ignore_ascii_case("none") {
        return Ok(Vec::new());
    }
    all.split(';')
        .map(str::trim)
        .filter(|t| !t.is_empty())
        .map(|t| parse_one(t, all))
        .collect()
}

fn parse_one(s: &str, all: &str) -> Result<BBox, String> {
    let v: Option<Vec<f32>> = s
        .split(|c: char| c == ',' || c.is_whitespace())
        .filter(|t| !t.is_empty())
        .map(|t| t.parse::<f32>().ok())
        .collect();
    let of = if s == all {
        String::new()
    } else {
        format!(" (in \"{all}\")")
    };
    match v.as_deref() {
        Some(&[x, y, w, h]) if [x, y, w, h].iter().all(|v| v.is_finite()) => {
            Ok(BBox::new(x, y, w, h))
        }
        // what a shell leaves of init-box="" on a gst-launch line: the next word
        _ if s.contains('=') || s == "!" => Err(format!(
            "init-box \"{s}\" is not a box \"x,y,w,h\"; for no box, leave init-box out or write init-box=none (a shell turns init-box=\"\" into a bare init-box=, which takes the next word)"
        )),
        _ => Err(format!(
            "init-box \"{s}\"{of} is not a box: expected four finite numbers \"x,y,w,h\", several separated by ';'"
        )),
    }
}

pub(super) fn format_boxes(boxes: &[BBox]) -> String {
    boxes
        .iter()
        .map(|b| format!("{},{},{},{}", b.x, b.y, b.w, b.h))
        .collect::<Vec<_>>()
        .join(";")
}

/// The non-empty, trimmed items of a comma-separated property value.
#[cfg_attr(
    not(any(feature = "analytics", feature = "fault-injection")),
    allow(dead_code)
)]
fn comma_list(text: &str) -> impl Iterator<Item = &str> {
    text.split(',').map(str::trim).filter(|t| !t.is_empty())
}

#[cfg(test)]
mod tests {
    use super::*;
    use std::str::FromStr;

    fn settings() -> Settings {
        gst::init().unwrap();
        Settings::default()
    }

    fn structure(text: &str) -> glib::Value {
        gst::init().unwrap();
        gst::Structure::from_str(text).unwrap().to_value()
    }

    #[test]
    fn tracker_params_refusals_say_what_was_not_understood() {
        let s = settings();
        for (text, says) in [
            ("params", "it sets no field. Separate fields with ','"),
            (
                "p, tau=30",
                "the structure is named p, where params is expected",
            ),
            (
                "params, template-size=(int)-16",
                "template-size=-16 is negative: it must be at least 4 (4 – 64)",
            ),
            (
                "params, coast-frames=1e30",
                "is too large: it must be at most 100000",
            ),
            (
                "params, coast-frames=1e9",
                "coast-frames=1000000000 is outside 0 – 100000",
            ),
            (
                "params, tau=x",
                "update-angle (tau)=x is not a number (0 – 90)",
            ),
            (
                "params, redetect=maybe",
                "redetect=maybe is not true or false",
            ),
            (
                "params, r1=2, positive-radius=3",
                "positive-radius (r1) is given twice",
            ),
            ("params, particles=5", "particles has a property of its own"),
        ] {
            let e = s.with("tracker-params", &structure(text)).unwrap_err();
            assert!(e.contains(says), "{text}: {e}");
            assert!(e.starts_with("tracker-params \""), "{text}: {e}");
        }
        // NULL goes back to the preset without a word
        let set = s
            .with("tracker-params", &structure("params, tau=30"))
            .unwrap();
        let none = set
            .with("tracker-params", &None::<gst::Structure>.to_value())
            .unwrap();
        assert_eq!(none.params(), TrackerParams::default());
        assert_eq!(none.tracker_params.n_fields(), 0);
    }

    #[test]
    fn aliases_set_the_field_and_read_back_under_its_name() {
        let s = settings()
            .with(
                "tracker-params",
                &structure("params, lambda=0.01, r1-fraction=0.3, coast-frames=4"),
            )
            .unwrap();
        let p = s.params();
        assert_eq!((p.lambda, p.extensions.r1_fraction), (0.01, 0.3));
        assert_eq!(p.extensions.coast_frames, 4);
        let back = s.get("tracker-params").get::<gst::Structure>().unwrap();
        assert_eq!(back.get::<f64>("sparsity").unwrap(), 0.01);
        assert_eq!(back.get::<f64>("positive-radius-fraction").unwrap(), 0.3);
        assert_eq!(back.get::<u32>("coast-frames").unwrap(), 4);
        assert!(!back.has_field("lambda") && !back.has_field("r1-fraction"));
    }

    #[test]
    fn a_rule_two_writes_break_waits_for_start_in_either_order() {
        let particles = 10u32.to_value();
        let field = structure("params, estimate-top=50, velocity-gain=0.2");
        let writes = [("particles", &particles), ("tracker-params", &field)];
        for order in [[0, 1], [1, 0]] {
            let mut s = settings();
            for i in order {
                s = s.with(writes[i].0, writes[i].1).unwrap();
            }
            let warnings = s.settle().unwrap();
            assert_eq!(
                warnings,
                [
                    "tracker-params estimate-top refused: estimate-top=50 must be at most \
                  particles (10); the preset's estimate-top=0 is used"
                ]
            );
            let p = s.params();
            assert_eq!((p.particles, p.extensions.estimate_top), (10, 0));
            assert_eq!(p.extensions.velocity_gain, 0.2);
            assert!(s.started && s.check().is_ok());
            // once started, the same write is refused, naming both values
            let e = s
                .with("tracker-params", &structure("params, estimate-top=50"))
                .unwrap_err();
            assert!(
                e.ends_with("refused: estimate-top=50 must be at most particles (10)"),
                "{e}"
            );
        }
        // one write that breaks a rule with the preset's value is refused at once
        let e = settings()
            .with("tracker-params", &structure("params, estimate-top=601"))
            .unwrap_err();
        assert!(
            e.ends_with("refused: estimate-top=601 must be at most particles (600)"),
            "{e}"
        );
    }

    #[test]
    fn the_blurb_lists_fields_by_name_never_by_symbol() {
        let blurb = tracker_params_blurb();
        let names: Vec<_> = blurb
            .lines()
            .filter_map(|l| l.strip_prefix("  ")?.split_once(':'))
            .map(|(n, _)| n)
            .collect();
        let fields: Vec<_> = structure_params().map(|d| d.name).collect();
        assert_eq!(names, fields);
        for d in PARAMS.iter().filter(|d| !d.alias.is_empty()) {
            assert!(!names.contains(&d.alias), "{}", d.alias);
        }
        assert!(blurb.contains("  update-angle: ") && blurb.contains("[τ, alias tau]"));
        assert!(blurb.contains("[alias r1-fraction]"));
    }

    #[test]
    fn init_box_text() {
        assert_eq!(parse_boxes(" ").unwrap(), vec![]);
        assert_eq!(parse_boxes("none").unwrap(), vec![]);
        assert_eq!(
            parse_boxes("1.5, 2 30 40").unwrap(),
            vec![BBox::new(1.5, 2.0, 30.0, 40.0)]
        );
        assert_eq!(
            parse_boxes("1,2,3,4; 5,6,7,8;").unwrap(),
            vec![BBox::new(1.0, 2.0, 3.0, 4.0), BBox::new(5.0, 6.0, 7.0, 8.0)]
        );
        for bad in [
            "10,10,50",
            "abc",
            "10;10;50;50",
            "10,10,50,50,5",
            "nan,1,2,3",
            "1,2,inf,4",
            "1,2,3,4;5,6,7",
        ] {
            let e = parse_boxes(bad).unwrap_err();
            assert!(e.contains(bad) && e.contains("x,y,w,h"), "{e}");
        }
        for shell_leftover in ["draw=true", "!"] {
            assert!(parse_boxes(shell_leftover)
                .unwrap_err()
                .contains("init-box=none"));
        }
        let two = parse_boxes("1,2,3,4;5,6,7,8").unwrap();
        assert_eq!(parse_boxes(&format_boxes(&two)).unwrap(), two);
    }
}
