// SPDX-License-Identifier: MIT OR Apache-2.0
//! Bad input: malformed and impossible boxes given every way, bad property values (NaN, inf,
//! negative, huge, invalid enums), unusable results paths, extreme geometry (1x1 to 8K, odd
//! sizes, padded strides, boxes at every edge), absurd mouse coordinates. The element warns
//! (one warning, with a text that says what and why), posts `sparsetracker-init-rejected`
//! for boxes, and never errors or panics.

mod element_support;

use element_support::*;
use gst::prelude::*;
use gst_video::VideoFormat;

use gstsparsetrack::sparsetracker::{SparseTrackerState, TargetSource, TrackerEventKind};
use gstsparsetrack::tracking::params::{ParamRange, PARAMS};

#[test]
fn bad_boxes_warn_and_pass_frames_untouched() {
    // (box, what the warning says): the same path and the same kind of text for all
    for (bad, says) in [
        (
            "5000,5000,20,20",
            "init-box 5000,5000,20,20 lies outside the 128x96 frame",
        ),
        ("10,10,0,0", "init-box 10,10,0,0 is empty"),
        (
            "10,10,2,2",
            "init-box 10,10,2,2 is smaller than min-size (4 px)",
        ),
        (
            "-100,-100,50,50",
            "init-box -100,-100,50,50 lies outside the 128x96 frame",
        ),
        ("nonsense", "init-box \"nonsense\" is not a box"),
        ("10,10,50", "init-box \"10,10,50\" is not a box"),
        ("abc", "init-box \"abc\" is not a box"),
        (
            "10;10;50;50",
            "init-box \"10\" (in \"10;10;50;50\") is not a box",
        ),
        ("10,10,50,50,5", "init-box \"10,10,50,50,5\" is not a box"),
        ("nan,10,50,50", "init-box \"nan,10,50,50\" is not a box"),
        ("draw=true", "write init-box=none"),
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
        assert_eq!(c.errors.len(), 0, "{bad}");
        assert_eq!(c.warnings.len(), 1, "{bad}");
        assert!(c.warnings[0].contains(says), "{bad}: {}", c.warnings[0]);
        let rejected: Vec<_> = c
            .events
            .iter()
            .filter(|e| e.kind == TrackerEventKind::InitRejected)
            .collect();
        assert_eq!(rejected.len(), 1, "{bad}: {:?}", c.events);
        assert_eq!(rejected[0].reason.as_deref(), Some(c.warnings[0].as_str()));
        assert_eq!(rejected[0].source, Some(TargetSource::InitBox));
        // posted for the buffer it was refused on, with its timestamps
        assert_eq!(rejected[0].timestamp, Some(gst::ClockTime::ZERO), "{bad}");
        assert_eq!(
            rejected[0].running_time,
            Some(gst::ClockTime::ZERO),
            "{bad}"
        );
        assert_eq!(rejected[0].frame, 1);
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
    assert_eq!((c.errors.len(), c.warnings.len()), (0, 1));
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
            assert!(drain(&r.bus).errors.is_empty());
        }
    }
}

#[test]
fn an_empty_init_box_is_no_box_and_no_warning() {
    let mut r = rig(
        VideoFormat::Gray8,
        W,
        H,
        &[("init-box", boxed(&init_box_for(0)))],
    );
    r.elem.set_property("init-box", "");
    assert_eq!(r.elem.property::<String>("init-box"), "");
    r.push_scene(0);
    let c = drain(&r.bus);
    assert!(c.warnings.is_empty(), "{:?}", c.warnings);
}

