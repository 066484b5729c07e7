// SPDX-License-Identifier: MIT OR Apache-2.0
//! The tracker core on synthetic sequences with known truth: it follows a moving target,
//! it is deterministic for a seed and any thread count, and bad input is an error, not a panic.

use gstsparsetrack::tracking::{
    BBox, LumaView, Model, TrackState, Tracker, TrackerError, TrackerParams,
};

/// A textured square moving over a textured background; returns frames and true boxes.
fn moving_square(frames: usize, w: usize, h: usize, stride: usize) -> (Vec<Vec<u8>>, Vec<BBox>) {
    let side = 24.0;
    let mut out = Vec::new();
    let mut truth = Vec::new();
    for k in 0..frames {
        let t = k as f32;
        let x0 = 20.0 + 2.5 * t;
        let y0 = 30.0 + 12.0 * (t * 0.15).sin();
        let mut d = vec![0u8; stride * h];
        for y in 0..h {
            for x in 0..w {
                let bg = (((x / 6) + (y / 6)) % 2) as f32 * 40.0 + 60.0;
                let (u, v) = (x as f32 - x0, y as f32 - y0);
                let val = if (0.0..side).contains(&u) && (0.0..side).contains(&v) {
                    // a cross pattern inside the target
                    if (u - side / 2.0).abs() < 4.0 || (v - side / 2.0).abs() < 4.0 {
                        230.0
                    } else {
                        150.0
                    }
                } else {
                    bg
                };
                d[y * stride + x] = val as u8;
            }
            for x in w..stride {
                d[y * stride + x] = 255; // padding the tracker must not read as pixels
            }
        }
        out.push(d);
        truth.push(BBox::new(x0, y0, side, side));
    }
    (out, truth)
}

fn run(
    params: &TrackerParams,
    frames: &[Vec<u8>],
    w: usize,
    h: usize,
    stride: usize,
    init: BBox,
) -> Vec<BBox> {
    let view = |i: usize| LumaView::from_u8(&frames[i], w, h, stride).unwrap();
    let mut t = Tracker::new(params.clone(), &view(0), init).unwrap();
    let mut boxes = vec![t.initial_output().bbox];
    for i in 1..frames.len() {
        boxes.push(t.step(&view(i)).bbox);
    }
    boxes
}

fn small_params() -> TrackerParams {
    TrackerParams {
        particles: 200,
        template_size: 16,
        seed: 3,
        ..TrackerParams::default()
    }
}

#[test]
fn follows_a_moving_target_within_a_few_pixels() {
    let (w, h, stride) = (160, 120, 176);
    let (frames, truth) = moving_square(40, w, h, stride);
    for model in [Model::Full, Model::L1, Model::Temporal, Model::Occlusion] {
        let params = TrackerParams {
            model,
            ..small_params()
        };
        let boxes = run(&params, &frames, w, h, stride, truth[0]);
        let errors: Vec<f32> = boxes
            .iter()
            .zip(&truth)
            .map(|(b, t)| b.centre_distance(t))
            .collect();
        let worst = errors.iter().fold(0.0f32, |a, &b| a.max(b));
        let mean = errors.iter().sum::<f32>() / errors.len() as f32;
        assert!(
            worst < 5.0 && mean < 2.0,
            "{model:?}: centre error worst {worst} px, mean {mean} px"
        );
    }
}

#[test]
fn same_seed_same_boxes_for_one_and_two_threads() {
    let (w, h) = (160, 120);
    let (frames, truth) = moving_square(20, w, h, w);
    let p1 = TrackerParams {
        threads: 1,
        ..small_params()
    };
    let p2 = TrackerParams {
        threads: 2,
        ..small_params()
    };
    let a = run(&p1, &frames, w, h, w, truth[0]);
    let b = run(&p2, &frames, w, h, w, truth[0]);
    let c = run(&p2, &frames, w, h, w, truth[0]);
    assert_eq!(a, b);
    assert_eq!(b, c);
    let other = TrackerParams { seed: 4, ..p2 };
    assert_ne!(
        run(&other, &frames, w, h, w, truth[0]),
        a,
        "the seed must matter"
    );
}

#[test]
fn bad_boxes_and_frames_are_errors_not_panics() {
    let (w, h) = (64, 48);
    let d = vec![100u8; w * h];
    let v = LumaView::from_u8(&d, w, h, w).unwrap();
    let p = small_params();
    let cases = [
        BBox::new(5000.0, 5000.0, 20.0, 20.0),
        BBox::new(-100.0, 10.0, 20.0, 20.0),
        BBox::new(10.0, 10.0, 0.0, 0.0),
        BBox::new(10.0, 10.0, -5.0, 10.0),
        BBox::new(f32::NAN, 10.0, 10.0, 10.0),
        BBox::new(62.0, 10.0, 20.0, 20.0), // clamps to 2 px wide
    ];
    for b in cases {
        assert!(Tracker::new(p.clone(), &v, b).is_err(), "{b:?} accepted");
    }
    // partly outside: clamped to the frame and accepted
    let t = Tracker::new(p.clone(), &v, BBox::new(-5.0, -5.0, 20.0, 20.0)).unwrap();
    assert_eq!(t.bbox(), BBox::new(0.0, 0.0, 15.0, 15.0));
    let tiny = vec![0u8; 4 * 4];
    let tv = LumaView::from_u8(&tiny, 4, 4, 4).unwrap();
    assert!(matches!(
        Tracker::new(p.clone(), &tv, BBox::new(0.0, 0.0, 4.0, 4.0)),
        Err(TrackerError::FrameTooSmall { .. })
    ));
    let bad = TrackerParams { particles: 0, ..p };
    assert!(matches!(
        Tracker::new(bad, &v, BBox::new(10.0, 10.0, 20.0, 20.0)),
        Err(TrackerError::InvalidParameter {
            name: "particles",
            ..
        })
    ));
}

