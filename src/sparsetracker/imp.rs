// SPDX-License-Identifier: MIT OR Apache-2.0
//! GObject side of `sparsetracker`: settings, state, properties, signals and the
//! BaseTransform/VideoFilter virtual methods. The algorithm lives in `crate::tracking`.

use std::sync::{LazyLock, Mutex};

use gst::glib;
use gst::prelude::*;
use gst::subclass::prelude::*;
use gst_base::prelude::*;
use gst_base::subclass::prelude::*;
use gst_video::subclass::prelude::*;

use super::meta::{self, ResultsWriter, RoiOutput};
use super::overlay::{self, Rect};
use super::{
    frame, MessageBox, SparseTrackerModel, SparseTrackerPreset, SparseTrackerState, TargetSource,
    TrackerEvent, TrackerEventKind, TrackerMessage,
};
use crate::tracking::{BBox, Model, Preset, TrackState, Tracker, TrackerParams};

static CAT: LazyLock<gst::DebugCategory> = LazyLock::new(|| {
    gst::DebugCategory::new(
        "sparsetracker",
        gst::DebugColorFlags::empty(),
        Some("Sparse-representation single-target tracker"),
    )
});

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
struct Settings {
    init_box: Option<BBox>,
    preset: SparseTrackerPreset,
    overrides: Overrides,
    draw: bool,
    draw_mask: bool,
    results_location: Option<String>,
    post_messages: bool,
    label: String,
    seed_roi_type: String,
}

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
        }
    }
}

impl Settings {
    fn params(&self) -> TrackerParams {
        let mut p = TrackerParams::preset(self.preset.into());
        self.overrides.apply(&mut p);
        p
    }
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

fn format_box(b: &Option<BBox>) -> String {
    match b {
        Some(b) => format!("{},{},{},{}", b.x, b.y, b.w, b.h),
        None => String::new(),
    }
}

fn message_box(b: &BBox) -> MessageBox {
    MessageBox {
        x: b.x as f64,
        y: b.y as f64,
        width: b.w as f64,
        height: b.h as f64,
    }
}

#[derive(Debug, Clone, Copy)]
struct Request {
    bbox: BBox,
    source: TargetSource,
    parent_id: i32,
}

/// Requests from other threads, applied by the streaming thread on the next buffer.
#[derive(Debug, Default)]
struct Control {
    pending: Option<Request>,
    reset: bool,
    /// Mouse drag in progress: press point and current point, frame pixels.
    drag: Option<(f64, f64, f64, f64)>,
}

/// What property readers see (kept apart from `State` so reading never waits for a frame).
#[derive(Debug, Default, Clone, Copy, PartialEq)]
struct Public {
    state: SparseTrackerState,
    track_id: i32,
}

struct State {
    info: Option<gst_video::VideoInfo>,
    tracker: Option<Tracker>,
    status: SparseTrackerState,
    track_id: i32,
    parent_id: i32,
    next_track_id: i32,
    /// Last box reported as tracked, for the flush policy and resizes.
    last_box: Option<BBox>,
    /// Re-initialisation asked by the stream itself (resize, flush).
    internal: Option<Request>,
    frame: u64,
    stream_id: Option<String>,
    scratch: frame::Scratch,
    csv: Option<ResultsWriter>,
}

impl State {
    fn new(csv: Option<ResultsWriter>) -> Self {
        State {
            info: None,
            tracker: None,
            status: SparseTrackerState::Idle,
            track_id: 0,
            parent_id: 0,
            next_track_id: 1,
            last_box: None,
            internal: None,
            frame: 0,
            stream_id: None,
            scratch: frame::Scratch::default(),
            csv,
        }
    }

    fn go_idle(&mut self) {
        self.tracker = None;
        self.status = SparseTrackerState::Idle;
        self.track_id = 0;
        self.parent_id = 0;
        self.last_box = None;
        self.internal = None;
    }

