// SPDX-License-Identifier: MIT OR Apache-2.0
//! GObject side of `sparsetracker`: pending requests, properties, signals and the
//! BaseTransform/VideoFilter virtual methods. Per buffer, `transform_ip` reads the buffer
//! (`digest`), hands it to the per-stream [`Engine`] (under the state lock), then puts the
//! report on the buffer (`annotate`) and on the bus (`post_report`), locks released.

use std::sync::{Arc, LazyLock, Mutex};

use gst::glib;
use gst::prelude::*;
use gst::subclass::prelude::*;
use gst_base::prelude::*;
use gst_base::subclass::prelude::*;
use gst_video::subclass::prelude::*;

#[cfg(feature = "analytics")]
use super::analytics;
use super::engine::{
    box_text, init_box_requests, Engine, FrameReport, Notice, Picture, Request, Target,
};
use super::input;
use super::meta::{self, BufferTimes, Results};
use super::overlay::{self, Rect};
use super::requests::{Drag, PendingRequests};
use super::settings::{self, parse_boxes, Settings};
use super::{frame, EnumNick, SparseTrackerState, TargetSource, TrackerEvent};
use crate::tracking::BBox;

static CAT: LazyLock<gst::DebugCategory> = LazyLock::new(|| {
    gst::DebugCategory::new(
        "sparsetracker",
        gst::DebugColorFlags::empty(),
        Some("Sparse-representation tracker"),
    )
});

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

/// The streaming state, created in `start()` and dropped in `stop()`.
struct State {
    info: Option<gst_video::VideoInfo>,
    engine: Engine,
    /// The settings the engine's tracker parameters were taken from.
    params_of: Arc<Settings>,
    /// A buffer could not be read once: later ones are only logged.
    unreadable_warned: bool,
    stream_id: Option<String>,
    scratch: frame::Scratch,
    results: Results,
    upstream: Upstream,
    /// The upstream classes by the ids the engine's detections carry.
    #[cfg(feature = "analytics")]
    classes: analytics::ClassIds,
}

/// One buffer's report with what only the glue knows about it.
#[derive(Default)]
struct Digested {
    report: FrameReport,
    /// The upstream object-detection Mtd of each detection (GstAnalytics builds).
    #[cfg(feature = "analytics")]
    od_of: Vec<Option<u32>>,
    /// The class of each of the report's targets (GstAnalytics builds).
    #[cfg(feature = "analytics")]
    class_of: Vec<Option<gst::glib::Quark>>,
    /// Warnings of the glue itself (an unreadable buffer, the results file).
    warnings: Vec<gst::Message>,
    /// With `strict`, the first refusal: posted as an element error, and the stream stops.
    fatal: Option<String>,
}

#[derive(Default)]
pub struct SparseTracker {
    settings: Mutex<Arc<Settings>>,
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
        self.requests.lock().unwrap().push(reqs, replace_init_box);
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
            .is_some_and(|s| !s.engine.tracked_any());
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

    /// Mouse selection: a drag's release requests its box.
    fn navigation(&self, nav: gst_video::NavigationEvent) {
        let selected = self.requests.lock().unwrap().navigate(nav);
        if let Some(bbox) = selected {
            self.request(Request::new(bbox, TargetSource::Navigation));
        }
    }

