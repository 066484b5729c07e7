// SPDX-License-Identifier: MIT OR Apache-2.0
//! GObject side of `sparsetracker`: pending requests, the streaming state, properties,
//! signals and the BaseTransform/VideoFilter virtual methods. The algorithm lives in
//! `crate::tracking`; per buffer, `transform_ip` takes the requests, tracks (`track_buffer`,
//! under the state lock) and then outputs (meta, drawing, CSV and messages, locks released).

use std::collections::HashMap;
use std::sync::{Arc, LazyLock, Mutex};

use gst::glib;
use gst::prelude::*;
use gst::subclass::prelude::*;
use gst_base::prelude::*;
use gst_base::subclass::prelude::*;
use gst_video::subclass::prelude::*;

#[cfg(feature = "analytics")]
use super::analytics::{self, AnalyticsTrack};
use super::meta::{self, MotRow, ResultsRow, ResultsWriter, RoiOutput};
use super::overlay::{self, Rect};
use super::settings::{self, parse_boxes, Settings};
use super::{
    frame, EnumNick, SkipReason, SparseTrackerState, TargetEntry, TargetSource, TrackerEvent,
    TrackerEventKind, TrackerMessage,
};
use crate::tracking::build_pool;
use crate::tracking::targets::{
    EventKind, FrameTimes, TargetStatus, Targets, TerminateReason, TrackSource, MAX_TARGETS,
};
use crate::tracking::{BBox, TrackOutput, TrackState, Tracker, TrackerError, MIN_FRAME_SIDE};

static CAT: LazyLock<gst::DebugCategory> = LazyLock::new(|| {
    gst::DebugCategory::new(
        "sparsetracker",
        gst::DebugColorFlags::empty(),
        Some("Sparse-representation tracker"),
    )
});

/// What a request asks to track: a box, or `init-box` text that is not one (refused at the
/// next buffer, through the same path as every other refused box).
#[derive(Debug, Clone)]
enum Target {
    Box(BBox),
    Unparsable(String),
}

/// A new target, from the user (property, signal, ROI, mouse) or from the stream (resize,
/// flush, recovery).
#[derive(Debug, Clone)]
struct Request {
    target: Target,
    source: TargetSource,
    parent_id: i32,
}

impl Request {
    fn new(bbox: BBox, source: TargetSource, parent_id: i32) -> Self {
        Request {
            target: Target::Box(bbox),
            source,
            parent_id,
        }
    }

    /// Re-initialisations asked by the stream keep the track id.
    fn continues_track(&self) -> bool {
        matches!(
            self.source,
            TargetSource::Resize | TargetSource::Flush | TargetSource::Recovery
        )
    }
}

/// A mouse drag in progress: press point and current point, frame pixels.
#[derive(Debug, Clone, Copy)]
struct Drag {
    x0: f64,
    y0: f64,
    x1: f64,
    y1: f64,
}

/// Requests from application threads, taken by the streaming thread at the next buffer.
#[derive(Debug, Default)]
struct PendingRequests {
    /// New targets, in the order asked; with max-targets=1 the last one wins (the first of
    /// an `init-box` list).
    targets: Vec<Request>,
    /// `add-target` boxes from before the element started, added first when it starts (so
    /// they get the ids the signal returned).
    early_adds: Vec<BBox>,
    reset: bool,
    drag: Option<Drag>,
    /// The negotiated frame size, to clamp mouse coordinates to.
    frame_size: Option<(u32, u32)>,
}

/// What the read-only properties report (kept apart from the streaming state so reading
/// never waits for a frame).
#[derive(Debug, Default, Clone, Copy, PartialEq)]
struct PublishedStatus {
    state: SparseTrackerState,
    track_id: u64,
    n_targets: u32,
}

/// Whether upstream is live, from the latency query at the first buffer of a stream.
#[derive(Debug, Clone, Copy, PartialEq)]
enum Upstream {
    Unknown,
    NotLive,
    Live { latency: gst::ClockTime },
}

/// With `max-targets` > 1: the manager that holds every track, and what the element needs
/// beside it to report them.
struct Multi {
    targets: Targets,
    /// What asked for tracks not acquired yet (add-target, set-target, init-box, mouse).
    sources: HashMap<u64, TargetSource>,
    /// Where each track was last tracked: a lost one is drawn there, a terminated one reported
    /// there.
    seen: HashMap<u64, BBox>,
    /// What kind of upstream detection started each live track a detection started (an ROI
    /// meta or an object-detection Mtd), for its `acquired` message.
    started_by: HashMap<u64, TargetSource>,
    /// The boxes of each tentative track, written to the MOT file once it is confirmed, so
    /// that its rows start on the frame the detection started it.
    probation: HashMap<u64, Vec<MotRow>>,
}

impl Multi {
    fn reset(&mut self) {
        self.targets.reset();
        self.sources.clear();
        self.seen.clear();
        self.started_by.clear();
        self.probation.clear();
    }
}

/// One reported target of a frame (max-targets > 1; tentative tracks are not reported).
#[derive(Debug, Clone, Copy)]
struct TargetOut {
    id: u64,
    status: SparseTrackerState,
    /// Clamped to the frame; while lost, where it was last tracked.
    bbox: BBox,
    confidence: f32,
    occlusion: f32,
    parent_id: i32,
}

impl TargetOut {
    fn entry(&self) -> TargetEntry {
        TargetEntry {
            id: self.id,
            state: self.status,
            bbox: (self.status == SparseTrackerState::Tracking).then_some(self.bbox),
            confidence: self.confidence as f64,
            occlusion: self.occlusion as f64,
            parent_id: self.parent_id,
        }
    }
}

/// Message fields hold track ids as int (the single-target type); ids past i32::MAX saturate.
fn id_i32(id: u64) -> i32 {
    i32::try_from(id).unwrap_or(i32::MAX)
}

/// The streaming state, created in `start()` and dropped in `stop()`.
struct State {
    info: Option<gst_video::VideoInfo>,
    tracker: Option<Tracker>,
    /// `Some` when the element started with max-targets > 1: then `tracker` stays `None`.
    multi: Option<Multi>,
    /// The one worker pool of the element (parameter `threads` > 0), with its size; every
    /// tracker runs on it, so re-targeting does not start threads.
    pool: Option<(usize, Arc<rayon::ThreadPool>)>,
    status: SparseTrackerState,
    track_id: u64,
    parent_id: i32,
    next_track_id: u64,
    /// Last box reported as tracked, for the flush policy, resizes and drawing while lost.
    last_box: Option<BBox>,
    /// Re-initialisation asked by the stream itself (resize, flush, recovery), or init-box
    /// again after a flush or a new stream.
    reinit: Vec<Request>,
    /// Requests that arrived on a skipped buffer, kept for the first tracked one.
    deferred: Vec<Request>,
    /// Whether any target was accepted since the element started (the end of a stream
    /// with none is worth a warning).
    tracked_any: bool,
    /// A buffer could not be read once: later ones are only logged.
    unreadable_warned: bool,
    /// The report of the last tracked buffer, repeated on GAP buffers (`videorate`'s
    /// duplicates); `None` after a reset or a size change.
    last_report: Option<FrameReport>,
    frame: u64,
    /// The timestamp of the last buffer given to the tracker, for the gap to the next one
    /// (`None` after a flush, a new segment or a discontinuity).
    last_pts: Option<gst::ClockTime>,
    /// The samples of the last tracked picture, for `skip-repeats`; forgotten with
    /// `last_report` and `last_pts`.
    last_picture: frame::LastPicture,
    stream_id: Option<String>,
    scratch: frame::Scratch,
    results: Option<ResultsWriter>,
    /// The `results-location` the CSV was opened for; another value switches files.
    results_for: Option<String>,
    upstream: Upstream,
    /// The single target's first/last seen running times, for its tracking Mtd.
    #[cfg(feature = "analytics")]
    track_times: analytics::TrackTimes,
    /// The upstream object-detection Mtd that seeded the single target on this buffer.
    #[cfg(feature = "analytics")]
    seed_od: Option<u32>,
}

impl State {
    fn new() -> Self {
        State {
            info: None,
            tracker: None,
            multi: None,
            pool: None,
            status: SparseTrackerState::Idle,
            track_id: 0,
            parent_id: 0,
            next_track_id: 1,
            last_box: None,
            reinit: Vec::new(),
            deferred: Vec::new(),
            tracked_any: false,
            unreadable_warned: false,
            last_report: None,
            frame: 0,
            last_pts: None,
            last_picture: frame::LastPicture::default(),
            stream_id: None,
            scratch: frame::Scratch::default(),
            results: None,
            results_for: None,
            upstream: Upstream::Unknown,
            #[cfg(feature = "analytics")]
            track_times: analytics::TrackTimes::default(),
            #[cfg(feature = "analytics")]
            seed_od: None,
        }
    }

    fn go_idle(&mut self) {
        self.tracker = None;
        // ids start again from 1 (reset signal, new stream)
        if let Some(m) = self.multi.as_mut() {
            m.reset();
        }
        self.status = SparseTrackerState::Idle;
        self.track_id = 0;
        self.parent_id = 0;
        self.last_box = None;
        self.reinit.clear();
        self.deferred.clear();
        self.last_report = None;
        self.last_picture.clear();
    }

    /// The element's pool for `threads` workers (0 = rayon's global pool), built once and
    /// rebuilt only when the `threads` property changed.
    fn pool_for(&mut self, threads: usize) -> Option<Arc<rayon::ThreadPool>> {
        if threads == 0 {
            return None;
        }
        match &self.pool {
            Some((n, p)) if *n == threads => Some(p.clone()),
            _ => {
                // a pool that cannot start (thread limits) is not worth failing the stream
                // for: the trackers run on rayon's shared pool, with the same boxes
                let p = match build_pool(threads) {
                    Ok(p) => Arc::new(p),
                    Err(e) => {
                        gst::warning!(
                            CAT,
                            "could not start {threads} worker threads ({e}); using the shared pool"
                        );
                        return None;
                    }
                };
                self.pool = Some((threads, p.clone()));
                Some(p)
            }
        }
    }

    fn frame_size(&self) -> (u32, u32) {
        self.info
            .as_ref()
            .map_or((0, 0), |i| (i.width(), i.height()))
    }

    fn event(&self, kind: TrackerEventKind) -> TrackerEvent {
        let mut e = TrackerEvent::new(kind);
        e.frame = self.frame;
        e.track_id = self.track_id;
        e.state = self.status;
        e.parent_id = self.parent_id;
        e.bbox = self.last_box;
        (e.frame_width, e.frame_height) = self.frame_size();
        e
    }