    fn event(&self, kind: TrackerEventKind) -> TrackerEvent {
        let mut e = TrackerEvent::new(kind);
        e.frame = self.frame;
        e.track_id = self.track_id;
        e.parent_id = self.parent_id;
        e.bbox = self.last_box.as_ref().map(message_box);
        if let Some(info) = &self.info {
            e.frame_width = info.width();
            e.frame_height = info.height();
        }
        e
    }
}

#[derive(Default)]
pub struct SparseTracker {
    settings: Mutex<Settings>,
    control: Mutex<Control>,
    public: Mutex<Public>,
    state: Mutex<Option<State>>,
}

/// Report, events to post, and refused targets with the reason.
type Processed = (FrameReport, Vec<TrackerEvent>, Vec<(TrackerEvent, String)>);

/// The result for one buffer, decided under the state lock and acted on after it.
struct FrameReport {
    bbox: Option<BBox>,
    /// Occluded template cells in frame pixels, filled only when drawing the mask.
    mask_cells: Vec<BBox>,
    confidence: f32,
    occlusion: f32,
    status: SparseTrackerState,
    track_id: i32,
    parent_id: i32,
}

impl SparseTracker {
    fn request(&self, req: Request) {
        gst::info!(
            CAT,
            imp = self,
            "target requested from {}: {:?}",
            req.source.nick(),
            req.bbox
        );
        self.control.lock().unwrap().pending = Some(req);
    }

    fn post_event(&self, e: TrackerEvent) {
        gst::info!(CAT, imp = self, "{}: {:?}", e.kind.structure_name(), e);
        let s: gst::Structure = e.into();
        let _ = self
            .obj()
            .post_message(gst::message::Element::builder(s).src(&*self.obj()).build());
    }

    fn reject(&self, mut e: TrackerEvent, reason: String) {
        gst::element_imp_warning!(
            self,
            gst::LibraryError::Settings,
            ["Target refused: {}", reason]
        );
        e.reason = Some(reason);
        self.post_event(e);
    }

    fn publish(&self, p: Public) {
        let old = std::mem::replace(&mut *self.public.lock().unwrap(), p);
        if old.state != p.state {
            self.obj().notify("state");
        }
        if old.track_id != p.track_id {
            self.obj().notify("track-id");
        }
    }