    /// `add-target`: the id of the new track (started on the next frame), 0 when refused.
    /// With max-targets=1 it replaces the running target.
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
            match guard.as_mut() {
                Some(state) => state.engine.add_target(bbox),
                None => {
                    drop(guard);
                    let max = self.settings.lock().unwrap().max_targets as usize;
                    self.requests.lock().unwrap().add_early(bbox, max)
                }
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

    /// `remove-target`: ends track `id` (terminated with the next frame). False when there
    /// is no such track.
    fn remove_target(&self, id: u64) -> bool {
        let mut guard = self.state.lock().unwrap();
        guard
            .as_mut()
            .is_some_and(|state| state.engine.remove_target(id))
    }
}

// The way of one buffer: digest, engine, annotate, post.
impl SparseTracker {
    /// Reads the buffer into the engine's input and runs the engine, under the state lock.
    #[allow(clippy::too_many_arguments)] // the buffer and what transform_ip took apart from the locks
    fn digest(
        &self,
        state: &mut State,
        settings: &Arc<Settings>,
        buf: &gst::BufferRef,
        requests: Vec<Request>,
        reset: bool,
        late: bool,
        times: &BufferTimes,
    ) -> Result<Digested, gst::FlowError> {
        let info = state.info.clone().ok_or(gst::FlowError::NotNegotiated)?;
        self.refresh_params(state, settings);
        let mut out = Digested::default();
        let mut input = input::frame_input(settings, &info, buf, requests, reset, times);
        input.inject_fault = settings.fault_at(state.engine.frame() + 1);
        if let Some(reason) = input::skip_reason(buf, late) {
            input.picture = Picture::Skipped(reason);
            out.report = state.engine.on_frame(input);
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
            self.unreadable(state, &why, &mut out);
            out.report = state.engine.on_frame(input);
            return Ok(out);
        };
        // taken out of the state for the frame so the rest of the state stays borrowable
        let mut scratch = std::mem::take(&mut state.scratch);
        match frame::luma_view(&vframe, &mut scratch) {
            Ok(luma) => {
                // with one target running, upstream detections are not looked at
                if !state.engine.single() || !state.engine.running() {
                    #[cfg_attr(not(feature = "analytics"), allow(unused_variables))]
                    let od_of = input::read_detections(
                        buf,
                        settings,
                        #[cfg(feature = "analytics")]
                        &mut state.classes,
                        &mut input,
                    );
                    #[cfg(feature = "analytics")]
                    {
                        out.od_of = od_of;
                    }
                }
                input.picture = Picture::Frame(&luma);
                out.report = state.engine.on_frame(input);
            }
            Err(e) => {
                self.unreadable(state, &format!("a frame cannot be read: {e}"), &mut out);
                out.report = state.engine.on_frame(input);
            }
        }
        drop(vframe);
        state.scratch = scratch;
        if CAT.above_threshold(gst::DebugLevel::Log) {
            gst::log!(CAT, imp = self, "{}", out.report.summary());
        }
        Ok(out)
    }

    /// A property written while running: its tracker parameters are for the targets started
    /// from now on.
    fn refresh_params(&self, state: &mut State, settings: &Arc<Settings>) {
        if Arc::ptr_eq(&state.params_of, settings) {
            return;
        }
        if let Err(e) = state.engine.set_params(settings.params()) {
            // settings are checked as they are written: not expected
            gst::warning!(CAT, imp = self, "new tracker settings not taken: {}", e);
        }
        state.params_of = settings.clone();
    }