    /// Opens the CSV for `location` when it differs from the open one; the error text when
    /// the file cannot be created.
    fn switch_results(&mut self, location: &Option<String>) -> Option<String> {
        if self.results_for == *location {
            return None;
        }
        self.results_for = location.clone();
        self.results = None;
        let path = location.as_ref()?;
        match ResultsWriter::create(path, self.multi.is_some()) {
            Ok(w) => {
                self.results = Some(w);
                None
            }
            Err(e) => Some(format!("{e}; no results are written")),
        }
    }
}

/// Timestamps of a buffer, carried by every message posted for it.
#[derive(Debug, Clone, Copy, Default)]
struct BufferTimes {
    pts: Option<gst::ClockTime>,
    running_time: Option<gst::ClockTime>,
    stream_time: Option<gst::ClockTime>,
    duration: Option<gst::ClockTime>,
}

/// The result for one buffer, decided under the state lock and acted on after it.
#[derive(Clone)]
struct FrameReport {
    bbox: Option<BBox>,
    /// The last tracked box while lost, drawn dashed.
    lost_box: Option<BBox>,
    /// Occluded template cells in frame pixels, filled only when drawing the mask.
    mask_cells: Vec<BBox>,
    confidence: f32,
    occlusion: f32,
    /// The confidence under which a frame counts towards loss (NaN without a tracker).
    loss_threshold: f32,
    status: SparseTrackerState,
    track_id: u64,
    parent_id: i32,
    skipped: Option<SkipReason>,
    /// The report of the last tracked buffer, carried by one that repeats its picture.
    repeat: bool,
    /// max-targets > 1: every reported target (the fields above then describe the first
    /// tracked one).
    targets: Option<Vec<TargetOut>>,
    /// MOT rows of tracks confirmed on this frame, for the frames they were tentative.
    backfill: Vec<MotRow>,
    /// The tracks as GstAnalytics tracking Mtds (empty on skipped buffers).
    #[cfg(feature = "analytics")]
    analytics: Vec<AnalyticsTrack>,
}

impl FrameReport {
    fn of(state: &State) -> Self {
        FrameReport {
            bbox: None,
            lost_box: None,
            mask_cells: Vec::new(),
            confidence: 0.0,
            occlusion: 0.0,
            loss_threshold: f32::NAN,
            status: state.status,
            track_id: state.track_id,
            parent_id: state.parent_id,
            skipped: None,
            repeat: false,
            targets: None,
            backfill: Vec::new(),
            #[cfg(feature = "analytics")]
            analytics: Vec::new(),
        }
    }

    /// Whether the buffer carries this report's boxes (ROI metas, drawing, MOT rows): it was
    /// tracked, or it repeats the last tracked picture. A buffer skipped with nothing to
    /// repeat (a GAP buffer before any target or after a size change) carries none, whatever
    /// its tracks' state.
    fn carries_boxes(&self) -> bool {
        self.skipped.is_none() || self.repeat
    }

    /// This report for a buffer that repeats its picture: the same boxes and states, related
    /// to no upstream object (those of the earlier buffer are not in this one's meta).
    fn repeated(&self) -> Self {
        #[cfg_attr(not(feature = "analytics"), allow(unused_mut))]
        let mut r = self.clone();
        r.repeat = true;
        r.backfill.clear();
        #[cfg(feature = "analytics")]
        for t in &mut r.analytics {
            t.upstream_od = None;
        }
        r
    }

    /// The `targets` list of the frame message.
    fn entries(&self) -> Vec<TargetEntry> {
        if let Some(ts) = &self.targets {
            return ts.iter().map(TargetOut::entry).collect();
        }
        if self.status == SparseTrackerState::Idle || self.track_id == 0 {
            return Vec::new();
        }
        vec![TargetEntry {
            id: self.track_id,
            state: self.status,
            bbox: self.bbox,
            confidence: self.confidence as f64,
            occlusion: self.occlusion as f64,
            parent_id: self.parent_id,
        }]
    }

    fn n_targets(&self) -> u32 {
        match &self.targets {
            Some(ts) => ts.len().min(u32::MAX as usize) as u32,
            None => u32::from(self.status != SparseTrackerState::Idle),
        }
    }
}

/// What one buffer produced: the report and the messages to post once the locks are released.
struct FrameOutcome {
    report: FrameReport,
    /// The tracker failed (panicked) on this buffer: it is reported skipped.
    failed: bool,
    events: Vec<TrackerEvent>,
    warnings: Vec<gst::Message>,
    /// `strict`: refusals become `fatal` instead of warnings.
    strict: bool,
    /// With `strict`, the first refusal: posted as an element error, and the stream stops.
    fatal: Option<String>,
}

impl FrameOutcome {
    fn new(state: &State, settings: &Settings) -> Self {
        FrameOutcome {
            report: FrameReport::of(state),
            failed: false,
            events: Vec::new(),
            warnings: Vec::new(),
            strict: settings.strict,
            fatal: None,
        }
    }
}

#[derive(Default)]
pub struct SparseTracker {
    settings: Mutex<Settings>,
    requests: Mutex<PendingRequests>,
    published: Mutex<PublishedStatus>,
    state: Mutex<Option<State>>,
    /// The unpacked frame drawn on for formats not drawn in place (streaming thread only).
    canvas: Mutex<overlay::Canvas>,
    /// Messages that could not be posted yet (no bus: e.g. properties set on a gst-launch
    /// line), posted when the element starts.
    undelivered: Mutex<Vec<gst::Message>>,
    /// Settings refused before the element started: with `strict`, `start()` fails on them.
    refused: Mutex<Vec<String>>,
}

// Requests: what application threads ask for, and the messages that answer them.
impl SparseTracker {
    /// A refused target request: the `init-rejected` event `e` (completed with the request's
    /// box, source and `reason`) and one warning, for every way a box can be refused.
    fn reject(&self, out: &mut FrameOutcome, mut e: TrackerEvent, req: &Request, reason: &str) {
        if let Target::Box(b) = &req.target {
            e.bbox = Some(*b);
        }
        e.source = Some(req.source);
        e.reason = Some(reason.to_string());
        out.events.push(e);
        self.refuse(out, gst::LibraryError::Settings, reason);
    }

    /// A refusal of what the user asked (a box, a setting, the results file): one warning,
    /// or with `strict` the error that stops the stream after this buffer.
    fn refuse<T: gst::MessageErrorDomain>(&self, out: &mut FrameOutcome, error: T, text: &str) {
        if out.strict {
            gst::error!(CAT, imp = self, "{}", text);
            if out.fatal.is_none() {
                out.fatal = Some(text.to_string());
            }
        } else {
            out.warnings.push(self.warning(error, text));
        }
    }

    /// Queues new targets for the next buffer; `replace_init_box` drops the boxes an earlier
    /// `init-box` value queued (a new value replaces the old one).
    fn request_all(&self, reqs: Vec<Request>, replace_init_box: bool) {
        for req in &reqs {
            gst::info!(
                CAT,
                imp = self,
                "target requested from {}: {:?}",
                req.source.nick(),
                req.target
            );
        }
        let mut r = self.requests.lock().unwrap();
        if replace_init_box {
            r.targets.retain(|q| q.source != TargetSource::InitBox);
        }
        r.targets.extend(reqs);
        // an application asking faster than buffers come keeps the newest ones
        let excess = r.targets.len().saturating_sub(MAX_TARGETS);
        r.targets.drain(..excess);
    }

    fn request(&self, req: Request) {
        self.request_all(vec![req], false);
    }

    /// Posts `msg`, or keeps it for `start()` when the element has no bus yet.
    fn post(&self, msg: gst::Message) {
        if self.obj().post_message(msg.clone()).is_err() {
            self.undelivered.lock().unwrap().push(msg);
        }
    }

    fn post_event(&self, e: TrackerEvent) {
        gst::info!(CAT, imp = self, "{}: {:?}", e.kind.structure_name(), e);
        let s: gst::Structure = e.into();
        self.post(gst::message::Element::builder(s).src(&*self.obj()).build());
    }

    /// A warning whose headline is `text` (what was refused or failed, and why).
    fn warning<T: gst::MessageErrorDomain>(&self, error: T, text: &str) -> gst::Message {
        gst::warning!(CAT, imp = self, "{}", text);
        gst::message::Warning::builder(error, text)
            .src(&*self.obj())
            .build()
    }

    /// A refused property write: a warning; with `strict`, an element error once the element
    /// runs, and a failed `start()` before (refusals from a launch line come before it).
    fn refused_setting(&self, strict: bool, text: &str) {
        let running = self.state.lock().unwrap().is_some();
        if strict && running {
            gst::element_imp_error!(self, gst::LibraryError::Settings, ("{}", text));
            return;
        }
        self.post(self.warning(gst::LibraryError::Settings, text));
        if !running {
            self.refused.lock().unwrap().push(text.to_string());
        }
    }

    fn publish(&self, p: PublishedStatus) {
        let old = std::mem::replace(&mut *self.published.lock().unwrap(), p);
        if old.state != p.state {
            self.obj().notify("state");
        }
        if old.track_id != p.track_id {
            self.obj().notify("track-id");
        }
        if old.n_targets != p.n_targets {
            self.obj().notify("n-targets");
        }
    }

    /// The end of a stream in which no target was ever accepted: one warning (an error with
    /// `strict`), since a run that tracked nothing is rarely what was meant.
    fn end_of_stream(&self) {
        let nothing = self
            .state
            .lock()
            .unwrap()
            .as_ref()
            .is_some_and(|s| !s.tracked_any);
        if !nothing {
            return;
        }
        let text =
            "the stream ended and nothing was tracked: no init-box, set-target, add-target, \
                    mouse selection or upstream region-of-interest meta gave a target that could \
                    be tracked";
        if self.settings.lock().unwrap().strict {
            gst::element_imp_error!(self, gst::StreamError::Failed, ("strict: {}", text));
        } else {
            self.post(self.warning(gst::StreamError::Failed, text));
        }
    }