    /// Tracks one frame under the state lock; returns the report and the events to post.
    fn process(
        &self,
        state: &mut State,
        settings: &Settings,
        buf: &gst::BufferRef,
        pending: Option<Request>,
        reset: bool,
    ) -> Result<Processed, gst::FlowError> {
        let mut events = Vec::new();
        let mut rejects = Vec::new();
        let info = state.info.clone().ok_or(gst::FlowError::NotNegotiated)?;
        let (w, h) = (info.width(), info.height());
        state.frame += 1;

        if reset {
            state.go_idle();
            events.push(state.event(TrackerEventKind::Reset));
        }

        let vframe =
            gst_video::VideoFrameRef::from_buffer_ref_readable(buf, &info).map_err(|_| {
                gst::element_imp_error!(
                    self,
                    gst::CoreError::Failed,
                    ["Failed to map buffer readable"]
                );
                gst::FlowError::Error
            })?;
        // taken out of the state for the frame so the rest of the state stays borrowable
        let mut scratch = std::mem::take(&mut state.scratch);
        let luma = frame::luma_view(&vframe, &mut scratch).map_err(|e| {
            gst::element_imp_error!(self, gst::CoreError::Failed, ["Cannot read frame: {}", e]);
            gst::FlowError::Error
        })?;

        // a caps change left the tracker in the old geometry: re-initialise at the scaled box
        if let Some(t) = &state.tracker {
            let (tw, th) = t.frame_size();
            if (tw, th) != (w as usize, h as usize) && state.internal.is_none() {
                let b = state.last_box.unwrap_or_else(|| t.bbox());
                state.internal = Some(Request {
                    bbox: b.scaled(w as f32 / tw as f32, h as f32 / th as f32),
                    source: TargetSource::Resize,
                    parent_id: state.parent_id,
                });
            }
        }

        let mut request = pending.or(state.internal.take());
        if request.is_none() && state.tracker.is_none() {
            if let Some((bbox, id)) = meta::find_seed_roi(buf, &settings.seed_roi_type) {
                request = Some(Request {
                    bbox,
                    source: TargetSource::Roi,
                    parent_id: id,
                });
            }
        }

        let mut output = None;
        if let Some(req) = request {
            let continues = matches!(req.source, TargetSource::Resize | TargetSource::Flush);
            match Tracker::new(settings.params(), &luma, req.bbox) {
                Ok(t) => {
                    let out = t.initial_output();
                    state.tracker = Some(t);
                    if !continues || state.track_id == 0 {
                        state.track_id = state.next_track_id;
                        state.next_track_id = state.next_track_id.wrapping_add(1).max(1);
                    }
                    state.parent_id = req.parent_id;
                    state.status = SparseTrackerState::Tracking;
                    state.last_box = Some(out.bbox.clamp_to(w as f32, h as f32));
                    let mut e = state.event(TrackerEventKind::Acquired);
                    e.source = Some(req.source);
                    e.confidence = out.confidence as f64;
                    events.push(e);
                    output = Some(out);
                }
                Err(err) => {
                    let mut e = state.event(TrackerEventKind::InitRejected);
                    e.bbox = Some(message_box(&req.bbox));
                    e.source = Some(req.source);
                    rejects.push((e, err.to_string()));
                    if continues {
                        // the old tracker cannot go on in the new geometry
                        state.go_idle();
                    }
                }
            }
        }
        // a buffer flagged CORRUPTED (a decoder's concealed frame) is passed through untracked:
        // no ROI, a NaN CSV row, and nothing of it reaches the tracker's templates
        let corrupted = buf.flags().contains(gst::BufferFlags::CORRUPTED);
        if output.is_none() && !corrupted {
            if let Some(t) = state.tracker.as_mut() {
                output = Some(t.step(&luma));
            }
        }
        drop(vframe);
        state.scratch = scratch;

        let mut report = FrameReport {
            bbox: None,
            mask_cells: Vec::new(),
            confidence: 0.0,
            occlusion: 0.0,
            status: state.status,
            track_id: state.track_id,
            parent_id: state.parent_id,
        };
        if let (Some(out), Some(t)) = (output, state.tracker.as_ref()) {
            let min = t.params().min_box_size;
            let b = out.bbox.clamp_to(w as f32, h as f32);
            let sane = out.track_state == TrackState::Tracking
                && b.is_finite()
                && b.w >= min
                && b.h >= min
                && out.confidence.is_finite();
            let status = if sane {
                SparseTrackerState::Tracking
            } else {
                SparseTrackerState::Lost
            };
            report.confidence = if out.confidence.is_finite() {
                out.confidence
            } else {
                0.0
            };
            if settings.draw && settings.draw_mask {
                report.mask_cells = t.occluded_cells();
            }
            report.occlusion = if out.occlusion.is_finite() {
                out.occlusion
            } else {
                0.0
            };
            gst::log!(
                CAT,
                imp = self,
                "frame {}: {:?} conf {:.3} occ {:.3} {:?} in {:?}",
                state.frame,
                b,
                out.confidence,
                out.occlusion,
                out.track_state,
                out.profile.total
            );
            match (state.status, status) {
                (SparseTrackerState::Tracking, SparseTrackerState::Lost) => {
                    state.status = status;
                    let mut e = state.event(TrackerEventKind::Lost);
                    e.confidence = report.confidence as f64;
                    events.push(e);
                }
                (SparseTrackerState::Lost, SparseTrackerState::Tracking) => {
                    state.status = status;
                    state.last_box = Some(b);
                    let mut e = state.event(TrackerEventKind::Reacquired);
                    e.confidence = report.confidence as f64;
                    events.push(e);
                }
                _ => state.status = status,
            }
            if sane {
                state.last_box = Some(b);
                report.bbox = Some(b);
            }
            report.status = state.status;
        }
        Ok((report, events, rejects))
    }
}

#[glib::object_subclass]
impl ObjectSubclass for SparseTracker {
    const NAME: &'static str = "GstSparseTracker";
    type Type = super::SparseTracker;
    type ParentType = gst_video::VideoFilter;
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

impl ObjectImpl for SparseTracker {
    fn properties() -> &'static [glib::ParamSpec] {
        static PROPERTIES: LazyLock<Vec<glib::ParamSpec>> = LazyLock::new(|| {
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
        });
        PROPERTIES.as_ref()
    }

