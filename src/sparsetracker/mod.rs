// SPDX-License-Identifier: MIT OR Apache-2.0
//! The `sparsetracker` element: public wrapper, enums and typed bus messages.

/**
 * SECTION:element-sparsetracker
 * @see_also: cvtracker, facedetect
 *
 * Follows one target, or several, through a video with the sparse-representation tracker
 * of the [`tracking`](crate::tracking) core, in place: pixels are only written when
 * `draw=true`.
 *
 * The target is given by the `init-box` property ("x,y,w,h", frame pixels, top-left origin;
 * with `max-targets` > 1 several boxes separated by `;`, each a track from the first frame;
 * settable while PLAYING, applied on the next frame), the `set-target` action signal
 * (four doubles x, y, w, h), an upstream `GstVideoRegionOfInterestMeta` of type `seed-roi-type`
 * while the element is idle, or a mouse drag (button 1 press, move, release) in a video sink
 * window. `reset` drops the target. Every box goes through the same checks at the next
 * buffer: one that is not four finite numbers, empty, outside the frame or smaller than
 * `min-size` is refused with a warning saying what and why and a
 * `sparsetracker-init-rejected` message; frames then pass through untouched. A box partly
 * outside the frame is tracked clamped, with one warning giving the box before and after.
 * With `strict=true` (batch jobs) a refused box, setting or results file, and a stream that
 * ends with nothing tracked, are element errors; otherwise the last is one warning at EOS.
 *
 * The user-facing knobs are properties (`preset`, `model`, `particles`, `threads`, `seed`,
 * `lost-confidence`, `lost-frames`, output and drawing); every other tracker parameter is a
 * field of the `tracker-params` structure ("params, update-angle=30.0, velocity-gain=0.5"), named
 * for what it does; the paper's symbols (`lambda`, `tau`, `r1`, ...) are accepted as aliases.
 * Settings are checked as a whole when set (a refusal is a warning, the old value stays). A
 * rule that two writes break together before the element starts (`particles=10` and
 * `estimate-top=50`) is settled in `start()`, the same for either order: the property wins
 * and the field is dropped, with a warning giving both values.
 *
 * With `max-targets` > 1 the element tracks many targets, each with its own tracker: every
 * upstream ROI of type `seed-roi-type` is a detection that starts (after `probation-frames`),
 * corrects or reacquires a track (its rows reach the MOT file from the detection's frame once
 * it is confirmed); `add-target` (x, y, w, h → guint64 id, 0 when refused; before the element
 * starts, kept and added first) and `remove-target` (id → gboolean) manage targets; `set-target`, `init-box` and the mouse add one.
 * Tracks are lost, kept `lost-timeout` ns, then terminated (`sparsetracker-terminated`); ids
 * count from 1 and are never reused until `reset` or a new stream. One ROI per tracked target,
 * a `targets` list in the per-frame message, the MOT Challenge layout in the CSV.
 *
 * ## Example launch lines
 * |[
 * gst-launch-1.0 multifilesrc location=img/%05d.jpg index=1 caps=image/jpeg,framerate=30/1 ! jpegdec ! sparsetracker init-box=539,253,355,255 results-location=track.csv ! fakesink
 * gst-launch-1.0 filesrc location=in.mp4 ! decodebin ! sparsetracker init-box=100,80,40,30 draw=true draw-label=true ! videoconvert ! x264enc ! mp4mux ! filesink location=out.mp4
 * gst-launch-1.0 v4l2src ! videoconvert ! sparsetracker draw=true ! videoconvert ! autovideosink
 * ]|
 *
 * ## Output on every tracked buffer
 * A `GstVideoRegionOfInterestMeta` with roi_type = `label`, id = track id, parent_id = id of
 * the ROI that seeded the track (0 otherwise), the box clamped to the frame and never smaller
 * than `min-size`, and one params structure:
 * |[
 * sparsetracker, confidence=(double), occlusion=(double), state=(string)tracking, track-id=(guint64)
 * ]|
 * No ROI is added while idle or lost. Note that videoscale/videoconvertscale rescale the box and
 * keep id/parent_id but drop the params.
 *
 * ## Bus messages (element messages)
 * Per frame, when `post-messages=true` (off by default), from the first buffer:
 * |[
 * sparsetracker, timestamp=(guint64), stream-time=(guint64), running-time=(guint64),
 *   duration=(guint64), frame=(guint64), track-id=(guint64), frame-width=(uint),
 *   frame-height=(uint), x=(double), y=(double), width=(double), height=(double),
 *   confidence=(double), occlusion=(double), loss-threshold=(double), state=(string),
 *   skipped=(string), targets=(GstValueList){ target, id=(guint64), state=(string), x, y,
 *   width, height, confidence, occlusion=(double), parent-id=(int) }
 * ]|
 * Times are GST_CLOCK_TIME_NONE when unknown; the box fields are NaN unless a target is
 * tracking (on a skipped buffer, the box it was last tracked at); a tracked frame whose
 * confidence is under `loss-threshold` counts towards loss; `skipped` is `none`, `corrupted` (a CORRUPTED buffer), `gap` (a GAP buffer: a
 * frame `videorate` repeated, which carries the last tracked buffer's boxes), `repeat` (the
 * same picture again without the GAP flag, see below) or `late` (see below); `frame` counts
 * buffers from 1 since the element started.
 *
 * Always, on each change of state, with the timestamps of the buffer they are posted for:
 * |[
 * sparsetracker-acquired      (new target; field source = init-box|set-target|roi|navigation|resize|flush|recovery)
 * sparsetracker-lost          (tracking -> lost)
 * sparsetracker-reacquired    (lost -> tracking)
 * sparsetracker-init-rejected (field reason; the box fields hold the refused box)
 * sparsetracker-resized       (caps changed size; old-frame-width/old-frame-height; box rescaled)
 * sparsetracker-reset         (reset signal or a new stream)
 * sparsetracker-terminated    (max-targets > 1: a track ended; field reason = timeout|removed|duplicate of N)
 * sparsetracker-error         (the tracker failed inside; field reason; the track is dropped and
 *                              re-initialised from the last good box, source=recovery)
 * ]|
 * each with timestamp, stream-time, running-time, frame, track-id (guint64), state (the
 * target's state after the event), x, y, width, height, confidence, frame-width,
 * frame-height and parent-id. A `lost` or `terminated` event's box is NaN, as that frame's
 * message; the last tracked box is in last-x, last-y, last-width and last-height.
 *
 * ## State machine
 * idle -> tracking on a new target; tracking -> lost when the confidence stays under the loss
 * threshold for `lost-frames` frames, or the box leaves the frame or gets smaller than
 * `min-size`; lost -> tracking (reacquired) when the confidence recovers. With `draw=true` a
 * lost target's last box is drawn dashed.
 *
 * ## Stream events
 * A size change rescales the box and re-initialises the tracker there on the next frame (same
 * track id). FLUSH_STOP (flushing seek) re-initialises from the last reported box (same track
 * id; from `init-box` when there was none). A STREAM_START with a new stream id resets the
 * element to idle, then `init-box` applies again. EOS before any target is fine. GAP events
 * and DISCONT buffers are passed on; the tracker simply searches the next frame it gets. A
 * buffer flagged GAP (a picture `videorate` repeats) is not tracked: it carries the last
 * tracked buffer's boxes (`skipped=gap`), and the next picture's gap in time counts it. So
 * is, with `skip-repeats` (the default), a buffer that repeats the last tracked picture
 * sample for sample without the flag (`skipped=repeat`): a stalled source, or a file with
 * duplicated frames.
 * An interlaced frame (interleaved caps, or mixed caps with the buffer flagged INTERLACED) is
 * tracked on its top field with the lines doubled, with one warning when the caps turn
 * interlaced: `deinterlace` before the element gives the full picture.
 *
 * The `qos` property defaults to FALSE: a tracker needs every frame, and a dropped frame is a
 * larger jump for the motion model. On a live source, a buffer more than `max-lateness` late
 * is passed on untracked instead (`skipped=late`), so a tracker that cannot keep up tracks
 * the frames it can on time rather than falling further behind.
 *
 * Since: plugins-rs-0.1.0
 */
