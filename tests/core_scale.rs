// SPDX-License-Identifier: MIT OR Apache-2.0
//! Scale that holds on an approaching target (issue 9, item 4): a target that grows by 2 % a
//! frame, centred, over a textured world. The scale filter (`scale-filter=true` on the default
//! preset, its size verified by the sparse model) follows it; unverified, its per-frame change
//! never exceeds `scale-filter-limit` and a limit of 1 holds the size; below
//! `scale-filter-min-size` the particles decide exactly as without the filter.

use gstsparsetrack::tracking::{BBox, LumaView, Tracker, TrackerParams};

mod common;
use common::{frames::set_param, scenes};

const W: usize = 480;
const H: usize = 360;
const FRAMES: usize = 25;
const GROWTH: f32 = 1.02;

/// The frames and true boxes of a target centred at (240, 180) that grows from 40 px.
fn approaching() -> (Vec<Vec<u8>>, Vec<BBox>) {
    let mut frames = Vec::new();
    let mut truth = Vec::new();
    for k in 0..FRAMES {
        let side = 40.0 * GROWTH.powi(k as i32);
        let at = (240.0 - side / 2.0, 180.0 - side / 2.0);
        frames.push(scenes::render(W, H, (0.0, 0.0), Some(at), side));
        truth.push(BBox::new(at.0, at.1, side, side));
    }
    (frames, truth)
}

/// The reported box widths, frame by frame.
fn widths(params: TrackerParams) -> Vec<f32> {
    let (frames, truth) = approaching();
    let view = |i: usize| LumaView::from_u8(&frames[i], W, H, W).unwrap();
    let mut t = Tracker::new(params, &view(0), truth[0]).unwrap();
    let mut w = vec![truth[0].w];
    for i in 1..FRAMES {
        w.push(t.step(&view(i)).bbox.w);
    }
    w
}

fn with(set: &[(&str, &str)]) -> TrackerParams {
    let mut p = TrackerParams {
        seed: 7,
        ..TrackerParams::default()
    };
    for (k, v) in set {
        set_param(&mut p, k, v);
    }
    p.validate().unwrap();
    p
}

#[test]
fn the_scale_filter_follows_an_approaching_target() {
    // the default preset: the filter on, verified (margin 0), the 40 px target above the gate
    let d = TrackerParams::default().extensions;
    assert!(d.scale_filter && d.scale_filter_margin == 0.0 && d.scale_filter_min_size <= 40.0);
    let w = widths(with(&[]));
    let truth = 40.0 * GROWTH.powi(FRAMES as i32 - 1);
    let last = *w.last().unwrap();
    assert!(
        (last / truth - 1.0).abs() < 0.1,
        "final width {last} against {truth}: {w:?}"
    );
}

#[test]
fn the_scale_filter_never_changes_the_size_by_more_than_its_limit() {
    // margin 1: every frame's size is the filter's (a frame whose filter size the sparse model
    // rejects is sized by the particles, which the limit does not bind)
    let w = widths(with(&[("scale-filter-margin", "1")]));
    let limit = TrackerParams::default().extensions.scale_filter_limit;
    for p in w.windows(2) {
        let r = p[1] / p[0];
        // the aspect is held, so the width changes by the clamped factor exactly
        assert!(
            r <= limit + 1e-4 && r >= 1.0 / limit - 1e-4,
            "a change of {r} in one frame: {w:?}"
        );
    }
}

#[test]
fn a_limit_of_one_holds_the_size() {
    let w = widths(with(&[
        ("scale-filter-margin", "1"),
        ("scale-filter-limit", "1"),
    ]));
    for &x in &w {
        assert!((x - 40.0).abs() <= 1.0, "{w:?}");
    }
}

#[test]
fn below_the_size_gate_the_particles_decide_as_without_the_filter() {
    // the target (40 to 64 px) is below a gate of 100 px on every frame
    let gated = widths(with(&[("scale-filter-min-size", "100")]));
    let off = widths(with(&[("scale-filter", "false")]));
    assert_eq!(gated, off);
}
