// SPDX-License-Identifier: MIT OR Apache-2.0
//! Many targets at once: one [`Tracker`] per target (its own dictionary and random stream),
//! started by [`Targets::add_target`] or by detections, and corrected by detections.
//!
//! Each frame, [`Targets::update`] steps every track's tracker (in parallel, on one thread
//! pool), then matches the frame's detections to the tracks with an optimal assignment
//! ([`assign::assign_max`], Kuhn–Munkres) and acts on the result:
//!
//! 1. **IoU stage**: every track against every detection, IoU at least
//!    [`TargetsConfig::match_iou`], classes compatible (equal, or either unknown).
//! 2. **Reacquire stage**: tracks still unmatched that are lost, against detections still
//!    unmatched, scored by centre distance up to [`TargetsConfig::reacquire_distance`] target
//!    sizes (sizes within a factor 2) from the tracker's search box or from where the track
//!    was last tracked, whichever is nearer: a lost tracker searches where the object is not,
//!    and an object that moved on overlaps neither.
//! 3. A matched detection **re-centres** its track (a new [`Tracker`] at the detection's box,
//!    same id and random stream) when the track is lost, or when their IoU is below
//!    [`TargetsConfig::recentre_iou`]; otherwise the tracker's own, finer box is kept.
//! 4. An unmatched detection whose IoU with every track is at most
//!    [`TargetsConfig::new_track_iou`] starts a **tentative** track, while there is room
//!    ([`TargetsConfig::max_targets`]), the most confident detections first.
//! 5. Two tracks that are not lost overlapping by more than [`TargetsConfig::duplicate_iou`]
//!    are **duplicates**: the younger is terminated and the older id kept. Before that, a
//!    lost track whose own tracker finds an object another confirmed track goes on following
//!    (IoU at least [`TargetsConfig::match_iou`]) found a look-alike: the object stays with
//!    the track that followed it, and the lost one waits without a tracker for a detection
//!    near where it was last seen (an id switch between twins otherwise).
//! 6. With [`TargetsConfig::max_missed_detections`], a track that the detector keeps not
//!    seeing (frames with detections, none matched to it) is taken for a **drifted** one: it
//!    is lost and waits without a tracker for a detection near it.
//! 7. A track lost for [`TargetsConfig::lost_timeout`] of stream time is **terminated**.
//!
//! ## States and events
//!
//! ```text
//!            add_target ───────────────┐
//! detection ─► tentative ──(probation)─► tracking ◄──(tracker or detection)──┐
//!                 │                        │                                 │
//!   (lost in probation: dropped,           └──(tracker loses it)──► lost ────┘
//!    no event)                                                       │
//!                                          (lost-timeout, remove_target, duplicate)
//!                                                                    ▼
//!                                                                terminated
//! ```
//!
//! A tentative track becomes `tracking` after [`TargetsConfig::probation_frames`] frames in
//! which its tracker did not lose it, or at once when a second detection matches it. Events
//! ([`TrackEvent`]) are reported only for tracks that were confirmed: `Acquired` (confirmed),
//! `Lost`, `Reacquired`, `Relocated` (moved by its tracker's re-detection while tracking),
//! `Terminated`; and `Rejected` for an `add_target` box that could not start a tracker. A confirmed track can be terminated from any state (removal, duplicate).
//!
//! ## Ids and random streams
//!
//! Ids are `u64` from 1 per manager, given in order of creation (tentative tracks included, so
//! a track dropped in probation leaves a gap) and never reused until [`Targets::reset`]. Each
//! track's tracker draws from its own stream, [`stream_seed`]`(seed, id)`: track 1 uses `seed`
//! itself, so one target without detections gives exactly the boxes of a plain [`Tracker`]
//! with that seed; with `max_targets = 1` every track uses `seed`, as the single-target element
//! always did. Trackers share nothing, so boxes do not depend on the thread count.
//!
//! ## Bad detections
//!
//! See [`DetectionCounts`]: a detection with a NaN or infinite field, no overlap with the
//! frame, a side below the tracker's `min_box_size` once clamped, or a confidence below
//! [`TargetsConfig::min_confidence`] is ignored; one partly outside the frame is clamped; above
//! [`TargetsConfig::max_detections`] per frame only the most confident are kept. None of this
//! can panic.
//!
//! ## Cost
//!
//! Linear in the number of targets: each tracker costs what a single [`Tracker`] costs; the
//! association works on the pairs that overlap at all and is negligible next to the particles.

pub mod assign;
mod detection;

use std::sync::Arc;

use rayon::prelude::*;

pub use detection::{Detection, DetectionCounts};

use super::error::TrackerError;
use super::geometry::BBox;
use super::image::LumaView;
use super::params::TrackerParams;
use super::tracker::{build_pool, TrackOutput, TrackState, Tracker};
use detection::{sanitise, Kept};

