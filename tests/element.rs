// SPDX-License-Identifier: MIT OR Apache-2.0
//! The `sparsetracker` element through gst-check's Harness and whole pipelines, on synthetic
//! frames: formats, properties, meta, messages, CSV, every way to start, bad input, caps
//! changes, flushes, restarts and a moving target.

use std::sync::Once;

use gst::glib;
use gst::prelude::*;
use gst_check::Harness;
use gst_video::prelude::*;
use gst_video::{VideoFormat, VideoInfo, VideoRegionOfInterestMeta};

use gstsparsetrack::sparsetracker::{
    SparseTrackerState, TargetSource, TrackerEvent, TrackerEventKind, TrackerMessage,
};

static INIT: Once = Once::new();

fn init() {
    INIT.call_once(|| {
        gst::init().unwrap();
        gstsparsetrack::plugin_register_static().expect("register plugin");
    });
}

const W: u32 = 128;
const H: u32 = 96;
const TS: u32 = 24;

const ALL_FORMATS: &[VideoFormat] = &[
    VideoFormat::I420,
    VideoFormat::Yv12,
    VideoFormat::Nv12,
    VideoFormat::Nv21,
    VideoFormat::Y42b,
    VideoFormat::Y444,
    VideoFormat::Gray8,
    VideoFormat::Gray16Le,
    VideoFormat::Gray16Be,
    VideoFormat::Rgb,
    VideoFormat::Bgr,
    VideoFormat::Rgbx,
    VideoFormat::Bgrx,
    VideoFormat::Xrgb,
    VideoFormat::Xbgr,
    VideoFormat::Rgba,
    VideoFormat::Bgra,
    VideoFormat::Argb,
    VideoFormat::Abgr,
];

/// Target top-left corner in frame `i` of the synthetic clip: 1 px right and 0.5 px down per
/// frame, starting at (30, 24).
fn target_at(i: u32) -> (u32, u32) {
    (30 + i, 24 + i / 2)
}

/// A smooth low-contrast background with a high-contrast checkered square of side `ts`.
fn scene(w: u32, h: u32, tx: u32, ty: u32, ts: u32) -> Vec<u8> {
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
                .clamp(0.0, 255.0)
            } else {
                bg
            };
            v.push(val as u8);
        }
    }
    v
}

