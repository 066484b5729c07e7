// SPDX-License-Identifier: MIT OR Apache-2.0
//! The per-stream engine of `sparsetracker`: everything between "buffer digested" and
//! "report ready", in plain Rust (no GStreamer type). `imp.rs` reads a buffer into a
//! [`FrameInput`] (the picture, the requests, the upstream detections, the times) and
//! [`Engine::on_frame`] answers with the [`FrameReport`]: every target, the events and the
//! refusals, as values that `imp.rs` turns into metas, drawing, CSV rows and messages.
//!
//! There is one engine for one target or many: the multi-target manager ([`Targets`]).
//! `max-targets = 1` is one of its configurations ([`Engine::single`]): a new target replaces
//! the running one, upstream detections only seed while no track runs, and a lost track
//! searches until it is replaced (no timeout, no probation).

use std::collections::HashMap;
use std::sync::Arc;

use super::frame::LastPicture;
use super::meta::MotRow;
use super::{
    EnumNick, SkipReason, SparseTrackerState, TargetSource, TrackerEvent, TrackerEventKind,
};
use crate::tracking::params::frame_interval_for_gap;
use crate::tracking::targets::{
    Detection, DetectionCounts, EventKind, FrameTimes, TargetState, Targets, TargetsConfig,
    TargetsError, TerminateReason, TrackReport, TrackSource, MAX_TARGETS,
};
use crate::tracking::{
    build_pool, BBox, LumaView, TrackOutput, TrackerError, TrackerParams, MIN_FRAME_SIDE,
};

/// What a request asks to track: a box, or `init-box` text that is not one (refused at the
/// next buffer, through the same path as every other refused box).
#[derive(Debug, Clone)]
pub(crate) enum Target {
    Box(BBox),
    Unparsable(String),
}

/// A new target asked by the user (property, signal, mouse), taken at the next buffer.
#[derive(Debug, Clone)]
pub(crate) struct Request {
    pub target: Target,
    pub source: TargetSource,
}

impl Request {
    pub fn new(bbox: BBox, source: TargetSource) -> Self {
        Request {
            target: Target::Box(bbox),
            source,
        }
    }
}

/// The requests of an `init-box` value, one a box.
pub(crate) fn init_box_requests(boxes: &[BBox]) -> Vec<Request> {
    boxes
        .iter()
        .map(|b| Request::new(*b, TargetSource::InitBox))
        .collect()
}

/// "900,10,50,50"
pub(crate) fn box_text(b: &BBox) -> String {
    format!("{},{},{},{}", b.x, b.y, b.w, b.h)
}

/// Something the application should be told, beside the events.
#[derive(Debug, Clone, PartialEq)]
pub(crate) enum Notice {
    /// What the user asked for was refused: a warning, or with `strict` the error that stops
    /// the stream.
    Refused(String),
    /// A box partly outside the frame is tracked clamped (a warning).
    Clamped(String),
    /// The tracker failed inside (a defect; a warning).
    Failed(String),
}

/// What the buffer holds for the tracker.
pub(crate) enum Picture<'p, 'a> {
    /// Passed on untracked, for this reason.
    Skipped(SkipReason),
    /// The frame's luma (or grey) plane.
    Frame(&'p LumaView<'a>),
}

/// One buffer, digested.
pub(crate) struct FrameInput<'p, 'a> {
    pub picture: Picture<'p, 'a>,
    /// The buffer is flagged DISCONT: the gap to the last one means nothing.
    pub discont: bool,
    /// Its PTS, ns.
    pub pts: Option<u64>,
    /// New targets asked since the last buffer, in the order asked.
    pub requests: Vec<Request>,
    /// The reset signal was emitted since the last buffer.
    pub reset: bool,
    /// Upstream ROI metas, then (GstAnalytics builds) object-detection Mtds.
    pub detections: Vec<Detection>,
    /// Detections at or past this index are object-detection Mtds.
    pub n_rois: usize,
    pub times: FrameTimes,
    /// The interval of the caps' frame rate; `None` when the element does not adapt the
    /// interval (preset `paper`, or set by hand).
    pub rate_interval: Option<f32>,
    /// Whether to adapt the interval at all (see `Settings::interval_rule`).
    pub adapt_interval: bool,
    pub skip_repeats: bool,
    /// Report each tracked target's occluded cells (drawing the mask).
    pub mask_cells: bool,
    /// Test-only fault injection: the tracker panics on this buffer.
    pub inject_fault: bool,
}

/// One reported target of a frame (tentative tracks are not reported).
#[derive(Debug, Clone, PartialEq)]
pub(crate) struct TargetResult {
    pub id: u64,
    /// Tracking or lost.
    pub state: SparseTrackerState,
    /// Clamped to the frame; while lost, where it was last tracked.
    pub bbox: BBox,
    pub confidence: f32,
    pub occlusion: f32,
    /// The confidence under which a frame counts towards loss (NaN without a tracker).
    pub loss_threshold: f32,
    /// The id of the upstream ROI that started or last matched it, 0 otherwise.
    pub parent_id: i32,
    /// Occluded template cells in frame pixels, filled only when drawing the mask.
    pub mask_cells: Vec<BBox>,
    /// From the detection that started or last matched it (a class quark).
    pub class: Option<u32>,
    /// The index in this frame's detections of the one matched to it.
    pub matched: Option<usize>,
    /// Running times of its first frame and of the last one it was tracked or matched, ns.
    pub first_seen: Option<u64>,
    pub last_seen: Option<u64>,
    /// The tracker's own output on the frame it was last tracked (`None` without a tracker).
    pub output: Option<TrackOutput>,
}