/// How the manager associates, starts and ends tracks. Build from [`Default`] and adjust.
#[derive(Debug, Clone, PartialEq)]
pub struct TargetsConfig {
    /// Most live tracks (tentative, tracking and lost) at once, 1..=1024. Default 1, like the
    /// element's `max-targets`.
    pub max_targets: usize,
    /// Frames a detection-started track must be held by its tracker before it is confirmed;
    /// 0 = confirmed at once. Default 5 (with the default `lost_frames` = 5, a detection the
    /// tracker cannot hold is dropped before it is ever reported).
    pub probation_frames: u32,
    /// Stream time (ns) a lost track is kept searching before it is terminated; `None` = kept
    /// until removed. Default 5 s.
    pub lost_timeout: Option<u64>,
    /// Time a frame without a usable stream time (none, or earlier than the previous one, as
    /// after a backward seek) counts for the lost timeout, ns. Default 1/30 s.
    pub fallback_frame_duration: u64,
    /// Least IoU for a detection to match a track. Default 0.3.
    pub match_iou: f32,
    /// A matched detection re-centres a track whose box it overlaps by less than this.
    /// Default 0.5.
    pub recentre_iou: f32,
    /// An unmatched detection starts a track only if it overlaps every track by at most this.
    /// Default 0.1.
    pub new_track_iou: f32,
    /// Two tracks (not lost) overlapping by more than this are one: the younger is
    /// terminated. Default 0.7.
    pub duplicate_iou: f32,
    /// Reacquire stage: a lost track matches an unmatched detection whose centre is within
    /// this many target sizes (sqrt(w h)) of its search box or of where it was last tracked;
    /// 0 = IoU only. Default 2.
    pub reacquire_distance: f32,
    /// Detections below this confidence are ignored. Default 0.
    pub min_confidence: f32,
    /// At most this many detections per frame are used (the most confident). Default 256.
    pub max_detections: usize,
    /// A track (tentative or tracking) that no detection matched on this many consecutive
    /// frames that had detections is taken for a drifted one: it loses its tracker and waits,
    /// lost, for a detection near it (reacquire stage) or the timeout; a tentative one is
    /// dropped. `None` = the trackers alone decide (a detector that misses objects often).
    /// Default `None`.
    pub max_missed_detections: Option<u32>,
    /// On [`Targets::reinitialise`], restart a lost track at the box where it was last tracked
    /// (the single-target element's flush policy) instead of waiting for a detection.
    /// Default false.
    pub restart_lost_on_reinit: bool,
    /// Worker threads of the one pool that scores every track's particles; 0 = rayon's
    /// global pool. The per-track [`TrackerParams::threads`] is ignored.
    pub threads: usize,
}

impl Default for TargetsConfig {
    fn default() -> Self {
        TargetsConfig {
            max_targets: 1,
            probation_frames: 5,
            lost_timeout: Some(5_000_000_000),
            fallback_frame_duration: 33_333_333,
            match_iou: 0.3,
            recentre_iou: 0.5,
            new_track_iou: 0.1,
            duplicate_iou: 0.7,
            reacquire_distance: 2.0,
            min_confidence: 0.0,
            max_detections: 256,
            max_missed_detections: None,
            restart_lost_on_reinit: false,
            threads: 0,
        }
    }
}

/// Upper bound of [`TargetsConfig::max_targets`].
pub const MAX_TARGETS: usize = 1024;
/// Upper bound of [`TargetsConfig::max_detections`].
pub const MAX_DETECTIONS: usize = 4096;

impl TargetsConfig {
    /// Checks every field against its range.
    pub fn validate(&self) -> Result<(), TargetsError> {
        let bad =
            |name: &'static str, reason: &'static str| Err(TargetsError::Config { name, reason });
        if !(1..=MAX_TARGETS).contains(&self.max_targets) {
            return bad("max-targets", "must be in 1..=1024");
        }
        if !(1..=MAX_DETECTIONS).contains(&self.max_detections) {
            return bad("max-detections", "must be in 1..=4096");
        }
        for (name, v) in [
            ("match-iou", self.match_iou),
            ("recentre-iou", self.recentre_iou),
            ("new-track-iou", self.new_track_iou),
            ("duplicate-iou", self.duplicate_iou),
            ("min-confidence", self.min_confidence),
        ] {
            if !(0.0..=1.0).contains(&v) {
                return bad(name, "must be in [0, 1]");
            }
        }
        if self.match_iou <= 0.0 {
            return bad("match-iou", "must be above 0");
        }
        if !(self.reacquire_distance.is_finite() && self.reacquire_distance >= 0.0) {
            return bad("reacquire-distance", "must be finite and >= 0");
        }
        Ok(())
    }
}

/// Why the manager refused something.
#[derive(Debug, Clone, PartialEq)]
pub enum TargetsError {
    /// The tracker parameters are invalid.
    Params(TrackerError),
    /// The [`TargetsConfig`] field `name` is out of range: `reason`.
    #[allow(missing_docs)]
    Config {
        name: &'static str,
        reason: &'static str,
    },
    /// `add_target` with `max_targets` live or pending tracks.
    #[allow(missing_docs)]
    Full { max_targets: usize },
    /// The worker pool could not be built.
    ThreadPool(String),
}

impl std::fmt::Display for TargetsError {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        match self {
            TargetsError::Params(e) => e.fmt(f),
            TargetsError::Config { name, reason } => write!(f, "{name} {reason}"),
            TargetsError::Full { max_targets } => {
                write!(f, "already tracking max-targets = {max_targets} targets")
            }
            TargetsError::ThreadPool(e) => write!(f, "could not start the worker threads: {e}"),
        }
    }
}

impl std::error::Error for TargetsError {}

/// Where a track is in its life; terminated tracks are gone (see [`EventKind::Terminated`]).
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum TargetState {
    /// Started by a detection, not yet confirmed: not to be shown as a track.
    Tentative,
    /// Reported.
    Tracking,
    /// Searching: the box is where the tracker looks, not where the object is.
    Lost,
}

impl TargetState {
    /// `tentative`, `tracking` or `lost`, as in messages and the CSV.
    pub fn nick(self) -> &'static str {
        match self {
            TargetState::Tentative => "tentative",
            TargetState::Tracking => "tracking",
            TargetState::Lost => "lost",
        }
    }
}

/// What started a track.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum TrackSource {
    /// [`Targets::add_target`].
    Added,
    /// An unmatched detection.
    Detection,
}

/// Why a track ended.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum TerminateReason {
    /// Lost for longer than [`TargetsConfig::lost_timeout`].
    Timeout,
    /// [`Targets::remove_target`].
    Removed,
    /// It overlapped the older track `of` by more than [`TargetsConfig::duplicate_iou`].
    #[allow(missing_docs)]
    Duplicate { of: u64 },
}

