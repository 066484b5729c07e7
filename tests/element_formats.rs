// SPDX-License-Identifier: MIT OR Apache-2.0
//! Every accepted format gives the same boxes as GRAY8 (harness, synthetic grey picture; the
//! formats without a fixed place per sample, v210 and the like, written by GStreamer's pack), and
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
            (b.x as f64, b.y as f64, b.w as f64, b.h as f64)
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
        VideoFormat::I42010le,
        VideoFormat::P01010be,
        VideoFormat::Yuy2,
        VideoFormat::Ayuv,
        VideoFormat::Rgb,
        VideoFormat::Bgrx,
        VideoFormat::V210,
        VideoFormat::Gbr10le,
        VideoFormat::Rgb16,
        VideoFormat::Gray10Le32,
    ] {
        cases.push((f, true));
    }
    for (format, padded) in cases {
        let boxes = run_format(format, padded, N);
        assert_eq!(boxes.len(), reference.len());
        // RGB15/BGR15 and RGB16/BGR16 keep 5 or 6 bits of each component, a coarser
        // picture than GRAY8's (measured: within 1.15 px; 10-bit formats 0.85, RGB 0)
        let coarse = gst_video::VideoFormatInfo::from_format(format).depth()[0] < 8;
        let tolerance = if coarse { 1.5 } else { 1.0 };
        for (i, (a, b)) in boxes.iter().zip(&reference).enumerate() {
            let d = [
                (a.0 - b.0).abs(),
                (a.1 - b.1).abs(),
                (a.2 - b.2).abs(),
                (a.3 - b.3).abs(),
            ];
            assert!(
                d.iter().all(|&d| d <= tolerance),
                "{format:?} padded={padded} frame {i}: {a:?} vs GRAY8 {b:?}"
            );
        }
    }
}

/// Boxes of the tracker on `frames` frames of a coloured videotestsrc ball, rendered once in
/// RGB and converted by videoconvert to `format`, at `w`x`h`.
fn videoconvert_boxes(format: &str, w: u32, h: u32, frames: u32) -> Vec<(f64, f64, f64, f64)> {
    videoconvert_boxes_with(format, w, h, frames, "")
}

/// [`videoconvert_boxes`] with more element properties (`extra`, gst-launch syntax).
fn videoconvert_boxes_with(
    format: &str,
    w: u32,
    h: u32,
    frames: u32,
    extra: &str,
) -> Vec<(f64, f64, f64, f64)> {
    init();
    let (bx, by, bs) = (w as f64 * 0.35, h as f64 * 0.3, h as f64 * 0.3);
    let p = gst::parse::launch(&format!(
        "videotestsrc pattern=ball foreground-color=0xffe8b020 background-color=0xff304090 \
         num-buffers={frames} ! video/x-raw,format=RGB,width={w},height={h} ! videoconvert \
         ! video/x-raw,format={format} \
         ! sparsetracker post-messages=true init-box={bx},{by},{bs},{bs} particles=100 seed=5 {extra} ! fakesink"
    ))
    .unwrap()
    .downcast::<gst::Pipeline>()
    .unwrap();
    let c = run_pipeline(&p);
    assert_eq!(c.frames.len(), frames as usize, "{format}");
    c.frames
        .iter()
        .map(|m| {
            let b = m.bbox.unwrap_or_else(|| panic!("{format} {w}x{h}: {m:?}"));
            (b.x as f64, b.y as f64, b.w as f64, b.h as f64)
        })
        .collect()
}

#[test]
fn packed_rgb_gives_the_boxes_of_the_yuv_formats_videoconvert_makes_from_it() {
    // the element's grey of an RGB frame is bit-exact the Y that videoconvert writes (BT.601
    // at 320x240, BT.709 at 1280x720, limited range), so every format tracks the same picture
    // and gives the same boxes; (GRAY8 made by videoconvert from RGB is full range, another
    // picture, so it is not compared here; GRAY8 and YUV frames of one picture are, above)
    for (w, h, frames) in [(320, 240, 8), (1280, 720, 10)] {
        let reference = videoconvert_boxes("I420", w, h, frames);
        for format in [
            "NV12", "Y42B", "Y444", "RGB", "BGR", "RGBx", "BGRx", "xRGB", "xBGR", "RGBA", "BGRA",
            "ARGB", "ABGR",
        ] {
            assert_eq!(
                videoconvert_boxes(format, w, h, frames),
                reference,
                "{format} {w}x{h} vs I420"
            );
        }
    }
}

#[test]
fn with_colour_the_yuv_formats_give_one_colour_picture_and_rgb_stays_grey() {
    // `colour` reads the chroma planes: the 4:2:0 layouts (planar, swapped planes,
    // interleaved) hold the same samples and give the same boxes, which differ from the grey
    // run's (the chroma was read); RGB frames carry no chroma, so they keep the grey boxes
    let (w, h, frames) = (320, 240, 12);
    let colour = "tracker-params=\"params, colour=true\"";
    let reference = videoconvert_boxes_with("I420", w, h, frames, colour);
    for format in ["YV12", "NV12", "NV21"] {
        assert_eq!(
            videoconvert_boxes_with(format, w, h, frames, colour),
            reference,
            "{format} vs I420 with colour"
        );
    }
    let grey = videoconvert_boxes("I420", w, h, frames);
    assert_ne!(reference, grey, "colour=true gave the grey run's boxes");
    assert_eq!(
        videoconvert_boxes_with("RGB", w, h, frames, colour),
        videoconvert_boxes("RGB", w, h, frames)
    );
}