impl TargetResult {
    pub fn tracking(&self) -> bool {
        self.state == SparseTrackerState::Tracking
    }
}

/// The result for one buffer.
#[derive(Debug, Clone, Default)]
pub(crate) struct FrameReport {
    /// Buffer number since the element started, from 1.
    pub frame: u64,
    /// Every reported target, by id.
    pub targets: Vec<TargetResult>,
    pub skipped: Option<SkipReason>,
    /// The report of the last tracked buffer, carried by one that repeats its picture.
    pub repeat: bool,
    /// MOT rows of tracks confirmed on this frame, for the frames they were tentative.
    pub backfill: Vec<MotRow>,
    /// What became of the frame's detections.
    pub detections: DetectionCounts,
    /// The frame interval the tracker used, when the element set it.
    pub interval: Option<f32>,
    pub events: Vec<TrackerEvent>,
    pub notices: Vec<Notice>,
}

impl FrameReport {
    /// One line for the debug log: what was tracked and what became of the detections.
    pub fn summary(&self) -> String {
        let c = self.detections;
        let targets: Vec<_> = (self.targets.iter())
            .map(|t| (t.id, t.state.nick(), t.bbox, t.confidence, t.occlusion))
            .collect();
        format!(
            "frame {}: skipped {:?}, interval {:?}, detections {} ({} used, {} ignored, {} capped), targets {:?}",
            self.frame, self.skipped, self.interval, c.given, c.used, c.ignored, c.capped, targets
        )
    }

    /// The target the single-target fields describe: the first tracked one (by id), else
    /// the first lost one.
    pub fn first(&self) -> Option<&TargetResult> {
        self.targets
            .iter()
            .find(|t| t.tracking())
            .or_else(|| self.targets.first())
    }

    pub fn state(&self) -> SparseTrackerState {
        self.first().map_or(SparseTrackerState::Idle, |t| t.state)
    }

    pub fn track_id(&self) -> u64 {
        self.first().map_or(0, |t| t.id)
    }

    /// The first target's box while it is tracked.
    pub fn bbox(&self) -> Option<BBox> {
        self.first().filter(|t| t.tracking()).map(|t| t.bbox)
    }

    /// Whether the buffer carries this report's boxes (ROI metas, drawing, MOT rows): it was
    /// tracked, or it repeats the last tracked picture. A buffer skipped with nothing to
    /// repeat carries none, whatever its tracks' state.
    pub fn carries_boxes(&self) -> bool {
        self.skipped.is_none() || self.repeat
    }

    /// This report for a buffer that repeats its picture: the same boxes and states, related
    /// to no upstream object (those of the earlier buffer are not in this one's meta).
    fn repeated(&self, frame: u64, reason: SkipReason) -> Self {
        let mut r = self.clone();
        r.frame = frame;
        r.repeat = true;
        r.skipped = Some(reason);
        r.backfill.clear();
        r.events.clear();
        r.notices.clear();
        r.detections = DetectionCounts::default();
        for t in &mut r.targets {
            t.matched = None;
        }
        r
    }
}

impl TrackerEvent {
    /// The state after the event, where its kind says it, and for `lost` and `terminated`
    /// the last box tracked in the last-* fields (nothing is tracked on that frame: its
    /// message has NaN).
    fn settled(mut self) -> Self {
        self.state = match self.kind {
            TrackerEventKind::Acquired
            | TrackerEventKind::Reacquired
            | TrackerEventKind::Relocated => SparseTrackerState::Tracking,
            TrackerEventKind::Lost => SparseTrackerState::Lost,
            TrackerEventKind::Reset | TrackerEventKind::Terminated => SparseTrackerState::Idle,
            // a refusal leaves the target as it was; so do a size change and a failure
            // (after which the element says what it does next)
            _ => self.state,
        };
        if matches!(
            self.kind,
            TrackerEventKind::Lost | TrackerEventKind::Terminated
        ) {
            self.last_bbox = self.bbox.take();
        }
        self
    }
}

/// Message fields hold track ids as int (the single-target type); ids past i32::MAX saturate.
fn id_i32(id: u64) -> i32 {
    i32::try_from(id).unwrap_or(i32::MAX)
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
    let clamped = outside.then(|| {
        format!(
            "{source} {text} lies partly outside the {w}x{h} frame: tracking the part inside, {}",
            box_text(&c)
        )
    });
    Ok(Checked { bbox: b, clamped })
}

/// Events and notices of one buffer, gathered as it goes.
#[derive(Default)]
struct Said {
    events: Vec<TrackerEvent>,
    notices: Vec<Notice>,
}