    fn signals() -> &'static [glib::subclass::Signal] {
        static SIGNALS: LazyLock<Vec<glib::subclass::Signal>> = LazyLock::new(|| {
            vec![
                glib::subclass::Signal::builder("set-target")
                    .param_types([f64::static_type(); 4])
                    .action()
                    .class_handler(|args| {
                        let elem = args[0].get::<super::SparseTracker>().expect("signal arg");
                        let v: Vec<f64> = args[1..5]
                            .iter()
                            .map(|a| a.get::<f64>().expect("signal arg"))
                            .collect();
                        elem.imp().request(Request {
                            bbox: BBox::new(v[0] as f32, v[1] as f32, v[2] as f32, v[3] as f32),
                            source: TargetSource::SetTarget,
                            parent_id: 0,
                        });
                        None
                    })
                    .build(),
                glib::subclass::Signal::builder("reset")
                    .action()
                    .class_handler(|args| {
                        let elem = args[0].get::<super::SparseTracker>().expect("signal arg");
                        let imp = elem.imp();
                        gst::info!(CAT, imp = imp, "reset requested");
                        let mut c = imp.control.lock().unwrap();
                        c.reset = true;
                        c.pending = None;
                        None
                    })
                    .build(),
            ]
        });
        SIGNALS.as_ref()
    }

    fn constructed(&self) {
        self.parent_constructed();
        // a tracker needs every frame: a QoS drop is a bigger jump for the motion model
        self.obj().set_qos(false);
    }

    fn set_property(&self, _id: usize, value: &glib::Value, pspec: &glib::ParamSpec) {
        let name = pspec.name();
        if name == "init-box" {
            let s = value
                .get::<Option<String>>()
                .expect("type checked upstream");
            match parse_box(s.as_deref().unwrap_or("")) {
                Ok(b) => {
                    gst::info!(CAT, imp = self, "init-box -> {:?}", b);
                    self.settings.lock().unwrap().init_box = b;
                    if let Some(bbox) = b {
                        self.request(Request {
                            bbox,
                            source: TargetSource::InitBox,
                            parent_id: 0,
                        });
                    }
                }
                Err(reason) => {
                    let mut e = TrackerEvent::new(TrackerEventKind::InitRejected);
                    e.source = Some(TargetSource::InitBox);
                    self.reject(e, format!("init-box: {reason}"));
                }
            }
            return;
        }
        let mut s = self.settings.lock().unwrap();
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
            _ => unimplemented!(),
        }
        gst::info!(CAT, imp = self, "{} -> {:?}", name, value);
    }

    fn property(&self, _id: usize, pspec: &glib::ParamSpec) -> glib::Value {
        if pspec.name() == "state" {
            return self.public.lock().unwrap().state.to_value();
        }
        if pspec.name() == "track-id" {
            return self.public.lock().unwrap().track_id.to_value();
        }
        let s = self.settings.lock().unwrap();
        let p = s.params();
        match pspec.name() {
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
            "post-messages" => s.post_messages.to_value(),
            "label" => s.label.to_value(),
            "seed-roi-type" => s.seed_roi_type.to_value(),
            _ => unimplemented!(),
        }
    }
}

impl GstObjectImpl for SparseTracker {}

impl ElementImpl for SparseTracker {
    fn metadata() -> Option<&'static gst::subclass::ElementMetadata> {
        static ELEMENT_METADATA: LazyLock<gst::subclass::ElementMetadata> = LazyLock::new(|| {
            gst::subclass::ElementMetadata::new(
                "Sparse-representation tracker",
                "Filter/Analyzer/Video",
                "Follows one target with sparse coding over positive and negative templates, \
                 attaching region-of-interest meta and posting messages",
                "sparsetrack developers",
            )
        });
        Some(&*ELEMENT_METADATA)
    }

    fn pad_templates() -> &'static [gst::PadTemplate] {
        static PAD_TEMPLATES: LazyLock<Vec<gst::PadTemplate>> = LazyLock::new(|| {
            let caps = gst_video::VideoCapsBuilder::new()
                .format_list(frame::FORMATS.iter().copied())
                .build();
            vec![
                gst::PadTemplate::new(
                    "src",
                    gst::PadDirection::Src,
                    gst::PadPresence::Always,
                    &caps,
                )
                .unwrap(),
                gst::PadTemplate::new(
                    "sink",
                    gst::PadDirection::Sink,
                    gst::PadPresence::Always,
                    &caps,
                )
                .unwrap(),
            ]
        });
        PAD_TEMPLATES.as_ref()
    }
}

