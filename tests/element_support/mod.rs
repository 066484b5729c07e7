// SPDX-License-Identifier: MIT OR Apache-2.0
//! Shared helpers of the element tests (`tests/element*.rs`): plugin init, a synthetic scene
//! with a textured target, buffers of any format (optionally with padded rows), a Harness rig
//! with its own bus, and collectors of the element's messages.
#![allow(dead_code)] // each test file uses a different part

use std::sync::Once;

use gst::glib;
use gst::prelude::*;
use gst_check::Harness;
use gst_video::prelude::*;
use gst_video::{VideoFormat, VideoInfo, VideoRegionOfInterestMeta};

use gstsparsetrack::sparsetracker::{TrackerEvent, TrackerEventKind, TrackerMessage};

static INIT: Once = Once::new();

pub fn init() {
    INIT.call_once(|| {
        gst::init().unwrap();
        gstsparsetrack::plugin_register_static().expect("register plugin");
    });
}

pub const W: u32 = 128;
pub const H: u32 = 96;
pub const TS: u32 = 24;

/// Every format the element accepts (its caps template's list).
pub const ALL_FORMATS: &[VideoFormat] = gstsparsetrack::sparsetracker::FORMATS;

/// Target top-left corner in frame `i` of the synthetic clip: 1 px right and 0.5 px down per
/// frame, starting at (30, 24).
pub fn target_at(i: u32) -> (u32, u32) {
    (30 + i, 24 + i / 2)
}

/// A smooth low-contrast background with a high-contrast checkered square of side `ts`.
pub fn scene(w: u32, h: u32, tx: u32, ty: u32, ts: u32) -> Vec<u8> {
    let mut v = Vec::with_capacity((w * h) as usize);
    for y in 0..h {
        for x in 0..w {
            let bg = 110.0 + 25.0 * ((x as f32) / 9.0).sin() * ((y as f32) / 7.0).cos();
            let val = if x >= tx && x < tx + ts && y >= ty && y < ty + ts {
                // two bright blobs and a dark one, placed relative to the target size
                let (u, q) = ((x - tx) as f32 / ts as f32, (y - ty) as f32 / ts as f32);
                let blob = |cx: f32, cy: f32, r: f32| {
                    (-((u - cx).powi(2) + (q - cy).powi(2)) / (r * r)).exp()
                };
                (60.0 + 190.0 * blob(0.3, 0.35, 0.22) + 150.0 * blob(0.72, 0.65, 0.18)
                    - 50.0 * blob(0.7, 0.2, 0.15))
                .clamp(16.0, 235.0)
            } else {
                bg
            };
            v.push(val as u8);
        }
    }
    v
}

/// Writes the grey picture `g` (w*h, values 16-235) into a mapped frame of any format: luma
/// = g, chroma 128, alpha 255, 16-bit grey = g * 257 (10 and 12 bits: its top bits), and for
/// RGB the grey R=G=B whose limited-range luma (what the element computes, as videoconvert
/// does) is g.
pub fn fill(vf: &mut gst_video::VideoFrameRef<&mut gst::BufferRef>, g: &[u8]) {
    let finfo = vf.format_info();
    let (w, h) = (vf.width() as usize, vf.height() as usize);
    if !gstsparsetrack::sparsetracker::is_direct(&finfo) {
        return fill_by_converting(vf, g);
    }
    let strides: Vec<i32> = vf.plane_stride().to_vec();
    for c in 0..finfo.n_components() as usize {
        let plane = finfo.plane()[c];
        let poff = finfo.poffset()[c] as usize;
        let ps = finfo.pixel_stride()[c] as usize;
        let (ws, hs) = (finfo.w_sub()[c], finfo.h_sub()[c]);
        let cw = (w + (1 << ws) - 1) >> ws;
        let ch = (h + (1 << hs) - 1) >> hs;
        let stride = strides[plane as usize] as usize;
        let wide = finfo.depth()[c] > 8;
        let (depth, shift) = (finfo.depth()[c], finfo.shift()[c]);
        let le = finfo.is_le();
        let data = vf.plane_data_mut(plane).unwrap();
        for y in 0..ch {
            for x in 0..cw {
                let grey = g[(y << hs).min(h - 1) * w + (x << ws).min(w - 1)];
                let v = if c == 3 {
                    255
                } else if finfo.is_yuv() && c > 0 {
                    128
                } else if finfo.is_rgb() {
                    rgb_for_luma(grey)
                } else {
                    grey
                };
                let o = y * stride + x * ps + poff;
                if wide {
                    // v * 257 at 16 bits, the top `depth` bits of it at `shift`
                    let v16 = ((v as u32 * 257) >> (16 - depth) << shift) as u16;
                    let b = if le {
                        v16.to_le_bytes()
                    } else {
                        v16.to_be_bytes()
                    };
                    data[o..o + 2].copy_from_slice(&b);
                } else {
                    data[o] = v;
                }
            }
        }
    }
}