/// The per-stream engine. See the [module docs](self).
pub(crate) struct Engine {
    targets: Targets,
    /// `max-targets = 1`: a new target replaces the running one and detections only seed.
    single: bool,
    frame: u64,
    frame_size: (u32, u32),
    /// Why the next frame rebuilds every track at its box (flush, resize, recovery).
    restart: Option<TargetSource>,
    /// init-box again after a flush or a new stream with no track running.
    reinit: Vec<Request>,
    /// Requests that arrived on a skipped buffer, kept for the first tracked one.
    deferred: Vec<Request>,
    /// What asked for tracks not acquired yet (add-target, set-target, init-box, mouse).
    sources: HashMap<u64, TargetSource>,
    /// Where each track was last tracked: a lost one is drawn there, a terminated one
    /// reported there.
    seen: HashMap<u64, BBox>,
    /// What kind of upstream detection started each track a detection started.
    started_by: HashMap<u64, TargetSource>,
    /// The boxes of each tentative track, written to the MOT file once it is confirmed.
    probation: HashMap<u64, Vec<MotRow>>,
    /// The report of the last tracked buffer, repeated on GAP buffers; `None` after a reset
    /// or a size change.
    last_report: Option<FrameReport>,
    /// The samples of the last tracked picture, for `skip-repeats`.
    last_picture: LastPicture,
    /// The PTS of the last buffer given to the tracker, ns, for the gap to the next one.
    last_pts: Option<u64>,
    tracked_any: bool,
}

impl Engine {
    /// An engine with no target. `pool` runs every tracker (`None`: rayon's shared pool).
    pub fn new(
        params: TrackerParams,
        config: TargetsConfig,
        pool: Option<Arc<rayon::ThreadPool>>,
    ) -> Result<Self, TargetsError> {
        let single = config.max_targets <= 1;
        Ok(Engine {
            targets: Targets::with_pool(params, config, pool)?,
            single,
            frame: 0,
            frame_size: (0, 0),
            restart: None,
            reinit: Vec::new(),
            deferred: Vec::new(),
            sources: HashMap::new(),
            seen: HashMap::new(),
            started_by: HashMap::new(),
            probation: HashMap::new(),
            last_report: None,
            last_picture: LastPicture::default(),
            last_pts: None,
            tracked_any: false,
        })
    }

    /// [`new`](Self::new) on a pool of `params.threads` workers (0: rayon's shared pool),
    /// and the warning to give when that pool cannot be started (the trackers then run on
    /// the shared pool, with the same boxes).
    pub fn with_threads(
        params: TrackerParams,
        config: TargetsConfig,
    ) -> Result<(Self, Option<String>), TargetsError> {
        let (pool, warning) = match params.threads {
            0 => (None, None),
            n => match build_pool(n) {
                Ok(p) => (Some(Arc::new(p)), None),
                Err(e) => (
                    None,
                    Some(format!(
                        "could not start {n} worker threads ({e}): tracking on the shared pool"
                    )),
                ),
            },
        };
        Ok((Self::new(params, config, pool)?, warning))
    }

    /// `config` as the element runs it with one target (`max-targets = 1`): an upstream
    /// detection seeds it at once, and a lost target searches until it is replaced (no
    /// detector is there to bring it back). Several targets keep `config` as it is.
    pub fn targets_config(config: TargetsConfig) -> TargetsConfig {
        if config.max_targets > 1 {
            return config;
        }
        TargetsConfig {
            probation_frames: 0,
            lost_timeout: None,
            max_missed_detections: None,
            ..config
        }
    }

    /// An engine for one target with the element's default target settings, its trackers on
    /// the current rayon pool: what the core evaluation drives (`crate::core_run`).
    pub fn one_target(params: TrackerParams) -> Result<Self, TargetsError> {
        let config = TargetsConfig {
            restart_lost_on_reinit: true,
            ..TargetsConfig::default()
        };
        Self::new(params, Self::targets_config(config), None)
    }

    /// One target at a time (`max-targets = 1`).
    pub fn single(&self) -> bool {
        self.single
    }

    /// Buffers seen since the element started.
    pub fn frame(&self) -> u64 {
        self.frame
    }

    /// Whether any target was accepted since the element started.
    pub fn tracked_any(&self) -> bool {
        self.tracked_any
    }

    /// Whether a track runs (tracking or lost).
    pub fn running(&self) -> bool {
        !self.targets.is_empty()
    }

    /// New tracker parameters (a property written while running): for the targets started
    /// from now on.
    pub fn set_params(&mut self, params: TrackerParams) -> Result<(), String> {
        self.targets.set_params(params).map_err(|e| e.to_string())
    }

    /// `add-target`: the id of the new track (started on the next frame). With one target,
    /// it replaces the running one.
    pub fn add_target(&mut self, bbox: BBox) -> Result<u64, String> {
        if self.single {
            self.replace_running();
        }
        let id = self.targets.add_target(bbox).map_err(|e| e.to_string())?;
        self.sources.insert(id, TargetSource::AddTarget);
        Ok(id)
    }

    /// `remove-target`: ends track `id` (terminated with the next frame). False when there
    /// is no such track.
    pub fn remove_target(&mut self, id: u64) -> bool {
        self.sources.remove(&id);
        self.targets.remove_target(id)
    }

    /// The running track (or the one asked for) makes way for a new one.
    fn replace_running(&mut self) {
        for t in self.targets.tracks() {
            self.targets.remove_target(t.id);
        }
        for id in std::mem::take(&mut self.sources).into_keys() {
            self.targets.remove_target(id);
        }
    }

    /// Drops every track (reset signal, new stream); ids are not given again until the
    /// element stops, so that no two objects share one in a results file.
    fn go_idle(&mut self) {
        self.targets.clear();
        self.restart = None;
        self.reinit.clear();
        self.deferred.clear();
        self.sources.clear();
        self.seen.clear();
        self.started_by.clear();
        self.probation.clear();
        self.last_report = None;
        self.last_picture.clear();
    }