use gst::glib;
use gst::prelude::*;

use crate::tracking::{BBox, Model, Preset};

pub mod analytics;
pub(crate) mod engine;
pub(crate) mod frame;
pub use frame::{is_direct, LastPicture, FORMATS};
mod imp;
mod input;
mod meta;
pub use meta::roi_rect;
mod overlay;
mod requests;
mod settings;

/// Name of the per-frame message structure and of the ROI params structure.
pub const MESSAGE_NAME: &str = "sparsetracker";

glib::wrapper! {
    pub struct SparseTracker(ObjectSubclass<imp::SparseTracker>)
        @extends gst_video::VideoFilter, gst_base::BaseTransform, gst::Element, gst::Object;
}

/// Parameter presets (the `preset` property).
#[derive(Debug, Eq, PartialEq, Ord, PartialOrd, Hash, Clone, Copy, glib::Enum)]
#[repr(u32)]
#[enum_type(name = "GstSparseTrackerPreset")]
#[allow(missing_docs)] // each value's `enum_value` name documents it (gst-inspect shows it)
#[non_exhaustive]
pub enum SparseTrackerPreset {
    #[enum_value(name = "Paper: Table III of Wan et al.", nick = "paper")]
    Paper = 0,
    #[enum_value(
        name = "UAV: the paper's model with motion prediction, loss handling and scale damping",
        nick = "uav"
    )]
    Uav = 1,
}

impl From<SparseTrackerPreset> for Preset {
    fn from(p: SparseTrackerPreset) -> Self {
        Preset::from_name(&p.nick()).expect("preset nicks are the core's names")
    }
}

impl From<Preset> for SparseTrackerPreset {
    fn from(p: Preset) -> Self {
        SparseTrackerPreset::from_nick(p.name()).expect("preset nicks are the core's names")
    }
}