/// [`fill`] for the formats without a fixed place per sample (v210, ...): the picture filled
/// into AYUV (or ARGB for RGB formats) and converted by GStreamer's video converter (the
/// videoconvert engine), with the same colorimetry and no dithering.
fn fill_by_converting(vf: &mut gst_video::VideoFrameRef<&mut gst::BufferRef>, g: &[u8]) {
    let out_info = vf.info().clone();
    let source = if vf.format_info().is_rgb() {
        VideoFormat::Argb
    } else {
        VideoFormat::Ayuv
    };
    let in_info = VideoInfo::builder(source, out_info.width(), out_info.height())
        .fps(out_info.fps())
        .colorimetry(&out_info.colorimetry())
        .chroma_site(out_info.chroma_site())
        .build()
        .unwrap();
    let mut src = gst::Buffer::with_size(in_info.size()).unwrap();
    {
        let b = src.get_mut().unwrap();
        let mut sf = gst_video::VideoFrameRef::from_buffer_ref_writable(b, &in_info).unwrap();
        fill(&mut sf, g);
    }
    let sf = gst_video::VideoFrameRef::from_buffer_ref_readable(src.as_ref(), &in_info).unwrap();
    let mut config = gst_video::VideoConverterConfig::new();
    config.set_dither_method(gst_video::VideoDitherMethod::None);
    let conv = gst_video::VideoConverter::new(&in_info, &out_info, Some(config)).unwrap();
    conv.frame_ref(&sf, vf);
}

/// The smallest grey level v with limited-range luma (220 v + 4096) >> 8 = `y` (16-235).
pub fn rgb_for_luma(y: u8) -> u8 {
    (0..=255u32)
        .find(|v| ((220 * v + 4096) >> 8) as u8 >= y)
        .unwrap_or(255) as u8
}

pub fn info(format: VideoFormat, w: u32, h: u32) -> VideoInfo {
    VideoInfo::builder(format, w, h)
        .fps(gst::Fraction::new(30, 1))
        .build()
        .unwrap()
}

pub fn buffer(info: &VideoInfo, g: &[u8], i: u64) -> gst::Buffer {
    let mut buf = gst::Buffer::with_size(info.size()).unwrap();
    {
        let b = buf.get_mut().unwrap();
        b.set_pts(gst::ClockTime::from_mseconds(i * 33));
        b.set_duration(gst::ClockTime::from_mseconds(33));
        let mut vf = gst_video::VideoFrameRef::from_buffer_ref_writable(b, info).unwrap();
        fill(&mut vf, g);
    }
    buf
}

/// A buffer whose rows are `pad` bytes longer than needed, described by a GstVideoMeta.
pub fn padded_buffer(
    format: VideoFormat,
    w: u32,
    h: u32,
    pad: u32,
    g: &[u8],
    i: u64,
) -> gst::Buffer {
    let mut pinfo = info(format, w, h);
    let mut align = gst_video::VideoAlignment::new(0, 0, pad, 0, &[0; gst_video::VIDEO_MAX_PLANES]);
    pinfo.align(&mut align).unwrap();
    let mut buf = buffer(&pinfo, g, i);
    {
        let b = buf.get_mut().unwrap();
        let n = pinfo.n_planes() as usize;
        gst_video::VideoMeta::add_full(
            b,
            gst_video::VideoFrameFlags::empty(),
            format,
            w,
            h,
            &pinfo.offset()[..n],
            &pinfo.stride()[..n],
        )
        .unwrap();
    }
    buf
}

pub fn tracker(props: &[(&str, glib::Value)]) -> gst::Element {
    // the per-frame messages (off by default) are what most tests read
    let e = gst::ElementFactory::make("sparsetracker")
        .property("particles", 120u32)
        .property("seed", 7u64)
        .property("post-messages", true)
        .build()
        .unwrap();
    for (k, v) in props {
        e.set_property_from_value(k, v);
    }
    e
}

pub struct Rig {
    pub h: Harness,
    pub bus: gst::Bus,
    pub elem: gst::Element,
    pub info: VideoInfo,
}

pub fn rig(format: VideoFormat, w: u32, h: u32, props: &[(&str, glib::Value)]) -> Rig {
    init();
    let elem = tracker(props);
    let bus = gst::Bus::new();
    elem.set_bus(Some(&bus));
    let mut hr = Harness::with_element(&elem, Some("sink"), Some("src"));
    hr.play();
    let info = info(format, w, h);
    hr.set_src_caps(info.to_caps().unwrap());
    Rig {
        h: hr,
        bus,
        elem,
        info,
    }
}

#[derive(Debug, Default)]
pub struct Collected {
    pub frames: Vec<TrackerMessage>,
    pub events: Vec<TrackerEvent>,
    /// Warning headlines.
    pub warnings: Vec<String>,
    pub errors: Vec<String>,
}

impl Collected {
    /// The events of `kind`, in the order they were posted.
    pub fn events_of(&self, kind: TrackerEventKind) -> Vec<&TrackerEvent> {
        self.events.iter().filter(|e| e.kind == kind).collect()
    }