    /// An event about the frame's first target (the single-target fields), as it stands.
    fn event(&self, kind: TrackerEventKind) -> TrackerEvent {
        let mut e = TrackerEvent::new(kind);
        e.frame = self.frame;
        (e.frame_width, e.frame_height) = self.frame_size;
        if let Some(t) = self.last_report.as_ref().and_then(FrameReport::first) {
            e.track_id = t.id;
            e.state = t.state;
            e.parent_id = t.parent_id;
            e.bbox = self.seen.get(&t.id).copied().or(Some(t.bbox));
        }
        e
    }

    /// A new stream: every track goes, and init-box applies again. The `reset` event.
    pub fn new_stream(&mut self, init_box: &[BBox]) -> TrackerEvent {
        let e = self.event(TrackerEventKind::Reset);
        self.go_idle();
        self.reinit = init_box_requests(init_box);
        self.last_pts = None;
        e.settled()
    }

    /// A flushing seek: every track restarts at its box on the next frame (same id, no
    /// motion prior across the flush), or init-box applies again when none runs.
    pub fn flush(&mut self, init_box: &[BBox]) {
        if self.targets.is_empty() {
            self.reinit = init_box_requests(init_box);
        } else {
            self.targets.reinitialise(1.0, 1.0);
            self.restart = Some(TargetSource::Flush);
            self.reinit.clear();
        }
    }

    /// A new segment: its timestamps are not comparable with the last one's.
    pub fn new_segment(&mut self) {
        self.last_pts = None;
        self.last_picture.clear();
    }

    /// The negotiated frame size; on a change, every track restarts at its box scaled (the
    /// `resized` event, when a track runs).
    pub fn resize(&mut self, w: u32, h: u32) -> Option<TrackerEvent> {
        let (ow, oh) = self.frame_size;
        if (ow, oh) == (w, h) {
            return None;
        }
        self.frame_size = (w, h);
        let mut e = self.event(TrackerEventKind::Resized);
        e.old_frame_size = Some((ow, oh));
        // its boxes are in the old geometry: nothing to repeat on a GAP buffer
        self.last_report = None;
        self.last_picture.clear();
        if (ow, oh) == (0, 0) {
            return None;
        }
        let (sx, sy) = (w as f32 / ow as f32, h as f32 / oh as f32);
        // every last-tracked box, also of a track removed since the last frame (its
        // `terminated` event, posted with the next frame, gives it in the new size)
        for b in self.seen.values_mut() {
            *b = b.scaled(sx, sy).clamp_to(w as f32, h as f32);
        }
        if self.targets.is_empty() {
            return None;
        }
        self.targets.reinitialise(sx, sy);
        self.restart = Some(TargetSource::Resize);
        e.bbox = e
            .bbox
            .map(|b| b.scaled(sx, sy).clamp_to(w as f32, h as f32));
        Some(e)
    }

    /// One buffer through the tracker.
    pub fn on_frame(&mut self, input: FrameInput<'_, '_>) -> FrameReport {
        let mut r = self.frame_report(input);
        r.events = r.events.into_iter().map(TrackerEvent::settled).collect();
        r
    }

    fn frame_report(&mut self, mut input: FrameInput<'_, '_>) -> FrameReport {
        self.frame += 1;
        let mut said = Said::default();
        if input.reset {
            let e = self.event(TrackerEventKind::Reset);
            self.go_idle();
            said.events.push(e);
        }
        let mut requests = std::mem::take(&mut input.requests);
        if requests.is_empty() {
            requests = std::mem::take(&mut self.deferred);
        }
        if requests.is_empty() {
            requests = std::mem::take(&mut self.reinit);
        }
        // nothing of a skipped buffer (a decoder's concealed frame, a repeated one, or too
        // late on a live source) reaches the tracker; a request that lands on it waits for
        // the next one
        let luma = match input.picture {
            Picture::Skipped(reason) => return self.skip(reason, requests, said),
            Picture::Frame(luma) => luma,
        };
        if input.skip_repeats {
            // a repeat of the picture the last boxes were found in, with a track running and
            // nothing new asked of this buffer: as a GAP buffer. Tracking it would show the
            // motion model a target that stops, then jumps. A DISCONT buffer is tracked,
            // since the gap to the next one could not be counted across it.
            let repeat = self.running()
                && requests.is_empty()
                && self.last_report.is_some()
                && !input.discont
                && self.last_picture.repeats(luma);
            if repeat {
                return self.skip(SkipReason::Repeat, requests, said);
            }
            self.last_picture.keep(luma);
        } else {
            // nothing kept while off: a picture kept before is not the last tracked one
            self.last_picture.clear();
        }
        // the time since the last tracked buffer sets how far the target's shape may move
        let last = std::mem::replace(&mut self.last_pts, input.pts);
        let gap = match (input.pts, last) {
            _ if input.discont => None,
            (Some(now), Some(before)) if now > before => Some((now - before) as f64 * 1e-9),
            _ => None,
        };
        let interval = input
            .adapt_interval
            .then(|| gap.and_then(frame_interval_for_gap).or(input.rate_interval))
            .flatten();
        if let Some(k) = interval {
            self.targets.set_frame_interval(k);
        }
        let mut report = self.track(luma, requests, &input, said);
        report.interval = interval;
        self.last_report = Some(report.clone());
        report
    }

