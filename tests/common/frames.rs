// SPDX-License-Identifier: MIT OR Apache-2.0
//! Shared by the core's integration tests, bench and examples (and the evaluate tool's decoder
//! choice): JPEG frames decoded to the luma plane the element sees, the shared-sequence
//! location, `name=value` parameter overrides, and a core run reported the way the element
//! reports it.
#![allow(dead_code)]

use std::path::{Path, PathBuf};

use gst_video::prelude::*;
use gstsparsetrack::sparsetracker::LastPicture;
use gstsparsetrack::tracking::params::frame_interval_for_gap;
use gstsparsetrack::tracking::{BBox, LumaView, Preset, TrackState, Tracker, TrackerParams};

/// An owned 8-bit grey frame, rows packed (stride = width).
pub struct GreyFrame {
    pub data: Vec<u8>,
    pub width: usize,
    pub height: usize,
}

impl GreyFrame {
    pub fn view(&self) -> LumaView<'_> {
        LumaView::from_u8(&self.data, self.width, self.height, self.width).expect("packed frame")
    }
}

/// `(components, max horizontal, max vertical sampling factor)` from a JPEG's SOF marker.
pub fn jpeg_layout(path: &Path) -> Option<(u8, u8, u8)> {
    let d = std::fs::read(path).ok()?;
    let mut i = 2;
    while i + 9 < d.len() && d[i] == 0xff {
        let marker = d[i + 1];
        let len = usize::from(d[i + 2]) << 8 | usize::from(d[i + 3]);
        if matches!(marker, 0xc0..=0xc3 | 0xc5..=0xc7 | 0xc9..=0xcb | 0xcd..=0xcf) {
            let n = d[i + 9];
            let (mut h, mut v) = (1, 1);
            for k in 0..usize::from(n) {
                let f = *d.get(i + 11 + 3 * k)?;
                h = h.max(f >> 4);
                v = v.max(f & 15);
            }
            return Some((n, h, v));
        }
        i += 2 + len;
    }
    None
}

/// The JPEG decoder for a sequence: `jpegdec`, except for single-component (grey) JPEGs with
/// a sampling factor above 1, which GStreamer 1.22's jpegdec cannot decode ("Buffer passed
/// to JPEG library is too small", every frame dropped; OTB Car4 is such a sequence): those
/// go through `avdec_mjpeg` (gstreamer1.0-libav).
pub fn choose_decoder(first_frame: &Path, forced: Option<&str>) -> Result<String, String> {
    if let Some(f) = forced {
        return Ok(f.to_string());
    }
    let grey_subsampled = matches!(jpeg_layout(first_frame), Some((1, h, v)) if h > 1 || v > 1);
    if !grey_subsampled {
        return Ok("jpegdec".into());
    }
    if gst::ElementFactory::find("avdec_mjpeg").is_some() {
        Ok("avdec_mjpeg".into())
    } else {
        Err(format!(
            "{}: grey JPEG with subsampled luma, which jpegdec (GStreamer 1.22) cannot decode; \
             install gstreamer1.0-libav (avdec_mjpeg) or pass --decoder",
            first_frame.display()
        ))
    }
}

/// Decodes the frames with GStreamer itself, `appsrc (image/jpeg, parsed) ! DECODER ! appsink`
/// with the decoder of [`choose_decoder`] (the evaluate tool's pipeline up to the tracker),
/// and keeps plane 0, the luma the element tracks on. So the core tests, benches and
/// `track_core` see exactly the pixels the element sees in a pipeline.
pub fn load_grey(paths: &[PathBuf]) -> Vec<GreyFrame> {
    try_load_grey(paths).unwrap_or_else(|e| panic!("decoding frames: {e}"))
}