/// Writes the grey picture `g` (w*h) into a mapped frame of any format: luma / R=G=B = g,
/// chroma 128, alpha 255, 16-bit grey = g * 257.
fn fill(vf: &mut gst_video::VideoFrameRef<&mut gst::BufferRef>, g: &[u8]) {
    let finfo = vf.format_info();
    let (w, h) = (vf.width() as usize, vf.height() as usize);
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
        let le = finfo.is_le();
        let data = vf.plane_data_mut(plane).unwrap();
        for y in 0..ch {
            for x in 0..cw {
                let grey = g[(y << hs).min(h - 1) * w + (x << ws).min(w - 1)];
                let v = if c == 3 {
                    255
                } else if finfo.is_yuv() && c > 0 {
                    128
                } else {
                    grey
                };
                let o = y * stride + x * ps + poff;
                if wide {
                    let v16 = v as u16 * 257;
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

fn info(format: VideoFormat, w: u32, h: u32) -> VideoInfo {
    VideoInfo::builder(format, w, h)
        .fps(gst::Fraction::new(30, 1))
        .build()
        .unwrap()
}

fn buffer(info: &VideoInfo, g: &[u8], i: u64) -> gst::Buffer {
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
fn padded_buffer(format: VideoFormat, w: u32, h: u32, pad: u32, g: &[u8], i: u64) -> gst::Buffer {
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

fn tracker(props: &[(&str, glib::Value)]) -> gst::Element {
    let e = gst::ElementFactory::make("sparsetracker")
        .property("particles", 120u32)
        .property("seed", 7u64)
        .build()
        .unwrap();
    for (k, v) in props {
        e.set_property_from_value(k, v);
    }
    e
}

struct Rig {
    h: Harness,
    bus: gst::Bus,
    elem: gst::Element,
    info: VideoInfo,
}

fn rig(format: VideoFormat, w: u32, h: u32, props: &[(&str, glib::Value)]) -> Rig {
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
struct Collected {
    frames: Vec<TrackerMessage>,
    events: Vec<TrackerEvent>,
    warnings: usize,
    errors: usize,
}

fn drain(bus: &gst::Bus) -> Collected {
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
            gst::MessageView::Warning(_) => c.warnings += 1,
            gst::MessageView::Error(_) => c.errors += 1,
            _ => (),
        }
    }
    c
}

/// Our ROI metas on `buf`, checking the output invariant: inside the frame, >= min-size.
fn rois(buf: &gst::BufferRef, w: u32, h: u32) -> Vec<(u32, u32, u32, u32, i32, i32, String)> {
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
            assert_eq!(p.get::<i32>("track-id").unwrap(), m.id());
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
    fn push_scene(&mut self, i: u32) -> gst::Buffer {
        let (tx, ty) = target_at(i);
        let g = scene(self.info.width(), self.info.height(), tx, ty, TS);
        self.h.push(buffer(&self.info, &g, i as u64)).unwrap();
        self.h.pull().unwrap()
    }
}

fn boxed(s: &str) -> glib::Value {
    s.to_value()
}

fn init_box_for(i: u32) -> String {
    let (x, y) = target_at(i);
    format!("{x},{y},{TS},{TS}")
}

fn centre_err(m: &TrackerMessage, i: u32) -> f64 {
    let b = m.bbox.expect("tracked box");
    let (tx, ty) = target_at(i);
    let (cx, cy) = (tx as f64 + TS as f64 / 2.0, ty as f64 + TS as f64 / 2.0);
    ((b.x + b.width / 2.0 - cx).powi(2) + (b.y + b.height / 2.0 - cy).powi(2)).sqrt()
}

#[test]
fn property_defaults_ranges_and_preset_override() {
    init();
    let d = gstsparsetrack::tracking::TrackerParams::default();
    let e = gst::ElementFactory::make("sparsetracker").build().unwrap();
    assert_eq!(e.property::<u32>("particles"), d.particles as u32);
    assert_eq!(e.property::<f64>("lambda"), d.lambda as f64);
    assert_eq!(e.property::<f64>("gamma"), d.gamma as f64);
    assert_eq!(e.property::<f64>("tau"), d.tau_deg as f64);
    assert_eq!(e.property::<f64>("xi"), d.xi as f64);
    assert_eq!(e.property::<f64>("omega"), d.omega as f64);
    assert_eq!(e.property::<f64>("r1"), d.r1 as f64);
    assert_eq!(e.property::<f64>("r2"), d.r2 as f64);
    assert_eq!(e.property::<f64>("r3"), d.r3 as f64);
    assert_eq!(
        e.property::<u32>("positive-templates"),
        d.positive_templates as u32
    );
    assert_eq!(
        e.property::<u32>("negative-templates"),
        d.negative_templates as u32
    );
    assert_eq!(e.property::<f64>("beta"), d.beta as f64);
    assert_eq!(e.property::<f64>("kappa"), d.kappa as f64);
    assert_eq!(e.property::<u32>("template-size"), d.template_size as u32);
    assert_eq!(
        e.property::<f64>("motion-translation"),
        d.motion.translation as f64
    );
    assert_eq!(e.property::<f64>("motion-scale"), d.motion.scale as f64);
    assert_eq!(e.property::<u64>("seed"), d.seed);
    assert_eq!(e.property::<u32>("threads"), d.threads as u32);
    assert_eq!(e.property::<f64>("min-size"), d.min_box_size as f64);
    assert_eq!(e.property::<u32>("lost-frames"), d.lost_frames);
    assert_eq!(e.property::<String>("label"), "object");
    assert_eq!(e.property::<String>("seed-roi-type"), "");
    assert_eq!(e.property::<String>("init-box"), "");
    assert!(!e.property::<bool>("draw"));
    assert!(e.property::<bool>("post-messages"));
    assert!(!e.property::<bool>("qos"), "qos must default to false");
    assert_eq!(
        e.property::<SparseTrackerState>("state"),
        SparseTrackerState::Idle
    );
    assert_eq!(e.property::<i32>("track-id"), 0);
    assert_eq!(
        e.property_value("model")
            .get::<gstsparsetrack::sparsetracker::SparseTrackerModel>()
            .unwrap(),
        gstsparsetrack::sparsetracker::SparseTrackerModel::Full
    );

    // ranges as documented
    let p = e.find_property("particles").unwrap();
    let p = p.downcast_ref::<glib::ParamSpecUInt>().unwrap();
    assert_eq!((p.minimum(), p.maximum()), (1, 100_000));
    let t = e.find_property("tau").unwrap();
    let t = t.downcast_ref::<glib::ParamSpecDouble>().unwrap();
    assert_eq!((t.minimum(), t.maximum()), (0.0, 90.0));
    for name in ["state", "track-id"] {
        assert!(!e
            .find_property(name)
            .unwrap()
            .flags()
            .contains(glib::ParamFlags::WRITABLE));
    }
    for name in [
        "init-box",
        "particles",
        "draw",
        "post-messages",
        "lost-confidence",
    ] {
        assert!(e
            .find_property(name)
            .unwrap()
            .flags()
            .contains(gst::PARAM_FLAG_MUTABLE_PLAYING));
    }
    let enum_nicks = |name: &str| -> Vec<String> {
        let ps = e.find_property(name).unwrap();
        let ps = ps.downcast_ref::<glib::ParamSpecEnum>().unwrap();
        ps.enum_class()
            .values()
            .iter()
            .map(|v| v.nick().to_string())
            .collect()
    };
    assert_eq!(enum_nicks("model"), ["full", "l1", "temporal", "occlusion"]);
    assert_eq!(enum_nicks("state"), ["idle", "tracking", "lost"]);
    assert!(enum_nicks("preset").contains(&"paper".to_string()));

    // an explicit value wins over the preset, whatever the order
    e.set_property("particles", 150u32);
    e.set_property_from_str("preset", "paper");
    assert_eq!(e.property::<u32>("particles"), 150);
    e.set_property_from_str("model", "l1");
    e.set_property_from_str("preset", "paper");
    assert_eq!(
        e.property_value("model")
            .get::<gstsparsetrack::sparsetracker::SparseTrackerModel>()
            .unwrap(),
        gstsparsetrack::sparsetracker::SparseTrackerModel::L1
    );
    e.set_property("init-box", "1,2,30,40");
    assert_eq!(e.property::<String>("init-box"), "1,2,30,40");
}

#[test]
fn meta_and_messages_on_every_frame() {
    let mut r = rig(
        VideoFormat::Gray8,
        W,
        H,
        &[
            ("init-box", boxed(&init_box_for(0))),
            ("label", boxed("car")),
        ],
    );
    let notified = std::sync::Arc::new(std::sync::atomic::AtomicUsize::new(0));
    let n2 = notified.clone();
    r.elem.connect_notify(Some("state"), move |_, _| {
        n2.fetch_add(1, std::sync::atomic::Ordering::SeqCst);
    });
    for i in 0..6 {
        let out = r.push_scene(i);
        let roi = rois(&out, W, H);
        assert_eq!(roi.len(), 1, "frame {i}: one ROI");
        let (x, y, w, h, id, parent, ty) = roi[0].clone();
        assert_eq!((id, parent, ty.as_str()), (1, 0, "car"));
        if i == 0 {
            // the initialisation frame reports the initial box
            assert_eq!((x, y, w, h), (30, 24, TS, TS));
        }
    }
    let c = drain(&r.bus);
    assert_eq!(c.frames.len(), 6);
    for (i, m) in c.frames.iter().enumerate() {
        assert_eq!(m.frame, i as u64 + 1);
        assert_eq!(m.state, SparseTrackerState::Tracking);
        assert_eq!(m.track_id, 1);
        assert_eq!(
            m.timestamp,
            Some(gst::ClockTime::from_mseconds(i as u64 * 33))
        );
        assert_eq!(m.running_time, m.timestamp);
        assert_eq!(m.duration, Some(gst::ClockTime::from_mseconds(33)));
        assert!((0.0..=1.0).contains(&m.confidence));
        assert!(centre_err(m, i as u32) < 5.0, "frame {i}: {m:?}");
    }
    assert_eq!(c.events.len(), 1);
    assert_eq!(c.events[0].kind, TrackerEventKind::Acquired);
    assert_eq!(c.events[0].source, Some(TargetSource::InitBox));
    assert_eq!((c.events[0].frame_width, c.events[0].frame_height), (W, H));
    assert_eq!(c.errors + c.warnings, 0);
    assert_eq!(
        r.elem.property::<SparseTrackerState>("state"),
        SparseTrackerState::Tracking
    );
    assert_eq!(r.elem.property::<i32>("track-id"), 1);
    assert_eq!(notified.load(std::sync::atomic::Ordering::SeqCst), 1);

    // post-messages=false keeps only state-change messages
    r.elem.set_property("post-messages", false);
    r.push_scene(6);
    let c = drain(&r.bus);
    assert!(c.frames.is_empty());
}

#[test]
fn idle_frames_pass_untouched_and_report_nothing() {
    let mut r = rig(VideoFormat::I420, W, H, &[("draw", true.to_value())]);
    let g = scene(W, H, 30, 24, TS);
    let inbuf = buffer(&r.info, &g, 0);
    let before = inbuf.map_readable().unwrap().to_vec();
    r.h.push(inbuf).unwrap();
    let out = r.h.pull().unwrap();
    assert_eq!(out.map_readable().unwrap().as_slice(), &before[..]);
    assert!(rois(&out, W, H).is_empty());
    let c = drain(&r.bus);
    assert_eq!(c.frames.len(), 1);
    assert_eq!(c.frames[0].state, SparseTrackerState::Idle);
    assert!(c.frames[0].bbox.is_none());
    assert_eq!(c.frames[0].track_id, 0);
}

/// Runs the synthetic clip through one format and returns the per-frame boxes.
fn run_format(format: VideoFormat, padded: bool, frames: u32) -> Vec<(f64, f64, f64, f64)> {
    let mut r = rig(
        format,
        W,
        H,
        &[
            ("init-box", boxed(&init_box_for(0))),
            ("particles", 100u32.to_value()),
        ],
    );
    for i in 0..frames {
        let (tx, ty) = target_at(i);
        let g = scene(W, H, tx, ty, TS);
        let b = if padded {
            padded_buffer(format, W, H, 24, &g, i as u64)
        } else {
            buffer(&r.info, &g, i as u64)
        };
        r.h.push(b).unwrap();
        let out = r.h.pull().unwrap();
        assert_eq!(rois(&out, W, H).len(), 1, "{format:?} frame {i}");
    }
    let c = drain(&r.bus);
    assert_eq!(c.errors, 0);
    c.frames
        .iter()
        .map(|m| {
            let b = m.bbox.unwrap();
            (b.x, b.y, b.width, b.height)
        })
        .collect()
}

#[test]
fn every_format_matches_gray8_within_a_pixel() {
    const N: u32 = 10;
    let reference = run_format(VideoFormat::Gray8, false, N);
    assert_eq!(reference.len(), N as usize);
    let mut cases: Vec<(VideoFormat, bool)> = ALL_FORMATS.iter().map(|&f| (f, false)).collect();
    // padded rows described by a GstVideoMeta, for one format of each family
    for f in [
        VideoFormat::Gray8,
        VideoFormat::I420,
        VideoFormat::Nv12,
        VideoFormat::Gray16Le,
        VideoFormat::Rgb,
        VideoFormat::Bgrx,
    ] {
        cases.push((f, true));
    }
    for (format, padded) in cases {
        let boxes = run_format(format, padded, N);
        assert_eq!(boxes.len(), reference.len());
        for (i, (a, b)) in boxes.iter().zip(&reference).enumerate() {
            let d = [
                (a.0 - b.0).abs(),
                (a.1 - b.1).abs(),
                (a.2 - b.2).abs(),
                (a.3 - b.3).abs(),
            ];
            assert!(
                d.iter().all(|&d| d <= 1.0),
                "{format:?} padded={padded} frame {i}: {a:?} vs GRAY8 {b:?}"
            );
        }
    }
}

#[test]
fn draw_writes_the_box_in_every_format() {
    for &format in ALL_FORMATS {
        let mut r = rig(
            format,
            W,
            H,
            &[
                ("init-box", boxed("30,24,24,24")),
                ("draw", true.to_value()),
                ("draw-mask", true.to_value()),
            ],
        );
        let g = scene(W, H, 30, 24, TS);
        let inbuf = buffer(&r.info, &g, 0);
        let before = inbuf.map_readable().unwrap().to_vec();
        r.h.push(inbuf).unwrap();
        let out = r.h.pull().unwrap();
        let after = out.map_readable().unwrap().to_vec();
        assert_ne!(before, after, "{format:?}: nothing drawn");
        // the box edge is drawn, the far corner of the frame is untouched
        let vf = gst_video::VideoFrameRef::from_buffer_ref_readable(out.as_ref(), &r.info).unwrap();
        let finfo = vf.format_info();
        let stride = vf.plane_stride()[0] as usize;
        let ps = finfo.pixel_stride()[0] as usize;
        let data = vf.plane_data(0).unwrap();
        let px = |x: usize, y: usize| data[y * stride + x * ps + finfo.poffset()[0] as usize];
        let orig = gst_video::VideoFrameRef::from_buffer_ref_readable(
            gst::Buffer::from_slice(before.clone()).as_ref(),
            &r.info,
        )
        .unwrap()
        .plane_data(0)
        .unwrap()[(H as usize - 1) * stride + (W as usize - 1) * ps + finfo.poffset()[0] as usize];
        assert_eq!(
            px(W as usize - 1, H as usize - 1),
            orig,
            "{format:?}: corner changed"
        );
        let edge = px(40, 24);
        if finfo.is_rgb() {
            // first component is R (0 for green) — check G instead via its own offset
            let g_off = finfo.poffset()[1] as usize;
            let gdata = vf.plane_data(finfo.plane()[1]).unwrap();
            assert_eq!(gdata[24 * stride + 40 * ps + g_off], 255, "{format:?}");
        } else if finfo.is_yuv() {
            assert_eq!(edge, 149, "{format:?}");
        } else {
            assert_eq!(edge, 255, "{format:?}");
        }
        drop(vf);
    }
}

#[test]
fn csv_has_one_row_per_buffer() {
    let dir = std::env::temp_dir().join(format!("sparsetrack-csv-{}", std::process::id()));
    std::fs::create_dir_all(&dir).unwrap();
    let path = dir.join("track.csv");
    {
        let mut r = rig(
            VideoFormat::Gray8,
            W,
            H,
            &[("results-location", boxed(path.to_str().unwrap()))],
        );
        for i in 0..3 {
            r.push_scene(i);
        }
        r.elem.set_property("init-box", init_box_for(3));
        for i in 3..8 {
            r.push_scene(i);
        }
        r.h.push_event(gst::event::Eos::new());
        let text = std::fs::read_to_string(&path).unwrap();
        assert_eq!(text.lines().count(), 9, "flushed at EOS:\n{text}");
    }
    let text = std::fs::read_to_string(&path).unwrap();
    let lines: Vec<&str> = text.lines().collect();
    assert_eq!(lines[0], "frame,pts_ns,x,y,w,h,confidence,occlusion,state");
    assert_eq!(lines.len(), 9);
    for (i, l) in lines[1..4].iter().enumerate() {
        assert_eq!(
            *l,
            format!(
                "{},{},NaN,NaN,NaN,NaN,0.0000,0.0000,idle",
                i + 1,
                i as u64 * 33_000_000
            )
        );
    }
    let f: Vec<&str> = lines[4].split(',').collect();
    assert_eq!(f[0], "4");
    let (x, y) = target_at(3);
    assert_eq!(
        &f[2..6],
        &[
            format!("{x}.00"),
            format!("{y}.00"),
            "24.00".into(),
            "24.00".into()
        ]
    );
    assert_eq!(f[8], "tracking");
    for l in &lines[5..] {
        let f: Vec<&str> = l.split(',').collect();
        assert_eq!(f.len(), 9);
        assert!(f[2].parse::<f64>().unwrap().is_finite());
    }
    std::fs::remove_dir_all(&dir).ok();
}

#[test]
fn starts_from_set_target_signal_and_reset_stops() {
    let mut r = rig(VideoFormat::Nv12, W, H, &[]);
    r.push_scene(0);
    let (x, y) = target_at(1);
    r.elem.emit_by_name::<()>(
        "set-target",
        &[&(x as f64), &(y as f64), &(TS as f64), &(TS as f64)],
    );
    let out = r.push_scene(1);
    let roi = rois(&out, W, H);
    assert_eq!(roi.len(), 1);
    assert_eq!((roi[0].0, roi[0].1), (x, y));
    let out = r.push_scene(2);
    assert_eq!(rois(&out, W, H).len(), 1);
    r.elem.emit_by_name::<()>("reset", &[]);
    let out = r.push_scene(3);
    assert!(rois(&out, W, H).is_empty());
    assert_eq!(
        r.elem.property::<SparseTrackerState>("state"),
        SparseTrackerState::Idle
    );
    let c = drain(&r.bus);
    let kinds: Vec<_> = c.events.iter().map(|e| e.kind).collect();
    assert_eq!(kinds, [TrackerEventKind::Acquired, TrackerEventKind::Reset]);
    assert_eq!(c.events[0].source, Some(TargetSource::SetTarget));
    // a second target gets a new track id
    r.elem.emit_by_name::<()>(
        "set-target",
        &[&40.0f64, &30.0f64, &(TS as f64), &(TS as f64)],
    );
    let out = r.push_scene(4);
    assert_eq!(rois(&out, W, H)[0].4, 2);
}

#[test]
fn starts_from_upstream_roi_of_the_chosen_type() {
    let mut r = rig(VideoFormat::Gray8, W, H, &[("seed-roi-type", boxed("car"))]);
    let push_with_roi = |r: &mut Rig, i: u32, ty: &str, id: i32| {
        let (tx, ty_) = target_at(i);
        let g = scene(W, H, tx, ty_, TS);
        let mut b = buffer(&r.info, &g, i as u64);
        {
            let mut m = VideoRegionOfInterestMeta::add(b.get_mut().unwrap(), ty, (tx, ty_, TS, TS));
            m.set_id(id);
        }
        r.h.push(b).unwrap();
        r.h.pull().unwrap()
    };
    // another type does not seed
    let out = push_with_roi(&mut r, 0, "person", 3);
    assert!(rois(&out, W, H).is_empty());
    let out = push_with_roi(&mut r, 1, "car", 7);
    let roi = rois(&out, W, H);
    assert_eq!(roi.len(), 1);
    assert_eq!((roi[0].4, roi[0].5), (1, 7), "track id 1, parent id 7");
    // the upstream ROI is still there
    assert_eq!(out.iter_meta::<VideoRegionOfInterestMeta>().count(), 2);
    // while tracking, upstream ROIs do not re-seed
    let out = push_with_roi(&mut r, 2, "car", 8);
    assert_eq!(rois(&out, W, H)[0].5, 7);
    let c = drain(&r.bus);
    assert_eq!(c.events.len(), 1);
    assert_eq!(c.events[0].source, Some(TargetSource::Roi));
    assert_eq!(c.events[0].parent_id, 7);
}

#[test]
fn starts_from_a_mouse_drag() {
    let mut r = rig(VideoFormat::Bgrx, W, H, &[]);
    r.push_scene(0);
    let (x, y) = target_at(1);
    let nav = |e: gst_video::NavigationEvent| e.build();
    r.h.push_upstream_event(nav(gst_video::NavigationEvent::new_mouse_button_press(
        1, x as f64, y as f64,
    )));
    r.h.push_upstream_event(nav(gst_video::NavigationEvent::new_mouse_move(
        (x + 10) as f64,
        (y + 10) as f64,
    )));
    r.h.push_upstream_event(nav(gst_video::NavigationEvent::new_mouse_button_release(
        1,
        (x + TS) as f64,
        (y + TS) as f64,
    )));
    // the events travel on upstream
    let mut forwarded = 0;
    while let Some(e) = r.h.try_pull_upstream_event() {
        if e.type_() == gst::EventType::Navigation {
            forwarded += 1;
        }
    }
    assert_eq!(forwarded, 3);
    let out = r.push_scene(1);
    let roi = rois(&out, W, H);
    assert_eq!(roi.len(), 1);
    assert_eq!((roi[0].0, roi[0].1, roi[0].2, roi[0].3), (x, y, TS, TS));
    let c = drain(&r.bus);
    assert_eq!(c.events[0].source, Some(TargetSource::Navigation));
    // a click without a drag selects nothing
    r.h.push_upstream_event(nav(gst_video::NavigationEvent::new_mouse_button_press(
        1, 5.0, 5.0,
    )));
    r.h.push_upstream_event(nav(gst_video::NavigationEvent::new_mouse_button_release(
        1, 5.0, 5.0,
    )));
    r.push_scene(2);
    assert!(drain(&r.bus).events.is_empty());
}

#[test]
fn bad_boxes_warn_and_pass_frames_untouched() {
    for bad in [
        "5000,5000,20,20",
        "10,10,0,0",
        "10,10,2,2",
        "-100,-100,50,50",
        "nonsense",
        "1,2,3",
    ] {
        let mut r = rig(VideoFormat::I420, W, H, &[("draw", true.to_value())]);
        r.elem.set_property("init-box", bad);
        let g = scene(W, H, 30, 24, TS);
        let inbuf = buffer(&r.info, &g, 0);
        let before = inbuf.map_readable().unwrap().to_vec();
        r.h.push(inbuf).unwrap();
        let out = r.h.pull().unwrap();
        assert_eq!(out.map_readable().unwrap().as_slice(), &before[..], "{bad}");
        assert!(rois(&out, W, H).is_empty(), "{bad}");
        let c = drain(&r.bus);
        assert_eq!(c.errors, 0, "{bad}");
        assert_eq!(c.warnings, 1, "{bad}");
        let rejected: Vec<_> = c
            .events
            .iter()
            .filter(|e| e.kind == TrackerEventKind::InitRejected)
            .collect();
        assert_eq!(rejected.len(), 1, "{bad}: {:?}", c.events);
        assert!(rejected[0].reason.as_deref().is_some_and(|s| !s.is_empty()));
        assert_eq!(
            r.elem.property::<SparseTrackerState>("state"),
            SparseTrackerState::Idle
        );
    }
    // a box before caps are known, on a frame too small to track in
    let mut r = rig(VideoFormat::Gray8, 4, 4, &[("init-box", boxed("0,0,4,4"))]);
    r.h.push(buffer(&r.info, &[100; 16], 0)).unwrap();
    r.h.pull().unwrap();
    let c = drain(&r.bus);
    assert_eq!((c.errors, c.warnings), (0, 1));
    // a bad re-target while tracking keeps the current track
    let mut r = rig(
        VideoFormat::Gray8,
        W,
        H,
        &[("init-box", boxed(&init_box_for(0)))],
    );
    r.push_scene(0);
    r.elem
        .emit_by_name::<()>("set-target", &[&500.0f64, &500.0f64, &10.0f64, &10.0f64]);
    let out = r.push_scene(1);
    assert_eq!(rois(&out, W, H).len(), 1);
    assert_eq!(
        r.elem.property::<SparseTrackerState>("state"),
        SparseTrackerState::Tracking
    );
}

#[test]
fn tiny_and_odd_frames_are_fine() {
    for (w, h) in [(1, 1), (2, 2), (3, 5), (9, 9), (641, 481)] {
        for format in [VideoFormat::Gray8, VideoFormat::I420, VideoFormat::Rgb] {
            let mut r = rig(format, w, h, &[("init-box", boxed("0,0,8,8"))]);
            let g = vec![90u8; (w * h) as usize];
            for i in 0..2 {
                r.h.push(buffer(&r.info, &g, i)).unwrap();
                let out = r.h.pull().unwrap();
                rois(&out, w, h);
            }
            assert_eq!(drain(&r.bus).errors, 0);
        }
    }
}

#[test]
fn caps_change_rescales_and_continues() {
    // 256x192 with a 48 px target, then 128x96 with the same scene at half scale
    let mut r = rig(
        VideoFormat::Gray8,
        2 * W,
        2 * H,
        &[("init-box", boxed("60,48,48,48"))],
    );
    for i in 0..3 {
        let (tx, ty) = target_at(i);
        let g = scene(2 * W, 2 * H, 2 * tx, 2 * ty, 2 * TS);
        r.h.push(buffer(&r.info, &g, i as u64)).unwrap();
        rois(&r.h.pull().unwrap(), 2 * W, 2 * H);
    }
    let (w2, h2) = (W, H);
    let info2 = info(VideoFormat::Gray8, w2, h2);
    r.h.set_src_caps(info2.to_caps().unwrap());
    for i in 3..8 {
        let (tx, ty) = target_at(i);
        let g = scene(w2, h2, tx, ty, TS);
        r.h.push(buffer(&info2, &g, i as u64)).unwrap();
        let out = r.h.pull().unwrap();
        let roi = rois(&out, w2, h2);
        assert_eq!(roi.len(), 1, "frame {i}");
        assert_eq!(roi[0].4, 1, "same track id");
        let (cx, cy) = (roi[0].0 + roi[0].2 / 2, roi[0].1 + roi[0].3 / 2);
        let (ex, ey) = (tx + TS / 2, ty + TS / 2);
        assert!(
            (cx as i32 - ex as i32).abs() <= 6 && (cy as i32 - ey as i32).abs() <= 6,
            "frame {i}: {roi:?}"
        );
    }
    let c = drain(&r.bus);
    let resized: Vec<_> = c
        .events
        .iter()
        .filter(|e| e.kind == TrackerEventKind::Resized)
        .collect();
    assert_eq!(resized.len(), 1);
    assert_eq!(resized[0].old_frame_size, Some((2 * W, 2 * H)));
    assert_eq!((resized[0].frame_width, resized[0].frame_height), (w2, h2));
    let b = resized[0].bbox.unwrap();
    assert!(b.width < 28.0 && b.width > 20.0, "box rescaled: {b:?}");
    assert!(c
        .events
        .iter()
        .any(|e| e.kind == TrackerEventKind::Acquired && e.source == Some(TargetSource::Resize)));
    // and a format change at the same size just goes on
    let info3 = info(VideoFormat::I420, w2, h2);
    r.h.set_src_caps(info3.to_caps().unwrap());
    let (tx, ty) = target_at(8);
    r.h.push(buffer(&info3, &scene(w2, h2, tx, ty, TS), 8))
        .unwrap();
    assert_eq!(rois(&r.h.pull().unwrap(), w2, h2).len(), 1);
}

#[test]
fn flush_reinitialises_from_the_last_box_and_new_stream_resets() {
    let mut r = rig(
        VideoFormat::Gray8,
        W,
        H,
        &[("init-box", boxed(&init_box_for(0)))],
    );
    for i in 0..4 {
        r.push_scene(i);
    }
    drain(&r.bus);
    r.h.push_event(gst::event::FlushStart::new());
    r.h.push_event(gst::event::FlushStop::new(true));
    r.h.push_event(gst::event::Segment::new(&gst::FormattedSegment::<
        gst::ClockTime,
    >::new()));
    let out = r.push_scene(4);
    assert_eq!(rois(&out, W, H)[0].4, 1);
    let c = drain(&r.bus);
    assert_eq!(c.events.len(), 1);
    assert_eq!(c.events[0].kind, TrackerEventKind::Acquired);
    assert_eq!(c.events[0].source, Some(TargetSource::Flush));
    assert_eq!(c.events[0].track_id, 1);
    // a new stream: reset, then init-box applies again with a new track id
    r.h.push_event(gst::event::StreamStart::new("another-stream"));
    r.h.push_event(gst::event::Segment::new(&gst::FormattedSegment::<
        gst::ClockTime,
    >::new()));
    let out = r.push_scene(0);
    assert_eq!(rois(&out, W, H)[0].4, 2);
    let c = drain(&r.bus);
    let kinds: Vec<_> = c.events.iter().map(|e| e.kind).collect();
    assert_eq!(kinds, [TrackerEventKind::Reset, TrackerEventKind::Acquired]);
}

#[test]
fn gap_discont_and_missing_timestamps_are_tolerated() {
    let mut r = rig(
        VideoFormat::Gray8,
        W,
        H,
        &[("init-box", boxed(&init_box_for(0)))],
    );
    r.push_scene(0);
    r.h.push_event(gst::event::Gap::builder(gst::ClockTime::from_mseconds(33)).build());
    let (tx, ty) = target_at(2);
    let mut b = buffer(&r.info, &scene(W, H, tx, ty, TS), 2);
    {
        let b = b.get_mut().unwrap();
        b.set_flags(gst::BufferFlags::DISCONT);
        b.set_pts(gst::ClockTime::NONE);
        b.set_duration(gst::ClockTime::NONE);
    }
    r.h.push(b).unwrap();
    let out = r.h.pull().unwrap();
    assert_eq!(rois(&out, W, H).len(), 1);
    let c = drain(&r.bus);
    assert_eq!(c.errors, 0);
    let last = c.frames.last().unwrap();
    assert_eq!(
        (last.timestamp, last.running_time, last.duration),
        (None, None, None)
    );
}

#[test]
fn follows_a_moving_target() {
    let mut r = rig(
        VideoFormat::I420,
        W,
        H,
        &[
            ("init-box", boxed(&init_box_for(0))),
            ("particles", 200u32.to_value()),
        ],
    );
    for i in 0..40 {
        r.push_scene(i);
    }
    let c = drain(&r.bus);
    assert_eq!(c.frames.len(), 40);
    let mut sum = 0.0;
    for (i, m) in c.frames.iter().enumerate() {
        let e = centre_err(m, i as u32);
        assert_eq!(m.state, SparseTrackerState::Tracking, "frame {i}");
        assert!(e < 5.0, "frame {i}: centre error {e:.2} px, {m:?}");
        sum += e;
    }
    let mean = sum / c.frames.len() as f64;
    assert!(mean < 2.0, "mean centre error {mean:.2} px");
    assert!(!c.events.iter().any(|e| e.kind == TrackerEventKind::Lost));
}

fn run_pipeline(p: &gst::Pipeline) -> Collected {
    let bus = p.bus().unwrap();
    p.set_state(gst::State::Playing).unwrap();
    let mut c = Collected::default();
    for m in bus.iter_timed(gst::ClockTime::from_seconds(60)) {
        match m.view() {
            gst::MessageView::Eos(_) => break,
            gst::MessageView::Error(e) => panic!("error: {} ({:?})", e.error(), e.debug()),
            gst::MessageView::Warning(_) => c.warnings += 1,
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
    p.set_state(gst::State::Null).unwrap();
    c
}

#[test]
fn eos_before_any_target_is_no_error() {
    init();
    let p = gst::parse::launch(
        "videotestsrc num-buffers=5 ! video/x-raw,width=64,height=48 ! sparsetracker ! fakesink",
    )
    .unwrap()
    .downcast::<gst::Pipeline>()
    .unwrap();
    let c = run_pipeline(&p);
    assert_eq!(c.frames.len(), 5);
    assert!(c
        .frames
        .iter()
        .all(|m| m.state == SparseTrackerState::Idle && m.bbox.is_none()));
    assert_eq!(c.warnings, 0);
}

#[test]
fn ready_to_playing_twice_restarts_cleanly() {
    init();
    let p = gst::parse::launch(
        "videotestsrc num-buffers=6 pattern=ball ! video/x-raw,format=I420,width=96,height=72 ! sparsetracker name=t init-box=30,20,24,24 particles=100 ! fakesink",
    )
    .unwrap()
    .downcast::<gst::Pipeline>()
    .unwrap();
    for round in 0..2 {
        let c = run_pipeline(&p);
        assert_eq!(c.frames.len(), 6, "round {round}");
        assert_eq!(c.frames[0].frame, 1, "frame counter restarts");
        assert_eq!(c.frames[0].track_id, 1, "track ids restart");
        assert_eq!(
            c.events
                .iter()
                .filter(|e| e.kind == TrackerEventKind::Acquired)
                .count(),
            1
        );
        p.set_state(gst::State::Ready).unwrap();
    }
    let t = p.by_name("t").unwrap();
    assert_eq!(
        t.property::<SparseTrackerState>("state"),
        SparseTrackerState::Idle
    );
}

#[test]
fn set_target_before_start_is_kept() {
    init();
    let elem = tracker(&[]);
    let (x, y) = target_at(0);
    elem.emit_by_name::<()>(
        "set-target",
        &[&(x as f64), &(y as f64), &(TS as f64), &(TS as f64)],
    );
    let bus = gst::Bus::new();
    elem.set_bus(Some(&bus));
    let mut h = Harness::with_element(&elem, Some("sink"), Some("src"));
    h.play();
    let info = info(VideoFormat::Gray8, W, H);
    h.set_src_caps(info.to_caps().unwrap());
    h.push(buffer(&info, &scene(W, H, x, y, TS), 0)).unwrap();
    let out = h.pull().unwrap();
    assert_eq!(rois(&out, W, H).len(), 1);
    let c = drain(&bus);
    assert_eq!(c.events[0].source, Some(TargetSource::SetTarget));
}

#[test]
fn concurrent_retargeting_while_playing() {
    init();
    let p = gst::parse::launch(
        "videotestsrc num-buffers=40 pattern=ball ! video/x-raw,format=NV12,width=96,height=72 ! sparsetracker name=t particles=60 ! fakesink",
    )
    .unwrap()
    .downcast::<gst::Pipeline>()
    .unwrap();
    let t = p.by_name("t").unwrap();
    let stop = std::sync::Arc::new(std::sync::atomic::AtomicBool::new(false));
    let worker = {
        let (t, stop) = (t.clone(), stop.clone());
        std::thread::spawn(move || {
            let mut n = 0u32;
            while !stop.load(std::sync::atomic::Ordering::SeqCst) && n < 1000 {
                let k = (n % 40) as f64;
                match n % 4 {
                    0 => t.emit_by_name::<()>("set-target", &[&k, &k, &20.0f64, &20.0f64]),
                    1 => t.set_property("init-box", format!("{},{},16,16", 40.0 - k, k)),
                    2 => t.set_property("particles", 50 + n % 20),
                    _ => t.emit_by_name::<()>("reset", &[]),
                }
                let _ = t.property::<SparseTrackerState>("state");
                n += 1;
                std::thread::yield_now();
            }
            n
        })
    };
    let c = run_pipeline(&p);
    stop.store(true, std::sync::atomic::Ordering::SeqCst);
    assert!(worker.join().unwrap() > 0);
    assert_eq!(c.frames.len(), 40);
    for m in &c.frames {
        if let Some(b) = m.bbox {
            assert!(b.x >= 0.0 && b.y >= 0.0 && b.x + b.width <= 96.0 && b.y + b.height <= 72.0);
            assert!(b.width >= 4.0 && b.height >= 4.0);
        }
    }
}

#[test]
fn corrupted_buffers_pass_untracked_and_tracking_resumes() {
    let mut r = rig(
        VideoFormat::Gray8,
        W,
        H,
        &[("init-box", boxed(&init_box_for(0)))],
    );
    r.push_scene(0);
    r.push_scene(1);
    // a concealed frame: garbage pixels flagged CORRUPTED
    let mut b = buffer(&r.info, &vec![0u8; (W * H) as usize], 2);
    b.get_mut().unwrap().set_flags(gst::BufferFlags::CORRUPTED);
    r.h.push(b).unwrap();
    let out = r.h.pull().unwrap();
    assert!(rois(&out, W, H).is_empty(), "a corrupted buffer got a ROI");
    for i in 3..8 {
        r.push_scene(i);
    }
    let c = drain(&r.bus);
    assert_eq!(c.errors, 0);
    let last = c.frames.last().unwrap();
    assert_eq!(last.state, SparseTrackerState::Tracking);
    assert!(centre_err(last, 7) < 5.0, "{last:?}");
}

#[test]
fn tracker_params_structure_sets_core_parameters_and_refuses_bad_ones() {
    init();
    let e = gst::ElementFactory::make("sparsetracker").build().unwrap();
    e.set_property_from_str(
        "tracker-params",
        "params, velocity-gain=0.5, freeze-when-lost=false, particles=77",
    );
    // the named properties read the effective values
    assert_eq!(e.property::<f64>("velocity-gain"), 0.5);
    assert_eq!(e.property::<u32>("particles"), 77);
    let s = e.property::<gst::Structure>("tracker-params");
    assert_eq!(s.name(), "params");
    assert_eq!(s.get::<f64>("velocity-gain").unwrap(), 0.5);
    // a value that breaks a rule, or an unknown name, is refused: the old structure stays
    e.set_property_from_str("tracker-params", "params, omega=0.05");
    e.set_property_from_str("tracker-params", "params, no-such-thing=1");
    let kept = e.property::<gst::Structure>("tracker-params");
    assert_eq!(kept.get::<f64>("velocity-gain").unwrap(), 0.5);
    // and it reaches the tracker: a few particles still follow the synthetic target
    let mut r = rig(
        VideoFormat::Gray8,
        W,
        H,
        &[
            ("init-box", boxed(&init_box_for(0))),
            (
                "tracker-params",
                gst::Structure::builder("params")
                    .field("particles", 60i32)
                    .build()
                    .to_value(),
            ),
        ],
    );
    for i in 0..6 {
        let (tx, ty) = target_at(i);
        r.h.push(buffer(&r.info, &scene(W, H, tx, ty, TS), i as u64))
            .unwrap();
        assert_eq!(rois(&r.h.pull().unwrap(), W, H).len(), 1);
    }
}

#[test]
fn a_target_request_on_a_corrupted_buffer_waits_for_the_first_good_one() {
    let mut r = rig(
        VideoFormat::Gray8,
        W,
        H,
        &[("init-box", boxed(&init_box_for(0)))],
    );
    // the very first buffer, where init-box would apply, is a concealed frame
    let mut b = buffer(&r.info, &vec![0u8; (W * H) as usize], 0);
    b.get_mut().unwrap().set_flags(gst::BufferFlags::CORRUPTED);
    r.h.push(b).unwrap();
    assert!(rois(&r.h.pull().unwrap(), W, H).is_empty());
    let c = drain(&r.bus);
    assert!(
        !c.events
            .iter()
            .any(|e| e.kind == TrackerEventKind::Acquired),
        "templates were built from a corrupted buffer: {:?}",
        c.events
    );
    // the next good buffer starts the track, and it follows the target from there
    assert_eq!(rois(&r.push_scene(0), W, H).len(), 1);
    let c = drain(&r.bus);
    let acquired: Vec<_> = c
        .events
        .iter()
        .filter(|e| e.kind == TrackerEventKind::Acquired)
        .collect();
    assert_eq!(acquired.len(), 1);
    assert_eq!(acquired[0].frame, 2);
    for i in 1..6 {
        r.push_scene(i);
    }
    let c = drain(&r.bus);
    assert!(centre_err(c.frames.last().unwrap(), 5) < 5.0);
}
