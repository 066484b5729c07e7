// SPDX-License-Identifier: MIT OR Apache-2.0
//! The bundled real clip (tests/data/carchase2: 80 frames of TinyTLP CarChase2 at 640x360)
//! through a whole gst-launch style pipeline: CSV complete, every box inside the frame, and the
//! car followed (scored against the bundled ground truth); then the same clip as a 10-bit
//! H.265 file (as HDR and D-Log drone footage is recorded) through `decodebin`, tracked in the
//! 10-bit formats decoders give, and as the packed YUV of capture cards.

use gst::prelude::*;
use gstsparsetrack::eval::metrics::summarize;
use gstsparsetrack::eval::otb::{read_boxes, read_results_csv};
use gstsparsetrack::tracking::BBox;

fn clip_dir() -> std::path::PathBuf {
    std::path::Path::new(env!("CARGO_MANIFEST_DIR")).join("tests/data/carchase2")
}

fn run_to_eos(launch: &str) {
    let p = gst::parse::launch(launch).unwrap();
    let bus = p.bus().unwrap();
    p.set_state(gst::State::Playing).unwrap();
    for m in bus.iter_timed(gst::ClockTime::from_seconds(120)) {
        match m.view() {
            gst::MessageView::Eos(_) => break,
            gst::MessageView::Error(e) => panic!("{launch}: {}", e.error()),
            _ => (),
        }
    }
    p.set_state(gst::State::Null).unwrap();
}

/// `SOURCE ! sparsetracker post-messages=true ... ! fakesink` from the clip's first box; the CSV's boxes, each
/// checked inside the 640x360 frame, and the truth.
fn track(source: &str, tag: &str) -> (Vec<Option<BBox>>, Vec<Option<BBox>>) {
    gst::init().unwrap();
    gstsparsetrack::plugin_register_static().unwrap();
    let truth = read_boxes(&clip_dir().join("groundtruth_rect.txt")).unwrap();
    let init = truth[0].unwrap();
    let csv =
        std::env::temp_dir().join(format!("sparsetrack-clip-{tag}-{}.csv", std::process::id()));
    run_to_eos(&format!(
        "{source} ! sparsetracker post-messages=true init-box={},{},{},{} particles=300 seed=3 \
         results-location={} post-messages=false ! fakesink",
        init.x,
        init.y,
        init.w,
        init.h,
        csv.display()
    ));
    let results = read_results_csv(&csv).unwrap();
    std::fs::remove_file(&csv).ok();
    for r in results.iter().flatten() {
        assert!(r.x >= 0.0 && r.y >= 0.0 && r.x + r.w <= 640.0 && r.y + r.h <= 360.0);
    }
    assert_eq!(results.len(), 80, "{tag}");
    (results, truth)
}

fn jpegs() -> String {
    format!(
        "multifilesrc location={}/img/%04d.jpg index=1 caps=image/jpeg,framerate=30/1 ! jpegdec",
        clip_dir().display()
    )
}

#[test]
fn bundled_clip_is_followed() {
    let (results, truth) = track(&jpegs(), "jpeg");
    let s = summarize(&results, &truth);
    assert!(s.failures <= 8, "{s:?}");
    assert!(s.mean_centre_error < 10.0, "{s:?}");
    assert!(s.success_50 > 0.8, "{s:?}");
}

#[test]
fn a_capture_cards_packed_yuv_gives_the_boxes_of_the_decoded_jpegs() {
    // USB and HDMI capture cards deliver YUY2 or UYVY (v4l2src): the same luma, so the same
    // boxes, with no videoconvert before the element
    let (planar, _) = track(&jpegs(), "i420");
    for format in ["YUY2", "UYVY"] {
        let source = format!("{} ! videoconvert ! video/x-raw,format={format}", jpegs());
        let (packed, _) = track(&source, format);
        assert_eq!(packed, planar, "{format}");
    }
}

#[test]
fn a_ten_bit_hevc_file_through_decodebin_is_followed() {
    gst::init().unwrap();
    for f in ["x265enc", "avdec_h265"] {
        assert!(
            gst::ElementFactory::find(f).is_some(),
            "{f} missing (gstreamer1.0-plugins-bad, gstreamer1.0-libav; scripts/setup.sh)"
        );
    }
    let dir = tempfile::tempdir().unwrap();
    let mp4 = dir.path().join("clip-10bit.mp4");
    run_to_eos(&format!(
        "{} ! videoconvert ! video/x-raw,format=I420_10LE ! x265enc speed-preset=ultrafast \
         ! h265parse ! mp4mux ! filesink location={}",
        jpegs(),
        mp4.display()
    ));
    let (eight, truth) = track(&jpegs(), "eight");
    let eight = summarize(&eight, &truth);
    // decodebin as a user writes it (avdec_h265 gives I420_10LE, which the element takes as
    // it is), and P010 as hardware decoders give it
    for (tail, tag) in [
        ("", "decodebin"),
        (" ! video/x-raw,format=I420_10LE", "i420-10"),
        (" ! videoconvert ! video/x-raw,format=P010_10LE", "p010"),
    ] {
        let source = format!("filesrc location={} ! decodebin{tail}", mp4.display());
        let (results, truth) = track(&source, tag);
        let s = summarize(&results, &truth);
        println!(
            "10-bit H.265 ({tag}): AUC {:.3}, success@0.5 {:.3}; the JPEGs: AUC {:.3}",
            s.auc, s.success_50, eight.auc
        );
        assert!(s.failures <= 8, "{tag}: {s:?}");
        assert!(s.success_50 > 0.8, "{tag}: {s:?}");
        // a lossy re-encoding: not the same pixels, but as well followed
        assert!(
            (s.auc - eight.auc).abs() < 0.08,
            "{tag}: {s:?} against {eight:?}"
        );
    }
}

#[test]
fn an_sdi_cards_v210_and_planar_rgb_are_followed() {
    // SDI capture cards deliver v210 (10-bit 4:2:2 in 32-bit words), RGB-coded streams decode
    // to planar GBR, Xilinx decoders to NV12_10LE32: all are read through GStreamer's own
    // unpacking, with no videoconvert before the element
    let (eight, truth) = track(&jpegs(), "eight-sdi");
    let eight = summarize(&eight, &truth);
    for format in ["v210", "Y210", "NV12_10LE32", "GBR", "GBR_10LE", "r210"] {
        let source = format!("{} ! videoconvert ! video/x-raw,format={format}", jpegs());
        let (results, truth) = track(&source, format);
        let s = summarize(&results, &truth);
        println!(
            "{format}: AUC {:.3}, success@0.5 {:.3}; the JPEGs: AUC {:.3}",
            s.auc, s.success_50, eight.auc
        );
        assert!(s.failures <= 8, "{format}: {s:?}");
        assert!(s.success_50 > 0.8, "{format}: {s:?}");
        // the same picture: the luma is the JPEGs' (v210), or converted twice (RGB)
        assert!(
            (s.auc - eight.auc).abs() < 0.03,
            "{format}: {s:?} against {eight:?}"
        );
    }
}