/// The paper's ablation models (the `model` property).
#[derive(Debug, Eq, PartialEq, Ord, PartialOrd, Hash, Clone, Copy, glib::Enum)]
#[repr(u32)]
#[enum_type(name = "GstSparseTrackerModel")]
#[allow(missing_docs)] // each value's `enum_value` name documents it (gst-inspect shows it)
pub enum SparseTrackerModel {
    #[enum_value(
        name = "sparse coding + temporal term + occlusion mask (the paper's Model A)",
        nick = "full"
    )]
    Full = 0,
    #[enum_value(
        name = "sparse coding alone, no temporal term, no occlusion mask (the paper's Model B)",
        nick = "l1"
    )]
    L1 = 1,
    #[enum_value(
        name = "sparse coding + temporal term, no occlusion mask (the paper's Model C)",
        nick = "temporal"
    )]
    Temporal = 2,
    #[enum_value(
        name = "sparse coding + occlusion mask, no temporal term (the paper's Model D)",
        nick = "occlusion"
    )]
    Occlusion = 3,
}

impl From<SparseTrackerModel> for Model {
    fn from(m: SparseTrackerModel) -> Self {
        Model::from_name(&m.nick()).expect("model nicks are the core's names")
    }
}

impl From<Model> for SparseTrackerModel {
    fn from(m: Model) -> Self {
        SparseTrackerModel::from_nick(m.name()).expect("model nicks are the core's names")
    }
}

/// What the element is doing (the read-only `state` property and the `state` message field).
#[derive(Debug, Eq, PartialEq, Ord, PartialOrd, Hash, Clone, Copy, Default, glib::Enum)]
#[repr(u32)]
#[enum_type(name = "GstSparseTrackerState")]
#[allow(missing_docs)] // each value's `enum_value` name documents it (gst-inspect shows it)
pub enum SparseTrackerState {
    #[default]
    #[enum_value(name = "Idle: no target", nick = "idle")]
    Idle = 0,
    #[enum_value(name = "Tracking: the target is reported", nick = "tracking")]
    Tracking = 1,
    #[enum_value(name = "Lost: searching, nothing reported", nick = "lost")]
    Lost = 2,
}

/// Nicks read from the registered GEnum, so each enum's names are written once (in its
/// `enum_value` attributes).
pub trait EnumNick: Sized + Copy + StaticType + ToValue {
    /// The value's nick, e.g. `tracking`.
    fn nick(self) -> String {
        let v = self.to_value();
        glib::EnumValue::from_value(&v)
            .map(|(_, ev)| ev.nick().to_string())
            .expect("a registered enum value")
    }

    /// The value of a nick, `None` if no value has it.
    fn from_nick(nick: &str) -> Option<Self>
    where
        Self: for<'a> glib::value::FromValue<'a>,
    {
        let class = glib::EnumClass::with_type(Self::static_type())?;
        let v = class.value_by_nick(nick)?.to_value(&class);
        v.get::<Self>().ok()
    }
}

impl EnumNick for SparseTrackerState {}
impl EnumNick for SparseTrackerModel {}
impl EnumNick for SparseTrackerPreset {}
impl EnumNick for TargetSource {}
impl EnumNick for TrackerEventKind {}
impl EnumNick for SkipReason {}

/// Registers the element and its enum types with `plugin`.
pub fn register(plugin: &gst::Plugin) -> Result<(), glib::BoolError> {
    SparseTrackerPreset::static_type().mark_as_plugin_api(gst::PluginAPIFlags::empty());
    SparseTrackerModel::static_type().mark_as_plugin_api(gst::PluginAPIFlags::empty());
    SparseTrackerState::static_type().mark_as_plugin_api(gst::PluginAPIFlags::empty());
    TargetSource::static_type().mark_as_plugin_api(gst::PluginAPIFlags::empty());
    TrackerEventKind::static_type().mark_as_plugin_api(gst::PluginAPIFlags::empty());
    SkipReason::static_type().mark_as_plugin_api(gst::PluginAPIFlags::empty());
    gst::Element::register(
        Some(plugin),
        "sparsetracker",
        gst::Rank::NONE,
        SparseTracker::static_type(),
    )
}

// The message fields are doubles (what applications read with gst_structure_get_double); the
// tracker's f32 boxes convert exactly.
fn box_fields(b: Option<BBox>) -> [f64; 4] {
    match b {
        Some(b) => [b.x, b.y, b.w, b.h].map(f64::from),
        None => [f64::NAN; 4],
    }
}

/// The four fields of a box (NaN: none) ...
const BOX_FIELDS: [&str; 4] = ["x", "y", "width", "height"];
/// ... and of a lost or terminated target's last box (absent: none).
const LAST_BOX_FIELDS: [&str; 4] = ["last-x", "last-y", "last-width", "last-height"];

/// Reads the fields of a typed message's structure, for the `TryFrom` impls below. Every
/// error is a [`glib::BoolError`] in one style, "STRUCTURE: field NAME: what is wrong".
struct Fields<'a>(&'a gst::StructureRef);

impl<'a> Fields<'a> {
    fn error(&self, field: &str, what: impl std::fmt::Display) -> glib::BoolError {
        glib::bool_error!("{}: field {field}: {what}", self.0.name())
    }

    fn get_error<E: std::error::Error>(
        &self,
        field: &str,
        e: gst::structure::GetError<E>,
    ) -> glib::BoolError {
        match e {
            gst::structure::GetError::FieldNotFound { .. } => self.error(field, "missing"),
            gst::structure::GetError::ValueGetError { error, .. } => self.error(field, error),
        }
    }