impl BaseTransformImpl for SparseTracker {
    const MODE: gst_base::subclass::BaseTransformMode =
        gst_base::subclass::BaseTransformMode::AlwaysInPlace;
    const PASSTHROUGH_ON_SAME_CAPS: bool = false;
    const TRANSFORM_IP_ON_PASSTHROUGH: bool = false;

    fn start(&self) -> Result<(), gst::ErrorMessage> {
        let settings = self.settings.lock().unwrap().clone();
        let csv = match &settings.results_location {
            Some(path) => Some(ResultsWriter::create(path).map_err(|e| {
                gst::error_msg!(
                    gst::ResourceError::OpenWrite,
                    ["Could not create results file {}: {}", path, e]
                )
            })?),
            None => None,
        };
        *self.state.lock().unwrap() = Some(State::new(csv));
        {
            // a set-target emitted before start is kept; otherwise init-box applies
            let mut c = self.control.lock().unwrap();
            c.reset = false;
            c.drag = None;
            if c.pending.is_none() {
                c.pending = settings.init_box.map(|bbox| Request {
                    bbox,
                    source: TargetSource::InitBox,
                    parent_id: 0,
                });
            }
        }
        self.publish(Public::default());
        gst::info!(CAT, imp = self, "started");
        Ok(())
    }

    fn stop(&self) -> Result<(), gst::ErrorMessage> {
        if let Some(mut state) = self.state.lock().unwrap().take() {
            if let Some(csv) = state.csv.as_mut() {
                if let Err(e) = csv.flush() {
                    gst::warning!(CAT, imp = self, "results file: {}", e);
                }
            }
        }
        self.publish(Public::default());
        gst::info!(CAT, imp = self, "stopped");
        Ok(())
    }

    fn sink_event(&self, event: gst::Event) -> bool {
        let mut events = Vec::new();
        match event.view() {
            gst::EventView::FlushStop(_) => {
                let init_box = self.settings.lock().unwrap().init_box;
                let mut guard = self.state.lock().unwrap();
                if let Some(state) = guard.as_mut() {
                    // policy: re-initialise from the last reported box (same track id), or from
                    // init-box when there is none; no motion prior crosses the flush
                    state.internal = match (state.last_box, init_box) {
                        (Some(bbox), _) if state.tracker.is_some() => Some(Request {
                            bbox,
                            source: TargetSource::Flush,
                            parent_id: state.parent_id,
                        }),
                        (_, Some(bbox)) => Some(Request {
                            bbox,
                            source: TargetSource::InitBox,
                            parent_id: 0,
                        }),
                        _ => None,
                    };
                    gst::info!(
                        CAT,
                        imp = self,
                        "flush: re-init request {:?}",
                        state.internal
                    );
                }
            }
            gst::EventView::StreamStart(ss) => {
                let id = ss.stream_id().to_string();
                let init_box = self.settings.lock().unwrap().init_box;
                let mut guard = self.state.lock().unwrap();
                if let Some(state) = guard.as_mut() {
                    if state.stream_id.as_deref().is_some_and(|old| old != id) {
                        gst::info!(CAT, imp = self, "new stream {}: reset", id);
                        events.push(state.event(TrackerEventKind::Reset));
                        state.go_idle();
                        state.internal = init_box.map(|bbox| Request {
                            bbox,
                            source: TargetSource::InitBox,
                            parent_id: 0,
                        });
                    }
                    state.stream_id = Some(id);
                }
            }
            gst::EventView::Eos(_) => {
                if let Some(state) = self.state.lock().unwrap().as_mut() {
                    if let Some(csv) = state.csv.as_mut() {
                        if let Err(e) = csv.flush() {
                            gst::warning!(CAT, imp = self, "results file: {}", e);
                        }
                    }
                }
            }
            _ => (),
        }
        let publish = !events.is_empty();
        for e in events {
            self.post_event(e);
        }
        if publish {
            self.publish(Public::default());
        }
        self.parent_sink_event(event)
    }