    /// Mouse selection: button-1 press starts a drag, moves extend it, the release requests
    /// the box. Coordinates are clamped to the frame; releases that moved less than 2 px are
    /// clicks and are ignored.
    fn navigation(&self, nav: gst_video::NavigationEvent) {
        use gst_video::NavigationEvent as N;
        let mut r = self.requests.lock().unwrap();
        let (fw, fh) = r.frame_size.unwrap_or((u32::MAX, u32::MAX));
        let clamp = |x: f64, y: f64| {
            let c = |v: f64, max: u32| {
                if v.is_nan() {
                    0.0
                } else {
                    v.clamp(0.0, max as f64)
                }
            };
            (c(x, fw), c(y, fh))
        };
        match nav {
            N::MouseButtonPress {
                button: 1, x, y, ..
            } => {
                let (x, y) = clamp(x, y);
                r.drag = Some(Drag {
                    x0: x,
                    y0: y,
                    x1: x,
                    y1: y,
                });
            }
            N::MouseMove { x, y, .. } => {
                let (x, y) = clamp(x, y);
                if let Some(d) = r.drag.as_mut() {
                    (d.x1, d.y1) = (x, y);
                }
            }
            N::MouseButtonRelease {
                button: 1, x, y, ..
            } => {
                let (x, y) = clamp(x, y);
                if let Some(d) = r.drag.take() {
                    let (w, h) = ((x - d.x0).abs(), (y - d.y0).abs());
                    if w >= 2.0 || h >= 2.0 {
                        let bbox =
                            BBox::new(d.x0.min(x) as f32, d.y0.min(y) as f32, w as f32, h as f32);
                        drop(r);
                        self.request(Request::new(bbox, TargetSource::Navigation, 0));
                    }
                }
            }
            _ => (),
        }
    }
}

/// The requests of an `init-box` value, one a box.
fn init_box_requests(boxes: &[BBox]) -> Vec<Request> {
    boxes
        .iter()
        .map(|b| Request::new(*b, TargetSource::InitBox, 0))
        .collect()
}

/// "900,10,50,50"
fn box_text(b: &BBox) -> String {
    format!("{},{},{},{}", b.x, b.y, b.w, b.h)
}

/// A box that can be tracked, and the warning to give when it had to be clamped to the frame.
struct Checked {
    bbox: BBox,
    clamped: Option<String>,
}

/// Why a target cannot be tracked on a `w`×`h` frame, in the user's words; the same checks
/// for every way of giving a box. A box partly outside the frame is tracked clamped, with a
/// warning: a box meant for another frame size is the usual cause, and it tracks the wrong
/// patch without a word otherwise.
fn check_target(req: &Request, w: u32, h: u32, min_size: f32) -> Result<Checked, String> {
    let source = req.source.nick();
    let b = match &req.target {
        Target::Unparsable(reason) => return Err(reason.clone()),
        Target::Box(b) => *b,
    };
    let text = box_text(&b);
    if !b.is_finite() {
        return Err(format!("{source} {text} is not four finite numbers"));
    }
    if (w as usize) < MIN_FRAME_SIDE || (h as usize) < MIN_FRAME_SIDE {
        return Err(format!(
            "{source} {text} refused: the {w}x{h} frame is too small to track in (at least {MIN_FRAME_SIDE}x{MIN_FRAME_SIDE})"
        ));
    }
    if b.w <= 0.0 || b.h <= 0.0 {
        return Err(format!("{source} {text} is empty"));
    }
    if b.x + b.w <= 0.0 || b.y + b.h <= 0.0 || b.x >= w as f32 || b.y >= h as f32 {
        return Err(format!("{source} {text} lies outside the {w}x{h} frame"));
    }
    let c = b.clamp_to(w as f32, h as f32);
    if c.w < min_size || c.h < min_size {
        return Err(format!(
            "{source} {text} is smaller than min-size ({min_size} px) inside the {w}x{h} frame"
        ));
    }
    let outside = b.x < 0.0 || b.y < 0.0 || b.x + b.w > w as f32 || b.y + b.h > h as f32;
    // the stream's own re-initialisations (resize, flush, recovery) are clamped already
    let clamped = (outside && !req.continues_track()).then(|| {
        format!(
            "{source} {text} lies partly outside the {w}x{h} frame: tracking the part inside, {}",
            box_text(&c)
        )
    });
    Ok(Checked { bbox: b, clamped })
}

// Tracking: one buffer through the tracker, under the state lock.
impl SparseTracker {
    // everything one buffer needs, taken apart from the locks by transform_ip
    #[allow(clippy::too_many_arguments)]
    fn track_buffer(
        &self,
        state: &mut State,
        settings: &Settings,
        buf: &gst::BufferRef,
        pending: Vec<Request>,
        reset: bool,
        late: bool,
        times: &BufferTimes,
    ) -> Result<FrameOutcome, gst::FlowError> {
        let mut out = FrameOutcome::new(state, settings);
        let info = state.info.clone().ok_or(gst::FlowError::NotNegotiated)?;
        state.frame += 1;
        if reset {
            state.go_idle();
            out.events.push(state.event(TrackerEventKind::Reset));
        }
        self.follow_resize(state, &info);

        let mut requests = pending;
        if requests.is_empty() {
            requests = std::mem::take(&mut state.deferred);
        }
        if requests.is_empty() {
            requests = std::mem::take(&mut state.reinit);
        }
        // nothing of a skipped buffer (a decoder's concealed frame, a repeated one, or too
        // late on a live source) reaches the tracker; a request that lands on it waits for
        // the next one. A repeat is skipped because tracking it would show the motion model
        // a target that stops, then jumps; the next frame's gap counts it instead.
        let skipped = if buf.flags().contains(gst::BufferFlags::CORRUPTED) {
            Some(SkipReason::Corrupted)
        } else if buf.flags().contains(gst::BufferFlags::GAP) {
            Some(SkipReason::Gap)
        } else if late {
            Some(SkipReason::Late)
        } else {
            None
        };
        if let Some(reason) = skipped {
            self.skip(state, reason, requests, &mut out);
            return Ok(out);
        }

        // a buffer that does not hold the frame its caps describe (a broken upstream) is
        // passed on untracked, as a CORRUPTED one, and the stream goes on
        let Ok(vframe) = gst_video::VideoFrameRef::from_buffer_ref_readable(buf, &info) else {
            let why = format!(
                "a buffer of {} bytes does not hold a {}x{} {:?} frame ({} bytes)",
                buf.size(),
                info.width(),
                info.height(),
                info.format(),
                info.size()
            );
            self.unreadable(state, &why, requests, &mut out);
            return Ok(out);
        };
        // taken out of the state for the frame so the rest of the state stays borrowable
        let mut scratch = std::mem::take(&mut state.scratch);
        let luma = match frame::luma_view(&vframe, &mut scratch) {
            Ok(l) => l,
            Err(e) => {
                drop(vframe);
                state.scratch = scratch;
                self.unreadable(
                    state,
                    &format!("a frame cannot be read: {e}"),
                    requests,
                    &mut out,
                );
                return Ok(out);
            }
        };
        if settings.skip_repeats {
            // a repeat of the picture the last boxes were found in, with a track running and
            // nothing new asked of this buffer: as a GAP buffer. While no track runs, the
            // picture is looked at (an upstream ROI on it may start one). A DISCONT buffer
            // is tracked, since the gap to the next one could not be counted across it.
            let running = match &state.multi {
                Some(m) => !m.targets.is_empty(),
                None => state.tracker.is_some(),
            };
            let repeat = running
                && requests.is_empty()
                && state.last_report.is_some()
                && !buf.flags().contains(gst::BufferFlags::DISCONT)
                && state.last_picture.repeats(&luma);
            if repeat {
                drop(vframe);
                state.scratch = scratch;
                self.skip(state, SkipReason::Repeat, requests, &mut out);
                return Ok(out);
            }
            state.last_picture.keep(&luma);
        } else {
            // nothing kept while off: a picture kept before is not the last tracked one
            state.last_picture.clear();
        }
        // the time since the last tracked buffer sets how far the target's shape may move
        let interval = self.buffer_interval(state, settings, buf);

        if let (Some(k), Some(m)) = (interval, state.multi.as_mut()) {
            m.targets.set_frame_interval(k);
        }
        if state.multi.is_some() {
            self.track_multi(state, settings, buf, &luma, requests, times, &mut out);
            drop(vframe);
            state.scratch = scratch;
            return Ok(out);
        }

        let request = self.single_request(requests, &mut out).or_else(|| {
            if state.tracker.is_some() {
                return None;
            }
            meta::find_seed_roi(buf, &settings.seed_roi_type)
                .map(|(bbox, id)| Request::new(bbox, TargetSource::Roi, id))
        });
        // then, with GstAnalytics, the most confident upstream object of the classes asked for
        #[cfg(feature = "analytics")]
        let request = request.or_else(|| {
            if state.tracker.is_some() {
                return None;
            }
            let (bbox, od) = analytics::find_seed(buf, &settings.analytics_classes)?;
            state.seed_od = Some(od);
            Some(Request::new(bbox, TargetSource::ObjectDetection, 0))
        });
        let mut output = None;
        if let Some(req) = request {
            output = self.start_track(state, settings, &luma, req, interval, &mut out);
        }
        if output.is_none() {
            // no new target (or a refused one: the current track goes on)
            if let Some(t) = state.tracker.as_mut() {
                if let Some(k) = interval {
                    t.set_frame_interval(k);
                }
                let fault = self.fault_injected(settings, state.frame);
                match guarded(|| {
                    fault();
                    t.step(&luma)
                }) {
                    Ok(o) => output = Some(o),
                    Err(panic) => self.tracker_failed(state, panic, true, &mut out),
                }
            }
        }
        drop(vframe);
        state.scratch = scratch;
        out.report = self.report(state, settings, output, &info, &mut out.events);
        if out.failed {
            out.report.skipped = Some(SkipReason::TrackerFailed);
        }
        #[cfg(feature = "analytics")]
        {
            out.report.analytics = single_track_analytics(state, &out.report, times, settings);
        }
        Ok(out)
    }