    /// A field that must be there, of type `T`.
    fn get<T: glib::value::FromValue<'a>>(&self, field: &str) -> Result<T, glib::BoolError> {
        self.0.get(field).map_err(|e| self.get_error(field, e))
    }

    /// A field that may be missing; when there, of type `T`.
    fn opt<T: glib::value::FromValue<'a>>(
        &self,
        field: &str,
    ) -> Result<Option<T>, glib::BoolError> {
        self.0
            .get_optional(field)
            .map_err(|e| self.get_error(field, e))
    }

    /// A clock time (a `guint64`); GST_CLOCK_TIME_NONE is `None`.
    fn time(&self, field: &str) -> Result<Option<gst::ClockTime>, glib::BoolError> {
        self.get(field)
    }

    /// `nick`, read from `field`, as a value of the enum `E`.
    fn enum_value<E: EnumNick + for<'v> glib::value::FromValue<'v>>(
        &self,
        field: &str,
        nick: &str,
    ) -> Result<E, glib::BoolError> {
        E::from_nick(nick).ok_or_else(|| self.error(field, format_args!("unknown value {nick}")))
    }

    /// A field holding an enum's nick.
    fn nick<E: EnumNick + for<'v> glib::value::FromValue<'v>>(
        &self,
        field: &str,
    ) -> Result<E, glib::BoolError> {
        let nick = self.get::<&str>(field)?;
        self.enum_value(field, nick)
    }

    /// The box in the four double fields `names` (x, y, width, height); `None` when one of
    /// them is not finite (NaN: no box).
    fn bbox(&self, names: [&str; 4]) -> Result<Option<BBox>, glib::BoolError> {
        let [x, y, w, h] = [
            self.get::<f64>(names[0])?,
            self.get::<f64>(names[1])?,
            self.get::<f64>(names[2])?,
            self.get::<f64>(names[3])?,
        ];
        Ok([x, y, w, h]
            .iter()
            .all(|v| v.is_finite())
            .then_some(BBox::new(x as f32, y as f32, w as f32, h as f32)))
    }
}

/// The per-frame element message `sparsetracker` (posted when `post-messages=true`).
#[derive(Debug, Clone, PartialEq)]
pub struct TrackerMessage {
    /// The buffer's PTS.
    pub timestamp: Option<gst::ClockTime>,
    /// The PTS in stream time.
    pub stream_time: Option<gst::ClockTime>,
    /// The PTS in running time.
    pub running_time: Option<gst::ClockTime>,
    /// The buffer's duration.
    pub duration: Option<gst::ClockTime>,
    /// Buffer number since the element started, from 1.
    pub frame: u64,
    /// 0 while idle.
    pub track_id: u64,
    /// Frame width, pixels.
    pub frame_width: u32,
    /// Frame height, pixels.
    pub frame_height: u32,
    /// `None` (NaN fields) while not tracking.
    pub bbox: Option<BBox>,
    /// The tracker's confidence in [0, 1].
    pub confidence: f64,
    /// Occluded fraction of the template.
    pub occlusion: f64,
    /// A tracked frame whose confidence is under this counts towards loss (`lost-frames` in
    /// a row turn the track lost); it adapts to the target, NaN without a tracker.
    pub loss_threshold: f64,
    /// The track's state; on a skipped buffer the state the track stays in.
    pub state: SparseTrackerState,
    /// Why this buffer was passed on untracked, `None` when it was tracked (or idle).
    pub skipped: Option<SkipReason>,
    /// Every reported target (tracking or lost), by id: with max-targets=1 the one target
    /// while not idle.
    pub targets: Vec<TargetEntry>,
}

/// Name of the structures in a frame message's `targets` list.
pub const TARGET_ENTRY_NAME: &str = "target";

/// One target of a frame message's `targets` list.
#[derive(Debug, Clone, PartialEq)]
pub struct TargetEntry {
    /// The track id.
    pub id: u64,
    /// Tracking or lost.
    pub state: SparseTrackerState,
    /// `None` (NaN fields) while lost.
    pub bbox: Option<BBox>,
    /// The tracker's confidence in [0, 1].
    pub confidence: f64,
    /// Occluded fraction of the template.
    pub occlusion: f64,
    /// The id of the upstream ROI that last matched it (0 = none).
    pub parent_id: i32,
}

impl From<&TargetEntry> for gst::Structure {
    fn from(t: &TargetEntry) -> gst::Structure {
        let [x, y, w, h] = box_fields(t.bbox);
        gst::Structure::builder(TARGET_ENTRY_NAME)
            .field("id", t.id)
            .field("state", t.state.nick())
            .field("x", x)
            .field("y", y)
            .field("width", w)
            .field("height", h)
            .field("confidence", t.confidence)
            .field("occlusion", t.occlusion)
            .field("parent-id", t.parent_id)
            .build()
    }
}

impl TryFrom<&gst::StructureRef> for TargetEntry {
    type Error = glib::BoolError;