#[test]
fn refusals_on_a_gst_launch_line_are_posted_when_the_element_starts() {
    init();
    // parse::launch sets the properties before the element is in a bin with a bus
    let p = gst::parse::launch(
        "videotestsrc num-buffers=3 ! video/x-raw,format=GRAY8,width=64,height=48 \
         ! sparsetracker post-messages=true tracker-params=\"params, omega=0.05\" init-box= draw=true ! fakesink",
    )
    .unwrap()
    .downcast::<gst::Pipeline>()
    .unwrap();
    let c = run_pipeline(&p);
    // the third: the stream ended with nothing tracked
    assert_eq!(c.warnings.len(), 3, "{:?}", c.warnings);
    assert!(
        c.warnings[2].contains("nothing was tracked"),
        "{}",
        c.warnings[2]
    );
    assert!(
        c.warnings[0].contains("tracker-params \"params, omega=0.05\" refused"),
        "{}",
        c.warnings[0]
    );
    assert!(
        c.warnings[1].contains("init-box \"draw=true\""),
        "{}",
        c.warnings[1]
    );
    assert_eq!(c.frames.len(), 3);
}

#[test]
fn bad_targets_from_the_signal_are_refused_like_any_box() {
    for (x, y, w, h, says) in [
        (f64::NAN, 10.0, 20.0, 20.0, "is not four finite numbers"),
        (
            10.0,
            f64::INFINITY,
            20.0,
            20.0,
            "is not four finite numbers",
        ),
        (10.0, 10.0, -20.0, 20.0, "is empty"),
        (1e30, 1e30, 20.0, 20.0, "lies outside"),
        (-1e30, -1e30, 1e30, 1e30, "lies outside"),
    ] {
        let mut r = rig(VideoFormat::Gray8, W, H, &[]);
        r.elem.emit_by_name::<()>("set-target", &[&x, &y, &w, &h]);
        r.push_scene(0);
        let c = drain(&r.bus);
        assert!(c.errors.is_empty());
        assert_eq!(c.warnings.len(), 1, "{x},{y},{w},{h}: {:?}", c.warnings);
        assert!(
            c.warnings[0].starts_with("set-target ") && c.warnings[0].contains(says),
            "{}",
            c.warnings[0]
        );
        assert!(c
            .events
            .iter()
            .any(|e| e.kind == TrackerEventKind::InitRejected
                && e.source == Some(TargetSource::SetTarget)));
    }
}

/// Out-of-range text values for a declared parameter: NaN, infinities, negative, huge.
fn bad_texts(range: ParamRange) -> Vec<String> {
    match range {
        ParamRange::Float { min, max } => {
            let mut v: Vec<String> = ["nan", "inf", "-inf", "1e30", "-1e30"]
                .map(String::from)
                .into();
            v.push(format!("{}", max * 2.0 + 1.0));
            if min > f64::MIN {
                v.push(format!("{}", min - 1.0));
            }
            v
        }
        ParamRange::Int { .. } => ["-1", "1e30", "nan", "99999999999999999999999"]
            .map(String::from)
            .into(),
        ParamRange::Bool => vec!["maybe".into(), "2".into()],
        ParamRange::Choice(_) => vec!["E".into(), "".into()],
    }
}

#[test]
fn every_tracker_params_field_refuses_nan_inf_negative_and_huge_values() {
    init();
    let e = gst::ElementFactory::make("sparsetracker").build().unwrap();
    let bus = gst::Bus::new();
    e.set_bus(Some(&bus));
    let fields: Vec<_> = PARAMS
        .iter()
        .filter(|d| e.find_property(d.name).is_none())
        .collect();
    assert!(fields.len() > 30);
    for d in fields {
        for bad in bad_texts(d.range) {
            let st = gst::Structure::builder("params")
                .field(d.name, bad.as_str())
                .build();
            e.set_property("tracker-params", &st);
            let c = drain(&bus);
            // u64::MAX-wide fields (seed) take any non-negative integer
            if d.name == "seed" && bad == "99999999999999999999999" {
                continue;
            }
            assert_eq!(c.warnings.len(), 1, "{}={bad}: {:?}", d.name, c.warnings);
            assert!(c.warnings[0].contains(d.name), "{}", c.warnings[0]);
            assert_eq!(
                e.property::<gst::Structure>("tracker-params").n_fields(),
                0,
                "{}={bad} was kept",
                d.name
            );
        }
    }
}