    /// Passes a buffer on untracked: the last tracked buffer's report when `reason` repeats
    /// its picture, otherwise the state as it stands. A request that lands on it waits for
    /// the next tracked buffer.
    fn skip(
        &self,
        state: &mut State,
        reason: SkipReason,
        requests: Vec<Request>,
        out: &mut FrameOutcome,
    ) {
        gst::log!(
            CAT,
            imp = self,
            "frame {}: skipped ({:?})",
            state.frame,
            reason
        );
        out.report = match &state.last_report {
            // the picture the last boxes were found in, shown again
            Some(last) if requests.is_empty() && reason.repeats_last() => last.repeated(),
            _ => {
                let mut r = FrameReport::of(state);
                if let Some(m) = &state.multi {
                    // the tracks stay as they were: their state, where last tracked
                    let outs = multi_outs_untracked(m);
                    let tracking = |t: &&TargetOut| t.status == SparseTrackerState::Tracking;
                    let first = outs
                        .iter()
                        .filter(tracking)
                        .find(|t| t.id == r.track_id)
                        .or_else(|| outs.iter().find(tracking));
                    r.bbox = first.map(|t| t.bbox);
                    r.targets = Some(outs);
                } else if r.status == SparseTrackerState::Tracking {
                    // not searched on this buffer: the track is where it was last seen, as
                    // sure as it was there
                    r.bbox = state.last_box;
                    if let Some(last) = &state.last_report {
                        (r.confidence, r.occlusion) = (last.confidence, last.occlusion);
                        r.loss_threshold = last.loss_threshold;
                    }
                }
                r
            }
        };
        if out.report.status == SparseTrackerState::Tracking && out.report.bbox.is_none() {
            // no box to stand for the track (none tracked yet in this geometry): it is not
            // reported tracking with a NaN box
            out.report.status = SparseTrackerState::Lost;
        }
        state.deferred = requests;
        out.report.skipped = Some(reason);
    }

    /// A buffer that cannot be read as its caps say: passed on untracked (`corrupted`), with
    /// one warning a stream (the rest are logged).
    fn unreadable(
        &self,
        state: &mut State,
        why: &str,
        requests: Vec<Request>,
        out: &mut FrameOutcome,
    ) {
        if std::mem::replace(&mut state.unreadable_warned, true) {
            gst::debug!(CAT, imp = self, "{}", why);
        } else {
            out.warnings.push(self.warning(
                gst::StreamError::Decode,
                &format!("{why}: passed on untracked (later ones are logged only)"),
            ));
        }
        self.skip(state, SkipReason::Corrupted, requests, out);
    }

    /// The one request a single-target element takes from those queued: the last one asked,
    /// or the first box of an `init-box` list (whose other boxes need max-targets > 1).
    fn single_request(
        &self,
        mut requests: Vec<Request>,
        out: &mut FrameOutcome,
    ) -> Option<Request> {
        let all_init_box =
            requests.len() > 1 && requests.iter().all(|r| r.source == TargetSource::InitBox);
        if !all_init_box {
            return requests.pop();
        }
        let text = format!(
            "init-box gives {} boxes but max-targets is 1: only the first is tracked (set max-targets={} to track them all)",
            requests.len(),
            requests.len()
        );
        self.refuse(out, gst::LibraryError::Settings, &text);
        requests.into_iter().next()
    }

    /// The `frame-interval` for this buffer from the gap to the last tracked buffer's
    /// timestamp, or the caps' rate (see [`Settings::buffer_frame_interval`]); remembers this
    /// buffer's timestamp for the next.
    fn buffer_interval(
        &self,
        state: &mut State,
        settings: &Settings,
        buf: &gst::BufferRef,
    ) -> Option<f32> {
        let pts = buf.pts();
        let last = std::mem::replace(&mut state.last_pts, pts);
        let gap = match (pts, last) {
            _ if buf.flags().contains(gst::BufferFlags::DISCONT) => None,
            (Some(now), Some(before)) if now > before => Some((now - before).seconds_f64()),
            _ => None,
        };
        let k = settings.buffer_frame_interval(state.info.as_ref(), gap);
        if let (Some(k), Some(gap)) = (k, gap) {
            if k > 1.0 {
                gst::log!(
                    CAT,
                    imp = self,
                    "{:.0} ms since the last frame: interval {k:.2}",
                    gap * 1e3
                );
            }
        }
        k
    }

    /// A caps change left the tracker in the old geometry: re-initialise at the scaled box.
    fn follow_resize(&self, state: &mut State, info: &gst_video::VideoInfo) {
        let (w, h) = (info.width(), info.height());
        if let Some(t) = &state.tracker {
            let (tw, th) = t.frame_size();
            if (tw, th) != (w as usize, h as usize) && state.reinit.is_empty() {
                let b = state.last_box.unwrap_or_else(|| t.bbox());
                let scaled = b.scaled(w as f32 / tw as f32, h as f32 / th as f32);
                state.reinit = vec![Request::new(scaled, TargetSource::Resize, state.parent_id)];
            }
        }
    }

    /// Initialises a tracker for `req`, or refuses the box; the initial output when it starts.
    /// `interval` is this buffer's frame interval (`buffer_interval`), if the element sets it.
    fn start_track(
        &self,
        state: &mut State,
        settings: &Settings,
        luma: &crate::tracking::LumaView<'_>,
        req: Request,
        interval: Option<f32>,
        out: &mut FrameOutcome,
    ) -> Option<TrackOutput> {
        let (w, h) = state.frame_size();
        let mut params = settings.params();
        if let Some(k) = interval {
            params.frame_interval = k;
        }
        let refused = |state: &mut State, out: &mut FrameOutcome, reason: String| {
            let e = state.event(TrackerEventKind::InitRejected);
            self.reject(out, e, &req, &reason);
            if req.continues_track() {
                // the old tracker cannot go on in the new geometry
                state.go_idle();
            }
        };
        let bbox = match check_target(&req, w, h, params.min_box_size) {
            Ok(c) => {
                if let Some(text) = &c.clamped {
                    out.warnings
                        .push(self.warning(gst::LibraryError::Settings, text));
                }
                c.bbox
            }
            Err(reason) => {
                refused(state, out, reason);
                return None;
            }
        };
        let fault = self.fault_injected(settings, state.frame);
        let pool = state.pool_for(params.threads);
        match guarded(|| {
            fault();
            Tracker::with_pool(params, luma, bbox, pool)
        }) {
            Ok(Ok(t)) => {
                let o = t.initial_output();
                state.tracker = Some(t);
                if !req.continues_track() || state.track_id == 0 {
                    state.track_id = state.next_track_id;
                    state.next_track_id = state.next_track_id.wrapping_add(1).max(1);
                }
                state.parent_id = req.parent_id;
                state.status = SparseTrackerState::Tracking;
                state.last_box = Some(o.bbox.clamp_to(w as f32, h as f32));
                let mut e = state.event(TrackerEventKind::Acquired);
                e.source = Some(req.source);
                e.confidence = o.confidence as f64;
                out.events.push(e);
                Some(o)
            }
            Ok(Err(err)) => {
                let why = match err {
                    TrackerError::InvalidParameter { .. } => format!("the settings: {err}"),
                    other => other.to_string(),
                };
                let reason = format!("{} {} refused: {why}", req.source.nick(), box_text(&bbox));
                refused(state, out, reason);
                None
            }
            Err(panic) => {
                // initialising failed inside: nothing to fall back on
                self.tracker_failed(state, panic, false, out);
                None
            }
        }
    }

    /// The published result of a tracker output, and the state changes it makes.
    fn report(
        &self,
        state: &mut State,
        settings: &Settings,
        output: Option<TrackOutput>,
        info: &gst_video::VideoInfo,
        events: &mut Vec<TrackerEvent>,
    ) -> FrameReport {
        let mut report = FrameReport::of(state);
        let (Some(o), Some(t)) = (output, state.tracker.as_ref()) else {
            report.lost_box = (state.status == SparseTrackerState::Lost)
                .then_some(state.last_box)
                .flatten();
            return report;
        };
        let (w, h) = (info.width() as f32, info.height() as f32);
        let min = t.params().min_box_size;
        let b = o.bbox.clamp_to(w, h);
        let sane = o.track_state == TrackState::Tracking
            && b.is_finite()
            && b.w >= min
            && b.h >= min
            && o.confidence.is_finite();
        let status = if sane {
            SparseTrackerState::Tracking
        } else {
            SparseTrackerState::Lost
        };
        let finite_or_0 = |v: f32| if v.is_finite() { v } else { 0.0 };
        report.confidence = finite_or_0(o.confidence);
        report.occlusion = finite_or_0(o.occlusion);
        report.loss_threshold = t.loss_threshold();
        if settings.draw && settings.draw_mask && sane {
            report.mask_cells = t.occluded_cells();
        }
        gst::log!(
            CAT,
            imp = self,
            "frame {}: {:?} conf {:.3} occ {:.3} {:?} in {:?}",
            state.frame,
            b,
            o.confidence,
            o.occlusion,
            o.track_state,
            o.profile.total
        );
        let change = match (state.status, status) {
            (SparseTrackerState::Tracking, SparseTrackerState::Lost) => {
                Some(TrackerEventKind::Lost)
            }
            (SparseTrackerState::Lost, SparseTrackerState::Tracking) => {
                Some(TrackerEventKind::Reacquired)
            }
            (SparseTrackerState::Tracking, SparseTrackerState::Tracking) if o.relocated => {
                Some(TrackerEventKind::Relocated)
            }
            _ => None,
        };
        state.status = status;
        if sane {
            state.last_box = Some(b);
            report.bbox = Some(b);
        } else {
            report.lost_box = state.last_box;
        }
        if let Some(kind) = change {
            let mut e = state.event(kind);
            e.confidence = report.confidence as f64;
            events.push(e);
        }
        report.status = state.status;
        report
    }

    /// The tracker panicked (a defect: it must not happen). The track is dropped; after a
    /// failed step it is re-initialised from the last good box on the next frame (same track
    /// id, source `recovery`); a failed initialisation leaves the element idle.
    fn tracker_failed(
        &self,
        state: &mut State,
        panic: String,
        recover: bool,
        out: &mut FrameOutcome,
    ) {
        gst::error!(CAT, imp = self, "tracker failed: {}", panic);
        out.failed = true;
        let mut e = state.event(TrackerEventKind::Error);
        e.reason = Some(panic.clone());
        out.events.push(e);
        out.warnings.push(self.warning(
            gst::LibraryError::Failed,
            &format!("Tracker failed, track dropped: {panic}"),
        ));
        let retry = recover.then_some(state.last_box).flatten();
        state.tracker = None;
        match retry {
            Some(bbox) => {
                state.status = SparseTrackerState::Lost;
                state.reinit = vec![Request::new(bbox, TargetSource::Recovery, state.parent_id)];
            }
            None => state.go_idle(),
        }
    }

    /// Test-only fault injection (cargo feature `fault-injection`): a closure that panics
    /// when `frame` is listed in the `fault-frames` property, run inside the guarded call.
    #[cfg(feature = "fault-injection")]
    fn fault_injected(&self, settings: &Settings, frame: u64) -> impl Fn() {
        let hit = settings.fault_frames.contains(&frame);
        move || {
            if hit {
                panic!("fault injected at frame {frame}");
            }
        }
    }

    #[cfg(not(feature = "fault-injection"))]
    #[inline]
    fn fault_injected(&self, _settings: &Settings, _frame: u64) -> impl Fn() {
        || ()
    }