    fn try_from(s: &gst::StructureRef) -> Result<Self, Self::Error> {
        let f = Fields(s);
        Ok(TargetEntry {
            id: f.get("id")?,
            state: f.nick("state")?,
            bbox: f.bbox(BOX_FIELDS)?,
            confidence: f.get("confidence")?,
            occlusion: f.get("occlusion")?,
            parent_id: f.get("parent-id")?,
        })
    }
}

impl From<TrackerMessage> for gst::Structure {
    fn from(m: TrackerMessage) -> gst::Structure {
        let [x, y, w, h] = box_fields(m.bbox);
        gst::Structure::builder(MESSAGE_NAME)
            .field("timestamp", m.timestamp)
            .field("stream-time", m.stream_time)
            .field("running-time", m.running_time)
            .field("duration", m.duration)
            .field("frame", m.frame)
            .field("track-id", m.track_id)
            .field("frame-width", m.frame_width)
            .field("frame-height", m.frame_height)
            .field("x", x)
            .field("y", y)
            .field("width", w)
            .field("height", h)
            .field("confidence", m.confidence)
            .field("occlusion", m.occlusion)
            .field("loss-threshold", m.loss_threshold)
            .field("state", m.state.nick())
            .field(
                "skipped",
                m.skipped.map_or("none".to_string(), |r| r.nick()),
            )
            .field(
                "targets",
                gst::List::new(m.targets.iter().map(gst::Structure::from)),
            )
            .build()
    }
}

impl TryFrom<&gst::StructureRef> for TrackerMessage {
    type Error = glib::BoolError;

    fn try_from(s: &gst::StructureRef) -> Result<Self, Self::Error> {
        if s.name() != MESSAGE_NAME {
            return Err(glib::bool_error!(
                "not a {MESSAGE_NAME} message: {}",
                s.name()
            ));
        }
        let f = Fields(s);
        Ok(TrackerMessage {
            timestamp: f.time("timestamp")?,
            stream_time: f.time("stream-time")?,
            running_time: f.time("running-time")?,
            duration: f.time("duration")?,
            frame: f.get("frame")?,
            track_id: f.get("track-id")?,
            frame_width: f.get("frame-width")?,
            frame_height: f.get("frame-height")?,
            bbox: f.bbox(BOX_FIELDS)?,
            confidence: f.get("confidence")?,
            occlusion: f.get("occlusion")?,
            loss_threshold: f.get("loss-threshold")?,
            state: f.nick("state")?,
            skipped: match f.opt::<&str>("skipped")? {
                None | Some("none") => None,
                Some(r) => Some(f.enum_value("skipped", r)?),
            },
            targets: match f.opt::<gst::List>("targets")? {
                None => Vec::new(),
                Some(list) => list
                    .iter()
                    .map(|v| {
                        v.get::<&gst::StructureRef>()
                            .map_err(|e| f.error("targets", e))
                            .and_then(TargetEntry::try_from)
                    })
                    .collect::<Result<_, _>>()?,
            },
        })
    }
}

impl TryFrom<gst::Structure> for TrackerMessage {
    type Error = glib::BoolError;

    fn try_from(s: gst::Structure) -> Result<Self, Self::Error> {
        TrackerMessage::try_from(s.as_ref())
    }
}

/// Which state change a [`TrackerEvent`] reports; the message structure is named
/// `sparsetracker-<nick>`.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash, glib::Enum)]
#[repr(u32)]
#[enum_type(name = "GstSparseTrackerEventKind")]
#[allow(missing_docs)] // each value's `enum_value` name documents it (gst-inspect shows it)
pub enum TrackerEventKind {
    #[enum_value(name = "A target was accepted", nick = "acquired")]
    Acquired,
    #[enum_value(name = "Tracking -> lost", nick = "lost")]
    Lost,
    #[enum_value(name = "Lost -> tracking", nick = "reacquired")]
    Reacquired,
    /// Still tracking, but re-detection moved the box to a verified peak elsewhere (the
    /// `redetect-unsure` search): the box jumped.
    #[enum_value(
        name = "Still tracking; re-detection moved the box elsewhere",
        nick = "relocated"
    )]
    Relocated,
    #[enum_value(name = "A box was refused", nick = "init-rejected")]
    InitRejected,
    #[enum_value(name = "The frame size changed", nick = "resized")]
    Resized,
    #[enum_value(name = "Reset signal or a new stream", nick = "reset")]
    Reset,
    /// The tracker failed inside (a panic caught by the element); the track was dropped.
    #[enum_value(
        name = "The tracker failed inside; the track was dropped",
        nick = "error"
    )]
    Error,
    /// A track ended (max-targets > 1): lost longer than lost-timeout, removed, or a
    /// duplicate of an older track.
    #[enum_value(
        name = "A track ended (timeout, removal or duplicate)",
        nick = "terminated"
    )]
    Terminated,
}

impl TrackerEventKind {
    /// Every kind.
    pub const ALL: [TrackerEventKind; 9] = [
        TrackerEventKind::Acquired,
        TrackerEventKind::Lost,
        TrackerEventKind::Reacquired,
        TrackerEventKind::Relocated,
        TrackerEventKind::InitRejected,
        TrackerEventKind::Resized,
        TrackerEventKind::Reset,
        TrackerEventKind::Error,
        TrackerEventKind::Terminated,
    ];

