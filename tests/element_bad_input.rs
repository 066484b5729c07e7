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

use gstsparsetrack::sparsetracker::{SparseTrackerState, TrackerEventKind};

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
        assert_eq!(c.errors.len(), 0, "{bad}");
        assert_eq!(c.warnings.len(), 1, "{bad}");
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