    /// Whether this buffer is too late to track: only on a live source, with a clock, when
    /// it reaches us more than `max-lateness` after its running time plus upstream latency.
    fn is_late(&self, settings: &Settings, upstream: Upstream, times: &BufferTimes) -> bool {
        let (Some(max), Upstream::Live { latency }, Some(rt)) =
            (settings.max_lateness, upstream, times.running_time)
        else {
            return false;
        };
        let Some(now) = self.obj().current_running_time() else {
            return false;
        };
        now > rt + latency + max
    }

    /// Asks upstream whether it is live (once per stream).
    fn query_upstream(&self) -> Upstream {
        let mut q = gst::query::Latency::new();
        if !self.obj().sink_pads()[0].peer_query(&mut q) {
            return Upstream::NotLive;
        }
        match q.result() {
            (true, min, _) => Upstream::Live { latency: min },
            _ => Upstream::NotLive,
        }
    }
}

/// The reported targets of a frame no tracker ran on (skipped buffer, failed update): each
/// with its state and where it was last tracked.
fn multi_outs_untracked(m: &Multi) -> Vec<TargetOut> {
    m.targets
        .tracks()
        .iter()
        .filter(|t| t.status != TargetStatus::Tentative)
        .map(|t| TargetOut {
            id: t.id,
            status: match t.status {
                TargetStatus::Tracking => SparseTrackerState::Tracking,
                _ => SparseTrackerState::Lost,
            },
            bbox: m.seen.get(&t.id).copied().unwrap_or(t.bbox),
            confidence: 0.0,
            occlusion: 0.0,
            parent_id: t.upstream_id.map_or(0, id_i32),
        })
        .collect()
}

/// An event about target `id` of a multi-target frame, with its box when it has one.
fn target_event(
    frame: u64,
    (fw, fh): (u32, u32),
    kind: TrackerEventKind,
    id: u64,
    target: Option<&TargetOut>,
) -> TrackerEvent {
    let mut e = TrackerEvent::new(kind);
    e.frame = frame;
    e.track_id = id;
    (e.frame_width, e.frame_height) = (fw, fh);
    if let Some(t) = target {
        e.state = t.status;
        e.bbox = Some(t.bbox);
        e.confidence = t.confidence as f64;
        e.parent_id = t.parent_id;
    }
    e
}

// Tracking with max-targets > 1: the manager, fed the frame's upstream ROIs as detections.
impl SparseTracker {
    // track_buffer's arguments, with the frame it mapped
    #[allow(clippy::too_many_arguments)]
    fn track_multi(
        &self,
        state: &mut State,
        settings: &Settings,
        buf: &gst::BufferRef,
        luma: &crate::tracking::LumaView<'_>,
        requests: Vec<Request>,
        times: &BufferTimes,
        out: &mut FrameOutcome,
    ) {
        let (frame, size) = (state.frame, state.frame_size());
        let fault = self.fault_injected(settings, frame);
        let Some(m) = state.multi.as_mut() else {
            return;
        };
        // set-target, init-box and the mouse add targets (each box checked as for one)
        for req in requests {
            let min = m.targets.params().min_box_size;
            let added = check_target(&req, size.0, size.1, min).and_then(|c| {
                m.targets
                    .add_target(c.bbox)
                    .map(|id| (id, c.clamped))
                    .map_err(|e| {
                        format!("{} {} refused: {e}", req.source.nick(), box_text(&c.bbox))
                    })
            });
            match added {
                Ok((id, clamped)) => {
                    m.sources.insert(id, req.source);
                    if let Some(text) = clamped {
                        out.warnings
                            .push(self.warning(gst::LibraryError::Settings, &text));
                    }
                }
                Err(reason) => {
                    let e = target_event(frame, size, TrackerEventKind::InitRejected, 0, None);
                    self.reject(out, e, &req, &reason);
                }
            }
        }
        let detections = meta::detections(buf, &settings.seed_roi_type);
        // detections at or past n_rois are upstream object-detection Mtds
        let n_rois = detections.len();
        #[cfg(feature = "analytics")]
        let (detections, od_of) =
            analytics::with_upstream_objects(buf, detections, &settings.analytics_classes);
        let ft = FrameTimes {
            stream_time: times.stream_time.map(|t| t.nseconds()),
            running_time: times.running_time.map(|t| t.nseconds()),
        };
        let targets = &mut m.targets;
        let report = match guarded(|| {
            fault();
            targets.update(luma, &detections, ft)
        }) {
            Ok(r) => r,
            Err(panic) => {
                // a tracker failed inside: every track is rebuilt at its box on the next
                // frame (same ids); nothing is reported tracked on this one
                gst::error!(CAT, imp = self, "tracker failed: {}", panic);
                m.targets.reinitialise(1.0, 1.0);
                let mut e = target_event(frame, size, TrackerEventKind::Error, 0, None);
                e.reason = Some(panic.clone());
                out.events.push(e);
                out.warnings.push(self.warning(
                    gst::LibraryError::Failed,
                    &format!("Tracker failed, every track re-initialised: {panic}"),
                ));
                // reported like a skipped buffer: every track as it stands, nothing tracked
                let outs = multi_outs_untracked(m);
                self.summarise(state, outs, out);
                out.report.bbox = None;
                out.report.skipped = Some(SkipReason::TrackerFailed);
                return;
            }
        };
        let c = report.detections;
        if c.given > 0 {
            gst::log!(
                CAT,
                imp = self,
                "frame {}: {} detections, {} used, {} ignored, {} capped",
                frame,
                c.given,
                c.used,
                c.ignored,
                c.capped
            );
        }
        for t in &report.tracks {
            if let (TrackSource::Detection, Some(i)) = (t.source, t.matched) {
                // a track is matched to the detection that starts it, on its first frame
                m.started_by.entry(t.id).or_insert(if i < n_rois {
                    TargetSource::Roi
                } else {
                    TargetSource::ObjectDetection
                });
            }
        }
        // a tentative track's boxes wait for its confirmation, then go to the MOT file
        m.probation
            .retain(|id, _| report.tracks.iter().any(|t| t.id == *id));
        let mut backfill = Vec::new();
        for t in &report.tracks {
            if t.status == TargetStatus::Tentative {
                m.probation.entry(t.id).or_default().push(MotRow {
                    frame,
                    id: t.id,
                    bbox: t.bbox,
                    confidence: if t.confidence.is_finite() {
                        t.confidence
                    } else {
                        0.0
                    },
                });
            } else if let Some(rows) = m.probation.remove(&t.id) {
                if t.status == TargetStatus::Tracking {
                    backfill.extend(rows);
                }
            }
        }
        let outs: Vec<TargetOut> = report
            .tracks
            .iter()
            .filter(|t| t.status != TargetStatus::Tentative)
            .map(|t| {
                let tracking = t.status == TargetStatus::Tracking;
                if tracking {
                    m.seen.insert(t.id, t.bbox);
                }
                let finite_or_0 = |v: f32| if v.is_finite() { v } else { 0.0 };
                TargetOut {
                    id: t.id,
                    status: if tracking {
                        SparseTrackerState::Tracking
                    } else {
                        SparseTrackerState::Lost
                    },
                    bbox: if tracking {
                        t.bbox
                    } else {
                        m.seen.get(&t.id).copied().unwrap_or(t.bbox)
                    },
                    confidence: finite_or_0(t.confidence),
                    occlusion: finite_or_0(t.occlusion),
                    parent_id: t.upstream_id.map_or(0, id_i32),
                }
            })
            .collect();
        for ev in report.events {
            let id = ev.id;
            let target = outs.iter().find(|t| t.id == id).copied().or_else(|| {
                // a terminated track is gone from the report: where it was last tracked
                m.seen.get(&id).map(|b| TargetOut {
                    id,
                    status: SparseTrackerState::Lost,
                    bbox: *b,
                    confidence: 0.0,
                    occlusion: 0.0,
                    parent_id: 0,
                })
            });
            let event = |kind| target_event(frame, size, kind, id, target.as_ref());
            let e = match ev.kind {
                EventKind::Acquired { source } => {
                    let mut e = event(TrackerEventKind::Acquired);
                    e.source = Some(match source {
                        TrackSource::Added => {
                            m.sources.remove(&id).unwrap_or(TargetSource::AddTarget)
                        }
                        TrackSource::Detection => {
                            m.started_by.get(&id).copied().unwrap_or(TargetSource::Roi)
                        }
                    });
                    e
                }
                EventKind::Lost => event(TrackerEventKind::Lost),
                EventKind::Reacquired { .. } => event(TrackerEventKind::Reacquired),
                EventKind::Relocated => event(TrackerEventKind::Relocated),
                EventKind::Terminated { reason } => {
                    m.seen.remove(&id);
                    m.started_by.remove(&id);
                    let mut e = event(TrackerEventKind::Terminated);
                    e.reason = Some(match reason {
                        TerminateReason::Timeout => "timeout".to_string(),
                        TerminateReason::Removed => "removed".to_string(),
                        TerminateReason::Duplicate { of } => format!("duplicate of {of}"),
                    });
                    e
                }
                EventKind::Rejected { reason } => {
                    let source = m.sources.remove(&id).unwrap_or(TargetSource::AddTarget);
                    let text = format!("{} target {id} refused: {reason}", source.nick());
                    out.warnings
                        .push(self.warning(gst::LibraryError::Settings, &text));
                    let mut e = event(TrackerEventKind::InitRejected);
                    e.source = Some(source);
                    e.reason = Some(text);
                    e
                }
            };
            out.events.push(e);
        }
        self.summarise(state, outs, out);
        out.report.backfill = backfill;
        #[cfg(feature = "analytics")]
        {
            let class = class_quark(&settings.label);
            out.report.analytics = report
                .tracks
                .iter()
                .filter_map(|t| {
                    let od = t.matched.and_then(|i| od_of.get(i).copied().flatten());
                    AnalyticsTrack::from_report(t, od, class)
                })
                .collect();
        }
    }

    /// The single-target fields of a multi-target frame: the first tracked target (by id),
    /// else the first lost one; idle without targets.
    fn summarise(&self, state: &mut State, outs: Vec<TargetOut>, out: &mut FrameOutcome) {
        let first = outs
            .iter()
            .find(|t| t.status == SparseTrackerState::Tracking)
            .or_else(|| outs.first())
            .copied();
        state.status = first.map_or(SparseTrackerState::Idle, |t| t.status);
        state.track_id = first.map_or(0, |t| t.id);
        state.parent_id = first.map_or(0, |t| t.parent_id);
        let mut r = FrameReport::of(state);
        if let Some(t) = first {
            r.confidence = t.confidence;
            r.occlusion = t.occlusion;
            if t.status == SparseTrackerState::Tracking {
                r.bbox = Some(t.bbox);
            }
        }
        r.targets = Some(outs);
        out.report = r;
    }