    /// The full structure name, e.g. `sparsetracker-lost`.
    pub fn structure_name(self) -> &'static str {
        // built once from the nicks, in ALL order
        static NAMES: std::sync::LazyLock<Vec<String>> = std::sync::LazyLock::new(|| {
            TrackerEventKind::ALL
                .iter()
                .map(|k| format!("{MESSAGE_NAME}-{}", k.nick()))
                .collect()
        });
        let i = Self::ALL.iter().position(|k| *k == self).expect("in ALL");
        &NAMES[i]
    }

    /// The kind of a `sparsetracker-<nick>` structure name.
    pub fn from_structure_name(name: &str) -> Option<Self> {
        name.strip_prefix(MESSAGE_NAME)
            .and_then(|n| n.strip_prefix('-'))
            .and_then(Self::from_nick)
    }
}

/// Where a target came from (the `source` field of `sparsetracker-acquired` and
/// `sparsetracker-init-rejected`).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash, glib::Enum)]
#[repr(u32)]
#[enum_type(name = "GstSparseTrackerTargetSource")]
#[allow(missing_docs)] // each value's `enum_value` name documents it (gst-inspect shows it)
pub enum TargetSource {
    #[enum_value(name = "The init-box property", nick = "init-box")]
    InitBox,
    #[enum_value(name = "The set-target action signal", nick = "set-target")]
    SetTarget,
    #[enum_value(name = "An upstream region-of-interest meta", nick = "roi")]
    Roi,
    #[enum_value(name = "A mouse drag (navigation events)", nick = "navigation")]
    Navigation,
    #[enum_value(name = "Re-initialisation after a frame size change", nick = "resize")]
    Resize,
    #[enum_value(name = "Re-initialisation after a flushing seek", nick = "flush")]
    Flush,
    #[enum_value(
        name = "Re-initialisation from the last good box after the tracker failed",
        nick = "recovery"
    )]
    Recovery,
    #[enum_value(name = "The add-target action signal", nick = "add-target")]
    AddTarget,
    #[enum_value(
        name = "An upstream object-detection analytics meta (GStreamer 1.24+ builds)",
        nick = "object-detection"
    )]
    ObjectDetection,
}

/// Why a buffer was passed on untracked (the `skipped` field of the per-frame message and
/// the CSV column).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash, glib::Enum)]
#[repr(u32)]
#[enum_type(name = "GstSparseTrackerSkipReason")]
#[allow(missing_docs)] // each value's `enum_value` name documents it (gst-inspect shows it)
pub enum SkipReason {
    #[enum_value(
        name = "The buffer is flagged CORRUPTED (a decoder's concealed frame)",
        nick = "corrupted"
    )]
    Corrupted,
    #[enum_value(
        name = "The buffer is flagged GAP (a frame videorate repeated, or filler): the boxes of the last tracked buffer are repeated",
        nick = "gap"
    )]
    Gap,
    #[enum_value(
        name = "The buffer repeats the last tracked picture sample for sample without the GAP flag (a stalled source, duplicated frames; skip-repeats): the boxes of the last tracked buffer are repeated",
        nick = "repeat"
    )]
    Repeat,
    #[enum_value(
        name = "The buffer arrived later than max-lateness on a live source",
        nick = "late"
    )]
    Late,
    #[enum_value(
        name = "The tracker failed on this buffer (a defect, reported by sparsetracker-error)",
        nick = "tracker-failed"
    )]
    TrackerFailed,
}

impl SkipReason {
    /// The buffer carries the last tracked buffer's boxes (ROI metas, drawing, results rows):
    /// a repeated picture is where the target was.
    pub fn repeats_last(self) -> bool {
        matches!(self, SkipReason::Gap | SkipReason::Repeat)
    }
}

/// A state-change message (always posted, whatever `post-messages` says).
#[derive(Debug, Clone, PartialEq)]
pub struct TrackerEvent {
    /// What changed.
    pub kind: TrackerEventKind,
    /// The PTS of the buffer it happened on.
    pub timestamp: Option<gst::ClockTime>,
    /// The same in running time.
    pub running_time: Option<gst::ClockTime>,
    /// The same in stream time.
    pub stream_time: Option<gst::ClockTime>,
    /// Buffer number since the element started, from 1.
    pub frame: u64,
    /// The track's id (0: none, e.g. a refused box).
    pub track_id: u64,
    /// The target's state after the event.
    pub state: SparseTrackerState,
    /// The new box; NaN for `lost` (as that frame's message; the last tracked box is
    /// `last_bbox`) and `terminated`; for init-rejected the refused box (as given, unclamped).
    pub bbox: Option<BBox>,
    /// lost and terminated: where the target was last tracked.
    pub last_bbox: Option<BBox>,
    /// The tracker's confidence, NaN where there is none.
    pub confidence: f64,
    /// Frame width, pixels.
    pub frame_width: u32,
    /// Frame height, pixels.
    pub frame_height: u32,
    /// The seeding ROI's id, 0 otherwise.
    pub parent_id: i32,
    /// acquired / init-rejected: where the box came from.
    pub source: Option<TargetSource>,
    /// init-rejected: why.
    pub reason: Option<String>,
    /// resized: the previous frame size.
    pub old_frame_size: Option<(u32, u32)>,
}