    /// Passes a buffer on untracked: the last tracked buffer's report when `reason` repeats
    /// its picture, otherwise every target as it stands, where it was last tracked.
    fn skip(&mut self, reason: SkipReason, requests: Vec<Request>, said: Said) -> FrameReport {
        let mut r = match &self.last_report {
            Some(last) if requests.is_empty() && reason.repeats_last() => {
                last.repeated(self.frame, reason)
            }
            _ => FrameReport {
                frame: self.frame,
                targets: self.untracked(),
                skipped: Some(reason),
                ..FrameReport::default()
            },
        };
        self.deferred = requests;
        r.events.extend(said.events);
        r.notices.extend(said.notices);
        r
    }

    /// The targets of a frame no tracker ran on: each with its state, where it was last
    /// tracked, as sure as it was there.
    fn untracked(&self) -> Vec<TargetResult> {
        let last = self.last_report.as_ref();
        self.targets
            .tracks()
            .iter()
            .filter(|t| t.state != TargetState::Tentative)
            .map(|t| {
                let before = last.and_then(|r| r.targets.iter().find(|o| o.id == t.id));
                let seen = self.seen.get(&t.id).copied();
                TargetResult {
                    id: t.id,
                    // no box to stand for the track (none tracked yet in this geometry): it
                    // is not reported tracking
                    state: if t.state == TargetState::Tracking && seen.is_some() {
                        SparseTrackerState::Tracking
                    } else {
                        SparseTrackerState::Lost
                    },
                    bbox: seen.unwrap_or(t.bbox),
                    confidence: before.map_or(0.0, |o| o.confidence),
                    occlusion: before.map_or(0.0, |o| o.occlusion),
                    loss_threshold: before.map_or(f32::NAN, |o| o.loss_threshold),
                    parent_id: t.upstream_id.map_or(0, id_i32),
                    mask_cells: Vec::new(),
                    class: t.class,
                    matched: None,
                    first_seen: t.first_seen,
                    last_seen: t.last_seen,
                    output: before.and_then(|o| o.output),
                }
            })
            .collect()
    }

    /// The request a single-target engine takes: the last one asked, or the first box of an
    /// `init-box` list (whose other boxes need max-targets > 1).
    fn single_request(&self, mut requests: Vec<Request>, said: &mut Said) -> Vec<Request> {
        let all_init_box =
            requests.len() > 1 && requests.iter().all(|r| r.source == TargetSource::InitBox);
        if !all_init_box {
            return requests.pop().into_iter().collect();
        }
        said.notices.push(Notice::Refused(format!(
            "init-box gives {} boxes but max-targets is 1: only the first is tracked (set max-targets={} to track them all)",
            requests.len(),
            requests.len()
        )));
        requests.truncate(1);
        requests
    }

    /// Set-target, init-box and the mouse add targets, each box checked as for one.
    fn add_requests(&mut self, requests: Vec<Request>, said: &mut Said) {
        let (w, h) = self.frame_size;
        for req in requests {
            let min = self.targets.params().min_box_size;
            let checked = check_target(&req, w, h, min);
            if self.single && checked.is_ok() {
                self.replace_running();
            }
            let added = checked.and_then(|c| {
                let id = self.targets.add_target(c.bbox).map_err(|e| {
                    format!("{} {} refused: {e}", req.source.nick(), box_text(&c.bbox))
                })?;
                Ok((id, c.clamped))
            });
            match added {
                Ok((id, clamped)) => {
                    self.sources.insert(id, req.source);
                    said.notices.extend(clamped.map(Notice::Clamped));
                }
                Err(reason) => {
                    let mut e = self.event(TrackerEventKind::InitRejected);
                    e.track_id = 0;
                    if let Target::Box(b) = &req.target {
                        e.bbox = Some(*b);
                    }
                    e.source = Some(req.source);
                    e.reason = Some(reason.clone());
                    said.events.push(e);
                    said.notices.push(Notice::Refused(reason));
                }
            }
        }
    }

    /// The frame through the manager, and its report.
    fn track(
        &mut self,
        luma: &LumaView<'_>,
        requests: Vec<Request>,
        input: &FrameInput<'_, '_>,
        mut said: Said,
    ) -> FrameReport {
        let requests = if self.single {
            self.single_request(requests, &mut said)
        } else {
            requests
        };
        let asked = !requests.is_empty();
        self.add_requests(requests, &mut said);
        // with one target, an upstream detection only seeds while nothing runs
        let seeding = !self.single || (!asked && self.targets.is_empty());
        let detections = if seeding { &input.detections[..] } else { &[] };
        let restart = self.restart.take();
        let restarting: Vec<u64> = match restart {
            Some(_) => self.targets.tracks().iter().map(|t| t.id).collect(),
            None => Vec::new(),
        };
        let (fault, frame) = (input.inject_fault, self.frame);
        let targets = &mut self.targets;
        let update = guarded(|| {
            if fault {
                panic!("fault injected at frame {frame}");
            }
            targets.update(luma, detections, input.times)
        });
        match update {
            Ok(update) => {
                let mut r = self.absorb(update, input, restart.map(|s| (s, restarting)), said);
                r.frame = self.frame;
                r
            }
            Err(panic) => self.failed(panic, asked || restart.is_some(), said),
        }
    }