    /// A buffer that cannot be read as its caps say: passed on untracked (`corrupted`), with
    /// one warning a stream (the rest are logged).
    fn unreadable(&self, state: &mut State, why: &str, out: &mut Digested) {
        if std::mem::replace(&mut state.unreadable_warned, true) {
            gst::debug!(CAT, imp = self, "{}", why);
        } else {
            out.warnings.push(self.warning(
                gst::StreamError::Decode,
                &format!("{why}: passed on untracked (later ones are logged only)"),
            ));
        }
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

    /// Whether upstream is live, asked once per stream (without our locks held: the query
    /// travels upstream).
    fn upstream(&self) -> Result<Upstream, gst::FlowError> {
        let known = self.state.lock().unwrap().as_ref().map(|s| s.upstream);
        match known.ok_or(gst::FlowError::Flushing)? {
            Upstream::Unknown => {
                let mut q = gst::query::Latency::new();
                let u = match self.obj().sink_pads()[0].peer_query(&mut q) {
                    false => Upstream::NotLive,
                    true => match q.result() {
                        (true, min, _) => Upstream::Live { latency: min },
                        _ => Upstream::NotLive,
                    },
                };
                gst::debug!(CAT, imp = self, "upstream: {:?}", u);
                if let Some(s) = self.state.lock().unwrap().as_mut() {
                    s.upstream = u;
                }
                Ok(u)
            }
            u => Ok(u),
        }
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

    /// A refusal of what the user asked (a box, a setting, the results file): one warning,
    /// or with `strict` the error that stops the stream after this buffer.
    fn refuse<T: gst::MessageErrorDomain>(
        &self,
        strict: bool,
        out: &mut Digested,
        error: T,
        text: &str,
    ) {
        if strict {
            gst::error!(CAT, imp = self, "{}", text);
            out.fatal.get_or_insert_with(|| text.to_string());
        } else {
            out.warnings.push(self.warning(error, text));
        }
    }

    /// The engine's notices as warnings (refusals: the error that stops the stream, with
    /// `strict`).
    fn take_notices(&self, strict: bool, out: &mut Digested) {
        for n in std::mem::take(&mut out.report.notices) {
            match n {
                Notice::Refused(text) => {
                    self.refuse(strict, out, gst::LibraryError::Settings, &text)
                }
                Notice::Clamped(text) => out
                    .warnings
                    .push(self.warning(gst::LibraryError::Settings, &text)),
                Notice::Failed(text) => {
                    gst::error!(CAT, imp = self, "{}", text);
                    out.warnings
                        .push(self.warning(gst::LibraryError::Failed, &text));
                }
            }
        }
    }

    /// Writes the CSV row(s) (switching files when `results-location` changed); the first
    /// write error becomes one warning, and no more rows are written to that file.
    fn write_results(
        &self,
        state: &mut State,
        settings: &Settings,
        times: &BufferTimes,
        out: &mut Digested,
    ) {
        let single = state.engine.single();
        if let Some(text) = state.results.switch(&settings.results_location, !single) {
            self.refuse(settings.strict, out, gst::ResourceError::OpenWrite, &text);
        }
        if let Err(text) = state.results.write(&out.report, times.pts, single) {
            self.refuse(settings.strict, out, gst::ResourceError::Write, &text);
        }
    }
}

// Output: what a tracked buffer carries and what is posted, with every lock released.
impl SparseTracker {
    /// ROI metas (and GstAnalytics Mtds) for the tracked targets, and the drawing.
    fn annotate(
        &self,
        buf: &mut gst::BufferRef,
        info: &gst_video::VideoInfo,
        settings: &Settings,
        out: &Digested,
        single: bool,
        drag: Option<Drag>,
    ) {
        let (fw, fh) = (info.width(), info.height());
        let report = &out.report;
        // a GAP or repeated picture carries the last tracked buffer's tracks, as its ROIs
        #[cfg(feature = "analytics")]
        if report.carries_boxes() {
            let tracks =
                analytics::tracks_of(&report.targets, &out.od_of, &out.class_of, &settings.label);
            if !tracks.is_empty() {
                if let Err(e) = analytics::attach_tracks(buf, &tracks, fw, fh) {
                    gst::warning!(CAT, imp = self, "cannot add the analytics meta: {}", e);
                }
            }
        }
        // a buffer skipped with nothing to repeat was not searched: no ROI, nothing drawn
        let targets = if report.carries_boxes() {
            &report.targets[..]
        } else {
            &[]
        };
        meta::add_rois(buf, targets, &settings.label, fw, fh);
        // idle frames (and every frame without draw) pass untouched: no writable map
        if !settings.draw || (targets.is_empty() && drag.is_none()) {
            return;
        }
        let style = overlay::Style {
            single,
            mask: settings.draw_mask,
            labels: settings.draw_label,
        };
        self.draw(buf, info, drag, |vf| {
            overlay::paint_targets(vf, targets, style, fw, fh)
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

    /// The warnings, the events and (with `post-messages`) the frame message, then the
    /// read-only properties.
    fn post_report(
        &self,
        out: Digested,
        settings: &Settings,
        info: &gst_video::VideoInfo,
        times: &BufferTimes,
    ) {
        for w in out.warnings {
            self.post(w);
        }
        let r = out.report;
        for mut e in r.events.iter().cloned() {
            e.timestamp = times.pts;
            e.running_time = times.running_time;
            e.stream_time = times.stream_time;
            self.post_event(e);
        }
        if settings.post_messages {
            let m = meta::frame_message(&r, times, info.width(), info.height());
            let s: gst::Structure = m.into();
            self.post(gst::message::Element::builder(s).src(&*self.obj()).build());
        }
        self.publish(PublishedStatus {
            state: r.state(),
            track_id: r.track_id(),
            n_targets: r.targets.len().min(u32::MAX as usize) as u32,
        });
    }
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
                            .request(Request::new(bbox, TargetSource::SetTarget));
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
                        gst::info!(CAT, obj = elem, "reset requested");
                        elem.imp().requests.lock().unwrap().reset();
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
                    Arc::make_mut(&mut self.settings.lock().unwrap()).init_box = boxes.clone();
                    init_box_requests(&boxes)
                }
                Err(reason) => vec![Request {
                    target: Target::Unparsable(reason),
                    source: TargetSource::InitBox,
                }],
            };
            self.request_all(reqs, true);
            return;
        }
        let checked = {
            let mut s = self.settings.lock().unwrap();
            s.with(name, value).map(|new| {
                *s = Arc::new(new);
                s.strict
            })
        };
        match checked {
            Ok(strict) => {
                gst::info!(CAT, imp = self, "{} -> {:?}", name, value);
                let clamped = self.settings.lock().unwrap().clamped(name);
                if let Some(text) = clamped {
                    self.refused_setting(strict, &text);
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
        static PAD_TEMPLATES: LazyLock<Vec<gst::PadTemplate>> = LazyLock::new(frame::pad_templates);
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
        let settings = self.settle()?;
        let (mut state, pool_warning) = new_state(&settings)?;
        let mut add_refusals = Vec::new();
        // add-target before start: first, so they get the ids the signal returned
        for b in std::mem::take(&mut self.requests.lock().unwrap().early_adds) {
            if let Err(e) = state.engine.add_target(b) {
                add_refusals.push(format!(
                    "add-target {} (before start) refused: {e}",
                    box_text(&b)
                ));
            }
        }
        let mot = !state.engine.single();
        let results_error = state.results.switch(&settings.results_location, mot);
        if settings.strict {
            if let Some(text) = add_refusals.first().or(results_error.as_ref()) {
                return Err(gst::error_msg!(
                    gst::ResourceError::Settings,
                    ("strict: {}", text)
                ));
            }
        }
        *self.state.lock().unwrap() = Some(state);
        if let Some(text) = pool_warning {
            self.post(self.warning(gst::ResourceError::NoSpaceLeft, &text));
        }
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
        Arc::make_mut(&mut self.settings.lock().unwrap()).started = false;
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
                    state.engine.new_segment();
                }
            }
            gst::EventView::FlushStop(_) => {
                // policy: every track restarts at its last box (same id), or init-box
                // applies again when none runs; no motion prior crosses the flush
                let init_box = self.settings.lock().unwrap().init_box.clone();
                if let Some(state) = self.state.lock().unwrap().as_mut() {
                    state.engine.flush(&init_box);
                    gst::info!(CAT, imp = self, "flush: tracks restart");
                }
            }
            gst::EventView::StreamStart(ss) => {
                let id = ss.stream_id().to_string();
                let init_box = self.settings.lock().unwrap().init_box.clone();
                if let Some(state) = self.state.lock().unwrap().as_mut() {
                    if state.stream_id.as_deref().is_some_and(|old| old != id) {
                        gst::info!(CAT, imp = self, "new stream {}: reset", id);
                        reset = Some(state.engine.new_stream(&init_box));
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
            let reset = std::mem::take(&mut r.reset);
            (std::mem::take(&mut r.targets), reset, r.drag)
        };
        let times = self.buffer_times(buf);
        let late = self.is_late(&settings, self.upstream()?, &times);
        let (out, info, single) = {
            let mut guard = self.state.lock().unwrap();
            let state = guard.as_mut().ok_or(gst::FlowError::Flushing)?;
            let mut out = self.digest(state, &settings, buf, pending, reset, late, &times)?;
            #[cfg(feature = "analytics")]
            {
                out.class_of = state.classes.of(&out.report.targets);
            }
            self.take_notices(settings.strict, &mut out);
            self.write_results(state, &settings, &times, &mut out);
            let info = state.info.clone().ok_or(gst::FlowError::NotNegotiated)?;
            (out, info, state.engine.single())
        };
        self.annotate(buf, &info, &settings, &out, single, drag);
        let fatal = out.fatal.clone();
        self.post_report(out, &settings, &info, &times);
        if let Some(text) = fatal {
            gst::element_imp_error!(self, gst::LibraryError::Settings, ("strict: {}", text));
            return Err(gst::FlowError::Error);
        }
        Ok(gst::FlowSuccess::Ok)
    }
}

impl SparseTracker {
    /// Settles the rules that two writes broke together (the same for either order) and
    /// posts what was refused; `start()` fails on invalid settings, and with `strict` on any
    /// refusal.
    fn settle(&self) -> Result<Arc<Settings>, gst::ErrorMessage> {
        let settled = {
            let mut s = self.settings.lock().unwrap();
            Arc::make_mut(&mut s)
                .settle()
                .map(|warnings| (s.clone(), warnings))
        };
        let mut refused = std::mem::take(&mut *self.refused.lock().unwrap());
        let (settings, warnings) = settled.map_err(|why| {
            gst::error_msg!(
                gst::LibraryError::Settings,
                ("Invalid tracker settings: {}", why)
            )
        })?;
        if !settings.strict {
            for w in &warnings {
                self.post(self.warning(gst::LibraryError::Settings, w));
            }
        }
        refused.extend(warnings);
        if settings.strict && !refused.is_empty() {
            return Err(gst::error_msg!(
                gst::LibraryError::Settings,
                ("strict: refused settings: {}", refused.join("; "))
            ));
        }
        Ok(settings)
    }
}

/// The streaming state for `settings`: the engine on the element's one worker pool
/// (`threads` > 0), and the warning to post when that pool cannot be started (the trackers
/// then run on rayon's shared pool, with the same boxes).
fn new_state(settings: &Arc<Settings>) -> Result<(State, Option<String>), gst::ErrorMessage> {
    let (engine, pool_warning) = Engine::with_threads(settings.params(), settings.targets_config())
        .map_err(|why| {
            gst::error_msg!(
                gst::LibraryError::Settings,
                ("Invalid tracker settings: {}", why)
            )
        })?;
    let state = State {
        info: None,
        engine,
        params_of: settings.clone(),
        unreadable_warned: false,
        stream_id: None,
        scratch: frame::Scratch::default(),
        results: Results::default(),
        upstream: Upstream::Unknown,
        #[cfg(feature = "analytics")]
        classes: analytics::ClassIds::default(),
    };
    Ok((state, pool_warning))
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
        let (event, was_interlaced) = {
            let mut guard = self.state.lock().unwrap();
            let state = guard
                .as_mut()
                .ok_or_else(|| gst::loggable_error!(CAT, "set_info before start"))?;
            let was_interlaced = state.info.as_ref().is_some_and(|i| i.is_interlaced());
            // the frame interval of the new rate is set with the next buffer
            state.info = Some(in_info.clone());
            (state.engine.resize(nw, nh), was_interlaced)
        };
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