pub fn try_load_grey(paths: &[PathBuf]) -> Result<Vec<GreyFrame>, String> {
    let Some(first) = paths.first() else {
        return Ok(Vec::new());
    };
    gst::init().map_err(|e| e.to_string())?;
    let decoder = choose_decoder(first, None)?;
    let pipeline = gst::Pipeline::new();
    let caps = gst::Caps::builder("image/jpeg")
        .field("parsed", true)
        .field("framerate", gst::Fraction::new(30, 1))
        .build();
    let src = gst_app::AppSrc::builder()
        .caps(&caps)
        .format(gst::Format::Time)
        .block(true)
        .max_buffers(4)
        .build();
    let dec = gst::ElementFactory::make(&decoder)
        .build()
        .map_err(|_| format!("no {decoder} element"))?;
    let sink = gst_app::AppSink::builder().sync(false).build();
    pipeline
        .add_many([src.upcast_ref(), &dec, sink.upcast_ref()])
        .map_err(|e| e.to_string())?;
    gst::Element::link_many([src.upcast_ref(), &dec, sink.upcast_ref()])
        .map_err(|e| e.to_string())?;
    pipeline
        .set_state(gst::State::Playing)
        .map_err(|e| e.to_string())?;
    let files = paths.to_vec();
    let feeder = std::thread::spawn(move || -> Result<(), String> {
        let dur = gst::ClockTime::SECOND / 30;
        for (i, f) in files.iter().enumerate() {
            let data = std::fs::read(f).map_err(|e| format!("{}: {e}", f.display()))?;
            let mut buf = gst::Buffer::from_mut_slice(data);
            {
                let b = buf.get_mut().expect("new buffer is writable");
                b.set_pts(dur * i as u64);
                b.set_duration(dur);
            }
            if src.push_buffer(buf).is_err() {
                return Ok(());
            }
        }
        let _ = src.end_of_stream();
        Ok(())
    });
    let mut out = Vec::with_capacity(paths.len());
    let result = (|| -> Result<(), String> {
        while out.len() < paths.len() {
            let sample = sink.pull_sample().map_err(|_| {
                let bus = pipeline.bus().expect("bus");
                match bus.pop_filtered(&[gst::MessageType::Error]) {
                    Some(m) => format!("{m:?}"),
                    None => format!("stream ended after {} of {} frames", out.len(), paths.len()),
                }
            })?;
            let caps = sample.caps().ok_or("sample without caps")?;
            let info = gst_video::VideoInfo::from_caps(caps).map_err(|e| e.to_string())?;
            if !(info.format_info().is_yuv() || info.format_info().is_gray())
                || info.format_info().depth()[0] != 8
            {
                return Err(format!("decoder gave {:?}, not 8-bit luma", info.format()));
            }
            let buffer = sample.buffer().ok_or("sample without buffer")?;
            let frame = gst_video::VideoFrameRef::from_buffer_ref_readable(buffer, &info)
                .map_err(|e| e.to_string())?;
            let (w, h) = (info.width() as usize, info.height() as usize);
            let stride = frame.plane_stride()[0] as usize;
            let plane = frame.plane_data(0).map_err(|e| e.to_string())?;
            let mut data = Vec::with_capacity(w * h);
            for row in plane.chunks(stride).take(h) {
                data.extend_from_slice(row.get(..w).ok_or("short row")?);
            }
            if data.len() != w * h {
                return Err("short plane".into());
            }
            out.push(GreyFrame {
                data,
                width: w,
                height: h,
            });
        }
        Ok(())
    })();
    let _ = pipeline.set_state(gst::State::Null);
    feeder.join().map_err(|_| "feeder panicked")??;
    result.map(|()| out)
}

/// `../shared/data/sequences` next to the repository, or `$SPARSETRACK_SEQUENCES`.
pub fn sequences_dir() -> Option<PathBuf> {
    let dir = std::env::var_os("SPARSETRACK_SEQUENCES")
        .map(PathBuf::from)
        .unwrap_or_else(|| Path::new(env!("CARGO_MANIFEST_DIR")).join("../shared/data/sequences"));
    dir.is_dir().then_some(dir)
}

pub fn parse_preset(s: &str) -> Preset {
    Preset::from_name(s).unwrap_or_else(|| panic!("unknown preset {s}"))
}

/// Sets one parameter by its element property name; panics with the error (tools and tests).
pub fn set_param(p: &mut TrackerParams, name: &str, value: &str) {
    p.set(name, value).unwrap_or_else(|e| panic!("{e}"));
}

/// The initial box as the evaluate tool gives it to the element: rounded to whole pixels.
pub fn rounded_init(r: &BBox) -> BBox {
    BBox::new(
        r.x.round().max(0.0),
        r.y.round().max(0.0),
        r.w.round().max(1.0),
        r.h.round().max(1.0),
    )
}

/// The element's ROI rectangle for a box: rounded edges, clamped to the frame.
pub fn roi_rect(b: &BBox, width: usize, height: usize) -> BBox {
    let (w, h) = (width as f32, height as f32);
    let x0 = b.x.round().clamp(0.0, w);
    let y0 = b.y.round().clamp(0.0, h);
    let x1 = (b.x + b.w).round().clamp(0.0, w);
    let y1 = (b.y + b.h).round().clamp(0.0, h);
    BBox::new(x0, y0, (x1 - x0).max(0.0), (y1 - y0).max(0.0))
}