    /// The tracker panicked (a defect: it must not happen). The buffer is reported skipped
    /// (`tracker-failed`), and every track restarts from its last good box on the next frame
    /// (same id, acquired from `recovery`); a panic on a frame that starts or restarts tracks
    /// leaves the element idle, as there is nothing to fall back on.
    fn failed(&mut self, panic: String, starting: bool, mut said: Said) -> FrameReport {
        let mut e = self.event(TrackerEventKind::Error);
        e.reason = Some(panic.clone());
        // reported as a skipped buffer: every track as it stood, where last tracked
        let mut targets = self.untracked();
        if starting {
            self.go_idle();
            targets.clear();
            e.state = SparseTrackerState::Idle;
            said.notices.push(Notice::Failed(format!(
                "Tracker failed, track dropped: {panic}"
            )));
        } else {
            self.targets.reinitialise(1.0, 1.0);
            self.restart = Some(TargetSource::Recovery);
            said.notices.push(Notice::Failed(format!(
                "Tracker failed, every track re-initialised from its last box: {panic}"
            )));
        }
        said.events.push(e);
        FrameReport {
            frame: self.frame,
            targets,
            skipped: Some(SkipReason::TrackerFailed),
            events: said.events,
            notices: said.notices,
            ..FrameReport::default()
        }
    }

    /// The manager's report as the element's: the targets, the MOT rows of newly confirmed
    /// tracks, and the events.
    fn absorb(
        &mut self,
        update: crate::tracking::targets::TargetsReport,
        input: &FrameInput<'_, '_>,
        restart: Option<(TargetSource, Vec<u64>)>,
        mut said: Said,
    ) -> FrameReport {
        for t in &update.tracks {
            if let (TrackSource::Detection, Some(i)) = (t.source, t.matched) {
                // a track is matched to the detection that starts it, on its first frame
                self.started_by.entry(t.id).or_insert(if i < input.n_rois {
                    TargetSource::Roi
                } else {
                    TargetSource::ObjectDetection
                });
            }
        }
        let backfill = self.probation_rows(&update.tracks);
        let targets: Vec<TargetResult> = update
            .tracks
            .iter()
            .filter(|t| t.state != TargetState::Tentative)
            .map(|t| self.result(t, input.mask_cells))
            .collect();
        let (restart_source, restarted) = match restart {
            Some((s, ids)) => (Some(s), ids),
            None => (None, Vec::new()),
        };
        for ev in update.events {
            self.track_event(ev, &targets, &restarted, &mut said);
        }
        if let Some(source) = restart_source {
            // each track rebuilt at its box is acquired again from the flush, resize or
            // recovery, with its id
            for t in targets.iter().filter(|t| restarted.contains(&t.id)) {
                if t.tracking() {
                    let mut e = self.target_event(TrackerEventKind::Acquired, t.id, Some(t));
                    e.source = Some(source);
                    said.events.push(e);
                }
            }
        }
        self.tracked_any |= said
            .events
            .iter()
            .any(|e| e.kind == TrackerEventKind::Acquired);
        FrameReport {
            frame: self.frame,
            targets,
            backfill,
            detections: update.detections,
            events: said.events,
            notices: said.notices,
            ..FrameReport::default()
        }
    }

    /// A tentative track's boxes wait for its confirmation, then go to the MOT file.
    fn probation_rows(&mut self, tracks: &[TrackReport]) -> Vec<MotRow> {
        self.probation
            .retain(|id, _| tracks.iter().any(|t| t.id == *id));
        let mut backfill = Vec::new();
        for t in tracks {
            if t.state == TargetState::Tentative {
                self.probation.entry(t.id).or_default().push(MotRow {
                    frame: self.frame,
                    id: t.id,
                    bbox: t.bbox,
                    confidence: if t.confidence.is_finite() {
                        t.confidence
                    } else {
                        0.0
                    },
                });
            } else if let Some(rows) = self.probation.remove(&t.id) {
                if t.state == TargetState::Tracking {
                    backfill.extend(rows);
                }
            }
        }
        backfill
    }

    /// One reported track.
    fn result(&mut self, t: &TrackReport, mask_cells: bool) -> TargetResult {
        let tracking = t.state == TargetState::Tracking;
        let (w, h) = self.frame_size;
        let bbox = t.bbox.clamp_to(w as f32, h as f32);
        if tracking {
            self.seen.insert(t.id, bbox);
        }
        let tracker = self.targets.tracker(t.id);
        let finite_or_0 = |v: f32| if v.is_finite() { v } else { 0.0 };
        TargetResult {
            id: t.id,
            state: if tracking {
                SparseTrackerState::Tracking
            } else {
                SparseTrackerState::Lost
            },
            bbox: if tracking {
                bbox
            } else {
                self.seen.get(&t.id).copied().unwrap_or(t.bbox)
            },
            confidence: finite_or_0(t.confidence),
            occlusion: finite_or_0(t.occlusion),
            loss_threshold: tracker.map_or(f32::NAN, |k| k.loss_threshold()),
            parent_id: t.upstream_id.map_or(0, id_i32),
            mask_cells: match tracker {
                Some(k) if mask_cells && tracking => k.occluded_cells(),
                _ => Vec::new(),
            },
            class: t.class,
            matched: t.matched,
            first_seen: t.first_seen,
            last_seen: t.last_seen,
            output: t.output,
        }
    }

