// SPDX-License-Identifier: MIT OR Apache-2.0
//! The bundled real clip (tests/data/carchase2: 80 frames of TinyTLP CarChase2 at 640x360)
//! through a whole gst-launch style pipeline: CSV complete, every box inside the frame, and the
//! car followed (scored against the bundled ground truth).

use gst::prelude::*;
use gstsparsetrack::eval::metrics::summarize;
use gstsparsetrack::eval::otb::{read_boxes, read_results_csv};

#[test]
fn bundled_clip_is_followed() {
    gst::init().unwrap();
    gstsparsetrack::plugin_register_static().unwrap();
    let dir = std::path::Path::new(env!("CARGO_MANIFEST_DIR")).join("tests/data/carchase2");
    let truth = read_boxes(&dir.join("groundtruth_rect.txt")).unwrap();
    let init = truth[0].unwrap();
    let csv = std::env::temp_dir().join(format!("sparsetrack-clip-{}.csv", std::process::id()));
    let launch = format!(
        "multifilesrc location={}/img/%04d.jpg index=1 caps=image/jpeg,framerate=30/1 ! jpegdec \
         ! sparsetracker init-box={},{},{},{} particles=300 seed=3 \
         results-location={} post-messages=false ! fakesink",
        dir.display(),
        init.x,
        init.y,
        init.w,
        init.h,
        csv.display()
    );
    let p = gst::parse::launch(&launch).unwrap();
    let bus = p.bus().unwrap();
    p.set_state(gst::State::Playing).unwrap();
    for m in bus.iter_timed(gst::ClockTime::from_seconds(120)) {
        match m.view() {
            gst::MessageView::Eos(_) => break,
            gst::MessageView::Error(e) => panic!("{}", e.error()),
            _ => (),
        }
    }
    p.set_state(gst::State::Null).unwrap();
    let results = read_results_csv(&csv).unwrap();
    std::fs::remove_file(&csv).ok();
    for r in results.iter().flatten() {
        assert!(r.x >= 0.0 && r.y >= 0.0 && r.x + r.w <= 640.0 && r.y + r.h <= 360.0);
    }
    assert_eq!(results.len(), 80);
    let s = summarize(&results, &truth);
    assert!(s.failures <= 8, "{s:?}");
    assert!(s.mean_centre_error < 10.0, "{s:?}");
    assert!(s.success_50 > 0.8, "{s:?}");
}