    fn src_event(&self, event: gst::Event) -> bool {
        if let gst::EventView::Navigation(_) = event.view() {
            if let Ok(nav) = gst_video::NavigationEvent::parse(&event) {
                self.navigation(nav);
            }
        }
        self.parent_src_event(event)
    }

    fn propose_allocation(
        &self,
        decide_query: Option<&gst::query::Allocation>,
        query: &mut gst::query::Allocation,
    ) -> Result<(), gst::LoggableError> {
        self.parent_propose_allocation(decide_query, query)?;
        if query
            .find_allocation_meta::<gst_video::VideoMeta>()
            .is_none()
        {
            query.add_allocation_meta::<gst_video::VideoMeta>(None);
        }
        Ok(())
    }

    fn transform_ip(&self, buf: &mut gst::BufferRef) -> Result<gst::FlowSuccess, gst::FlowError> {
        let settings = self.settings.lock().unwrap().clone();
        let (pending, reset, drag) = {
            let mut c = self.control.lock().unwrap();
            (c.pending.take(), std::mem::take(&mut c.reset), c.drag)
        };
        let pts = buf.pts();
        let segment = self.obj().segment();
        let segment = segment.downcast_ref::<gst::ClockTime>();
        let running_time = segment.and_then(|s| s.to_running_time(pts));
        let stream_time = segment.and_then(|s| s.to_stream_time(pts));

        let mut guard = self.state.lock().unwrap();
        let state = guard.as_mut().ok_or(gst::FlowError::Flushing)?;
        let (report, mut events, rejects) = self.process(state, &settings, buf, pending, reset)?;
        let info = state.info.clone().ok_or(gst::FlowError::NotNegotiated)?;
        let frame_no = state.frame;
        if let Some(csv) = state.csv.as_mut() {
            if let Err(e) = csv.row(
                frame_no,
                pts,
                report.bbox,
                report.confidence,
                report.occlusion,
                report.status,
            ) {
                gst::warning!(CAT, imp = self, "results file: {}", e);
            }
        }
        drop(guard);

        if let Some(b) = report.bbox {
            let rect = meta::roi_rect(&b, info.width(), info.height());
            meta::add_roi(
                buf,
                &RoiOutput {
                    label: &settings.label,
                    rect,
                    track_id: report.track_id,
                    parent_id: report.parent_id,
                    confidence: report.confidence,
                    occlusion: report.occlusion,
                    state: report.status,
                },
            );
        }
        if settings.draw && (report.bbox.is_some() || drag.is_some()) {
            match gst_video::VideoFrameRef::from_buffer_ref_writable(buf, &info) {
                Ok(mut vf) => {
                    if let Some(b) = report.bbox {
                        let (x, y, w, h) = meta::roi_rect(&b, info.width(), info.height());
                        let r = Rect {
                            x0: x as i64,
                            y0: y as i64,
                            x1: (x + w) as i64,
                            y1: (y + h) as i64,
                        };
                        for c in &report.mask_cells {
                            let cell = Rect {
                                x0: c.x.floor() as i64,
                                y0: c.y.floor() as i64,
                                x1: (c.x + c.w).ceil() as i64,
                                y1: (c.y + c.h).ceil() as i64,
                            };
                            overlay::fill_rect(&mut vf, cell, &overlay::OCCLUSION);
                        }
                        overlay::draw_target(
                            &mut vf,
                            r,
                            settings.draw_mask.then_some(report.occlusion),
                        );
                    }
                    if let Some((x0, y0, x1, y1)) = drag {
                        let r = Rect {
                            x0: x0.min(x1).round() as i64,
                            y0: y0.min(y1).round() as i64,
                            x1: x0.max(x1).round() as i64,
                            y1: y0.max(y1).round() as i64,
                        };
                        overlay::outline(&mut vf, r, 1, &overlay::SELECTION);
                    }
                }
                Err(_) => gst::warning!(CAT, imp = self, "cannot map buffer writable to draw"),
            }
        }

        for (e, reason) in rejects {
            self.reject(e, reason);
        }
        for e in events.iter_mut() {
            e.timestamp = pts;
            e.running_time = running_time;
        }
        for e in events {
            self.post_event(e);
        }
        if settings.post_messages {
            let m = TrackerMessage {
                timestamp: pts,
                stream_time,
                running_time,
                duration: buf.duration(),
                frame: frame_no,
                track_id: report.track_id,
                bbox: report.bbox.as_ref().map(message_box),
                confidence: report.confidence as f64,
                occlusion: report.occlusion as f64,
                state: report.status,
            };
            let s: gst::Structure = m.into();
            let _ = self
                .obj()
                .post_message(gst::message::Element::builder(s).src(&*self.obj()).build());
        }
        self.publish(Public {
            state: report.status,
            track_id: report.track_id,
        });
        Ok(gst::FlowSuccess::Ok)
    }
}