    /// `add-target`: the id of the new track (started on the next frame), 0 when refused.
    fn add_target(&self, bbox: BBox) -> u64 {
        let refusal = |why: String| {
            let text = format!("add-target {} refused: {why}", box_text(&bbox));
            self.post(self.warning(gst::LibraryError::Settings, &text));
            0
        };
        if !bbox.is_finite() || bbox.w <= 0.0 || bbox.h <= 0.0 {
            return refusal("not a box of positive size".to_string());
        }
        let added = {
            let mut guard = self.state.lock().unwrap();
            match guard.as_mut().map(|s| s.multi.as_mut()) {
                None => {
                    drop(guard);
                    self.add_before_start(bbox)
                }
                Some(None) => Err("max-targets is 1: use set-target".to_string()),
                Some(Some(m)) => m
                    .targets
                    .add_target(bbox)
                    .inspect(|id| {
                        m.sources.insert(*id, TargetSource::AddTarget);
                    })
                    .map_err(|e| e.to_string()),
            }
        };
        match added {
            Ok(id) => {
                gst::info!(CAT, imp = self, "add-target {:?} -> track {}", bbox, id);
                id
            }
            Err(why) => refusal(why),
        }
    }

    /// `add-target` before the element starts: kept, and added first when it starts. Ids
    /// count from 1 in a started element, so the one returned is the one the track gets.
    fn add_before_start(&self, bbox: BBox) -> Result<u64, String> {
        let max = self.settings.lock().unwrap().max_targets as usize;
        if max <= 1 {
            return Err("max-targets is 1: use set-target (or set max-targets first)".to_string());
        }
        let mut r = self.requests.lock().unwrap();
        if r.early_adds.len() >= max.min(MAX_TARGETS) {
            return Err(format!("max-targets ({max}) boxes are already waiting"));
        }
        r.early_adds.push(bbox);
        Ok(r.early_adds.len() as u64)
    }

    /// `remove-target`: ends track `id` (terminated with the next frame); with max-targets=1,
    /// removing the current track is a reset. False when there is no such track.
    fn remove_target(&self, id: u64) -> bool {
        let mut guard = self.state.lock().unwrap();
        let Some(state) = guard.as_mut() else {
            return false;
        };
        match state.multi.as_mut() {
            Some(m) => {
                m.sources.remove(&id);
                m.targets.remove_target(id)
            }
            None => {
                let current = state.tracker.is_some() && id != 0 && id == state.track_id;
                drop(guard);
                if current {
                    let mut r = self.requests.lock().unwrap();
                    r.reset = true;
                    r.targets.clear();
                }
                current
            }
        }
    }
}

// Output: what a tracked buffer carries and what is posted, with every lock released.
impl SparseTracker {
    fn annotate(
        &self,
        buf: &mut gst::BufferRef,
        info: &gst_video::VideoInfo,
        settings: &Settings,
        report: &FrameReport,
        drag: Option<Drag>,
    ) {
        let (fw, fh) = (info.width(), info.height());
        #[cfg(feature = "analytics")]
        if !report.analytics.is_empty() {
            if let Err(e) = analytics::attach_tracks(buf, &report.analytics, fw, fh) {
                gst::warning!(CAT, imp = self, "cannot add the analytics meta: {}", e);
            }
        }
        if let Some(targets) = &report.targets {
            // a skipped buffer was not tracked: no ROI, nothing drawn (as with one target),
            // unless it repeats the last picture
            if report.carries_boxes() {
                self.annotate_targets(buf, info, settings, targets, drag);
            }
            return;
        }
        // a buffer skipped with nothing to repeat was not searched: no ROI, nothing drawn
        let (bbox, lost_box) = if report.carries_boxes() {
            (report.bbox, report.lost_box)
        } else {
            (None, None)
        };
        if let Some(b) = bbox {
            meta::add_roi(
                buf,
                &RoiOutput {
                    label: &settings.label,
                    rect: meta::roi_rect(&b, fw, fh),
                    track_id: report.track_id,
                    parent_id: report.parent_id,
                    confidence: report.confidence,
                    occlusion: report.occlusion,
                    state: report.status,
                },
            );
        }
        // idle frames (and every frame without draw) pass untouched: no writable map
        if !settings.draw || (bbox.is_none() && lost_box.is_none() && drag.is_none()) {
            return;
        }
        self.draw(buf, info, drag, |vf| {
            let t = overlay::thickness(fw, fh);
            let scale = overlay::label_scale(fw, fh);
            let label_at = |r: &Rect| (r.x0, (r.y0 - 10 * scale - t).max(0));
            if let Some(b) = bbox {
                let r = Rect::covering(&b, fw, fh);
                for c in &report.mask_cells {
                    overlay::fill_rect(vf, Rect::covering(c, fw, fh), &overlay::OCCLUSION);
                }
                overlay::draw_target(vf, r, settings.draw_mask.then_some(report.occlusion));
                if settings.draw_label {
                    let (x, y) = label_at(&r);
                    let text = format!("#{} {:.2}", report.track_id, report.confidence);
                    overlay::text(vf, x, y, scale, &text, &overlay::BOX);
                }
            } else if let Some(b) = lost_box {
                let r = Rect::covering(&b, fw, fh);
                overlay::dashed_outline(vf, r, t, 4 * t, &overlay::LOST);
                if settings.draw_label {
                    let (x, y) = label_at(&r);
                    let text = format!("#{} lost", report.track_id);
                    overlay::text(vf, x, y, scale, &text, &overlay::LOST);
                }
            }
        });
    }

    /// max-targets > 1: one ROI meta per tracked target (id = track id, parent id = the id of
    /// the upstream ROI that last matched it), and each target drawn in its own colour.
    fn annotate_targets(
        &self,
        buf: &mut gst::BufferRef,
        info: &gst_video::VideoInfo,
        settings: &Settings,
        targets: &[TargetOut],
        drag: Option<Drag>,
    ) {
        let (fw, fh) = (info.width(), info.height());
        for t in targets
            .iter()
            .filter(|t| t.status == SparseTrackerState::Tracking)
        {
            meta::add_roi(
                buf,
                &RoiOutput {
                    label: &settings.label,
                    rect: meta::roi_rect(&t.bbox, fw, fh),
                    track_id: t.id,
                    parent_id: t.parent_id,
                    confidence: t.confidence,
                    occlusion: t.occlusion,
                    state: t.status,
                },
            );
        }
        if !settings.draw || (targets.is_empty() && drag.is_none()) {
            return;
        }
        self.draw(buf, info, drag, |vf| {
            let t = overlay::thickness(fw, fh);
            let scale = overlay::label_scale(fw, fh);
            for target in targets {
                let r = Rect::covering(&target.bbox, fw, fh);
                let colour = overlay::track_colour(target.id);
                if target.status == SparseTrackerState::Tracking {
                    overlay::outline(vf, r, t, &colour);
                } else {
                    overlay::dashed_outline(vf, r, t, 4 * t, &colour);
                }
            }
            // labels after every box, so no box is drawn over another track's label
            if settings.draw_label {
                for target in targets {
                    let r = Rect::covering(&target.bbox, fw, fh);
                    let text = if target.status == SparseTrackerState::Tracking {
                        format!("#{} {:.2}", target.id, target.confidence)
                    } else {
                        format!("#{} lost", target.id)
                    };
                    let (x, y) = (r.x0, (r.y0 - 10 * scale - t).max(0));
                    overlay::text(vf, x, y, scale, &text, &overlay::track_colour(target.id));
                }
            }
        });
    }

    /// Maps `buf` writable and runs `paint` on it, then draws the mouse selection `drag`
    /// (`overlay::draw_on`: in place, or row by row for v210 and the like).
    fn draw(
        &self,
        buf: &mut gst::BufferRef,
        info: &gst_video::VideoInfo,
        drag: Option<Drag>,
        paint: impl FnOnce(&mut overlay::Surface),
    ) {
        let Ok(mut vf) = gst_video::VideoFrameRef::from_buffer_ref_writable(buf, info) else {
            gst::warning!(CAT, imp = self, "cannot map buffer writable to draw");
            return;
        };
        let (fw, fh) = (info.width(), info.height());
        let canvas = &mut self.canvas.lock().unwrap();
        let drawn = overlay::draw_on(&mut vf, canvas, |s| {
            paint(s);
            if let Some(d) = drag {
                let r = Rect::corners(d.x0, d.y0, d.x1, d.y1, fw, fh);
                overlay::outline(s, r, 1, &overlay::SELECTION);
            }
        });
        if let Err(e) = drawn {
            gst::warning!(
                CAT,
                imp = self,
                "cannot draw on a {:?} frame: {}",
                info.format(),
                e
            );
        }
    }

    /// Writes the CSV row (switching files when `results-location` changed); the first write
    /// error becomes one warning, and no more rows are written to that file.
    fn write_results(
        &self,
        state: &mut State,
        settings: &Settings,
        times: &BufferTimes,
        out: &mut FrameOutcome,
    ) {
        if let Some(text) = state.switch_results(&settings.results_location) {
            self.refuse(out, gst::ResourceError::OpenWrite, &text);
        }
        let Some(w) = state.results.as_mut() else {
            return;
        };
        let r = &out.report;
        // nothing to be confident about while idle
        let idle_nan = |v: f32| {
            if r.status == SparseTrackerState::Idle {
                f32::NAN
            } else {
                v
            }
        };
        let written = match &r.targets {
            // MOT layout: a row per tracked target, none for a frame without one or skipped
            // (a repeated picture has the rows of the last one)
            Some(_) if !r.carries_boxes() => Ok(()),
            // a track confirmed on this frame first gets the rows of its probation
            Some(targets) => r
                .backfill
                .iter()
                .try_for_each(|row| w.mot_row(row))
                .and_then(|()| {
                    targets
                        .iter()
                        .filter(|t| t.status == SparseTrackerState::Tracking)
                        .try_for_each(|t| {
                            w.mot_row(&MotRow {
                                frame: state.frame,
                                id: t.id,
                                bbox: t.bbox,
                                confidence: t.confidence,
                            })
                        })
                }),
            None => w.row(&ResultsRow {
                frame: state.frame,
                pts: times.pts,
                bbox: r.bbox,
                confidence: idle_nan(r.confidence),
                occlusion: idle_nan(r.occlusion),
                loss_threshold: r.loss_threshold,
                state: r.status,
                skipped: r.skipped,
                track_id: if r.status == SparseTrackerState::Idle {
                    0
                } else {
                    r.track_id
                },
            }),
        };
        if let Err(e) = written {
            state.results = None;
            self.refuse(
                out,
                gst::ResourceError::Write,
                &format!("{e}; no more rows are written"),
            );
        }
    }

