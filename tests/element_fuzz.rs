// SPDX-License-Identifier: MIT OR Apache-2.0
//! Random streams through the element (a gst-check Harness), to find the cases the example
//! tests miss. A stream mixes buffers of a moving textured target, flat, noisy and repeated
//! pictures, flagged GAP, DISCONT or CORRUPTED or not, with timestamps that run on, jump,
//! go back or are missing; upstream ROI metas (detections) anywhere, of any size and
//! confidence; caps changes of size (down to 1x1) and format; flushes and new segments; target requests with good and absurd boxes; `reset`, `add-target` and
//! `remove-target`; and property changes while playing. Whatever the stream:
//! - the element posts no error and passes on every buffer it is given, one out per one in;
//! - every box it reports (ROI metas, per-frame messages and their targets, state-change
//!   events) is finite and inside the frame it was found in, with confidence in [0, 1].
//!
//! The cases are random on each run (`PROPTEST_CASES` sets how many; a failure prints the
//! shrunk stream to replay).

use gst::prelude::*;
use gst_video::VideoFormat;
use gstsparsetrack::sparsetracker::{is_direct, SparseTrackerState, TrackerMessage};
use gstsparsetrack::tracking::BBox;
use proptest::prelude::*;

mod element_support;
use element_support::*;

/// Formats every frame size is read in: those read in place, v210 (read through GStreamer's
/// row functions) at widths that are a multiple of its 6-pixel groups, the one kind of layout
/// the element refuses at some odd widths (README, *Element*), and RGB16 and GRAY10_LE32, also
/// read through the row functions, at any width.
const FORMATS: &[VideoFormat] = &[
    VideoFormat::Gray8,
    VideoFormat::I420,
    VideoFormat::Nv12,
    VideoFormat::Yuy2,
    VideoFormat::Rgb,
    VideoFormat::Bgrx,
    VideoFormat::Gray16Le,
    VideoFormat::I42010le,
    VideoFormat::V210,
    VideoFormat::Rgb16,
    VideoFormat::Gray10Le32,
];

#[derive(Debug, Clone)]
enum Picture {
    /// The synthetic scene with its target at frame `i`'s place.
    Scene(u32),
    Flat(u8),
    Noise(u64),
    /// The last picture pushed, again.
    Repeat,
}

#[derive(Debug, Clone)]
enum Pts {
    Next,
    None,
    /// This many frames back.
    Back(u64),
    /// This many frames on.
    Jump(u64),
}

/// An upstream ROI meta: rectangle, id and the confidence of its `detection` params.
type Roi = ((u32, u32, u32, u32), i32, f64);