    /// An event about target `id`, with its box when it has one.
    fn target_event(
        &self,
        kind: TrackerEventKind,
        id: u64,
        target: Option<&TargetResult>,
    ) -> TrackerEvent {
        let mut e = TrackerEvent::new(kind);
        e.frame = self.frame;
        e.track_id = id;
        (e.frame_width, e.frame_height) = self.frame_size;
        if let Some(t) = target {
            e.state = t.state;
            e.bbox = Some(t.bbox);
            e.confidence = t.confidence as f64;
            e.parent_id = t.parent_id;
        }
        e
    }

    /// The element's event for one of the manager's (none for a restart's reacquisition,
    /// which is announced as an acquisition from its cause).
    fn track_event(
        &mut self,
        ev: crate::tracking::targets::TrackEvent,
        targets: &[TargetResult],
        restarted: &[u64],
        said: &mut Said,
    ) {
        let id = ev.id;
        let target = targets.iter().find(|t| t.id == id).cloned().or_else(|| {
            // a terminated track is gone from the report: where it was last tracked
            self.seen.get(&id).map(|b| TargetResult {
                id,
                state: SparseTrackerState::Lost,
                bbox: *b,
                confidence: 0.0,
                occlusion: 0.0,
                loss_threshold: f32::NAN,
                parent_id: 0,
                mask_cells: Vec::new(),
                class: None,
                matched: None,
                first_seen: None,
                last_seen: None,
                output: None,
            })
        });
        let event = self.target_event(TrackerEventKind::Acquired, id, target.as_ref());
        let event = |kind| TrackerEvent {
            kind,
            ..event.clone()
        };
        let e = match ev.kind {
            EventKind::Acquired { source } => {
                let mut e = event(TrackerEventKind::Acquired);
                e.source = Some(match source {
                    TrackSource::Added => {
                        self.sources.remove(&id).unwrap_or(TargetSource::AddTarget)
                    }
                    TrackSource::Detection => self
                        .started_by
                        .get(&id)
                        .copied()
                        .unwrap_or(TargetSource::Roi),
                });
                e
            }
            EventKind::Lost => event(TrackerEventKind::Lost),
            EventKind::Reacquired {
                by_detection: false,
            } if restarted.contains(&id) => return,
            EventKind::Reacquired { .. } => event(TrackerEventKind::Reacquired),
            EventKind::Relocated => event(TrackerEventKind::Relocated),
            EventKind::Terminated { reason } => {
                let mut e = event(TrackerEventKind::Terminated);
                self.seen.remove(&id);
                self.started_by.remove(&id);
                e.reason = Some(match reason {
                    TerminateReason::Timeout => "timeout".to_string(),
                    TerminateReason::Removed => "removed".to_string(),
                    TerminateReason::Duplicate { of } => format!("duplicate of {of}"),
                });
                e
            }
            EventKind::Rejected { reason } => {
                let source = self.sources.remove(&id).unwrap_or(TargetSource::AddTarget);
                let why = match reason {
                    TrackerError::InvalidParameter { .. } => format!("the settings: {reason}"),
                    other => other.to_string(),
                };
                let text = format!("{} target {id} refused: {why}", source.nick());
                let mut e = event(TrackerEventKind::InitRejected);
                e.source = Some(source);
                e.reason = Some(text.clone());
                said.notices.push(Notice::Refused(text));
                e
            }
        };
        said.events.push(e);
    }
}

/// Upper bound of queued requests (an application asking faster than buffers come keeps the
/// newest ones).
pub(crate) const MAX_REQUESTS: usize = MAX_TARGETS;

#[cfg(test)]
mod tests {
    use super::*;

    const W: usize = 160;
    const H: usize = 120;

    /// A textured 24 px square at `(x, 40)` on a textured background.
    fn scene(x: usize) -> Vec<u8> {
        (0..W * H)
            .map(|i| {
                let (px, py) = (i % W, i / W);
                if (x..x + 24).contains(&px) && (40..64).contains(&py) {
                    (120 + ((px - x) * 5 + (py - 40) * 3) % 120) as u8
                } else {
                    ((px * 7 + py * 3) % 50) as u8
                }
            })
            .collect()
    }

    fn engine(max_targets: usize) -> Engine {
        let params = TrackerParams {
            particles: 60,
            seed: 1,
            ..TrackerParams::default()
        };
        let config = TargetsConfig {
            max_targets,
            probation_frames: 0,
            lost_timeout: (max_targets > 1).then_some(5_000_000_000),
            restart_lost_on_reinit: true,
            ..TargetsConfig::default()
        };
        let mut e = Engine::new(params, config, None).unwrap();
        e.resize(W as u32, H as u32);
        e
    }

    fn input<'p, 'a>(luma: &'p LumaView<'a>, requests: Vec<Request>) -> FrameInput<'p, 'a> {
        FrameInput {
            picture: Picture::Frame(luma),
            discont: false,
            pts: None,
            requests,
            reset: false,
            detections: Vec::new(),
            n_rois: 0,
            times: FrameTimes::default(),
            rate_interval: None,
            adapt_interval: false,
            skip_repeats: true,
            mask_cells: false,
            inject_fault: false,
        }
    }

    fn frame(e: &mut Engine, x: usize, requests: Vec<Request>) -> FrameReport {
        let pixels = scene(x);
        let luma = LumaView::from_u8(&pixels, W, H, W).unwrap();
        e.on_frame(input(&luma, requests))
    }

    fn kinds(r: &FrameReport) -> Vec<(TrackerEventKind, u64)> {
        r.events.iter().map(|e| (e.kind, e.track_id)).collect()
    }