    fn post_outcome(
        &self,
        out: FrameOutcome,
        settings: &Settings,
        info: &gst_video::VideoInfo,
        times: &BufferTimes,
        frame: u64,
    ) {
        for w in out.warnings {
            self.post(w);
        }
        let r = &out.report;
        for mut e in out.events {
            e.timestamp = times.pts;
            e.running_time = times.running_time;
            e.stream_time = times.stream_time;
            e.state = match e.kind {
                TrackerEventKind::Acquired
                | TrackerEventKind::Reacquired
                | TrackerEventKind::Relocated => SparseTrackerState::Tracking,
                TrackerEventKind::Lost => SparseTrackerState::Lost,
                TrackerEventKind::Reset | TrackerEventKind::Terminated => SparseTrackerState::Idle,
                // a refusal leaves the target as it was; so do a size change and a failure
                // (after which the element says what it does next)
                _ if r.targets.is_some() => e.state,
                _ => r.status,
            };
            if matches!(
                e.kind,
                TrackerEventKind::Lost | TrackerEventKind::Terminated
            ) {
                // nothing is tracked on this frame (its message has NaN): the last box
                // tracked goes in the last-* fields
                e.last_bbox = e.bbox.take();
            }
            self.post_event(e);
        }
        if settings.post_messages {
            let (frame_width, frame_height) = (info.width(), info.height());
            let m = TrackerMessage {
                timestamp: times.pts,
                stream_time: times.stream_time,
                running_time: times.running_time,
                duration: times.duration,
                frame,
                frame_width,
                frame_height,
                track_id: r.track_id,
                bbox: r.bbox,
                confidence: r.confidence as f64,
                occlusion: r.occlusion as f64,
                loss_threshold: r.loss_threshold as f64,
                state: r.status,
                skipped: r.skipped,
                targets: r.entries(),
            };
            let s: gst::Structure = m.into();
            self.post(gst::message::Element::builder(s).src(&*self.obj()).build());
        }
        self.publish(PublishedStatus {
            state: r.status,
            track_id: r.track_id,
            n_targets: r.n_targets(),
        });
    }

    fn buffer_times(&self, buf: &gst::BufferRef) -> BufferTimes {
        let pts = buf.pts();
        let segment = self.obj().segment();
        let segment = segment.downcast_ref::<gst::ClockTime>();
        BufferTimes {
            pts,
            running_time: segment.and_then(|s| s.to_running_time(pts)),
            stream_time: segment.and_then(|s| s.to_stream_time(pts)),
            duration: buf.duration(),
        }
    }
}

/// The class of our own object-detection Mtds: the `label` (`object` when empty).
#[cfg(feature = "analytics")]
fn class_quark(label: &str) -> glib::Quark {
    glib::Quark::from_str(if label.is_empty() { "object" } else { label })
}

/// The single target of a buffer as a tracking Mtd: tracked (related to the upstream
/// object that seeded it on this buffer, or to an object-detection Mtd of our own) or lost.
#[cfg(feature = "analytics")]
fn single_track_analytics(
    state: &mut State,
    r: &FrameReport,
    times: &BufferTimes,
    settings: &Settings,
) -> Vec<AnalyticsTrack> {
    let od = state.seed_od.take();
    if r.skipped.is_some() {
        return Vec::new();
    }
    let tracked = r.status == SparseTrackerState::Tracking && r.bbox.is_some();
    let bbox = match (r.track_id, r.bbox.or(r.lost_box)) {
        (1.., Some(b)) if r.status != SparseTrackerState::Idle => b,
        _ => return Vec::new(),
    };
    let id = r.track_id;
    let (first_seen, last_seen) = state.track_times.update(id, times.running_time, tracked);
    vec![AnalyticsTrack {
        id,
        bbox,
        confidence: r.confidence.clamp(0.0, 1.0),
        class: class_quark(&settings.label),
        first_seen,
        last_seen,
        lost: !tracked,
        upstream_od: od.filter(|_| tracked),
    }]
}

/// Runs tracker code with panics caught: the element is a library inside someone's pipeline,
/// so a defect in the tracker must cost the track, never the stream.
fn guarded<T>(f: impl FnOnce() -> T) -> Result<T, String> {
    std::panic::catch_unwind(std::panic::AssertUnwindSafe(f)).map_err(|p| {
        p.downcast_ref::<&str>()
            .map(|s| s.to_string())
            .or_else(|| p.downcast_ref::<String>().cloned())
            .unwrap_or_else(|| "unknown panic".to_string())
    })
}

/// The element and the box `(x, y, w, h)` of a `set-target` or `add-target` emission (GLib
/// has checked the four doubles against the signal's declared types before the handler).
fn signal_box(args: &[glib::Value]) -> (super::SparseTracker, BBox) {
    let elem = args[0].get::<super::SparseTracker>().expect("signal arg");
    let v = |i: usize| args[i].get::<f64>().expect("signal arg") as f32;
    (elem, BBox::new(v(1), v(2), v(3), v(4)))
}

#[glib::object_subclass]
impl ObjectSubclass for SparseTracker {
    const NAME: &'static str = "GstSparseTracker";
    type Type = super::SparseTracker;
    type ParentType = gst_video::VideoFilter;
}