/// What happened to a track.
#[derive(Debug, Clone, PartialEq)]
#[allow(missing_docs)] // each variant's doc says what its field holds
pub enum EventKind {
    /// The track was confirmed (at once for [`TrackSource::Added`]), started by `source`.
    Acquired { source: TrackSource },
    /// tracking → lost.
    Lost,
    /// lost → tracking, by its own tracker or, when `by_detection`, by a matched detection.
    Reacquired { by_detection: bool },
    /// Still tracking, but its tracker's re-detection moved it to a verified peak elsewhere
    /// ([`TrackOutput::relocated`](crate::tracking::TrackOutput::relocated)).
    Relocated,
    /// The track ended for `reason`; its id is never used again.
    Terminated { reason: TerminateReason },
    /// The box of an `add_target` could not start a tracker on this frame (`reason`); the id
    /// is spent.
    Rejected { reason: TrackerError },
}

/// One event of a track.
#[derive(Debug, Clone, PartialEq)]
pub struct TrackEvent {
    /// The track's id.
    pub id: u64,
    /// What happened.
    pub kind: EventKind,
}

/// Times of a frame, ns. Each is optional (buffers without timestamps).
#[derive(Debug, Clone, Copy, Default, PartialEq, Eq)]
pub struct FrameTimes {
    /// Drives the lost timeout.
    pub stream_time: Option<u64>,
    /// Reported as first/last seen (what GstAnalytics' tracking meta holds).
    pub running_time: Option<u64>,
}

/// One live track in a frame's [`TargetsReport`].
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct TrackReport {
    /// The track's id, from 1, never reused until a reset.
    pub id: u64,
    /// Tentative, tracking or lost.
    pub state: TargetState,
    /// Clamped to the frame. While lost: where the tracker searches.
    pub bbox: BBox,
    /// The tracker's confidence in [0, 1]; on a frame where a detection started or re-centred
    /// the track, the detection's.
    pub confidence: f32,
    /// Occluded fraction of the tracker's template, 0 without a tracker output.
    pub occlusion: f32,
    /// From the detection that started or last matched it.
    pub class: Option<u32>,
    /// The index in this frame's detection slice of the detection matched to the track.
    pub matched: Option<usize>,
    /// `upstream_id` of the last detection matched that had one (a parent ROI id).
    pub upstream_id: Option<u64>,
    /// Running time of the frame it started on (the first such frame with a time).
    pub first_seen: Option<u64>,
    /// Running time of the last frame it was tracked or matched.
    pub last_seen: Option<u64>,
    /// A detection started or re-centred the tracker on this frame.
    pub corrected: bool,
    /// What started the track.
    pub source: TrackSource,
    /// The tracker's own output this frame; `None` while it has no tracker (a lost track after
    /// [`Targets::reinitialise`], waiting for a detection).
    pub output: Option<TrackOutput>,
}

/// What [`Targets::update`] returns for a frame.
#[derive(Debug, Clone, PartialEq)]
pub struct TargetsReport {
    /// Frames since the manager was made or reset, from 1.
    pub frame: u64,
    /// Every live track, by id.
    pub tracks: Vec<TrackReport>,
    /// In the order they happened, including those of `remove_target` calls since the last
    /// frame.
    pub events: Vec<TrackEvent>,
    /// What became of this frame's detections.
    pub detections: DetectionCounts,
}

/// The random-stream seed of track `id`: `seed` for track 1 (and for every track when
/// `max_targets` is 1), otherwise a SplitMix64 mix of both, so that streams of different
/// tracks are unrelated. (Adding id to the seed would not do: xoshiro's `seed_from_u64`
/// expands the seed with SplitMix64, whose consecutive states differ by a constant, so nearby
/// seeds give shifted copies of one stream.)
pub fn stream_seed(seed: u64, id: u64, max_targets: usize) -> u64 {
    if id <= 1 || max_targets <= 1 {
        seed
    } else {
        mix64(seed ^ mix64(id))
    }
}

/// SplitMix64's output function (Steele, Lea, Flood 2014): a bijective 64-bit mixer.
fn mix64(mut z: u64) -> u64 {
    z = z.wrapping_add(0x9e37_79b9_7f4a_7c15);
    z = (z ^ (z >> 30)).wrapping_mul(0xbf58_476d_1ce4_e5b9);
    z = (z ^ (z >> 27)).wrapping_mul(0x94d0_49bb_1331_11eb);
    z ^ (z >> 31)
}

struct Track {
    id: u64,
    state: TargetState,
    source: TrackSource,
    /// `None`: lost with no tracker, after `reinitialise`; only a detection revives it.
    tracker: Option<Tracker>,
    bbox: BBox,
    /// The box of the last frame it was tracked: where a lost object was last seen.
    seen_at: BBox,
    confidence: f32,
    occlusion: f32,
    class: Option<u32>,
    upstream_id: Option<u64>,
    /// Frames held in probation.
    held: u32,
    /// Consecutive frames with detections none of which matched it.
    missed: u32,
    /// Stream time spent lost, ns.
    lost_for: u64,
    first_seen: Option<u64>,
    last_seen: Option<u64>,
    // this frame only
    fresh: bool,
    matched: Option<usize>,
    corrected: bool,
    output: Option<TrackOutput>,
}

impl Track {
    /// Drops the track's tracker and its last output: it waits for a detection.
    fn stop_tracking(&mut self) {
        self.tracker = None;
        self.output = None;
    }

    fn report(&self) -> TrackReport {
        TrackReport {
            id: self.id,
            state: self.state,
            bbox: self.bbox,
            confidence: self.confidence,
            occlusion: self.occlusion,
            class: self.class,
            matched: self.matched,
            upstream_id: self.upstream_id,
            first_seen: self.first_seen,
            last_seen: self.last_seen,
            corrected: self.corrected,
            source: self.source,
            output: self.output,
        }
    }