impl SparseTracker {
    /// Mouse selection: button-1 press starts a drag, moves extend it, the release requests
    /// the box. Releases that moved less than 2 px are clicks and are ignored.
    fn navigation(&self, nav: gst_video::NavigationEvent) {
        use gst_video::NavigationEvent as N;
        let mut c = self.control.lock().unwrap();
        match nav {
            N::MouseButtonPress {
                button: 1, x, y, ..
            } => c.drag = Some((x, y, x, y)),
            N::MouseMove { x, y, .. } => {
                if let Some(d) = c.drag.as_mut() {
                    d.2 = x;
                    d.3 = y;
                }
            }
            N::MouseButtonRelease {
                button: 1, x, y, ..
            } => {
                if let Some((x0, y0, _, _)) = c.drag.take() {
                    let (w, h) = ((x - x0).abs(), (y - y0).abs());
                    if w >= 2.0 || h >= 2.0 {
                        let bbox =
                            BBox::new(x0.min(x) as f32, y0.min(y) as f32, w as f32, h as f32);
                        drop(c);
                        self.request(Request {
                            bbox,
                            source: TargetSource::Navigation,
                            parent_id: 0,
                        });
                    }
                }
            }
            _ => (),
        }
    }
}

impl VideoFilterImpl for SparseTracker {
    fn set_info(
        &self,
        incaps: &gst::Caps,
        in_info: &gst_video::VideoInfo,
        outcaps: &gst::Caps,
        out_info: &gst_video::VideoInfo,
    ) -> Result<(), gst::LoggableError> {
        gst::debug!(CAT, imp = self, "caps {:?}", incaps);
        let mut event = None;
        {
            let mut guard = self.state.lock().unwrap();
            let state = guard
                .as_mut()
                .ok_or_else(|| gst::loggable_error!(CAT, "set_info before start"))?;
            if let Some(old) = &state.info {
                let (ow, oh) = (old.width(), old.height());
                let (nw, nh) = (in_info.width(), in_info.height());
                if (ow, oh) != (nw, nh) && state.status != SparseTrackerState::Idle {
                    // the tracker is re-initialised at the scaled box on the next frame
                    if let Some(b) = state.last_box {
                        state.last_box = Some(
                            b.scaled(nw as f32 / ow as f32, nh as f32 / oh as f32)
                                .clamp_to(nw as f32, nh as f32),
                        );
                    }
                    if let Some(t) = &state.tracker {
                        let b = state.last_box.unwrap_or_else(|| t.bbox());
                        state.internal = Some(Request {
                            bbox: b,
                            source: TargetSource::Resize,
                            parent_id: state.parent_id,
                        });
                    }
                    state.info = Some(in_info.clone());
                    let mut e = state.event(TrackerEventKind::Resized);
                    e.old_frame_size = Some((ow, oh));
                    event = Some(e);
                }
            }
            state.info = Some(in_info.clone());
        }
        if let Some(e) = event {
            self.post_event(e);
        }
        self.parent_set_info(incaps, in_info, outcaps, out_info)
    }
}