#[derive(Debug, Clone)]
enum Op {
    Push {
        picture: Picture,
        /// Bit 0 GAP, bit 1 DISCONT, bit 2 CORRUPTED, bit 3 INTERLACED.
        flags: u8,
        pts: Pts,
        /// Upstream ROI metas (a detector's, or a seed ROI).
        rois: Vec<Roi>,
        /// Bytes added to every row, described by a GstVideoMeta (0 = none).
        pad: u32,
    },
    Caps {
        format: usize,
        w: u32,
        h: u32,
    },
    /// Interleaved (true) or mixed (false) interlaced caps of the same format and size.
    Interlaced(bool),
    /// FLUSH_START, FLUSH_STOP and a new segment, as a flushing seek sends them.
    Flush,
    Segment,
    SetTarget(f64, f64, f64, f64),
    InitBox(String),
    AddTarget(f64, f64, f64, f64),
    RemoveTarget(u64),
    Reset,
    SkipRepeats(bool),
    Draw(bool),
    DrawMask(bool),
    DrawLabel(bool),
    Particles(u32),
    Threads(u32),
    Paper(bool),
    TrackerParams(&'static str),
    /// A mouse button pressed (0), moved (1) or released (2) at a place.
    Mouse(u8, f64, f64),
}

fn coordinate() -> impl Strategy<Value = f64> {
    prop_oneof![
        6 => -20.0..220.0f64,
        1 => Just(f64::NAN),
        1 => Just(f64::INFINITY),
        1 => Just(-1e12),
        1 => Just(1e12),
        1 => Just(0.0),
    ]
}

fn op() -> impl Strategy<Value = Op> {
    let picture = || {
        prop_oneof![
            6 => (0u32..40).prop_map(Picture::Scene),
            1 => any::<u8>().prop_map(Picture::Flat),
            1 => any::<u64>().prop_map(Picture::Noise),
            3 => Just(Picture::Repeat),
        ]
    };
    let pts = prop_oneof![
        8 => Just(Pts::Next),
        1 => Just(Pts::None),
        1 => (1u64..5).prop_map(Pts::Back),
        1 => (2u64..200).prop_map(Pts::Jump),
    ];
    let flags = prop_oneof![6 => Just(0u8), 2 => 0u8..16];
    let roi = (
        (0u32..220, 0u32..170, 0u32..120, 0u32..120),
        -2i32..6,
        prop_oneof![
            4 => 0.0..1.0f64,
            1 => Just(f64::NAN),
            1 => Just(f64::INFINITY),
            1 => Just(-3.0)
        ],
    );
    let rois = prop_oneof![3 => Just(Vec::new()), 1 => prop::collection::vec(roi, 1..5)];
    let bbox = || (coordinate(), coordinate(), coordinate(), coordinate());
    prop_oneof![
        30 => (picture(), flags, pts, rois).prop_map(|(picture, flags, pts, rois)| Op::Push {
            picture,
            flags,
            pts,
            rois,
            pad: 0,
        }),
        3 => (picture(), 1u32..70).prop_map(|(picture, pad)| Op::Push {
            picture,
            flags: 0,
            pts: Pts::Next,
            rois: Vec::new(),
            pad,
        }),
        1 => any::<bool>().prop_map(Op::Interlaced),
        3 => (0..FORMATS.len(), 1u32..200, 1u32..150).prop_map(|(format, w, h)| Op::Caps { format, w, h }),
        2 => Just(Op::Flush),
        1 => Just(Op::Segment),
        3 => bbox().prop_map(|(x, y, w, h)| Op::SetTarget(x, y, w, h)),
        1 => prop_oneof![
            Just(String::new()),
            Just("30,24,24,24".to_string()),
            Just("-5,-5,400,400".to_string()),
            Just("1,2,3".to_string()),
            Just("nan,0,10,10".to_string()),
        ].prop_map(Op::InitBox),
        2 => bbox().prop_map(|(x, y, w, h)| Op::AddTarget(x, y, w, h)),
        1 => (0u64..4).prop_map(Op::RemoveTarget),
        1 => Just(Op::Reset),
        1 => any::<bool>().prop_map(Op::SkipRepeats),
        1 => any::<bool>().prop_map(Op::Draw),
        1 => any::<bool>().prop_map(Op::DrawMask),
        1 => any::<bool>().prop_map(Op::DrawLabel),
        1 => (1u32..200).prop_map(Op::Particles),
        1 => (0u32..4).prop_map(Op::Threads),
        1 => any::<bool>().prop_map(Op::Paper),
        1 => prop_oneof![
            Just("params"),
            Just("params, camera-motion=false, redetect=false"),
            Just("params, frame-interval=(double)3"),
            Just("params, tau=(double)-1"),
            Just("params, no-such-field=1"),
        ].prop_map(Op::TrackerParams),
        3 => (0u8..3, coordinate(), coordinate()).prop_map(|(k, x, y)| Op::Mouse(k, x, y)),
    ]
}

/// Checks `b` is a finite box inside a `w` x `h` frame (a pixel of slack for rounding).
fn check_box(b: &BBox, w: u32, h: u32, what: &str) -> Result<(), TestCaseError> {
    let finite = [b.x, b.y, b.w, b.h].iter().all(|v| v.is_finite());
    prop_assert!(finite && b.w > 0.0 && b.h > 0.0, "{what}: {b:?}");
    prop_assert!(
        b.x >= -1.0 && b.y >= -1.0 && b.x + b.w <= w as f32 + 1.0 && b.y + b.h <= h as f32 + 1.0,
        "{what}: {b:?} outside {w}x{h}"
    );
    Ok(())
}

fn check_message(m: &TrackerMessage, w: u32, h: u32) -> Result<(), TestCaseError> {
    if let Some(b) = &m.bbox {
        check_box(b, w, h, "message box")?;
    }
    prop_assert!(
        (0.0..=1.0).contains(&m.confidence) || m.bbox.is_none(),
        "{m:?}"
    );
    // a message that says tracking gives the box it tracks (also on a skipped buffer)
    prop_assert!(
        m.state != SparseTrackerState::Tracking || m.bbox.is_some(),
        "tracking with a NaN box: {m:?}"
    );
    for t in &m.targets {
        prop_assert!(
            t.state != SparseTrackerState::Tracking || t.bbox.is_some(),
            "target tracking with a NaN box: {t:?}"
        );
        if let Some(b) = &t.bbox {
            check_box(b, w, h, "target box")?;
            prop_assert!((0.0..=1.0).contains(&t.confidence), "{t:?}");
        }
    }
    Ok(())
}

fn run(max_targets: u32, ops: &[Op]) -> Result<(), TestCaseError> {
    let mut r = rig(
        VideoFormat::Gray8,
        W,
        H,
        &[
            ("init-box", init_box_for(0).to_value()),
            ("particles", 40u32.to_value()),
            ("max-targets", max_targets.to_value()),
        ],
    );
    let (mut w, mut h) = (W, H);
    let mut frame = 0u64;
    let mut last = scene(w, h, 30, 24, TS);
    for op in ops {
        match op {
            Op::Push {
                picture,
                flags,
                pts,
                rois: metas,
                pad,
            } => {
                let g = match picture {
                    Picture::Scene(i) => {
                        let (tx, ty) = target_at(*i);
                        scene(w, h, tx % w.max(1), ty % h.max(1), TS)
                    }
                    Picture::Flat(v) => vec![*v; (w * h) as usize],
                    Picture::Noise(seed) => (0..w * h)
                        .map(|i| (seed.wrapping_mul(u64::from(i) + 1) >> 17) as u8)
                        .collect(),
                    Picture::Repeat if last.len() == (w * h) as usize => last.clone(),
                    Picture::Repeat => scene(w, h, 0, 0, TS),
                };
                frame = match pts {
                    Pts::Next | Pts::None => frame + 1,
                    Pts::Back(k) => frame.saturating_sub(*k),
                    Pts::Jump(k) => frame + k,
                };
                let mut b = if *pad > 0 && !r.info.is_interlaced() {
                    padded_buffer(r.info.format(), w, h, *pad, &g, frame)
                } else {
                    buffer(&r.info, &g, frame)
                };
                {
                    let b = b.get_mut().unwrap();
                    if matches!(pts, Pts::None) {
                        b.set_pts(gst::ClockTime::NONE);
                    }
                    for &(rect, id, confidence) in metas {
                        let mut m = gst_video::VideoRegionOfInterestMeta::add(b, "object", rect);
                        m.set_id(id);
                        m.add_param(
                            gst::Structure::builder("detection")
                                .field("confidence", confidence)
                                .build(),
                        );
                    }
                    for (bit, flag) in [
                        (1, gst::BufferFlags::GAP),
                        (2, gst::BufferFlags::DISCONT),
                        (4, gst::BufferFlags::CORRUPTED),
                        (
                            8,
                            gst::BufferFlags::from_bits_retain(
                                gst_video::VideoBufferFlags::INTERLACED.bits(),
                            ),
                        ),
                    ] {
                        if flags & bit != 0 {
                            b.set_flags(flag);
                        }
                    }
                }
                last = g;
                prop_assert!(r.h.push(b).is_ok(), "push refused");
                let out = r.h.try_pull();
                prop_assert!(out.is_some(), "no buffer out");
                // asserts each ROI is inside the frame, above min-size, confidence in [0, 1]
                rois(&out.unwrap(), w, h);
            }
            Op::Caps {
                format,
                w: nw,
                h: nh,
            } => {
                let f = FORMATS[*format];
                let nw = if f == VideoFormat::V210 {
                    nw.div_ceil(12) * 12
                } else {
                    *nw
                };
                r.info = info(f, nw, *nh);
                r.h.set_src_caps(r.info.to_caps().unwrap());
                (w, h) = (nw, *nh);
            }
            // the harness writes the formats with no fixed place per sample (v210, RGB16,
            // GRAY10_LE32) through GStreamer's converter, which has no interlaced conversion:
            // those caps stay progressive
            Op::Interlaced(_) if !is_direct(&r.info.format_info()) => {}
            Op::Interlaced(interleaved) => {
                let mode = if *interleaved {
                    gst_video::VideoInterlaceMode::Interleaved
                } else {
                    gst_video::VideoInterlaceMode::Mixed
                };
                r.info = gst_video::VideoInfo::builder(r.info.format(), w, h)
                    .fps(gst::Fraction::new(30, 1))
                    .interlace_mode(mode)
                    .build()
                    .unwrap();
                r.h.set_src_caps(r.info.to_caps().unwrap());
            }
            Op::Flush => {
                prop_assert!(r.h.push_event(gst::event::FlushStart::new()));
                prop_assert!(r.h.push_event(gst::event::FlushStop::new(true)));
                r.h.push_event(gst::event::Segment::new(&gst::FormattedSegment::<
                    gst::ClockTime,
                >::new()));
            }
            Op::Segment => {
                r.h.push_event(gst::event::Segment::new(&gst::FormattedSegment::<
                    gst::ClockTime,
                >::new()));
            }
            Op::SetTarget(x, y, bw, bh) => {
                r.elem.emit_by_name::<()>("set-target", &[x, y, bw, bh]);
            }
            Op::InitBox(s) => r.elem.set_property("init-box", s),
            Op::AddTarget(x, y, bw, bh) => {
                r.elem.emit_by_name::<u64>("add-target", &[x, y, bw, bh]);
            }
            Op::RemoveTarget(id) => {
                r.elem.emit_by_name::<bool>("remove-target", &[id]);
            }
            Op::Reset => r.elem.emit_by_name::<()>("reset", &[]),
            Op::SkipRepeats(on) => r.elem.set_property("skip-repeats", on),
            Op::Draw(on) => r.elem.set_property("draw", on),
            Op::DrawMask(on) => r.elem.set_property("draw-mask", on),
            Op::DrawLabel(on) => r.elem.set_property("draw-label", on),
            Op::Particles(n) => r.elem.set_property("particles", n),
            Op::Threads(n) => r.elem.set_property("threads", n),
            Op::Paper(on) => r
                .elem
                .set_property_from_str("preset", if *on { "paper" } else { "uav" }),
            Op::TrackerParams(t) => r.elem.set_property_from_str("tracker-params", t),
            Op::Mouse(kind, x, y) => {
                let e = match kind {
                    0 => gst_video::NavigationEvent::new_mouse_button_press(1, *x, *y),
                    1 => gst_video::NavigationEvent::new_mouse_move(*x, *y),
                    _ => gst_video::NavigationEvent::new_mouse_button_release(1, *x, *y),
                };
                r.h.push_upstream_event(e.build());
            }
        }
        let c = drain(&r.bus);
        prop_assert!(c.errors.is_empty(), "errors after {op:?}: {:?}", c.errors);
        for m in &c.frames {
            check_message(m, w, h)?;
        }
        for e in &c.events {
            if let Some(b) = &e.bbox {
                // a refused box is reported as given; every other box is one the element holds
                if e.kind != gstsparsetrack::sparsetracker::TrackerEventKind::InitRejected {
                    check_box(
                        b,
                        e.frame_width,
                        e.frame_height,
                        &format!("{:?} event", e.kind),
                    )?;
                }
            }
        }
    }
    Ok(())
}

proptest! {
    #![proptest_config(ProptestConfig::with_cases(96))]

    #[test]
    fn random_streams_never_error_and_keep_every_box_in_the_frame(
        max_targets in prop_oneof![3 => Just(1u32), 1 => Just(3u32)],
        ops in prop::collection::vec(op(), 1..60),
    ) {
        run(max_targets, &ops)?;
    }
}

/// Streams the fuzzing found, kept as they were shrunk.
#[test]
fn streams_the_fuzzing_found() {
    let push = |picture, flags| Op::Push {
        picture,
        flags,
        pts: Pts::Next,
        rois: Vec::new(),
        pad: 0,
    };
    // a GAP buffer after a size change, with three targets allowed: it has nothing to repeat,
    // yet it carried the tracks' boxes of the old size (an ROI 0 px wide in a 1x1 frame)
    run(
        3,
        &[
            push(Picture::Scene(0), 0),
            Op::Caps {
                format: 0,
                w: 1,
                h: 1,
            },
            push(Picture::Scene(0), 1),
        ],
    )
    .unwrap();
    // a size change between remove-target and the next frame: the `terminated` event, posted
    // with that frame, gave the removed track's box in the old size
    run(
        3,
        &[
            Op::AddTarget(139.3, 0.0, 27.6, 122.5),
            push(Picture::Scene(0), 0),
            Op::RemoveTarget(2),
            Op::Caps {
                format: 0,
                w: 1,
                h: 1,
            },
            push(Picture::Scene(0), 0),
        ],
    )
    .unwrap();
}