    /// The state change of its tracker's step: whether the tracker `held` the target (and
    /// `relocated` it), and whether what a lost one found `looks_taken` (another confirmed
    /// track follows it). True when a tentative track is to be dropped.
    fn follow(
        &mut self,
        held: bool,
        relocated: bool,
        looks_taken: bool,
        probation: u32,
        events: &mut Vec<TrackEvent>,
    ) -> bool {
        let id = self.id;
        match (self.state, held) {
            (TargetState::Tentative, false) => {
                // never reported: drop without an event
                self.tracker = None;
                return true;
            }
            (TargetState::Tentative, true) => {
                self.held += 1;
                if self.held >= probation {
                    self.state = TargetState::Tracking;
                    events.push(acquired(id, self.source));
                }
            }
            (TargetState::Tracking, false) => {
                self.state = TargetState::Lost;
                self.lost_for = 0;
                events.push(TrackEvent {
                    id,
                    kind: EventKind::Lost,
                });
            }
            (TargetState::Lost, true) if looks_taken => {
                // refused: it waits, without a tracker, for a detection near where it was
                // last seen (as a drifted track does)
                self.stop_tracking();
                self.bbox = self.seen_at;
            }
            (TargetState::Lost, true) => {
                self.state = TargetState::Tracking;
                events.push(TrackEvent {
                    id,
                    kind: EventKind::Reacquired {
                        by_detection: false,
                    },
                });
            }
            (TargetState::Tracking, true) if relocated => events.push(TrackEvent {
                id,
                kind: EventKind::Relocated,
            }),
            _ => {}
        }
        false
    }

    /// Takes a new tracker's initial output (a start or a re-centre).
    fn start_on(&mut self, tracker: Tracker, confidence: f32) {
        let out = tracker.initial_output();
        self.bbox = out.bbox;
        self.seen_at = out.bbox;
        self.confidence = confidence;
        self.occlusion = 0.0;
        self.output = Some(TrackOutput { confidence, ..out });
        self.tracker = Some(tracker);
        self.fresh = true;
    }
}

enum Request {
    Add {
        id: u64,
        bbox: BBox,
    },
    /// Boxes are scaled when asked; the trackers are rebuilt on the next frame.
    Reinitialise,
}

/// The multi-target manager. See the [module docs](self).
pub struct Targets {
    config: TargetsConfig,
    params: TrackerParams,
    pool: Option<Arc<rayon::ThreadPool>>,
    /// Live tracks, by id (ids grow and tracks are only appended).
    tracks: Vec<Track>,
    requests: Vec<Request>,
    /// Events of `remove_target` calls, reported with the next frame.
    events: Vec<TrackEvent>,
    next_id: u64,
    frame: u64,
    last_stream_time: Option<u64>,
}

impl std::fmt::Debug for Targets {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.debug_struct("Targets")
            .field("frame", &self.frame)
            .field("tracks", &self.tracks.len())
            .field("next_id", &self.next_id)
            .finish()
    }
}

impl Targets {
    /// A manager with no targets. Every track's tracker uses `params` with its own seed
    /// ([`stream_seed`]); both are validated here.
    pub fn new(params: TrackerParams, config: TargetsConfig) -> Result<Self, TargetsError> {
        let pool = if config.threads > 0 {
            Some(Arc::new(
                build_pool(config.threads).map_err(|e| TargetsError::ThreadPool(e.to_string()))?,
            ))
        } else {
            None
        };
        Self::with_pool(params, config, pool)
    }

    /// [`new`](Self::new) on a given pool (`None` = rayon's current pool), ignoring
    /// [`TargetsConfig::threads`]: the element builds its pool once and shares it.
    pub fn with_pool(
        params: TrackerParams,
        config: TargetsConfig,
        pool: Option<Arc<rayon::ThreadPool>>,
    ) -> Result<Self, TargetsError> {
        params.validate().map_err(TargetsError::Params)?;
        config.validate()?;
        Ok(Targets {
            config,
            params,
            pool,
            tracks: Vec::new(),
            requests: Vec::new(),
            events: Vec::new(),
            next_id: 1,
            frame: 0,
            last_stream_time: None,
        })
    }

    /// The configuration it was made with.
    pub fn config(&self) -> &TargetsConfig {
        &self.config
    }

    /// The tracker parameters every track starts from (each with its own seed).
    pub fn params(&self) -> &TrackerParams {
        &self.params
    }

    /// New parameters for the tracks started from now on (running ones keep theirs); the
    /// frame interval set by [`set_frame_interval`](Self::set_frame_interval) is kept.
    /// Refused (the old ones kept) when invalid.
    pub fn set_params(&mut self, params: TrackerParams) -> Result<(), TargetsError> {
        params.validate().map_err(TargetsError::Params)?;
        let interval = self.params.frame_interval;
        self.params = TrackerParams {
            frame_interval: interval,
            ..params
        };
        Ok(())
    }

    /// Sets [`TrackerParams::frame_interval`] for every track, running or started from now
    /// on (the stream's frame rate became known or changed, or the gap since the last buffer
    /// says frames were dropped); a value out of the parameter's range is ignored.
    pub fn set_frame_interval(&mut self, interval: f32) {
        if !Tracker::valid_frame_interval(interval) {
            return;
        }
        self.params.frame_interval = interval;
        for t in self.tracks.iter_mut().filter_map(|t| t.tracker.as_mut()) {
            t.set_frame_interval(interval);
        }
    }

    /// Live tracks (tentative, tracking, lost).
    pub fn len(&self) -> usize {
        self.tracks.len()
    }

    /// True when there is no live track.
    pub fn is_empty(&self) -> bool {
        self.tracks.is_empty()
    }

    /// Live tracks now (as in the last report).
    pub fn tracks(&self) -> Vec<TrackReport> {
        self.tracks.iter().map(Track::report).collect()
    }

    /// The tracker of track `id` (e.g. for its occlusion mask).
    pub fn tracker(&self, id: u64) -> Option<&Tracker> {
        self.tracks
            .iter()
            .find(|t| t.id == id)
            .and_then(|t| t.tracker.as_ref())
    }