#[test]
fn bad_values_of_the_named_properties_on_a_gst_launch_line_keep_the_defaults() {
    init();
    let defaults = gst::ElementFactory::make("sparsetracker").build().unwrap();
    for (name, bad) in [
        ("particles", "nan"),
        ("particles", "-1"),
        ("particles", "1e30"),
        ("particles", "0"),
        ("threads", "100000"),
        ("lost-frames", "0"),
        ("lost-confidence", "nan"),
        ("lost-confidence", "inf"),
        ("lost-confidence", "-1"),
        ("lost-confidence", "1e30"),
        ("max-lateness", "-9"),
        ("preset", "foo"),
        ("model", "E"),
    ] {
        // GStreamer's parser or GLib refuses these before the element sees them; the element
        // keeps its default and the pipeline runs
        let line = format!(
            "videotestsrc num-buffers=2 ! video/x-raw,format=GRAY8,width=64,height=48 \
             ! sparsetracker post-messages=true name=t {name}={bad} ! fakesink"
        );
        let p = match gst::parse::launch_full(&line, None, gst::ParseFlags::empty()) {
            Ok(p) => p.downcast::<gst::Pipeline>().unwrap(),
            Err(e) => {
                assert!(e.to_string().contains(name), "{name}={bad}: {e}");
                continue;
            }
        };
        let t = p.by_name("t").unwrap();
        assert_eq!(
            t.property_value(name).serialize().unwrap(),
            defaults.property_value(name).serialize().unwrap(),
            "{name}={bad}"
        );
        let c = run_pipeline(&p);
        assert_eq!(c.frames.len(), 2, "{name}={bad}");
    }
}

/// Pushes two frames of a textured picture at `w`x`h` with `init-box` and checks the output
/// invariant: ROIs inside the frame and at least min-size, no error, one warning at most.
fn geometry_case(format: VideoFormat, w: u32, h: u32, pad: u32, init: &str) -> Collected {
    let mut r = rig(
        format,
        w,
        h,
        &[("init-box", boxed(init)), ("particles", 30u32.to_value())],
    );
    let g: Vec<u8> = (0..w * h)
        .map(|i| (16 + (i % w * 7 + i / w * 13) % 200) as u8)
        .collect();
    for i in 0..2 {
        let b = if pad > 0 {
            padded_buffer(format, w, h, pad, &g, i)
        } else {
            buffer(&r.info, &g, i)
        };
        r.h.push(b).unwrap();
        let out = r.h.pull().unwrap();
        rois(&out, w, h);
    }
    let c = drain(&r.bus);
    assert!(c.errors.is_empty(), "{w}x{h} {init}: {:?}", c.errors);
    c
}