    /// Appends what `more` collected (e.g. a later `drain`).
    pub fn extend(&mut self, more: Collected) {
        self.frames.extend(more.frames);
        self.events.extend(more.events);
        self.warnings.extend(more.warnings);
        self.errors.extend(more.errors);
    }
}

pub fn drain(bus: &gst::Bus) -> Collected {
    let mut c = Collected::default();
    while let Some(m) = bus.pop() {
        match m.view() {
            gst::MessageView::Element(e) => {
                let s = e.structure().unwrap();
                if s.name() == "sparsetracker" {
                    c.frames.push(TrackerMessage::try_from(s).unwrap());
                } else if s.name().starts_with("sparsetracker-") {
                    c.events.push(TrackerEvent::try_from(s).unwrap());
                }
            }
            gst::MessageView::Warning(w) => c.warnings.push(w.error().to_string()),
            gst::MessageView::Error(e) => c.errors.push(e.error().to_string()),
            _ => (),
        }
    }
    c
}

/// Our ROI metas on `buf`, checking the output invariant: inside the frame, >= min-size.
pub fn rois(buf: &gst::BufferRef, w: u32, h: u32) -> Vec<(u32, u32, u32, u32, i32, i32, String)> {
    buf.iter_meta::<VideoRegionOfInterestMeta>()
        .filter(|m| m.param("sparsetracker").is_some())
        .map(|m| {
            let (x, y, rw, rh) = m.rect();
            assert!(
                x + rw <= w && y + rh <= h,
                "ROI {:?} outside {w}x{h}",
                m.rect()
            );
            assert!(rw >= 4 && rh >= 4, "ROI {:?} below min-size", m.rect());
            let p = m.param("sparsetracker").unwrap();
            let conf = p.get::<f64>("confidence").unwrap();
            assert!((0.0..=1.0).contains(&conf));
            assert!(p.get::<f64>("occlusion").unwrap().is_finite());
            assert_eq!(p.get::<&str>("state").unwrap(), "tracking");
            assert_eq!(p.get::<u64>("track-id").unwrap(), m.id() as u64);
            (
                x,
                y,
                rw,
                rh,
                m.id(),
                m.parent_id(),
                m.roi_type().to_string(),
            )
        })
        .collect()
}

impl Rig {
    pub fn push_scene(&mut self, i: u32) -> gst::Buffer {
        let (tx, ty) = target_at(i);
        let g = scene(self.info.width(), self.info.height(), tx, ty, TS);
        self.h.push(buffer(&self.info, &g, i as u64)).unwrap();
        self.h.pull().unwrap()
    }
}

pub fn boxed(s: &str) -> glib::Value {
    s.to_value()
}

pub fn init_box_for(i: u32) -> String {
    let (x, y) = target_at(i);
    format!("{x},{y},{TS},{TS}")
}

pub fn centre_err(m: &TrackerMessage, i: u32) -> f64 {
    let b = m.bbox.expect("tracked box");
    let (tx, ty) = target_at(i);
    let (cx, cy) = (tx as f64 + TS as f64 / 2.0, ty as f64 + TS as f64 / 2.0);
    let (bx, by) = b.centre();
    ((bx as f64 - cx).powi(2) + (by as f64 - cy).powi(2)).sqrt()
}

/// Adds a bus message to `c`: our element messages, warnings and errors (as "source: text").
pub fn collect(c: &mut Collected, m: &gst::Message) {
    let src = m.src().map(|s| s.name().to_string()).unwrap_or_default();
    match m.view() {
        gst::MessageView::Warning(w) => c.warnings.push(w.error().to_string()),
        gst::MessageView::Error(e) => c.errors.push(format!("{src}: {}", e.error())),
        gst::MessageView::Element(e) => {
            let s = e.structure().unwrap();
            if s.name() == "sparsetracker" {
                c.frames.push(TrackerMessage::try_from(s).unwrap());
            } else if s.name().starts_with("sparsetracker-") {
                c.events.push(TrackerEvent::try_from(s).unwrap());
            }
        }
        _ => (),
    }
}

/// Runs `p` to EOS (panicking on an error) and collects its messages.
pub fn run_pipeline(p: &gst::Pipeline) -> Collected {
    let c = run_pipeline_to_end(p);
    assert!(c.errors.is_empty(), "error: {:?}", c.errors);
    c
}

/// Runs `p` until EOS or its first error and collects its messages.
pub fn run_pipeline_to_end(p: &gst::Pipeline) -> Collected {
    let bus = p.bus().unwrap();
    p.set_state(gst::State::Playing).unwrap();
    let mut c = Collected::default();
    for m in bus.iter_timed(gst::ClockTime::from_seconds(60)) {
        collect(&mut c, &m);
        match m.view() {
            gst::MessageView::Eos(_) | gst::MessageView::Error(_) => break,
            _ => (),
        }
    }
    p.set_state(gst::State::Null).unwrap();
    c
}