impl TrackerEvent {
    /// An event of `kind` with nothing else set.
    pub fn new(kind: TrackerEventKind) -> Self {
        TrackerEvent {
            kind,
            timestamp: None,
            running_time: None,
            stream_time: None,
            frame: 0,
            track_id: 0,
            state: SparseTrackerState::Idle,
            bbox: None,
            last_bbox: None,
            confidence: f64::NAN,
            frame_width: 0,
            frame_height: 0,
            parent_id: 0,
            source: None,
            reason: None,
            old_frame_size: None,
        }
    }
}

impl From<TrackerEvent> for gst::Structure {
    fn from(e: TrackerEvent) -> gst::Structure {
        let [x, y, w, h] = box_fields(e.bbox);
        let mut b = gst::Structure::builder(e.kind.structure_name())
            .field("timestamp", e.timestamp)
            .field("stream-time", e.stream_time)
            .field("running-time", e.running_time)
            .field("frame", e.frame)
            .field("track-id", e.track_id)
            .field("state", e.state.nick())
            .field("x", x)
            .field("y", y)
            .field("width", w)
            .field("height", h)
            .field("confidence", e.confidence)
            .field("frame-width", e.frame_width)
            .field("frame-height", e.frame_height)
            .field("parent-id", e.parent_id);
        if let Some(l) = e.last_bbox {
            let [x, y, w, h] = box_fields(Some(l));
            b = b
                .field("last-x", x)
                .field("last-y", y)
                .field("last-width", w)
                .field("last-height", h);
        }
        if let Some(src) = e.source {
            b = b.field("source", src.nick());
        }
        if let Some(r) = e.reason {
            b = b.field("reason", r);
        }
        if let Some((w, h)) = e.old_frame_size {
            b = b.field("old-frame-width", w).field("old-frame-height", h);
        }
        b.build()
    }
}

impl TryFrom<&gst::StructureRef> for TrackerEvent {
    type Error = glib::BoolError;

    fn try_from(s: &gst::StructureRef) -> Result<Self, Self::Error> {
        let kind = TrackerEventKind::from_structure_name(s.name())
            .ok_or_else(|| glib::bool_error!("not a sparsetracker event: {}", s.name()))?;
        let f = Fields(s);
        Ok(TrackerEvent {
            kind,
            timestamp: f.time("timestamp")?,
            running_time: f.time("running-time")?,
            stream_time: f.time("stream-time")?,
            frame: f.get("frame")?,
            track_id: f.get("track-id")?,
            state: f.nick("state")?,
            bbox: f.bbox(BOX_FIELDS)?,
            // the last box is there whole or not at all
            last_bbox: match f.opt::<f64>(LAST_BOX_FIELDS[0])? {
                Some(_) => f.bbox(LAST_BOX_FIELDS)?,
                None => None,
            },
            confidence: f.get("confidence")?,
            frame_width: f.get("frame-width")?,
            frame_height: f.get("frame-height")?,
            parent_id: f.get("parent-id")?,
            source: match f.opt::<&str>("source")? {
                Some(v) => Some(f.enum_value("source", v)?),
                None => None,
            },
            reason: f.opt("reason")?,
            // the same: a width without its height is an error
            old_frame_size: match f.opt::<u32>("old-frame-width")? {
                Some(w) => Some((w, f.get("old-frame-height")?)),
                None => None,
            },
        })
    }
}

impl TryFrom<gst::Structure> for TrackerEvent {
    type Error = glib::BoolError;