    /// Asks for a new target at `bbox` (frame pixels) on the next frame given to
    /// [`update`](Self::update), and returns its id. The box is checked against that frame
    /// then: if it cannot start a tracker, the report carries [`EventKind::Rejected`] with the
    /// reason and the id stays spent. Refused when `max_targets` tracks are live or asked for.
    pub fn add_target(&mut self, bbox: BBox) -> Result<u64, TargetsError> {
        let pending = self
            .requests
            .iter()
            .filter(|r| matches!(r, Request::Add { .. }))
            .count();
        if self.tracks.len() + pending >= self.config.max_targets {
            return Err(TargetsError::Full {
                max_targets: self.config.max_targets,
            });
        }
        let id = self.take_id();
        self.requests.push(Request::Add { id, bbox });
        Ok(id)
    }

    /// Ends track `id` now (also one asked for and not started yet); a confirmed track's
    /// [`TerminateReason::Removed`] comes with the next report. False if there is no such track.
    pub fn remove_target(&mut self, id: u64) -> bool {
        let before = self.requests.len();
        self.requests
            .retain(|r| !matches!(r, Request::Add { id: i, .. } if *i == id));
        if self.requests.len() != before {
            return true;
        }
        let Some(pos) = self.tracks.iter().position(|t| t.id == id) else {
            return false;
        };
        let t = self.tracks.remove(pos);
        if t.state != TargetState::Tentative {
            self.events.push(TrackEvent {
                id,
                kind: EventKind::Terminated {
                    reason: TerminateReason::Removed,
                },
            });
        }
        true
    }

    /// Drops every track and request; ids go on from the last one given (so that no two
    /// objects share one in a results file across the reset).
    pub fn clear(&mut self) {
        self.tracks.clear();
        self.requests.clear();
        self.events.clear();
        self.last_stream_time = None;
    }

    /// Drops every track and request; ids start again at 1 (a new stream).
    pub fn reset(&mut self) {
        self.tracks.clear();
        self.requests.clear();
        self.events.clear();
        self.next_id = 1;
        self.frame = 0;
        self.last_stream_time = None;
    }

    /// After a discontinuity (flushing seek) or a frame-size change by `(sx, sy)` (1, 1 for a
    /// flush): on the next frame, each tracking or tentative track gets a new tracker at its
    /// last box scaled, with the same id and random stream. A lost track keeps its id without a
    /// tracker (its search box means nothing in the new frame) until a detection matches it or
    /// it times out; with [`TargetsConfig::restart_lost_on_reinit`] it is restarted at the box
    /// where it was last tracked instead (`Reacquired`). Boxes are scaled at once.
    pub fn reinitialise(&mut self, sx: f32, sy: f32) {
        let (sx, sy) = if sx.is_finite() && sy.is_finite() && sx > 0.0 && sy > 0.0 {
            (sx, sy)
        } else {
            (1.0, 1.0)
        };
        for t in &mut self.tracks {
            t.bbox = t.bbox.scaled(sx, sy);
            t.seen_at = t.seen_at.scaled(sx, sy);
        }
        self.requests.push(Request::Reinitialise);
    }

    fn take_id(&mut self) -> u64 {
        let id = self.next_id;
        self.next_id = self.next_id.saturating_add(1);
        id
    }

    fn params_for(&self, id: u64) -> TrackerParams {
        TrackerParams {
            seed: stream_seed(self.params.seed, id, self.config.max_targets),
            // the manager's pool runs every tracker; a pool per tracker would multiply threads
            threads: 0,
            ..self.params.clone()
        }
    }

    /// Tracks every target into `frame`, applies the requests made since the last frame and
    /// the frame's detections, and reports.
    pub fn update(
        &mut self,
        frame: &LumaView<'_>,
        detections: &[Detection],
        times: FrameTimes,
    ) -> TargetsReport {
        self.frame += 1;
        let mut events = std::mem::take(&mut self.events);
        let dt = match (self.last_stream_time, times.stream_time) {
            (Some(prev), Some(now)) if now >= prev => now - prev,
            _ => self.config.fallback_frame_duration,
        };
        if times.stream_time.is_some() {
            self.last_stream_time = times.stream_time;
        }
        for t in &mut self.tracks {
            t.fresh = false;
            t.matched = None;
            t.corrected = false;
            t.output = None;
        }

        self.apply_requests(frame, times, &mut events);
        self.step_all(frame);
        self.absorb_steps(frame, times, &mut events);
        let counts = self.associate(frame, detections, times, &mut events);
        self.suppress_duplicates(&mut events);
        self.expire_lost(dt, &mut events);

        TargetsReport {
            frame: self.frame,
            tracks: self.tracks.iter().map(Track::report).collect(),
            events,
            detections: counts,
        }
    }

    /// The requests made since the last frame, in order: targets added, and a
    /// re-initialisation of every track on this frame.
    fn apply_requests(
        &mut self,
        frame: &LumaView<'_>,
        times: FrameTimes,
        events: &mut Vec<TrackEvent>,
    ) {
        for req in std::mem::take(&mut self.requests) {
            match req {
                Request::Add { id, bbox } => self.add_requested(frame, id, bbox, times, events),
                Request::Reinitialise => self.restart_all(frame, events),
            }
        }
    }

    /// Starts the target `id` added at `bbox`, confirmed at once, or reports why not.
    fn add_requested(
        &mut self,
        frame: &LumaView<'_>,
        id: u64,
        bbox: BBox,
        times: FrameTimes,
        events: &mut Vec<TrackEvent>,
    ) {
        match Tracker::new(self.params_for(id), frame, bbox) {
            Ok(tracker) => {
                let mut t = self.new_track(id, TrackSource::Added, times);
                t.state = TargetState::Tracking;
                t.start_on(tracker, 1.0);
                self.tracks.push(t);
                events.push(TrackEvent {
                    id,
                    kind: EventKind::Acquired {
                        source: TrackSource::Added,
                    },
                });
            }
            Err(reason) => events.push(TrackEvent {
                id,
                kind: EventKind::Rejected { reason },
            }),
        }
    }

