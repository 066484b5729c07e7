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
use super::settings::{self, parse_box, Settings};
use super::{
    frame, MessageBox, SparseTrackerState, TargetSource, TrackerEvent, TrackerEventKind,
    TrackerMessage,
};
use crate::tracking::{BBox, TrackState, Tracker};

static CAT: LazyLock<gst::DebugCategory> = LazyLock::new(|| {
    gst::DebugCategory::new(
        "sparsetracker",
        gst::DebugColorFlags::empty(),
        Some("Sparse-representation single-target tracker"),
    )
});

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
    /// Re-initialisation asked by the stream itself (resize, flush, recovery).
    internal: Option<Request>,
    /// A request that arrived on a CORRUPTED buffer, kept for the first good one.
    deferred: Option<Request>,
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
            deferred: None,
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
        self.deferred = None;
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

/// Report, events to post, refused targets with the reason, and tracker failures.
type Processed = (
    FrameReport,
    Vec<TrackerEvent>,
    Vec<(TrackerEvent, String)>,
    Vec<(TrackerEvent, String)>,
);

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
        let mut failures = Vec::new();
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

        // a buffer flagged CORRUPTED (a decoder's concealed frame) is passed through untracked:
        // no ROI, a NaN CSV row, nothing of it reaches the templates, and a target request
        // that lands on it waits for the first good buffer
        let corrupted = buf.flags().contains(gst::BufferFlags::CORRUPTED);
        let mut request = pending.or(state.deferred.take()).or(state.internal.take());
        if request.is_none() && state.tracker.is_none() && !corrupted {
            if let Some((bbox, id)) = meta::find_seed_roi(buf, &settings.seed_roi_type) {
                request = Some(Request {
                    bbox,
                    source: TargetSource::Roi,
                    parent_id: id,
                });
            }
        }
        if corrupted {
            state.deferred = request.take();
        }

        let mut output = None;
        if let Some(req) = request {
            let continues = matches!(
                req.source,
                TargetSource::Resize | TargetSource::Flush | TargetSource::Recovery
            );
            let params = settings.params();
            let fault = self.fault_injected(settings, state.frame);
            match guarded(|| {
                fault();
                Tracker::new(params, &luma, req.bbox)
            }) {
                Ok(Ok(t)) => {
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
                Ok(Err(err)) => {
                    let mut e = state.event(TrackerEventKind::InitRejected);
                    e.bbox = Some(message_box(&req.bbox));
                    e.source = Some(req.source);
                    rejects.push((e, err.to_string()));
                    if continues {
                        // the old tracker cannot go on in the new geometry
                        state.go_idle();
                    }
                }
                Err(panic) => {
                    // initialising failed inside: nothing to fall back on
                    failures.push(self.tracker_failed(state, panic, false));
                }
            }
        }
        if output.is_none() && !corrupted {
            if let Some(t) = state.tracker.as_mut() {
                let fault = self.fault_injected(settings, state.frame);
                match guarded(|| {
                    fault();
                    t.step(&luma)
                }) {
                    Ok(out) => output = Some(out),
                    Err(panic) => failures.push(self.tracker_failed(state, panic, true)),
                }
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
        Ok((report, events, rejects, failures))
    }

    /// The tracker panicked (a defect: it must not happen). The track is dropped; after a
    /// failed step it is re-initialised from the last good box on the next frame (same track
    /// id, source `recovery`); a failed initialisation leaves the element idle. Returns the
    /// `sparsetracker-error` event and the reason, posted after the state lock is released.
    fn tracker_failed(
        &self,
        state: &mut State,
        panic: String,
        recover: bool,
    ) -> (TrackerEvent, String) {
        gst::error!(CAT, imp = self, "tracker failed: {}", panic);
        let e = state.event(TrackerEventKind::Error);
        let retry = recover.then_some(state.last_box).flatten();
        state.tracker = None;
        match retry {
            Some(bbox) => {
                state.status = SparseTrackerState::Lost;
                state.internal = Some(Request {
                    bbox,
                    source: TargetSource::Recovery,
                    parent_id: state.parent_id,
                });
            }
            None => state.go_idle(),
        }
        (e, panic)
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
        if name == "tracker-params" {
            let st = value
                .get::<Option<gst::Structure>>()
                .expect("type checked upstream")
                .unwrap_or_else(|| gst::Structure::new_empty(settings::TRACKER_PARAMS_NAME));
            let mut p = self.settings.lock().unwrap().base_params();
            match settings::apply_tracker_params(&mut p, &st) {
                Ok(()) => {
                    gst::info!(CAT, imp = self, "tracker-params -> {}", st);
                    self.settings.lock().unwrap().tracker_params = st;
                }
                Err(reason) => {
                    gst::warning!(CAT, imp = self, "{}", reason);
                    gst::element_imp_warning!(
                        self,
                        gst::LibraryError::Settings,
                        ["Refused {}", reason]
                    );
                }
            }
            return;
        }
        self.settings.lock().unwrap().set(name, value);
        gst::info!(CAT, imp = self, "{} -> {:?}", name, value);
    }

    fn property(&self, _id: usize, pspec: &glib::ParamSpec) -> glib::Value {
        if pspec.name() == "state" {
            return self.public.lock().unwrap().state.to_value();
        }
        if pspec.name() == "track-id" {
            return self.public.lock().unwrap().track_id.to_value();
        }
        self.settings.lock().unwrap().get(pspec.name())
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
        let (report, mut events, rejects, failures) =
            self.process(state, &settings, buf, pending, reset)?;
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
        for (mut e, reason) in failures {
            gst::element_imp_warning!(
                self,
                gst::LibraryError::Failed,
                ("Tracker failed, track dropped: {}", reason)
            );
            e.timestamp = pts;
            e.running_time = running_time;
            e.reason = Some(reason);
            self.post_event(e);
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
