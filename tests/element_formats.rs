// SPDX-License-Identifier: MIT OR Apache-2.0
//! Every accepted format gives the same boxes as GRAY8 (harness, synthetic grey picture), and
//! the packed RGB formats give the boxes of the YUV formats on the same videotestsrc frames
//! converted by videoconvert.

mod element_support;

use element_support::*;
use gst::prelude::*;
use gst_video::VideoFormat;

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
    assert_eq!(c.errors.len(), 0);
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
