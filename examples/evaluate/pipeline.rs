// SPDX-License-Identifier: MIT OR Apache-2.0
//! One tracker on one sequence through a real pipeline:
//! `appsrc (image/jpeg) ! jpegdec ! TRACKER ! appsink`.

use std::path::PathBuf;
use std::sync::{Arc, Mutex};
use std::time::{Duration, Instant};

use gst::prelude::*;
use gstsparsetrack::eval::{BBox, Sequence};
use indicatif::ProgressBar;

use super::cli::{Kind, TrackerSpec};

/// Frame rate stamped on the buffers (only the PTS spacing matters).
pub const FPS_N: i32 = 30;

/// What one pipeline run produced.
#[derive(Debug, Clone)]
pub struct RunResult {
    /// One box per frame (the previous box where the tracker reported none).
    pub boxes: Vec<Option<BBox>>,
    /// Frames (after the first) where the tracker reported no box.
    pub failures: usize,
    /// Wall time from PLAYING to EOS.
    pub elapsed: Duration,
}

impl RunResult {
    /// Frames per second of the whole pipeline (file reading, decoding, tracking).
    pub fn fps(&self) -> f64 {
        self.boxes.len() as f64 / self.elapsed.as_secs_f64().max(1e-9)
    }
}

/// Initialises GStreamer once and makes `sparsetracker` available if it can be found.
pub fn init() -> Result<(), String> {
    gst::init().map_err(|e| format!("gst::init failed: {e}"))?;
    static REGISTER: std::sync::Once = std::sync::Once::new();
    REGISTER.call_once(register_sparsetracker);
    Ok(())
}

/// Registers the element from this crate (statically linked, no plugin path needed).
fn register_sparsetracker() {
    if gst::ElementFactory::find("sparsetracker").is_none() {
        if let Err(e) = gstsparsetrack::plugin_register_static() {
            eprintln!("warning: registering sparsetracker failed: {e}");
        }
    }
}

/// Whether `sparsetracker` can be made.
pub fn sparsetracker_available() -> bool {
    gst::ElementFactory::find("sparsetracker").is_some()
}

fn make(factory: &str) -> Result<gst::Element, String> {
    gst::ElementFactory::make(factory).build().map_err(|_| {
        format!("cannot create element `{factory}` (is its plugin installed / registered?)")
    })
}

fn set_prop(el: &gst::Element, name: &str, value: &str) -> Result<(), String> {
    if el.find_property(name).is_none() {
        return Err(format!(
            "{} has no property `{name}`",
            el.factory()
                .map(|f| f.name().to_string())
                .unwrap_or_default()
        ));
    }
    // set_property_from_str panics on an unparsable value; check first.
    let pspec = el.find_property(name).expect("checked");
    if <gst::glib::Value as gst::prelude::GstValueExt>::deserialize_with_pspec(value, &pspec)
        .is_err()
    {
        return Err(format!(
            "bad value `{value}` for property `{name}` ({})",
            pspec.value_type()
        ));
    }
    el.set_property_from_str(name, value);
    Ok(())
}

/// The tracker part of the pipeline: (first element, last element).
fn tracker_elements(
    spec: &TrackerSpec,
    init: (u32, u32, u32, u32),
    seed: u64,
    global_props: &[(String, String)],
) -> Result<Vec<gst::Element>, String> {
    let (x, y, w, h) = init;
    match &spec.kind {
        Kind::Sparse { model } => {
            let t = make("sparsetracker")?;
            if let Some(p) = &spec.preset {
                set_prop(&t, "preset", p)?;
            }
            set_prop(&t, "model", model)?;
            set_prop(&t, "seed", &seed.to_string())?;
            set_prop(&t, "init-box", &format!("{x},{y},{w},{h}"))?;
            // names the element has as properties are set as such; every other tracker
            // parameter (the paper's symbols, the extensions) goes into one `tracker-params`
            // structure, checked as a whole by the element
            let mut params = gst::Structure::builder("params");
            let mut any = false;
            for (k, v) in spec.props.iter().chain(global_props) {
                if t.find_property(k).is_some() {
                    set_prop(&t, k, v)?;
                } else {
                    params = params.field(k.as_str(), v.as_str());
                    any = true;
                }
            }
            if any {
                let s = params.build();
                t.set_property("tracker-params", &s);
                // the element reads back each field under its own name and type (a paper
                // symbol as its descriptive name), so a refusal shows as fields missing
                let kept = t.property::<gst::Structure>("tracker-params");
                if kept.n_fields() != s.n_fields() {
                    return Err(format!("sparsetracker refused tracker-params {s}"));
                }
            }
            if t.find_property("qos").is_some() {
                t.set_property("qos", false);
            }
            Ok(vec![t])
        }
        Kind::Cv { algorithm } => {
            let conv = make("videoconvert")?;
            let filter = gst::ElementFactory::make("capsfilter")
                .property(
                    "caps",
                    gst::Caps::builder("video/x-raw")
                        .field("format", "RGB")
                        .build(),
                )
                .build()
                .map_err(|e| e.to_string())?;
            let t = make("cvtracker")?;
            set_prop(&t, "algorithm", algorithm)?;
            t.set_property("object-initial-x", x);
            t.set_property("object-initial-y", y);
            t.set_property("object-initial-width", w);
            t.set_property("object-initial-height", h);
            t.set_property("draw-rect", false);
            if t.find_property("qos").is_some() {
                t.set_property("qos", false);
            }
            for (k, v) in &spec.props {
                set_prop(&t, k, v)?;
            }
            Ok(vec![conv, filter, t])
        }
    }
}