impl ObjectImpl for SparseTracker {
    fn properties() -> &'static [glib::ParamSpec] {
        static PROPERTIES: LazyLock<Vec<glib::ParamSpec>> = LazyLock::new(settings::specs);
        PROPERTIES.as_ref()
    }

    fn signals() -> &'static [glib::subclass::Signal] {
        static SIGNALS: LazyLock<Vec<glib::subclass::Signal>> = LazyLock::new(|| {
            vec![
                glib::subclass::Signal::builder("set-target")
                    .param_types([f64::static_type(); 4])
                    .action()
                    .class_handler(|args| {
                        let (elem, bbox) = signal_box(args);
                        elem.imp()
                            .request(Request::new(bbox, TargetSource::SetTarget, 0));
                        None
                    })
                    .build(),
                glib::subclass::Signal::builder("add-target")
                    .param_types([f64::static_type(); 4])
                    .return_type::<u64>()
                    .action()
                    .class_handler(|args| {
                        let (elem, bbox) = signal_box(args);
                        let id = elem.imp().add_target(bbox);
                        Some(id.to_value())
                    })
                    .build(),
                glib::subclass::Signal::builder("remove-target")
                    .param_types([u64::static_type()])
                    .return_type::<bool>()
                    .action()
                    .class_handler(|args| {
                        let elem = args[0].get::<super::SparseTracker>().expect("signal arg");
                        let id = args[1].get::<u64>().expect("signal arg");
                        Some(elem.imp().remove_target(id).to_value())
                    })
                    .build(),
                glib::subclass::Signal::builder("reset")
                    .action()
                    .class_handler(|args| {
                        let elem = args[0].get::<super::SparseTracker>().expect("signal arg");
                        let imp = elem.imp();
                        gst::info!(CAT, imp = imp, "reset requested");
                        let mut r = imp.requests.lock().unwrap();
                        r.reset = true;
                        r.targets.clear();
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
            let text = value
                .get::<Option<String>>()
                .expect("type checked upstream")
                .unwrap_or_default();
            // a box that is not one is refused at the next buffer, like every refused box
            let reqs = match parse_boxes(&text) {
                Ok(boxes) => {
                    gst::info!(CAT, imp = self, "init-box -> {:?}", boxes);
                    self.settings.lock().unwrap().init_box = boxes.clone();
                    init_box_requests(&boxes)
                }
                Err(reason) => vec![Request {
                    target: Target::Unparsable(reason),
                    source: TargetSource::InitBox,
                    parent_id: 0,
                }],
            };
            self.request_all(reqs, true);
            return;
        }
        let checked = {
            let mut s = self.settings.lock().unwrap();
            s.with(name, value).map(|new| {
                *s = new;
                s.strict
            })
        };
        match checked {
            Ok(strict) => {
                gst::info!(CAT, imp = self, "{} -> {:?}", name, value);
                if name == "max-targets" {
                    let n = value.get::<u32>().expect("type checked upstream");
                    if n as usize > MAX_TARGETS {
                        self.refused_setting(
                            strict,
                            &format!(
                                "max-targets={n} is more than the {MAX_TARGETS} targets the element tracks at once: at most {MAX_TARGETS} are tracked"
                            ),
                        );
                    }
                }
            }
            Err(reason) => {
                let strict = self.settings.lock().unwrap().strict;
                self.refused_setting(strict, &reason);
            }
        }
    }

    fn property(&self, _id: usize, pspec: &glib::ParamSpec) -> glib::Value {
        match pspec.name() {
            "state" => self.published.lock().unwrap().state.to_value(),
            "track-id" => self.published.lock().unwrap().track_id.to_value(),
            "n-targets" => self.published.lock().unwrap().n_targets.to_value(),
            "init-box" => {
                settings::format_boxes(&self.settings.lock().unwrap().init_box).to_value()
            }
            name => self.settings.lock().unwrap().get(name),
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
                "Follows one or several targets through video (UAV, visible or infrared) with \
                 sparse coding over positive and negative templates, attaching \
                 region-of-interest meta, writing CSV/MOT results and posting messages",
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
            [gst::PadDirection::Src, gst::PadDirection::Sink]
                .into_iter()
                .map(|dir| {
                    let name = if dir == gst::PadDirection::Src {
                        "src"
                    } else {
                        "sink"
                    };
                    gst::PadTemplate::new(name, dir, gst::PadPresence::Always, &caps)
                        .expect("valid pad template")
                })
                .collect()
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
        // refusals from before the element had a bus (a gst-launch line) are posted now
        for m in std::mem::take(&mut *self.undelivered.lock().unwrap()) {
            let _ = self.obj().post_message(m);
        }
        // rules that two writes broke together are settled here, the same for either order
        let settled = {
            let mut s = self.settings.lock().unwrap();
            s.settle().map(|warnings| (s.clone(), warnings))
        };
        let mut refused = std::mem::take(&mut *self.refused.lock().unwrap());
        let settings = match settled {
            Ok((settings, warnings)) => {
                if !settings.strict {
                    for w in &warnings {
                        self.post(self.warning(gst::LibraryError::Settings, w));
                    }
                }
                refused.extend(warnings);
                settings
            }
            Err(why) => {
                return Err(gst::error_msg!(
                    gst::LibraryError::Settings,
                    ("Invalid tracker settings: {}", why)
                ))
            }
        };
        if settings.strict && !refused.is_empty() {
            return Err(gst::error_msg!(
                gst::LibraryError::Settings,
                ("strict: refused settings: {}", refused.join("; "))
            ));
        }
        let mut state = State::new();
        // the one pool of the element: built here, shared by every tracker
        let params = settings.params();
        let pool = state.pool_for(params.threads);
        let early_adds = std::mem::take(&mut self.requests.lock().unwrap().early_adds);
        let mut add_refusals = Vec::new();
        if settings.max_targets > 1 {
            let mut targets =
                Targets::with_pool(params, settings.targets_config(), pool).map_err(|why| {
                    gst::error_msg!(
                        gst::LibraryError::Settings,
                        ("Invalid tracker settings: {}", why)
                    )
                })?;
            let mut sources = HashMap::new();
            // add-target before start: first, so they get the ids the signal returned
            for b in early_adds {
                match targets.add_target(b) {
                    Ok(id) => {
                        sources.insert(id, TargetSource::AddTarget);
                    }
                    Err(e) => add_refusals.push(format!(
                        "add-target {} (before start) refused: {e}",
                        box_text(&b)
                    )),
                }
            }
            state.multi = Some(Multi {
                targets,
                sources,
                seen: HashMap::new(),
                started_by: HashMap::new(),
                probation: HashMap::new(),
            });
        } else {
            add_refusals.extend(early_adds.iter().map(|b| {
                format!(
                    "add-target {} (before start) refused: max-targets is 1: use set-target",
                    box_text(b)
                )
            }));
        }
        let results_error = state.switch_results(&settings.results_location);
        if settings.strict {
            if let Some(text) = add_refusals.first().or(results_error.as_ref()) {
                return Err(gst::error_msg!(
                    gst::ResourceError::Settings,
                    ("strict: {}", text)
                ));
            }
        }
        *self.state.lock().unwrap() = Some(state);
        if let Some(text) = results_error {
            self.post(self.warning(gst::ResourceError::OpenWrite, &text));
        }
        for text in add_refusals {
            self.post(self.warning(gst::LibraryError::Settings, &text));
        }
        {
            // a set-target (or a refused init-box) from before start is kept; otherwise
            // init-box applies
            let mut r = self.requests.lock().unwrap();
            r.reset = false;
            r.drag = None;
            if r.targets.is_empty() {
                r.targets = init_box_requests(&settings.init_box);
            }
        }
        self.publish(PublishedStatus::default());
        gst::info!(CAT, imp = self, "started");
        Ok(())
    }

    fn stop(&self) -> Result<(), gst::ErrorMessage> {
        self.refused.lock().unwrap().clear();
        // rows are flushed as they are written: dropping the state closes the CSV
        self.state.lock().unwrap().take();
        self.settings.lock().unwrap().started = false;
        self.publish(PublishedStatus::default());
        gst::info!(CAT, imp = self, "stopped");
        Ok(())
    }

    fn sink_event(&self, event: gst::Event) -> bool {
        let mut reset = None;
        match event.view() {
            gst::EventView::Segment(_) => {
                // timestamps of a new segment are not comparable with the last one's; a
                // segment follows every FLUSH_STOP and STREAM_START before any buffer, so
                // this one reset covers flushes, seeks and new streams
                if let Some(state) = self.state.lock().unwrap().as_mut() {
                    state.last_pts = None;
                    state.last_picture.clear();
                }
            }
            gst::EventView::FlushStop(_) => {
                let init_box = self.settings.lock().unwrap().init_box.clone();
                if let Some(state) = self.state.lock().unwrap().as_mut() {
                    // policy: re-initialise from the last reported box (same track id), or from
                    // init-box when there is none; no motion prior crosses the flush
                    let multi_tracks = state.multi.as_ref().map(|m| !m.targets.is_empty());
                    if multi_tracks == Some(true) {
                        // every track is rebuilt at its box (a lost one where last tracked)
                        if let Some(m) = state.multi.as_mut() {
                            m.targets.reinitialise(1.0, 1.0);
                        }
                    }
                    state.reinit = match state.last_box {
                        _ if multi_tracks == Some(true) => Vec::new(),
                        Some(bbox) if state.tracker.is_some() => {
                            vec![Request::new(bbox, TargetSource::Flush, state.parent_id)]
                        }
                        _ => init_box_requests(&init_box),
                    };
                    gst::info!(CAT, imp = self, "flush: re-init request {:?}", state.reinit);
                }
            }
            gst::EventView::StreamStart(ss) => {
                let id = ss.stream_id().to_string();
                let init_box = self.settings.lock().unwrap().init_box.clone();
                if let Some(state) = self.state.lock().unwrap().as_mut() {
                    if state.stream_id.as_deref().is_some_and(|old| old != id) {
                        gst::info!(CAT, imp = self, "new stream {}: reset", id);
                        reset = Some(state.event(TrackerEventKind::Reset));
                        state.go_idle();
                        state.reinit = init_box_requests(&init_box);
                        state.upstream = Upstream::Unknown;
                    }
                    state.stream_id = Some(id);
                }
            }
            gst::EventView::Eos(_) => self.end_of_stream(),
            _ => (),
        }
        if let Some(e) = reset {
            self.post_event(e);
            self.publish(PublishedStatus::default());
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
            let mut r = self.requests.lock().unwrap();
            (
                std::mem::take(&mut r.targets),
                std::mem::take(&mut r.reset),
                r.drag,
            )
        };
        let times = self.buffer_times(buf);
        let known = self.state.lock().unwrap().as_ref().map(|s| s.upstream);
        let upstream = match known {
            Some(Upstream::Unknown) => {
                // asked without our locks held: the query travels upstream
                let u = self.query_upstream();
                gst::debug!(CAT, imp = self, "upstream: {:?}", u);
                if let Some(s) = self.state.lock().unwrap().as_mut() {
                    s.upstream = u;
                }
                u
            }
            Some(u) => u,
            None => return Err(gst::FlowError::Flushing),
        };
        let late = self.is_late(&settings, upstream, &times);

        let (outcome, info, frame) = {
            let mut guard = self.state.lock().unwrap();
            let state = guard.as_mut().ok_or(gst::FlowError::Flushing)?;
            let mut outcome =
                self.track_buffer(state, &settings, buf, pending, reset, late, &times)?;
            if outcome.report.skipped.is_none() {
                state.last_report = Some(outcome.report.clone());
            }
            state.tracked_any |= outcome
                .events
                .iter()
                .any(|e| e.kind == TrackerEventKind::Acquired);
            self.write_results(state, &settings, &times, &mut outcome);
            let info = state.info.clone().ok_or(gst::FlowError::NotNegotiated)?;
            (outcome, info, state.frame)
        };
        self.annotate(buf, &info, &settings, &outcome.report, drag);
        let fatal = outcome.fatal.clone();
        self.post_outcome(outcome, &settings, &info, &times, frame);
        if let Some(text) = fatal {
            gst::element_imp_error!(self, gst::LibraryError::Settings, ("strict: {}", text));
            return Err(gst::FlowError::Error);
        }
        Ok(gst::FlowSuccess::Ok)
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
        let (nw, nh) = (in_info.width(), in_info.height());
        let mut event = None;
        let was_interlaced;
        {
            let mut guard = self.state.lock().unwrap();
            let state = guard
                .as_mut()
                .ok_or_else(|| gst::loggable_error!(CAT, "set_info before start"))?;
            let old = state.frame_size();
            was_interlaced = state.info.as_ref().is_some_and(|i| i.is_interlaced());
            let multi_tracks = state.multi.as_ref().is_some_and(|m| !m.targets.is_empty());
            let resized = state.info.is_some() && old != (nw, nh);
            let (ow, oh) = old;
            let (sx, sy) = (nw as f32 / ow.max(1) as f32, nh as f32 / oh.max(1) as f32);
            if let (true, Some(m)) = (resized, &mut state.multi) {
                // every last-tracked box, also of a track removed since the last frame (its
                // `terminated` event, posted with the next frame, gives it in the new size)
                for b in m.seen.values_mut() {
                    *b = b.scaled(sx, sy).clamp_to(nw as f32, nh as f32);
                }
            }
            if resized && multi_tracks {
                if let Some(m) = state.multi.as_mut() {
                    m.targets.reinitialise(sx, sy);
                }
                state.info = Some(in_info.clone());
                let mut e = state.event(TrackerEventKind::Resized);
                e.old_frame_size = Some((ow, oh));
                event = Some(e);
            } else if resized && state.status != SparseTrackerState::Idle {
                // the tracker is re-initialised at the scaled box on the next frame
                if let Some(b) = state.last_box {
                    state.last_box = Some(b.scaled(sx, sy).clamp_to(nw as f32, nh as f32));
                }
                if let Some(t) = &state.tracker {
                    let b = state.last_box.unwrap_or_else(|| t.bbox());
                    state.reinit = vec![Request::new(b, TargetSource::Resize, state.parent_id)];
                }
                state.info = Some(in_info.clone());
                let mut e = state.event(TrackerEventKind::Resized);
                e.old_frame_size = Some((ow, oh));
                event = Some(e);
            }
            // the frame interval of the new rate is set with the next buffer
            // (`buffer_interval`)
            state.info = Some(in_info.clone());
            if old != (nw, nh) {
                // its boxes are in the old geometry: nothing to repeat on a GAP buffer
                state.last_report = None;
                state.last_picture.clear();
            }
        }
        self.requests.lock().unwrap().frame_size = Some((nw, nh));
        if let Some(e) = event {
            self.post_event(e);
        }
        if in_info.is_interlaced() && !was_interlaced {
            // tracked on one field (frame::top_field), which halves the vertical detail:
            // the user should know, and that a real deinterlacer does better
            let mode = in_info.interlace_mode().to_str();
            self.post(self.warning(
                gst::StreamError::Format,
                &format!(
                    "interlaced video (interlace-mode={mode}): each interlaced frame is tracked \
                     on its top field, lines doubled, as a moving target's two fields comb the \
                     frame; put deinterlace before sparsetracker for the full picture"
                ),
            ));
        }
        self.parent_set_info(incaps, in_info, outcaps, out_info)
    }
}
