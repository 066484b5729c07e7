// SPDX-License-Identifier: MIT OR Apache-2.0
//! Every parameter anywhere in its declared range: a property test that starts from either
//! preset, moves a random quarter of the parameters (`tracking::params::PARAMS`) to their
//! bounds or to random values inside them, keeps the sets `validate` accepts (what
//! `tracker-params` lets a user give), and tracks a target that moves, leaves, comes back and
//! is hidden by flat and noisy frames. Whatever the parameters, no panic, and every output is
//! a finite box inside the frame with confidence and occlusion in [0, 1]. The costliest
//! counts are capped (particles, iterations, templates, cells) so a case stays quick; their
//! small ends are what the cap keeps.

use gstsparsetrack::tracking::params::{ParamRange, ParamValue, PARAMS};
use gstsparsetrack::tracking::{BBox, LumaView, Preset, Tracker, TrackerParams};
use proptest::prelude::*;

mod common;
use common::scenes;

const W: usize = 160;
const H: usize = 120;
const SIDE: f32 = 24.0;

/// The largest value a case may give a count whose cost grows with it.
fn cap(name: &str) -> Option<u64> {
    Some(match name {
        "particles" | "occlusion-candidates" | "refine-particles" | "estimate-top" => 150,
        "apg-max-iters" => 200,
        "template-size" => 32,
        "positive-templates" | "negative-templates" => 24,
        "cf-cells" => 48,
        "occlusion-rounds" => 8,
        "threads" => 2,
        _ => return None,
    })
}

/// A value of `range`: `pick` 0 the minimum, 1 the maximum, otherwise `t` of the way up.
fn value(name: &str, range: ParamRange, pick: u8, t: f64) -> ParamValue {
    match range {
        ParamRange::Float { min, max } => ParamValue::Float(match pick {
            0 => min,
            1 => max,
            _ => min + t * (max - min),
        }),
        ParamRange::Int { min, max } => {
            let max = cap(name).map_or(max, |c| c.clamp(min, max));
            ParamValue::Int(match pick {
                0 => min,
                1 => max,
                _ => min + ((max - min) as f64 * t) as u64,
            })
        }
        ParamRange::Bool => ParamValue::Bool(pick.is_multiple_of(2)),
        ParamRange::Choice(names) => ParamValue::Choice(names[pick as usize % names.len()]),
    }
}

/// Frame `k`: the target moving right and down, out of the frame by its right edge and back,
/// with a flat frame and a noise frame now and then.
fn frame(k: usize) -> (Vec<u8>, Option<(f32, f32)>) {
    match k % 11 {
        7 => (vec![128; W * H], None),
        9 => (
            (0..W * H)
                .map(|i| (i as u64).wrapping_mul(2_654_435_761) as u8)
                .collect(),
            None,
        ),
        _ => {
            let x = 20.0 + ((k * 9) % 170) as f32;
            let at = (x, 30.0 + (k % 5) as f32 * 4.0);
            (scenes::render(W, H, (0.0, 0.0), Some(at), SIDE), Some(at))
        }
    }
}

fn check(b: BBox, conf: f32, occ: f32, what: &str) -> Result<(), TestCaseError> {
    prop_assert!(b.is_finite(), "{what}: box {b:?}");
    prop_assert!(
        b.x >= 0.0 && b.y >= 0.0 && b.x + b.w <= W as f32 + 1e-3 && b.y + b.h <= H as f32 + 1e-3,
        "{what}: box {b:?} outside {W}x{H}"
    );
    prop_assert!((0.0..=1.0).contains(&conf), "{what}: confidence {conf}");
    prop_assert!((0.0..=1.0).contains(&occ), "{what}: occlusion {occ}");
    Ok(())
}

proptest! {
    #![proptest_config(ProptestConfig::with_cases(32))]

    #[test]
    fn any_valid_parameters_track_without_panic_and_stay_sane(
        paper in any::<bool>(),
        moves in prop::collection::vec((any::<u8>(), 0u8..4, 0.0..1.0f64), PARAMS.len()),
        seed in any::<u64>(),
    ) {
        let mut p = TrackerParams::preset(if paper { Preset::Paper } else { Preset::Uav });
        let mut moved = Vec::new();
        for (decl, &(r, pick, t)) in PARAMS.iter().zip(&moves) {
            // a quarter of the parameters move
            if r >= 64 {
                continue;
            }
            let v = value(decl.name, decl.range, pick, t);
            if decl.set(&mut p, v).is_ok() {
                moved.push((decl.name, v));
            }
        }
        p.seed = seed;
        if let Some(c) = cap("particles") {
            p.particles = p.particles.min(c as usize);
        }
        // a min-size above the target's side refuses it (tested in tests/tracking_core.rs):
        // here the target is tracked
        p.min_box_size = p.min_box_size.min(SIDE - 4.0);
        // what tracker-params refuses is not a tracker's input
        prop_assume!(p.validate().is_ok());
        let what = format!("{moved:?}");
        let (f0, at0) = frame(0);
        let init = BBox::new(at0.unwrap().0, at0.unwrap().1, SIDE, SIDE);
        // a refusal is an error for the user, not a failure; none is expected here (the box
        // is inside the frame and above the capped min-size), so it is reported
        let mut t = Tracker::new(p, &LumaView::from_u8(&f0, W, H, W).unwrap(), init)
            .map_err(|e| TestCaseError::fail(format!("refused, {what}: {e}")))?;
        for k in 1..24 {
            let (f, _) = frame(k);
            let out = t.step(&LumaView::from_u8(&f, W, H, W).unwrap());
            check(out.bbox, out.confidence, out.occlusion, &format!("frame {k}, {what}"))?;
        }
    }
}