/// The initial box, rounded to whole pixels (width/height at least 1).
pub fn rounded_init(r: &BBox) -> (u32, u32, u32, u32) {
    let x = r.x.round().max(0.0);
    let y = r.y.round().max(0.0);
    let w = r.w.round().max(1.0);
    let h = r.h.round().max(1.0);
    (x as u32, y as u32, w as u32, h as u32)
}

/// Checks that each frame is a readable JPEG (header only), naming the file otherwise.
pub fn check_frames(frames: &[PathBuf]) -> Result<(), String> {
    for f in frames {
        let ext_ok = f
            .extension()
            .and_then(|e| e.to_str())
            .is_some_and(|e| e.eq_ignore_ascii_case("jpg") || e.eq_ignore_ascii_case("jpeg"));
        if !ext_ok {
            return Err(format!(
                "{}: only JPEG frames can be fed to the pipeline (image/jpeg)",
                f.display()
            ));
        }
        let reader = image::ImageReader::open(f)
            .map_err(|e| format!("{}: cannot read frame: {e}", f.display()))?;
        let reader = reader
            .with_guessed_format()
            .map_err(|e| format!("{}: cannot read frame: {e}", f.display()))?;
        if reader.format() != Some(image::ImageFormat::Jpeg) {
            return Err(format!(
                "{}: unreadable image (not a JPEG file)",
                f.display()
            ));
        }
        reader
            .into_dimensions()
            .map_err(|e| format!("{}: unreadable image: {e}", f.display()))?;
    }
    Ok(())
}

/// One sample's result as seen on the appsink.
#[derive(Debug, Default)]
struct Collected {
    /// Per frame: `None` = no buffer arrived; `Some(None)` = buffer without ROI.
    frames: Vec<Option<Option<BBox>>>,
}

fn frame_duration(fps: u32) -> gst::ClockTime {
    gst::ClockTime::SECOND / u64::from(fps.max(1))
}

/// Settings shared by every run on one sequence.
pub struct RunSettings<'a> {
    /// sparsetracker properties applied to every sparse tracker.
    pub global_props: &'a [(String, String)],
    /// ROI meta type holding the tracker's box.
    pub roi_type: &'a str,
    /// JPEG decoder element.
    pub decoder: &'a str,
    /// Frame rate of the caps and timestamps (the element adapts its motion to it).
    pub fps: u32,
}