#[test]
fn extreme_geometry_from_1x1_to_8k_with_boxes_at_every_edge() {
    for (w, h) in [
        (1, 1),
        (2, 3),
        (7, 7),
        (8, 8),
        (9, 13),
        (641, 481),
        (1921, 1081),
    ] {
        for format in [
            VideoFormat::Gray8,
            VideoFormat::I420,
            VideoFormat::Nv12,
            VideoFormat::Rgb,
        ] {
            let c = geometry_case(format, w, h, 0, "0,0,8,8");
            // below 8x8 the box is refused with one warning, from 8x8 it is tracked
            let expect = usize::from(w < 8 || h < 8);
            assert_eq!(
                c.warnings.len(),
                expect,
                "{format:?} {w}x{h}: {:?}",
                c.warnings
            );
        }
    }
    let (w, h) = (641u32, 481u32);
    let (fw, fh) = (w as f32, h as f32);
    for init in [
        // at each edge and corner, half outside, larger than the frame, 8 px
        format!("{},{},40,40", -20, 100),
        format!("{},{},40,40", fw - 20.0, 100),
        format!("{},{},40,40", 100, -20),
        format!("{},{},40,40", 100, fh - 20.0),
        format!("{},{},40,40", fw - 40.0, fh - 40.0),
        "0,0,40,40".to_string(),
        format!("-100,-100,{},{}", fw + 200.0, fh + 200.0),
        "300,200,8,8".to_string(),
        format!("{},{},8,8", fw - 8.0, fh - 8.0),
    ] {
        for pad in [0, 24] {
            let c = geometry_case(VideoFormat::I420, w, h, pad, &init);
            // a box partly outside is tracked clamped, with one warning that says so
            let b: Vec<f32> = init.split(',').map(|v| v.parse().unwrap()).collect();
            let outside = b[0] < 0.0 || b[1] < 0.0 || b[0] + b[2] > fw || b[1] + b[3] > fh;
            assert_eq!(
                c.warnings.len(),
                usize::from(outside),
                "{init} pad {pad}: {:?}",
                c.warnings
            );
            if outside {
                assert!(
                    c.warnings[0]
                        .contains("partly outside the 641x481 frame: tracking the part inside"),
                    "{:?}",
                    c.warnings
                );
            }
            assert!(c.frames.iter().all(|f| f.track_id == 1), "{init}");
        }
    }
    // 8K: one frame at 7680x4320, padded, a box larger than the frame and an 8 px one
    for init in ["-10,-10,8000,5000", "4000,2000,8,8"] {
        let c = geometry_case(VideoFormat::Gray8, 7680, 4320, 64, init);
        let outside = init.starts_with('-');
        assert_eq!(
            c.warnings.len(),
            usize::from(outside),
            "8K {init}: {:?}",
            c.warnings
        );
    }
}

#[test]
fn absurd_mouse_coordinates_are_clamped_to_the_frame() {
    let mut r = rig(VideoFormat::I420, W, H, &[("draw", true.to_value())]);
    r.push_scene(0);
    let nav = |e: gst_video::NavigationEvent| e.build();
    r.h.push_upstream_event(nav(gst_video::NavigationEvent::new_mouse_button_press(
        1, -1e30, -1e30,
    )));
    r.h.push_upstream_event(nav(gst_video::NavigationEvent::new_mouse_move(
        1e30,
        f64::NAN,
    )));
    // the drag in progress is drawn, clamped: no overflow, no panic
    let out = r.push_scene(1);
    assert!(rois(&out, W, H).is_empty());
    r.h.push_upstream_event(nav(gst_video::NavigationEvent::new_mouse_button_release(
        1, 1e30, 1e30,
    )));
    // the selection is the whole frame, which is a valid target
    let out = r.push_scene(2);
    let roi = rois(&out, W, H);
    assert_eq!(roi.len(), 1);
    assert_eq!((roi[0].0, roi[0].1, roi[0].2, roi[0].3), (0, 0, W, H));
    let c = drain(&r.bus);
    assert!(c.errors.is_empty() && c.warnings.is_empty(), "{c:?}");
}

/// Runs three frames through `sparsetracker name=t <props>` from a launch line and returns
/// what was posted and the element.
fn launch_with(props: &str) -> (Collected, gst::Element) {
    init();
    let p = gst::parse::launch(&format!(
        "videotestsrc num-buffers=3 ! video/x-raw,format=GRAY8,width=64,height=48 \
         ! sparsetracker name=t post-messages=true init-box=10,10,20,20 particles=40 {props} ! fakesink"
    ))
    .unwrap()
    .downcast::<gst::Pipeline>()
    .unwrap();
    let c = run_pipeline(&p);
    let t = p.by_name("t").unwrap();
    (c, t)
}