    /// Restarts every track's tracker on `frame` at its box (a lost one, if restarted, where
    /// it was last seen).
    fn restart_all(&mut self, frame: &LumaView<'_>, events: &mut Vec<TrackEvent>) {
        let restart_lost = self.config.restart_lost_on_reinit;
        let mut dropped = false;
        for i in 0..self.tracks.len() {
            let params = self.params_for(self.tracks[i].id);
            let t = &mut self.tracks[i];
            let was_lost = t.state == TargetState::Lost;
            if was_lost && !restart_lost {
                t.tracker = None;
                continue;
            }
            let at = if was_lost { t.seen_at } else { t.bbox };
            match Tracker::new(params, frame, at) {
                Ok(tracker) => {
                    let c = t.confidence;
                    t.start_on(tracker, c);
                    if was_lost {
                        t.state = TargetState::Tracking;
                        events.push(TrackEvent {
                            id: t.id,
                            kind: EventKind::Reacquired {
                                by_detection: false,
                            },
                        });
                    }
                }
                // the box no longer fits the frame: a confirmed track keeps its id and waits
                // for a detection; a tentative one goes
                Err(_) => {
                    t.tracker = None;
                    match t.state {
                        TargetState::Tentative => dropped = true,
                        TargetState::Tracking => {
                            t.state = TargetState::Lost;
                            t.lost_for = 0;
                            events.push(TrackEvent {
                                id: t.id,
                                kind: EventKind::Lost,
                            });
                        }
                        TargetState::Lost => {}
                    }
                }
            }
        }
        if dropped {
            self.tracks
                .retain(|t| !(t.state == TargetState::Tentative && t.tracker.is_none()));
        }
    }

    fn new_track(&self, id: u64, source: TrackSource, times: FrameTimes) -> Track {
        Track {
            id,
            state: TargetState::Tentative,
            source,
            tracker: None,
            bbox: BBox::default(),
            seen_at: BBox::default(),
            confidence: 0.0,
            occlusion: 0.0,
            class: None,
            upstream_id: None,
            held: 0,
            missed: 0,
            lost_for: 0,
            first_seen: times.running_time,
            last_seen: times.running_time,
            fresh: true,
            matched: None,
            corrected: false,
            output: None,
        }
    }

    /// Steps every tracker not started on this frame. Each tracker only touches its own
    /// state, so running them side by side (and their particles on the same pool) gives the
    /// same boxes as one after the other.
    fn step_all(&mut self, frame: &LumaView<'_>) {
        let work = |tracks: &mut [Track]| {
            tracks.par_iter_mut().for_each(|t| {
                if t.fresh {
                    return;
                }
                if let Some(tracker) = t.tracker.as_mut() {
                    t.output = Some(tracker.step(frame));
                }
            })
        };
        match &self.pool {
            Some(pool) => pool.install(|| work(&mut self.tracks)),
            None => work(&mut self.tracks),
        }
    }

    /// State changes from the trackers' own outputs.
    fn absorb_steps(
        &mut self,
        frame: &LumaView<'_>,
        times: FrameTimes,
        events: &mut Vec<TrackEvent>,
    ) {
        let probation = self.config.probation_frames;
        let taken_iou = self.config.match_iou;
        let (fw, fh) = (frame.width() as f32, frame.height() as f32);
        let min = self.params.min_box_size;
        let held = |o: &TrackOutput| holds(o, fw, fh, min);
        // the objects confirmed tracks go on following this frame: a lost track that "finds"
        // one of them found a look-alike of its own object, which is taken
        let followed: Vec<BBox> = self
            .tracks
            .iter()
            .filter(|t| t.state == TargetState::Tracking && !t.fresh)
            .filter_map(|t| t.output.filter(|o| held(o)))
            .map(|o| o.bbox)
            .collect();
        let mut dropped = false;
        for t in &mut self.tracks {
            let Some(out) = t.output.filter(|_| !t.fresh) else {
                continue;
            };
            t.bbox = out.bbox;
            t.confidence = out.confidence;
            t.occlusion = out.occlusion;
            let looks_taken = followed.iter().any(|f| f.iou(&out.bbox) >= taken_iou);
            dropped |= t.follow(held(&out), out.relocated, looks_taken, probation, events);
            if t.state == TargetState::Tracking {
                t.last_seen = times.running_time.or(t.last_seen);
                t.seen_at = t.bbox;
            }
        }
        if dropped {
            self.tracks
                .retain(|t| !(t.state == TargetState::Tentative && t.tracker.is_none()));
        }
    }

    fn associate(
        &mut self,
        frame: &LumaView<'_>,
        detections: &[Detection],
        times: FrameTimes,
        events: &mut Vec<TrackEvent>,
    ) -> DetectionCounts {
        let (kept, counts) = sanitise(
            detections,
            frame.width(),
            frame.height(),
            self.params.min_box_size,
            self.config.min_confidence,
            self.config.max_detections,
        );
        if kept.is_empty() {
            return counts;
        }
        let (nt, nd) = (self.tracks.len(), kept.len());
        let compatible = |t: &Track, d: &Detection| match (t.class, d.class) {
            (Some(a), Some(b)) => a == b,
            _ => true,
        };

        // stage 1: IoU
        let mut score = vec![0.0f32; nt * nd];
        for (i, t) in self.tracks.iter().enumerate() {
            for (j, k) in kept.iter().enumerate() {
                if compatible(t, &k.det) {
                    score[i * nd + j] = t.bbox.iou(&k.det.bbox);
                }
            }
        }
        let mut track_of = vec![None; nd];
        let mut matched_track = vec![false; nt];
        for (i, j) in assign::assign_max(&score, nt, nd, self.config.match_iou) {
            track_of[j] = Some(i);
            matched_track[i] = true;
        }

        // stage 2: lost tracks by centre distance
        let reach = self.config.reacquire_distance;
        if reach > 0.0 {
            let lost: Vec<usize> = (0..nt)
                .filter(|&i| !matched_track[i] && self.tracks[i].state == TargetState::Lost)
                .collect();
            let free: Vec<usize> = (0..nd).filter(|&j| track_of[j].is_none()).collect();
            if !lost.is_empty() && !free.is_empty() {
                let mut near = vec![0.0f32; lost.len() * free.len()];
                for (a, &i) in lost.iter().enumerate() {
                    let t = &self.tracks[i];
                    for (b, &j) in free.iter().enumerate() {
                        let d = &kept[j].det;
                        near[a * free.len() + b] = if compatible(t, d) {
                            closeness(&t.bbox, &d.bbox, reach)
                                .max(closeness(&t.seen_at, &d.bbox, reach))
                        } else {
                            0.0
                        };
                    }
                }
                for (a, b) in assign::assign_max(&near, lost.len(), free.len(), f32::MIN_POSITIVE) {
                    if let (Some(&i), Some(&j)) = (lost.get(a), free.get(b)) {
                        track_of[j] = Some(i);
                        matched_track[i] = true;
                    }
                }
            }
        }

        for (j, k) in kept.iter().enumerate() {
            if let Some(i) = track_of[j] {
                self.correct(i, k, frame, times, events);
            }
        }
        self.count_misses(&matched_track, events);
        self.start_tracks(&kept, &track_of, frame, times, events);
        counts
    }