#[test]
fn a_target_that_vanishes_is_reported_lost_and_boxes_stay_in_the_frame() {
    let (w, h) = (160, 120);
    let (mut frames, truth) = moving_square(30, w, h, w);
    // from frame 10 on the target is gone: flat grey noise-free frames
    for f in frames.iter_mut().skip(10) {
        for (i, p) in f.iter_mut().enumerate() {
            *p = ((i * 7919) % 97) as u8 + 80;
        }
    }
    let view = |i: usize| LumaView::from_u8(&frames[i], w, h, w).unwrap();
    let mut t = Tracker::new(small_params(), &view(0), truth[0]).unwrap();
    let mut states = Vec::new();
    for i in 1..frames.len() {
        let out = t.step(&view(i));
        assert!(out.confidence.is_finite() && (0.0..=1.0).contains(&out.confidence));
        let b = out.bbox;
        assert!(
            b.x >= 0.0
                && b.y >= 0.0
                && b.x + b.w <= w as f32 + 1e-3
                && b.y + b.h <= h as f32 + 1e-3
        );
        states.push(out.state);
    }
    assert!(
        states[..8].iter().all(|s| *s == TrackState::Tracking),
        "{states:?}"
    );
    assert_eq!(*states.last().unwrap(), TrackState::Lost, "{states:?}");
}

#[test]
fn an_occluder_on_the_target_shows_in_the_mask_and_its_cells() {
    let (w, h) = (160, 120);
    let (mut frames, truth) = moving_square(12, w, h, w);
    // from frame 6 a flat bright bar covers the left quarter of the target
    for (k, f) in frames.iter_mut().enumerate().skip(6) {
        let b = truth[k];
        for y in b.y as usize..(b.y + b.h) as usize {
            for x in b.x as usize..(b.x + 6.0) as usize {
                f[y * w + x] = 255;
            }
        }
    }
    let params = TrackerParams {
        model: Model::Occlusion,
        ..small_params()
    };
    let view = |i: usize| LumaView::from_u8(&frames[i], w, h, w).unwrap();
    let mut t = Tracker::new(params, &view(0), truth[0]).unwrap();
    let mut seen = 0;
    for i in 1..frames.len() {
        let out = t.step(&view(i));
        let (mask, side) = t.occlusion_mask();
        assert_eq!(mask.len(), side * side);
        let n = mask.iter().filter(|&&m| m).count();
        assert_eq!((out.occlusion * (side * side) as f32).round() as usize, n);
        let cells = t.occluded_cells();
        assert_eq!(cells.len(), n);
        let b = t.bbox();
        for c in &cells {
            assert!(c.x >= b.x - 1e-3 && c.x + c.w <= b.x + b.w + 1e-3);
        }
        if i >= 6 && n > 0 {
            seen += 1;
        }
    }
    assert!(seen > 0, "the occluder never showed in the mask");
}

/// Random geometry, strides, bit depths, boxes and frame content: `Tracker::new` is Ok or a
/// typed error, `step` never panics, and every reported box is finite and inside the frame.
#[test]
fn random_geometry_never_panics_and_boxes_stay_in_the_frame() {
    let mut seed = 0x9e37_79b9_7f4a_7c15u64;
    let mut next = move || {
        seed ^= seed << 13;
        seed ^= seed >> 7;
        seed ^= seed << 17;
        seed
    };
    let params = TrackerParams {
        particles: 40,
        template_size: 8,
        ..TrackerParams::default()
    };
    let mut accepted = 0;
    for _ in 0..150 {
        let w = 1 + (next() % 90) as usize;
        let h = 1 + (next() % 70) as usize;
        let stride = w + (next() % 9) as usize;
        let sixteen = next() % 3 == 0;
        let rnd = |n: u64| (n % 2000) as f32 / 10.0 - 50.0;
        let b = BBox::new(rnd(next()), rnd(next()), rnd(next()), rnd(next()));
        let frames: Vec<Vec<u16>> = (0..4)
            .map(|_| (0..stride * h).map(|_| (next() % 65536) as u16).collect())
            .collect();
        let bytes: Vec<Vec<u8>> = frames
            .iter()
            .map(|f| f.iter().map(|&v| (v >> 8) as u8).collect())
            .collect();
        let view = |i: usize| {
            if sixteen {
                LumaView::from_u16(&frames[i], w, h, stride).unwrap()
            } else {
                LumaView::from_u8(&bytes[i], w, h, stride).unwrap()
            }
        };
        let Ok(mut t) = Tracker::new(params.clone(), &view(0), b) else {
            continue;
        };
        accepted += 1;
        for i in 1..4 {
            let out = t.step(&view(i));
            let o = out.bbox;
            assert!(o.is_finite() && out.confidence.is_finite(), "{out:?}");
            assert!(o.x >= 0.0 && o.y >= 0.0, "{o:?} in {w}x{h}");
            assert!(
                o.x + o.w <= w as f32 + 1e-3 && o.y + o.h <= h as f32 + 1e-3,
                "{o:?} in {w}x{h}"
            );
        }
    }
    assert!(accepted > 10, "only {accepted} random boxes were accepted");
}