    fn set_target(x: f32) -> Vec<Request> {
        vec![Request::new(
            BBox::new(x, 40.0, 24.0, 24.0),
            TargetSource::SetTarget,
        )]
    }

    #[test]
    fn one_target_follows_the_square_and_a_new_one_replaces_it() {
        let mut e = engine(1);
        let r = frame(&mut e, 40, set_target(40.0));
        assert_eq!(kinds(&r), [(TrackerEventKind::Acquired, 1)]);
        assert_eq!(r.events[0].source, Some(TargetSource::SetTarget));
        for k in 1..6 {
            let r = frame(&mut e, 40 + 2 * k, Vec::new());
            let b = r.bbox().expect("tracked");
            assert!((b.x - (40 + 2 * k) as f32).abs() <= 3.0, "frame {k}: {b:?}");
        }
        // a second box: the first target is terminated, the new one gets the next id
        let r = frame(&mut e, 52, set_target(52.0));
        assert_eq!(
            kinds(&r),
            [
                (TrackerEventKind::Terminated, 1),
                (TrackerEventKind::Acquired, 2)
            ]
        );
        assert_eq!(r.targets.len(), 1);
        assert_eq!(r.track_id(), 2);
    }

    #[test]
    fn a_refused_box_keeps_the_running_target_and_says_why() {
        let mut e = engine(1);
        frame(&mut e, 40, set_target(40.0));
        let r = frame(&mut e, 40, set_target(500.0));
        assert_eq!(kinds(&r), [(TrackerEventKind::InitRejected, 0)]);
        assert!(
            matches!(&r.notices[..], [Notice::Refused(t)] if t.contains("outside the 160x120 frame"))
        );
        assert_eq!(r.track_id(), 1);
        assert_eq!(r.state(), SparseTrackerState::Tracking);
    }

    #[test]
    fn a_repeated_picture_is_skipped_with_the_last_report() {
        let mut e = engine(1);
        frame(&mut e, 40, set_target(40.0));
        let moved = frame(&mut e, 42, Vec::new());
        let repeated = frame(&mut e, 42, Vec::new());
        assert_eq!(repeated.skipped, Some(SkipReason::Repeat));
        assert!(repeated.repeat && repeated.carries_boxes());
        assert_eq!(repeated.targets, moved.targets);
        assert_eq!(repeated.frame, 3);
    }

    #[test]
    fn a_panic_restarts_each_track_from_its_box_and_a_second_one_leaves_it_idle() {
        let mut e = engine(1);
        frame(&mut e, 40, set_target(40.0));
        let before = frame(&mut e, 41, Vec::new());
        let pixels = scene(42);
        let luma = LumaView::from_u8(&pixels, W, H, W).unwrap();
        let failed = e.on_frame(FrameInput {
            inject_fault: true,
            ..input(&luma, Vec::new())
        });
        assert_eq!(failed.skipped, Some(SkipReason::TrackerFailed));
        assert_eq!(failed.bbox(), before.bbox(), "as it stood");
        assert!(matches!(&failed.notices[..], [Notice::Failed(_)]));
        let r = frame(&mut e, 43, Vec::new());
        let acquired = &r.events[0];
        assert_eq!(
            (acquired.kind, acquired.track_id, acquired.source),
            (TrackerEventKind::Acquired, 1, Some(TargetSource::Recovery))
        );
        // a panic while rebuilding: nothing to fall back on
        frame(&mut e, 44, Vec::new());
        e.flush(&[]);
        let luma = LumaView::from_u8(&pixels, W, H, W).unwrap();
        let failed = e.on_frame(FrameInput {
            inject_fault: true,
            ..input(&luma, Vec::new())
        });
        assert!(failed.targets.is_empty());
        assert_eq!(failed.state(), SparseTrackerState::Idle);
        assert!(!e.running());
    }

    #[test]
    fn a_flush_restarts_the_track_with_its_id_and_ids_go_on_after_a_reset() {
        let mut e = engine(2);
        frame(&mut e, 40, set_target(40.0));
        frame(&mut e, 41, Vec::new());
        e.flush(&[]);
        let r = frame(&mut e, 42, Vec::new());
        let a = &r.events[0];
        assert_eq!(
            (a.kind, a.track_id, a.source),
            (TrackerEventKind::Acquired, 1, Some(TargetSource::Flush))
        );
        let r = e.on_frame(FrameInput {
            reset: true,
            ..input(&LumaView::from_u8(&scene(42), W, H, W).unwrap(), Vec::new())
        });
        assert_eq!(kinds(&r), [(TrackerEventKind::Reset, 1)]);
        assert!(r.targets.is_empty());
        let r = frame(&mut e, 42, set_target(42.0));
        assert_eq!(kinds(&r), [(TrackerEventKind::Acquired, 2)]);
    }

    #[test]
    fn a_skipped_buffer_keeps_its_request_for_the_next_one() {
        let mut e = engine(1);
        let r = e.on_frame(FrameInput {
            picture: Picture::Skipped(SkipReason::Corrupted),
            ..input(
                &LumaView::from_u8(&scene(40), W, H, W).unwrap(),
                set_target(40.0),
            )
        });
        assert!(r.targets.is_empty() && r.events.is_empty());
        let r = frame(&mut e, 40, Vec::new());
        assert_eq!(kinds(&r), [(TrackerEventKind::Acquired, 1)]);
        assert_eq!(r.frame, 2);
    }
}