    /// Track `i` was matched to detection `k`.
    fn correct(
        &mut self,
        i: usize,
        k: &Kept,
        frame: &LumaView<'_>,
        times: FrameTimes,
        events: &mut Vec<TrackEvent>,
    ) {
        let Some(id) = self.tracks.get(i).map(|t| t.id) else {
            return;
        };
        let params = self.params_for(id);
        let (recentre_iou, probation) = (self.config.recentre_iou, self.config.probation_frames);
        let Some(t) = self.tracks.get_mut(i) else {
            return;
        };
        let d = &k.det;
        t.matched = Some(k.index);
        t.class = d.class.or(t.class);
        t.upstream_id = d.upstream_id.or(t.upstream_id);
        t.last_seen = times.running_time.or(t.last_seen);
        let was_lost = t.state == TargetState::Lost;
        // a track started on this frame already sits on its box
        let recentre =
            !t.fresh && (was_lost || t.tracker.is_none() || t.bbox.iou(&d.bbox) < recentre_iou);
        if recentre {
            if let Ok(tracker) = Tracker::new(params, frame, d.bbox) {
                t.start_on(tracker, d.confidence);
                t.corrected = true;
            }
        }
        match t.state {
            TargetState::Lost if t.corrected => {
                t.state = TargetState::Tracking;
                events.push(TrackEvent {
                    id,
                    kind: EventKind::Reacquired { by_detection: true },
                });
            }
            // a second detection confirms a tentative track
            TargetState::Tentative if !t.fresh || t.corrected || probation == 0 => {
                t.state = TargetState::Tracking;
                events.push(acquired(id, t.source));
            }
            _ => {}
        }
    }

    /// The detector saw something this frame: tracks it did not see count a miss (see
    /// [`TargetsConfig::max_missed_detections`]). `matched[i]` is for track `i`.
    fn count_misses(&mut self, matched: &[bool], events: &mut Vec<TrackEvent>) {
        let limit = self.config.max_missed_detections;
        let mut dropped = false;
        for (t, &m) in self.tracks.iter_mut().zip(matched) {
            if m || t.fresh {
                t.missed = 0;
                continue;
            }
            if t.state == TargetState::Lost {
                continue;
            }
            t.missed = t.missed.saturating_add(1);
            if limit.is_none_or(|l| t.missed < l) {
                continue;
            }
            t.stop_tracking();
            if t.state == TargetState::Tentative {
                dropped = true;
            } else {
                t.state = TargetState::Lost;
                t.lost_for = 0;
                events.push(TrackEvent {
                    id: t.id,
                    kind: EventKind::Lost,
                });
            }
        }
        if dropped {
            self.tracks
                .retain(|t| !(t.state == TargetState::Tentative && t.tracker.is_none()));
        }
    }

    /// Unmatched detections far from every track start tentative tracks, the most confident
    /// first, while there is room.
    fn start_tracks(
        &mut self,
        kept: &[Kept],
        track_of: &[Option<usize>],
        frame: &LumaView<'_>,
        times: FrameTimes,
        events: &mut Vec<TrackEvent>,
    ) {
        let mut order: Vec<&Kept> = kept
            .iter()
            .zip(track_of)
            .filter(|(_, t)| t.is_none())
            .map(|(k, _)| k)
            .collect();
        order.sort_by(|a, b| b.det.confidence.total_cmp(&a.det.confidence));
        for k in order {
            if self.tracks.len() >= self.config.max_targets {
                break;
            }
            let d = &k.det;
            let near = self
                .tracks
                .iter()
                .any(|t| t.bbox.iou(&d.bbox) > self.config.new_track_iou);
            if near {
                continue;
            }
            let id = self.next_id;
            let Ok(tracker) = Tracker::new(self.params_for(id), frame, d.bbox) else {
                continue;
            };
            self.take_id();
            let mut t = self.new_track(id, TrackSource::Detection, times);
            t.start_on(tracker, d.confidence);
            t.corrected = true;
            t.matched = Some(k.index);
            t.class = d.class;
            t.upstream_id = d.upstream_id;
            if self.config.probation_frames == 0 {
                t.state = TargetState::Tracking;
                events.push(acquired(id, TrackSource::Detection));
            }
            self.tracks.push(t);
        }
    }