    fn try_from(s: gst::Structure) -> Result<Self, Self::Error> {
        TrackerEvent::try_from(s.as_ref())
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn init() {
        let _ = gst::init();
    }

    #[test]
    fn frame_message_round_trip() {
        init();
        let m = TrackerMessage {
            timestamp: Some(gst::ClockTime::from_mseconds(40)),
            stream_time: Some(gst::ClockTime::from_mseconds(40)),
            running_time: None,
            duration: Some(gst::ClockTime::from_mseconds(33)),
            frame: 2,
            frame_width: 64,
            frame_height: 48,
            track_id: 1,
            bbox: Some(BBox::new(1.5, 2.0, 30.0, 20.0)),
            confidence: 0.8,
            occlusion: 0.1,
            loss_threshold: 0.3,
            state: SparseTrackerState::Tracking,
            skipped: None,
            targets: vec![TargetEntry {
                id: 1,
                state: SparseTrackerState::Tracking,
                bbox: Some(BBox::new(1.5, 2.0, 30.0, 20.0)),
                confidence: 0.8,
                occlusion: 0.1,
                parent_id: 0,
            }],
        };
        let s: gst::Structure = m.clone().into();
        assert_eq!(s.name(), "sparsetracker");
        assert_eq!(s.get::<&str>("state").unwrap(), "tracking");
        // NONE times are u64::MAX, as GST_CLOCK_TIME_NONE
        assert_eq!(s.get::<u64>("running-time").unwrap(), u64::MAX);
        assert_eq!(TrackerMessage::try_from(s).unwrap(), m);
    }

    #[test]
    fn frame_message_without_box_uses_nan() {
        init();
        let m = TrackerMessage {
            timestamp: None,
            stream_time: None,
            running_time: None,
            duration: None,
            frame: 1,
            frame_width: 64,
            frame_height: 48,
            track_id: 0,
            bbox: None,
            confidence: 0.0,
            occlusion: 0.0,
            loss_threshold: 0.25,
            state: SparseTrackerState::Idle,
            skipped: Some(SkipReason::Corrupted),
            targets: Vec::new(),
        };
        let s: gst::Structure = m.clone().into();
        assert!(s.get::<f64>("x").unwrap().is_nan());
        assert_eq!(TrackerMessage::try_from(s).unwrap(), m);
    }

    #[test]
    fn event_round_trip_and_names() {
        init();
        for kind in TrackerEventKind::ALL {
            let mut e = TrackerEvent::new(kind);
            e.frame = 7;
            e.track_id = 3;
            e.frame_width = 64;
            e.frame_height = 48;
            e.confidence = 0.5;
            e.bbox = Some(BBox::new(1.0, 2.0, 3.0, 4.0));
            e.state = SparseTrackerState::Lost;
            e.stream_time = Some(gst::ClockTime::from_mseconds(5));
            if kind == TrackerEventKind::Lost {
                e.bbox = None;
                e.last_bbox = Some(BBox::new(1.0, 2.0, 3.0, 4.0));
            }
            if kind == TrackerEventKind::InitRejected {
                e.source = Some(TargetSource::SetTarget);
                e.reason = Some("box outside".into());
            }
            if kind == TrackerEventKind::Resized {
                e.old_frame_size = Some((128, 96));
            }
            let s: gst::Structure = e.clone().into();
            assert!(s.name().starts_with("sparsetracker-"));
            assert_eq!(TrackerEvent::try_from(s).unwrap(), e);
        }
    }

    #[test]
    fn wrong_structures_are_refused() {
        init();
        let s = gst::Structure::builder("other").build();
        assert!(TrackerMessage::try_from(s.clone()).is_err());
        assert!(TrackerEvent::try_from(s).is_err());
        let s = gst::Structure::builder("sparsetracker")
            .field("x", 1.0)
            .build();
        assert!(TrackerMessage::try_from(s).is_err());
    }

    #[test]
    fn refusals_name_the_structure_and_the_field() {
        init();
        let mut e: gst::Structure = TrackerEvent::new(TrackerEventKind::Resized).into();
        e.remove_field("frame");
        let err = TrackerEvent::try_from(e.clone()).unwrap_err().to_string();
        assert_eq!(err, "sparsetracker-resized: field frame: missing");
        e.set("frame", "seven");
        let err = TrackerEvent::try_from(e.clone()).unwrap_err().to_string();
        assert!(
            err.starts_with("sparsetracker-resized: field frame: "),
            "{err}"
        );
        e.set("frame", 7u64);
        e.set("old-frame-width", 64u32);
        let err = TrackerEvent::try_from(e.clone()).unwrap_err().to_string();
        assert_eq!(
            err,
            "sparsetracker-resized: field old-frame-height: missing"
        );
        e.set("old-frame-height", 48u32);
        e.set("source", "elsewhere");
        let err = TrackerEvent::try_from(e).unwrap_err().to_string();
        assert_eq!(
            err,
            "sparsetracker-resized: field source: unknown value elsewhere"
        );
        // a target of the list is read by the same reader, under its own name
        let mut t: gst::Structure = (&TargetEntry {
            id: 1,
            state: SparseTrackerState::Tracking,
            bbox: None,
            confidence: 0.5,
            occlusion: 0.0,
            parent_id: 0,
        })
            .into();
        t.set("state", "asleep");
        let err = TargetEntry::try_from(t.as_ref()).unwrap_err().to_string();
        assert_eq!(err, "target: field state: unknown value asleep");
    }

    #[test]
    fn enums_map_to_core() {
        assert_eq!(Model::from(SparseTrackerModel::L1), Model::L1);
        assert_eq!(
            SparseTrackerModel::from(Model::Occlusion),
            SparseTrackerModel::Occlusion
        );
        assert_eq!(
            SparseTrackerPreset::from(Preset::default()),
            SparseTrackerPreset::Uav
        );
        for s in [
            SparseTrackerState::Idle,
            SparseTrackerState::Tracking,
            SparseTrackerState::Lost,
        ] {
            assert_eq!(SparseTrackerState::from_nick(&s.nick()), Some(s));
        }
        // the model nicks are the core's names, both ways
        for m in Model::ALL {
            assert_eq!(SparseTrackerModel::from(m).nick(), m.name());
            assert_eq!(Model::from(SparseTrackerModel::from(m)), m);
        }
        for p in Preset::ALL {
            assert_eq!(Preset::from(SparseTrackerPreset::from(p)), p);
        }
        assert_eq!(
            TrackerEventKind::from_structure_name("sparsetracker-init-rejected"),
            Some(TrackerEventKind::InitRejected)
        );
        assert_eq!(TrackerEventKind::from_structure_name("sparsetracker"), None);
        assert_eq!(TargetSource::Recovery.nick(), "recovery");
    }
}
