// SPDX-License-Identifier: MIT OR Apache-2.0
//! The `sparsetracker` element through gst-check's Harness and whole pipelines, on synthetic
//! frames: formats, properties, meta, messages, CSV, every way to start, caps changes,
//! flushes, restarts and a moving target. Bad input, live sources and concurrency have their
//! own files (`tests/element_*.rs`).

mod element_support;

use element_support::*;
use std::str::FromStr;

use gst::glib;
use gst::prelude::*;
use gst_check::Harness;
use gst_video::prelude::*;
use gst_video::{VideoFormat, VideoRegionOfInterestMeta};

use gstsparsetrack::sparsetracker::{SparseTrackerState, TargetSource, TrackerEventKind};

#[test]
fn property_surface_defaults_and_blurbs() {
    init();
    let d = gstsparsetrack::tracking::TrackerParams::default();
    let e = gst::ElementFactory::make("sparsetracker").build().unwrap();
    assert_eq!(e.property::<u32>("particles"), d.particles as u32);
    assert_eq!(e.property::<u64>("seed"), d.seed);
    assert_eq!(e.property::<u32>("threads"), d.threads as u32);
    assert_eq!(e.property::<u32>("lost-frames"), d.lost_frames);
    // f32 parameters read back as the decimal they were written as
    assert_eq!(e.property::<f64>("lost-confidence"), 0.3);
    assert_eq!(d.lost_confidence, 0.3);
    assert_eq!(e.property::<String>("label"), "object");
    assert_eq!(e.property::<String>("seed-roi-type"), "");
    assert_eq!(e.property::<String>("init-box"), "");
    assert_eq!(e.property::<i64>("max-lateness"), 100_000_000);
    assert!(!e.property::<bool>("draw"));
    assert!(!e.property::<bool>("draw-label"));
    // per-frame messages are asked for (30 a second would bury everything else)
    assert!(!e.property::<bool>("post-messages"));
    assert!(!e.property::<bool>("qos"), "qos must default to false");
    assert_eq!(
        e.property::<SparseTrackerState>("state"),
        SparseTrackerState::Idle
    );
    assert_eq!(e.property::<u64>("track-id"), 0);
    assert_eq!(e.property::<u32>("max-targets"), 1);
    assert_eq!(e.property::<u32>("probation-frames"), 5);
    assert_eq!(e.property::<i64>("lost-timeout"), 5_000_000_000);
    assert_eq!(e.property::<u32>("max-missed-detections"), 0);
    assert_eq!(e.property::<f64>("min-detection-confidence"), 0.0);
    assert_eq!(e.property::<u32>("n-targets"), 0);
    assert_eq!(
        e.property_value("model")
            .get::<gstsparsetrack::sparsetracker::SparseTrackerModel>()
            .unwrap(),
        gstsparsetrack::sparsetracker::SparseTrackerModel::Full
    );

    // a user-sized surface: the paper's symbols live in tracker-params, not as properties
    let ours: Vec<_> = e
        .list_properties()
        .iter()
        .filter(|p| p.owner_type() == e.type_())
        .map(|p| p.name().to_string())
        .collect();
    for gone in [
        "lambda",
        "tau",
        "xi",
        "omega",
        "kappa",
        "r1",
        "velocity-gain",
    ] {
        assert!(
            !ours.iter().any(|n| n == gone),
            "{gone} is still a property"
        );
    }
    let writable = e
        .list_properties()
        .iter()
        .filter(|p| p.owner_type() == e.type_() && p.flags().contains(glib::ParamFlags::WRITABLE))
        .count();
    // the multi-target settings (max-targets, probation-frames, lost-timeout,
    // max-missed-detections, min-detection-confidence), strict, and analytics-classes in
    // GStreamer 1.24+ builds
    assert!(
        (12..=26).contains(&writable),
        "{writable} writable properties: {ours:?}"
    );
    for p in e
        .list_properties()
        .iter()
        .filter(|p| p.owner_type() == e.type_())
    {
        let blurb = p.blurb().unwrap_or_default();
        for jargon in ["eq.", "Table III", "rayon"] {
            assert!(!blurb.contains(jargon), "{}: {blurb}", p.name());
        }
        assert!(blurb.len() > 20, "{}: {blurb}", p.name());
    }
    // tracker-params names every field it takes
    let tp = e.find_property("tracker-params").unwrap();
    let blurb = tp.blurb().unwrap();
    for d in gstsparsetrack::tracking::params::PARAMS {
        let named = e.find_property(d.name).is_some();
        assert!(
            named || blurb.contains(d.name),
            "{} is neither a property nor named by tracker-params",
            d.name
        );
    }

    // ranges come from the core's declaration
    let p = e.find_property("particles").unwrap();
    let p = p.downcast_ref::<glib::ParamSpecUInt>().unwrap();
    assert_eq!((p.minimum(), p.maximum()), (1, 100_000));
    for name in ["state", "track-id", "n-targets"] {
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
        "results-location",
        "tracker-params",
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
    assert_eq!(enum_nicks("preset"), ["paper", "uav"]);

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
    assert!(c.errors.is_empty() && c.warnings.is_empty());
    assert_eq!(
        r.elem.property::<SparseTrackerState>("state"),
        SparseTrackerState::Tracking
    );
    assert_eq!(r.elem.property::<u64>("track-id"), 1);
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

/// The four components (A, Y, U, V or A, R, G, B) of pixel (x, y) at 8 bits, the frame
/// converted to AYUV (ARGB) by GStreamer's video converter with its own colorimetry.
fn unpacked(vf: &gst_video::VideoFrameRef<&gst::BufferRef>, x: usize, y: usize) -> [u8; 4] {
    let info = vf.info();
    let target = if vf.format_info().is_rgb() {
        VideoFormat::Argb
    } else {
        VideoFormat::Ayuv
    };
    let out_info = gst_video::VideoInfo::builder(target, info.width(), info.height())
        .fps(info.fps())
        .colorimetry(&info.colorimetry())
        .chroma_site(info.chroma_site())
        .build()
        .unwrap();
    let mut config = gst_video::VideoConverterConfig::new();
    config.set_dither_method(gst_video::VideoDitherMethod::None);
    let conv = gst_video::VideoConverter::new(info, &out_info, Some(config)).unwrap();
    let mut out = gst::Buffer::with_size(out_info.size()).unwrap();
    {
        let b = out.get_mut().unwrap();
        let mut of = gst_video::VideoFrameRef::from_buffer_ref_writable(b, &out_info).unwrap();
        conv.frame_ref(vf, &mut of);
    }
    let of = gst_video::VideoFrameRef::from_buffer_ref_readable(out.as_ref(), &out_info).unwrap();
    let o = y * of.plane_stride()[0] as usize + 4 * x;
    of.plane_data(0).unwrap()[o..o + 4].try_into().unwrap()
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
        if !gstsparsetrack::sparsetracker::is_direct(&finfo) {
            // v210 and the like: the pixels as GStreamer converts them
            let orig = gst::Buffer::from_slice(before.clone());
            let orig =
                gst_video::VideoFrameRef::from_buffer_ref_readable(orig.as_ref(), &r.info).unwrap();
            let (x, y) = (W as usize - 1, H as usize - 1);
            assert_eq!(
                unpacked(&vf, x, y),
                unpacked(&orig, x, y),
                "{format:?}: corner changed"
            );
            let edge = unpacked(&vf, 40, 24);
            if finfo.is_rgb() {
                assert_eq!(edge[2], 255, "{format:?}: {edge:?}");
            } else {
                assert_eq!(edge[1], 149, "{format:?}: {edge:?}");
            }
            // the pixels inside the box are the picture's
            assert_eq!(unpacked(&vf, 42, 30), unpacked(&orig, 42, 30), "{format:?}");
            continue;
        }
        let stride = vf.plane_stride()[0] as usize;
        let ps = finfo.pixel_stride()[0] as usize;
        let data = vf.plane_data(0).unwrap();
        // the top 8 bits of component 0 at (x, y): a byte, or a 10- to 16-bit sample in a word
        let sample = |data: &[u8], x: usize, y: usize| {
            let o = y * stride + x * ps + finfo.poffset()[0] as usize;
            if finfo.depth()[0] > 8 {
                let b = [data[o], data[o + 1]];
                let w = if finfo.is_le() {
                    u16::from_le_bytes(b)
                } else {
                    u16::from_be_bytes(b)
                };
                ((w >> finfo.shift()[0]) >> (finfo.depth()[0] - 8)) as u8
            } else {
                data[o]
            }
        };
        let px = |x: usize, y: usize| sample(data, x, y);
        let orig_frame = gst_video::VideoFrameRef::from_buffer_ref_readable(
            gst::Buffer::from_slice(before.clone()).as_ref(),
            &r.info,
        )
        .unwrap()
        .plane_data(0)
        .unwrap()
        .to_vec();
        assert_eq!(
            px(W as usize - 1, H as usize - 1),
            sample(&orig_frame, W as usize - 1, H as usize - 1),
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
    let out = push_with_roi(&mut r, 1, "person", 3);
    assert!(rois(&out, W, H).is_empty());
    // the same picture again (no track yet, so not skipped as a repeat), with a car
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

#[test]
fn ready_to_playing_twice_restarts_cleanly() {
    init();
    let p = gst::parse::launch(
        "videotestsrc num-buffers=6 pattern=ball ! video/x-raw,format=I420,width=96,height=72 ! sparsetracker post-messages=true name=t init-box=30,20,24,24 particles=100 ! fakesink",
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

/// A bare element with its own bus, so refusals can be read.
fn element_with_bus() -> (gst::Element, gst::Bus) {
    init();
    let e = gst::ElementFactory::make("sparsetracker").build().unwrap();
    let bus = gst::Bus::new();
    e.set_bus(Some(&bus));
    (e, bus)
}

#[test]
fn tracker_params_are_checked_as_a_whole_when_set() {
    let (e, bus) = element_with_bus();
    e.set_property_from_str(
        "tracker-params",
        "params, velocity-gain=0.5, freeze-when-lost=false, tau=30",
    );
    // read back under the fields' own names and types: the paper's tau is update-angle
    let s = e.property::<gst::Structure>("tracker-params");
    assert_eq!(s.name(), "params");
    assert_eq!(s.get::<f64>("velocity-gain").unwrap(), 0.5);
    assert_eq!(s.get::<f64>("update-angle").unwrap(), 30.0);
    assert!(!s.has_field("tau"));
    assert!(!s.get::<bool>("freeze-when-lost").unwrap());
    assert!(drain(&bus).warnings.is_empty());
    // each refusal is one warning naming the field and the rule; the old structure stays
    for (bad, says) in [
        (
            "params, omega=0.05",
            "max-template-weight=0.05 times positive-templates (10) must be at least 1",
        ),
        (
            "params, r2=40, r3=20",
            "negative-outer-radius=20 must exceed negative-inner-radius (40)",
        ),
        (
            "params, negative-inner-radius=40, negative-outer-radius=20",
            "negative-outer-radius=20 must exceed negative-inner-radius (40)",
        ),
        (
            "params, lambda=500",
            "sparsity (lambda)=500 is outside 0 – 100",
        ),
        (
            "params, sparsity=500",
            "sparsity (lambda)=500 is outside 0 – 100",
        ),
        ("params, lambda=nan", "sparsity (lambda)=NaN is outside"),
        (
            "params, tau=abc",
            "update-angle (tau)=abc is not a number (0 – 90)",
        ),
        ("params, no-such-thing=1", "has no field no-such-thing"),
        (
            "params, particles=77",
            "particles has a property of its own",
        ),
        (
            "params, estimate-top=601",
            "estimate-top=601 must be at most particles (600)",
        ),
    ] {
        e.set_property_from_str("tracker-params", bad);
        let c = drain(&bus);
        assert_eq!(c.warnings.len(), 1, "{bad}: {:?}", c.warnings);
        assert!(c.warnings[0].contains(says), "{bad}: {}", c.warnings[0]);
        let kept = e.property::<gst::Structure>("tracker-params");
        assert_eq!(kept.get::<f64>("velocity-gain").unwrap(), 0.5, "{bad}");
    }
}

#[test]
fn a_rule_across_writes_is_refused_while_running_naming_both_values() {
    // started, a write that breaks a rule with an earlier one is refused whichever came last
    let r = rig(VideoFormat::Gray8, W, H, &[]);
    r.elem
        .set_property_from_str("tracker-params", "params, estimate-top=100");
    assert!(drain(&r.bus).warnings.is_empty());
    r.elem.set_property("particles", 50u32);
    let c = drain(&r.bus);
    assert_eq!(c.warnings.len(), 1, "{:?}", c.warnings);
    assert!(
        c.warnings[0]
            .contains("particles=50 refused: estimate-top=100 must be at most particles (50)"),
        "{}",
        c.warnings[0]
    );
    assert_eq!(r.elem.property::<u32>("particles"), 120);
    r.elem
        .set_property_from_str("tracker-params", "params, estimate-top=200");
    let c = drain(&r.bus);
    assert_eq!(c.warnings.len(), 1, "{:?}", c.warnings);
    assert!(
        c.warnings[0].contains("estimate-top=200 must be at most particles (120)"),
        "{}",
        c.warnings[0]
    );
    let kept = r.elem.property::<gst::Structure>("tracker-params");
    assert_eq!(kept.get::<u32>("estimate-top").unwrap(), 100);
}

#[test]
fn the_tracker_params_blurb_gives_each_field_its_meaning_range_and_default() {
    init();
    let e = gst::ElementFactory::make("sparsetracker").build().unwrap();
    let blurb = e
        .find_property("tracker-params")
        .unwrap()
        .blurb()
        .unwrap()
        .to_string();
    let defaults = gstsparsetrack::tracking::TrackerParams::default();
    // the field lines: "  name: meaning; range; default value [symbol]"
    let listed: Vec<(&str, &str)> = blurb
        .lines()
        .filter_map(|l| l.strip_prefix("  ")?.split_once(": "))
        .collect();
    let fields: Vec<_> = gstsparsetrack::tracking::params::PARAMS
        .iter()
        .filter(|d| e.find_property(d.name).is_none())
        .collect();
    assert_eq!(listed.len(), fields.len(), "{blurb}");
    for ((name, rest), d) in listed.iter().zip(&fields) {
        assert_eq!(*name, d.name);
        assert!(rest.starts_with(d.doc), "{name}: {rest}");
        assert!(rest.contains(&d.range.describe()), "{name}: {rest}");
        assert!(
            rest.contains(&format!("; default {}", d.get(&defaults))),
            "{name}: {rest}"
        );
        if let Some(sym) = d.symbol() {
            assert!(rest.contains(&format!("[{sym}")), "{name}: {rest}");
        }
    }
    // no paper symbol is a field name, the symbols only mark the fields they set
    for alias in [
        "lambda",
        "gamma",
        "tau",
        "xi",
        "omega",
        "r1",
        "r2",
        "r3",
        "beta",
        "kappa",
        "r1-fraction",
    ] {
        assert!(
            listed.iter().all(|(n, _)| *n != alias),
            "{alias} is listed as a field"
        );
        assert!(
            blurb.contains(&format!("alias {alias}]")) || blurb.contains(&format!("[{alias}]"))
        );
    }
    assert!(blurb.contains("Worth turning: small targets"), "{blurb}");
    for turned in [
        "positive-radius-fraction",
        "motion-translation-rel",
        "frame-interval",
    ] {
        assert!(fields.iter().any(|d| d.name == turned), "{turned}");
    }
    // the model's values say what each one does
    let model = e.find_property("model").unwrap();
    let model = model.downcast_ref::<glib::ParamSpecEnum>().unwrap();
    let names: Vec<_> = model
        .enum_class()
        .values()
        .iter()
        .map(|v| v.name().to_string())
        .collect();
    // (gst-inspect prints each nick beside its name, so the name does not repeat it)
    assert!(names[0].starts_with("sparse coding + temporal term + occlusion mask"));
    assert!(names.iter().all(|n| !n.starts_with("Model")), "{names:?}");
    let nick = |e: &gst::Element| {
        let v = e.property_value("model");
        glib::EnumValue::from_value(&v)
            .unwrap()
            .1
            .nick()
            .to_string()
    };
    for (value, written) in ["occlusion", "temporal", "l1", "full"]
        .iter()
        .zip(names.iter().rev())
    {
        e.set_property_from_str("model", "l1");
        e.set_property_from_str("model", value);
        assert_eq!(nick(&e), *value);
        e.set_property_from_str("model", "occlusion");
        e.set_property_from_str("model", written);
        assert_eq!(nick(&e), *value, "{written}");
    }
}

#[test]
fn tracker_params_reach_the_tracker() {
    // the same run with and without fields: an empty structure is the preset, fields change it
    let run = |tp: Option<&str>| {
        let mut props = vec![("init-box", boxed(&init_box_for(0)))];
        if let Some(tp) = tp {
            props.push((
                "tracker-params",
                gst::Structure::from_str(tp).unwrap().to_value(),
            ));
        }
        let mut r = rig(VideoFormat::Gray8, W, H, &props);
        for i in 0..6 {
            assert_eq!(rois(&r.push_scene(i), W, H).len(), 1);
        }
        drain(&r.bus)
            .frames
            .iter()
            .map(|m| m.bbox.unwrap())
            .map(|b| (b.x, b.y, b.w, b.h))
            .collect::<Vec<_>>()
    };
    let base = run(None);
    assert_eq!(
        run(Some("params")),
        base,
        "an empty structure changes nothing"
    );
    assert_ne!(
        run(Some("params, motion-translation=9.0, velocity-gain=0")),
        base,
        "the fields reach the tracker"
    );
}

#[test]
fn plugin_licence_and_origin_are_true() {
    init();
    let plugin = gst::Registry::get().find_plugin("sparsetrack").unwrap();
    // Cargo.toml says MIT OR Apache-2.0; GStreamer can name one: the MIT choice
    assert_eq!(plugin.license(), "MIT/X11");
    let root = std::path::Path::new(env!("CARGO_MANIFEST_DIR"));
    assert_eq!(env!("CARGO_PKG_LICENSE"), "MIT OR Apache-2.0");
    for f in ["LICENSE-MIT", "LICENSE-APACHE"] {
        assert!(root.join(f).is_file(), "{f} missing");
    }
    assert_eq!(plugin.origin(), "Unknown package origin");
    assert_eq!(plugin.plugin_name(), "sparsetrack");
}

#[test]
fn a_lost_target_is_drawn_dashed_and_the_label_shows_id_and_confidence() {
    let mut r = rig(
        VideoFormat::Gray8,
        W,
        H,
        &[
            ("init-box", boxed(&init_box_for(0))),
            ("draw", true.to_value()),
            ("draw-label", true.to_value()),
            // the empty frames after the target left are the same picture: tracked as new
            // frames, so that the track is lost
            ("skip-repeats", false.to_value()),
        ],
    );
    let luma = |b: &gst::Buffer| b.map_readable().unwrap().to_vec();
    let out = luma(&r.push_scene(0));
    // GRAY8: the box is white (255), the label's text too, on a black (0) background above
    let (x, y) = target_at(0);
    let row = |img: &[u8], yy: u32| img[(yy * W) as usize..((yy + 1) * W) as usize].to_vec();
    let top = row(&out, y);
    assert!(top[(x + 2) as usize..(x + TS - 2) as usize]
        .iter()
        .all(|&v| v == 255));
    let above: Vec<u8> = (0..y).flat_map(|yy| row(&out, yy)).collect();
    assert!(
        above.contains(&0) && above.contains(&255),
        "no label above the box"
    );
    // the target leaves: once lost, the last box is drawn dashed in grey 128 (the default
    // preset's correlation filter bridges up to 2 x lost-frames doubted frames, then
    // lost-frames more make it lost)
    for i in 1..30 {
        let g = scene(W, H, W + 10, H + 10, TS);
        r.h.push(buffer(&r.info, &g, i)).unwrap();
        let out = r.h.pull().unwrap();
        if r.elem.property::<SparseTrackerState>("state") == SparseTrackerState::Lost {
            let img = luma(&out);
            let c = drain(&r.bus);
            let b = c
                .events
                .iter()
                .rev()
                .find(|e| e.kind == TrackerEventKind::Lost)
                .and_then(|e| {
                    assert!(
                        e.bbox.is_none(),
                        "a lost event's box is NaN, as its frame's"
                    );
                    e.last_bbox
                })
                .expect("lost event with the last box");
            let (bx, by, bw) = (b.x.round() as u32, b.y.round() as u32, b.w.round() as u32);
            let edge = row(&img, by);
            let seg = &edge[bx as usize..(bx + bw).min(W) as usize];
            let dashes = seg.iter().filter(|&&v| v == 128).count();
            assert!(dashes > 2 && dashes < seg.len(), "not dashed: {seg:?}");
            return;
        }
    }
    panic!("the target was never reported lost");
}