    /// Of two tracks (not lost) overlapping by more than `duplicate_iou`, the younger goes.
    fn suppress_duplicates(&mut self, events: &mut Vec<TrackEvent>) {
        let limit = self.config.duplicate_iou;
        let n = self.tracks.len();
        let mut gone = vec![false; n];
        for (a, ta) in self.tracks.iter().enumerate() {
            let (done, rest) = gone.split_at_mut(a + 1);
            if done.last() == Some(&true) || ta.state == TargetState::Lost {
                continue;
            }
            for (tb, g) in self.tracks.iter().skip(a + 1).zip(rest.iter_mut()) {
                if *g || tb.state == TargetState::Lost || ta.bbox.iou(&tb.bbox) <= limit {
                    continue;
                }
                // tracks are in id order: tb is the younger
                *g = true;
                if tb.state != TargetState::Tentative {
                    events.push(TrackEvent {
                        id: tb.id,
                        kind: EventKind::Terminated {
                            reason: TerminateReason::Duplicate { of: ta.id },
                        },
                    });
                }
            }
        }
        if gone.contains(&true) {
            let mut gone = gone.into_iter();
            self.tracks.retain(|_| !gone.next().unwrap_or(false));
        }
    }

    fn expire_lost(&mut self, dt: u64, events: &mut Vec<TrackEvent>) {
        let Some(timeout) = self.config.lost_timeout else {
            return;
        };
        self.tracks.retain_mut(|t| {
            if t.state != TargetState::Lost || t.corrected {
                return true;
            }
            t.lost_for = t.lost_for.saturating_add(dt);
            if t.lost_for < timeout {
                return true;
            }
            events.push(TrackEvent {
                id: t.id,
                kind: EventKind::Terminated {
                    reason: TerminateReason::Timeout,
                },
            });
            false
        });
    }
}

/// Whether a tracker's output holds its target: a box that is not one once clamped to the
/// `fw`×`fh` frame (a side below `min`), or no confidence, is a lost target whatever the
/// tracker says.
fn holds(o: &TrackOutput, fw: f32, fh: f32, min: f32) -> bool {
    let b = o.bbox.clamp_to(fw, fh);
    o.state == TrackState::Tracking
        && b.is_finite()
        && b.w >= min
        && b.h >= min
        && o.confidence.is_finite()
}

fn acquired(id: u64, source: TrackSource) -> TrackEvent {
    TrackEvent {
        id,
        kind: EventKind::Acquired { source },
    }
}

/// Reacquire-stage score in (0, 1]: 1 at the same centre, falling to 0 at `reach` target
/// sizes; 0 when the sizes differ by more than a factor 2.
fn closeness(track: &BBox, det: &BBox, reach: f32) -> f32 {
    let (st, sd) = (track.area().sqrt(), det.area().sqrt());
    if !(st > 0.0 && sd > 0.0) || st > 2.0 * sd || sd > 2.0 * st {
        return 0.0;
    }
    let s = (1.0 - track.centre_distance(det) / (reach * st)).max(0.0);
    if s.is_finite() {
        s
    } else {
        0.0
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn stream_seeds_keep_track_one_and_single_target_at_the_seed() {
        assert_eq!(stream_seed(42, 1, 16), 42);
        assert_eq!(stream_seed(42, 7, 1), 42);
        let seeds: std::collections::HashSet<u64> =
            (1..1000).map(|id| stream_seed(42, id, 16)).collect();
        assert_eq!(seeds.len(), 999);
        assert_ne!(stream_seed(42, 2, 16), stream_seed(43, 2, 16));
    }

    #[test]
    fn closeness_falls_with_distance_and_refuses_other_sizes() {
        let a = BBox::new(0.0, 0.0, 10.0, 10.0);
        assert_eq!(closeness(&a, &a, 2.0), 1.0);
        assert!((closeness(&a, &BBox::new(10.0, 0.0, 10.0, 10.0), 2.0) - 0.5).abs() < 1e-6);
        assert_eq!(closeness(&a, &BBox::new(30.0, 0.0, 10.0, 10.0), 2.0), 0.0);
        assert_eq!(closeness(&a, &BBox::new(0.0, 0.0, 30.0, 30.0), 2.0), 0.0);
        assert_eq!(closeness(&a, &BBox::new(0.0, 0.0, 0.0, 10.0), 2.0), 0.0);
    }

    #[test]
    fn config_ranges_are_checked() {
        assert!(TargetsConfig::default().validate().is_ok());
        for bad in [
            TargetsConfig {
                max_targets: 0,
                ..Default::default()
            },
            TargetsConfig {
                match_iou: 0.0,
                ..Default::default()
            },
            TargetsConfig {
                duplicate_iou: f32::NAN,
                ..Default::default()
            },
            TargetsConfig {
                reacquire_distance: f32::INFINITY,
                ..Default::default()
            },
            TargetsConfig {
                max_detections: 0,
                ..Default::default()
            },
        ] {
            assert!(matches!(bad.validate(), Err(TargetsError::Config { .. })));
        }
    }

    #[test]
    fn the_frame_interval_reaches_running_tracks() {
        // a textured square on a flat frame, one track started on it
        let (w, h) = (96usize, 96usize);
        let px: Vec<u8> = (0..w * h)
            .map(|i| {
                let (x, y) = (i % w, i / w);
                if (32..64).contains(&x) && (32..64).contains(&y) {
                    (40 + (x * 7 + y * 13) % 160) as u8
                } else {
                    100
                }
            })
            .collect();
        let frame = LumaView::from_u8(&px, w, h, w).unwrap();
        let params = TrackerParams {
            particles: 50,
            threads: 1,
            ..TrackerParams::default()
        };
        let mut t = Targets::new(params, TargetsConfig::default()).unwrap();
        t.add_target(BBox::new(32.0, 32.0, 32.0, 32.0)).unwrap();
        t.update(&frame, &[], FrameTimes::default());
        let intervals = |t: &Targets| -> Vec<f32> {
            t.tracks
                .iter()
                .filter_map(|k| k.tracker.as_ref())
                .map(|k| k.params().frame_interval)
                .collect()
        };
        assert_eq!(intervals(&t), vec![1.0]);
        t.set_frame_interval(3.0);
        assert_eq!(intervals(&t), vec![3.0]);
        assert_eq!(t.params().frame_interval, 3.0);
        // out of the parameter's range: nothing changes
        for bad in [0.0, f32::NAN, 1000.0] {
            t.set_frame_interval(bad);
            assert_eq!(intervals(&t), vec![3.0], "{bad}");
        }
    }
}