/// Runs `spec` on the first `n` frames of `seq`.
pub fn run(
    seq: &Sequence,
    n: usize,
    spec: &TrackerSpec,
    seed: u64,
    settings: &RunSettings<'_>,
    bar: &ProgressBar,
) -> Result<RunResult, String> {
    let RunSettings {
        global_props,
        roi_type,
        decoder,
        fps,
    } = *settings;
    let init_rect = seq
        .init_box()
        .ok_or_else(|| format!("{}: no initial box", seq.dir.display()))?;
    let init = rounded_init(&init_rect);
    let frames: Vec<PathBuf> = seq.frames[..n].to_vec();

    let pipeline = gst::Pipeline::new();
    let src = gstsparsetrack::eval::frames::jpeg_source(fps.max(1) as i32);
    let dec = make(decoder)?;
    let tracker = tracker_elements(spec, init, seed, global_props)?;
    let sink = gst_app::AppSink::builder().sync(false).build();

    let collected = Arc::new(Mutex::new(Collected {
        frames: vec![None; n],
    }));
    let coll = collected.clone();
    let roi_type_owned = roi_type.to_string();
    let bar_cb = bar.clone();
    sink.set_callbacks(
        gst_app::AppSinkCallbacks::builder()
            .new_sample(move |s| {
                let sample = s.pull_sample().map_err(|_| gst::FlowError::Eos)?;
                let Some(buffer) = sample.buffer() else {
                    return Ok(gst::FlowSuccess::Ok);
                };
                let idx = buffer.pts().map(|pts| {
                    (pts.nseconds() as f64 / frame_duration(fps).nseconds() as f64).round() as usize
                });
                let roi = buffer
                    .iter_meta::<gst_video::VideoRegionOfInterestMeta>()
                    .find(|m| m.roi_type() == roi_type_owned)
                    .map(|m| {
                        let (x, y, w, h) = m.rect();
                        BBox::new(x as f32, y as f32, w as f32, h as f32)
                    });
                if let Some(i) = idx {
                    let mut c = coll.lock().unwrap();
                    if let Some(slot) = c.frames.get_mut(i) {
                        *slot = Some(roi);
                    }
                }
                bar_cb.inc(1);
                Ok(gst::FlowSuccess::Ok)
            })
            .build(),
    );

    let mut chain: Vec<gst::Element> = vec![src.clone().upcast(), dec.clone()];
    chain.extend(tracker);
    chain.push(sink.clone().upcast());
    pipeline
        .add_many(&chain)
        .map_err(|e| format!("building pipeline: {e}"))?;
    gst::Element::link_many(&chain).map_err(|e| format!("linking pipeline: {e}"))?;

    // Feed the files from a thread; appsrc blocks when its queue is full.
    let src_thread = src.clone();
    let feed_frames = frames.clone();
    let feeder = std::thread::spawn(move || -> Result<(), String> {
        for (i, f) in feed_frames.iter().enumerate() {
            let data =
                std::fs::read(f).map_err(|e| format!("{}: cannot read frame: {e}", f.display()))?;
            let mut buf = gst::Buffer::from_mut_slice(data);
            {
                let b = buf.get_mut().expect("new buffer is writable");
                b.set_pts(frame_duration(fps) * i as u64);
                b.set_duration(frame_duration(fps));
            }
            if src_thread.push_buffer(buf).is_err() {
                // pipeline stopped (error or shutdown): the bus says why
                return Ok(());
            }
        }
        let _ = src_thread.end_of_stream();
        Ok(())
    });

    let start = Instant::now();
    let outcome = (|| -> Result<(), String> {
        pipeline
            .set_state(gst::State::Playing)
            .map_err(|_| bus_error(&pipeline).unwrap_or_else(|| "cannot start pipeline".into()))?;
        let bus = pipeline.bus().expect("pipeline has a bus");
        for msg in bus.iter_timed(gst::ClockTime::NONE) {
            use gst::MessageView;
            match msg.view() {
                MessageView::Eos(..) => return Ok(()),
                MessageView::Error(err) => return Err(describe_error(err)),
                _ => {}
            }
        }
        Ok(())
    })();
    let elapsed = start.elapsed();
    let _ = pipeline.set_state(gst::State::Null);
    let fed = feeder
        .join()
        .map_err(|_| "frame feeder panicked".to_string())?;
    fed?;
    outcome.map_err(|e| format!("{} on {}: {e}", spec.label, seq.name))?;

    let collected = std::mem::take(&mut collected.lock().unwrap().frames);
    assemble(&frames, &collected, &init_rect_rounded(init)).map(|(boxes, failures)| RunResult {
        boxes,
        failures,
        elapsed,
    })
}

fn init_rect_rounded(init: (u32, u32, u32, u32)) -> BBox {
    BBox::new(init.0 as f32, init.1 as f32, init.2 as f32, init.3 as f32)
}

/// Turns the appsink output into one box per frame; a frame without output buffer is an
/// error naming its file, a buffer without box keeps the previous box and is a failure.
fn assemble(
    frames: &[PathBuf],
    collected: &[Option<Option<BBox>>],
    init: &BBox,
) -> Result<(Vec<Option<BBox>>, usize), String> {
    let mut boxes = Vec::with_capacity(collected.len());
    let mut failures = 0;
    let mut last = *init;
    for (i, c) in collected.iter().enumerate() {
        match c {
            None => {
                return Err(format!(
                    "{}: frame {} produced no output buffer (the decoder could not decode it?)",
                    frames[i].display(),
                    i + 1
                ))
            }
            Some(Some(r)) => last = *r,
            Some(None) if i == 0 => last = *init,
            Some(None) => failures += 1,
        }
        boxes.push(Some(last));
    }
    Ok((boxes, failures))
}

fn describe_error(err: &gst::message::Error) -> String {
    let src = err
        .src()
        .map(|s| s.path_string().to_string())
        .unwrap_or_else(|| "pipeline".into());
    match err.debug() {
        Some(d) => format!("error from {src}: {} ({d})", err.error()),
        None => format!("error from {src}: {}", err.error()),
    }
}

fn bus_error(pipeline: &gst::Pipeline) -> Option<String> {
    let bus = pipeline.bus()?;
    let msg = bus.timed_pop_filtered(
        gst::ClockTime::from_mseconds(100),
        &[gst::MessageType::Error],
    )?;
    match msg.view() {
        gst::MessageView::Error(e) => Some(describe_error(e)),
        _ => None,
    }
}

/// The decoder choice is the library's frame loader's, so the pipeline and the core runs
/// decode alike.
pub use gstsparsetrack::eval::frames::choose_decoder;