#[test]
fn tracker_params_that_do_not_parse_whole_or_are_misnamed_are_refused_saying_why() {
    for (props, says) in [
        // GStreamer's parser stops at the ';' and leaves a structure without fields
        (
            "tracker-params=\"params; tau=30.0\"",
            "tracker-params \"params\" refused: it sets no field. Separate fields with ','",
        ),
        (
            "tracker-params=\"tracker, tau=30.0\"",
            "the structure is named tracker, where params is expected",
        ),
        (
            "tracker-params=\"params, template-size=(int)-16\"",
            "template-size=-16 is negative: it must be at least 4 (4 – 64)",
        ),
        (
            "tracker-params=\"params, coast-frames=2.5\"",
            "coast-frames=2.5 is not a whole number",
        ),
        (
            "tracker-params=\"params, tau=20, update-angle=30\"",
            "update-angle (tau) is given twice",
        ),
    ] {
        let (c, t) = launch_with(props);
        assert_eq!(c.warnings.len(), 1, "{props}: {:?}", c.warnings);
        assert!(c.warnings[0].contains(says), "{props}: {}", c.warnings[0]);
        assert_eq!(
            t.property::<gst::Structure>("tracker-params").n_fields(),
            0,
            "{props}"
        );
        assert_eq!(c.frames.len(), 3);
    }
}

#[test]
fn a_rule_between_a_property_and_a_field_does_not_depend_on_their_order() {
    let orders = [
        "particles=10 tracker-params=\"params, estimate-top=50, velocity-gain=0.2\"",
        "tracker-params=\"params, estimate-top=50, velocity-gain=0.2\" particles=10",
    ];
    for props in orders {
        let (c, t) = launch_with(props);
        // one warning naming both sides and their values, the same for either order
        assert_eq!(c.warnings.len(), 1, "{props}: {:?}", c.warnings);
        assert_eq!(
            c.warnings[0],
            "tracker-params estimate-top refused: estimate-top=50 must be at most particles (10); \
             the preset's estimate-top=0 is used",
            "{props}"
        );
        // the property wins, the field is dropped, the other fields stay
        assert_eq!(t.property::<u32>("particles"), 10, "{props}");
        let tp = t.property::<gst::Structure>("tracker-params");
        assert!(!tp.has_field("estimate-top"), "{props}: {tp}");
        assert_eq!(tp.get::<f64>("velocity-gain").unwrap(), 0.2, "{props}");
        assert_eq!(c.frames.len(), 3);
    }
    // a rule broken by one write alone (the other side is the preset's) is refused when set
    let (c, t) = launch_with("tracker-params=\"params, omega=0.05\"");
    assert_eq!(c.warnings.len(), 1, "{:?}", c.warnings);
    assert!(
        c.warnings[0].contains(
            "tracker-params \"params, omega=0.05\" refused: max-template-weight=0.05 times \
             positive-templates (10) must be at least 1"
        ),
        "{}",
        c.warnings[0]
    );
    assert_eq!(t.property::<gst::Structure>("tracker-params").n_fields(), 0);
}

#[test]
fn the_paper_symbols_set_the_fields_named_for_users() {
    let (c, t) = launch_with(
        "tracker-params=\"params, lambda=0.01, r1-fraction=0.3, kappa=0.5, update-angle=20\"",
    );
    assert!(c.warnings.is_empty(), "{:?}", c.warnings);
    let tp = t.property::<gst::Structure>("tracker-params");
    let names: Vec<_> = tp.fields().map(|f| f.to_string()).collect();
    assert_eq!(
        names,
        [
            "sparsity",
            "positive-radius-fraction",
            "background-weight",
            "update-angle"
        ]
    );
    assert_eq!(tp.get::<f64>("sparsity").unwrap(), 0.01);
    assert_eq!(tp.get::<f64>("positive-radius-fraction").unwrap(), 0.3);
    assert_eq!(tp.get::<f64>("background-weight").unwrap(), 0.5);
    assert_eq!(tp.get::<f64>("update-angle").unwrap(), 20.0);
    // what is read back can be set again as it is
    t.set_property("tracker-params", &tp);
    assert_eq!(t.property::<gst::Structure>("tracker-params"), tp);
}