/// What one core run gives, reported as the element and the evaluate tool report it.
pub struct CoreRun {
    /// One box per frame: the ROI rectangle while tracking, the previous box otherwise.
    pub boxes: Vec<Option<BBox>>,
    /// Frames (after the first) without a reported box (state lost).
    pub failures: usize,
    pub outputs: Vec<gstsparsetrack::tracking::TrackOutput>,
    pub seconds: f64,
}

/// How the element paces a stream of frames 1/30 s apart, for [`track_like_element`].
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum Pacing {
    /// The default: a frame that repeats the last tracked picture is skipped (`skip-repeats`)
    /// and the next one's frame interval counts it ([`frame_interval_for_gap`]).
    Rate,
    /// As [`Pacing::Rate`], but the interval stays the parameter's: the `paper` preset, or
    /// `frame-interval` set in `tracker-params`.
    Fixed,
}

impl Pacing {
    /// The element's pacing for these parameters: fixed for the paper's tracker (its
    /// extensions off), or when `frame_interval_set` says `frame-interval` was given.
    pub fn of(preset: Preset, frame_interval_set: bool) -> Self {
        if preset == Preset::Paper || frame_interval_set {
            Pacing::Fixed
        } else {
            Pacing::Rate
        }
    }
}

/// Runs the core from the rounded first box over `frames`, reporting boxes as the element
/// does (rounded, clamped, none while lost or below the minimum size, the previous box kept
/// by the evaluate tool), so its scores equal the pipeline's. A frame that repeats the last
/// tracked picture is skipped as the element skips it (its box the last one), and the next
/// frame's interval counts it as `pacing` says.
pub fn track_like_element(
    params: &TrackerParams,
    frames: &[GreyFrame],
    init: &BBox,
    pacing: Pacing,
) -> CoreRun {
    track_views_like_element(params, frames.len(), |i| frames[i].view(), init, pacing)
}

/// [`track_like_element`] over `count` frames given as views (16-bit ones, say).
pub fn track_views_like_element<'a>(
    params: &TrackerParams,
    count: usize,
    view: impl Fn(usize) -> LumaView<'a>,
    init: &BBox,
    pacing: Pacing,
) -> CoreRun {
    let init = rounded_init(init);
    let first = view(0);
    let (w, h) = (first.width(), first.height());
    let mut t = Tracker::new(params.clone(), &first, init).expect("init");
    let min = params.min_box_size;
    let mut last = roi_rect(&t.initial_output().bbox.clamp_to(w as f32, h as f32), w, h);
    let mut boxes = vec![Some(last)];
    let mut failures = 0;
    let mut outputs = Vec::with_capacity(count);
    outputs.push(t.initial_output());
    // the last tracked frame, its picture (the element's `skip-repeats` test), and whether it
    // gave a box
    let (mut tracked, mut last_sane) = (0, true);
    let mut picture = LastPicture::default();
    picture.keep(&first);
    let t0 = std::time::Instant::now();
    for i in 1..count {
        let f = view(i);
        if picture.repeats(&f) {
            // the element carries the last boxes on a repeat (none while lost)
            failures += usize::from(!last_sane);
            boxes.push(Some(last));
            outputs.push(outputs[outputs.len() - 1]);
            continue;
        }
        if pacing == Pacing::Rate {
            let gap = (i - tracked) as f64 * params.frame_interval as f64 / 30.0;
            let k = frame_interval_for_gap(gap).unwrap_or(params.frame_interval);
            t.set_frame_interval(k);
        }
        tracked = i;
        picture.keep(&f);
        let out = t.step(&f);
        let b = out.bbox.clamp_to(f.width() as f32, f.height() as f32);
        let sane = out.track_state == TrackState::Tracking
            && b.is_finite()
            && b.w >= min
            && b.h >= min
            && out.confidence.is_finite();
        last_sane = sane;
        if sane {
            last = roi_rect(&b, f.width(), f.height());
        } else {
            failures += 1;
        }
        boxes.push(Some(last));
        outputs.push(out);
    }
    CoreRun {
        boxes,
        failures,
        outputs,
        seconds: t0.elapsed().as_secs_f64(),
    }
}
