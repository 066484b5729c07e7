// SPDX-License-Identifier: MIT OR Apache-2.0
//! A long randomised run of the tracker core on adversarial frames: flat, noise, saturated,
//! a target leaving by each edge, boxes from 8 px to the full frame, frames that change size
//! (down to 1x1) between steps. The target is lost most of the time, so the lost state and the
//! wide search run for thousands of steps. Every output must stay sane: a finite box inside
//! the frame, confidence and occlusion in [0, 1]. A panic anywhere fails the test.

use gstsparsetrack::tracking::rng::TrackerRng;
use gstsparsetrack::tracking::{BBox, LumaView, Model, Preset, TrackState, Tracker, TrackerParams};

#[derive(Debug, Clone, Copy)]
enum Scene {
    Flat(u8),
    Noise,
    Saturated,
    /// A textured square leaving by edge 0..4 (left, right, top, bottom) at this speed.
    Leaving(usize, f32),
    /// A textured square jumping to a random place every frame.
    Jumping,
}

fn render(scene: Scene, w: usize, h: usize, k: usize, rng: &mut TrackerRng) -> Vec<u8> {
    let mut d = vec![0u8; w * h];
    match scene {
        Scene::Flat(v) => d.iter_mut().for_each(|p| *p = v),
        Scene::Noise => d
            .iter_mut()
            .for_each(|p| *p = (rng.uniform() * 256.0) as u8),
        Scene::Saturated => d
            .iter_mut()
            .enumerate()
            .for_each(|(i, p)| *p = if (i / 3) % 2 == 0 { 255 } else { 0 }),
        Scene::Leaving(..) | Scene::Jumping if w > 0 && h > 0 => {
            let side = (w.min(h) as f32 * 0.3).max(3.0);
            let speed = match scene {
                Scene::Leaving(_, s) => s,
                _ => 0.0,
            };
            let t = k as f32 * speed;
            let (cx, cy) = (w as f32 / 2.0, h as f32 / 2.0);
            let (x0, y0) = match scene {
                Scene::Leaving(0, _) => (cx - t, cy),
                Scene::Leaving(1, _) => (cx + t, cy),
                Scene::Leaving(2, _) => (cx, cy - t),
                Scene::Leaving(_, _) => (cx, cy + t),
                _ => (rng.uniform() * w as f32, rng.uniform() * h as f32),
            };
            for y in 0..h {
                for x in 0..w {
                    let (u, v) = (x as f32 - x0, y as f32 - y0);
                    let inside = u.abs() < side / 2.0 && v.abs() < side / 2.0;
                    d[y * w + x] = if inside {
                        if (u.abs() < 2.0) ^ (v.abs() < 2.0) {
                            240
                        } else {
                            120
                        }
                    } else {
                        (40 + (x * 3 + y * 5) % 30) as u8
                    };
                }
            }
        }
        _ => {}
    }
    d
}

fn check(out_box: BBox, conf: f32, occ: f32, w: usize, h: usize, what: &str) {
    assert!(out_box.is_finite(), "{what}: box {out_box:?}");
    assert!(
        out_box.x >= 0.0
            && out_box.y >= 0.0
            && out_box.x + out_box.w <= w as f32 + 1e-3
            && out_box.y + out_box.h <= h as f32 + 1e-3,
        "{what}: box {out_box:?} outside {w}x{h}"
    );
    assert!((0.0..=1.0).contains(&conf), "{what}: confidence {conf}");
    assert!((0.0..=1.0).contains(&occ), "{what}: occlusion {occ}");
}

#[test]
fn thousands_of_lost_and_wide_search_steps_on_adversarial_frames_stay_sane() {
    let mut rng = TrackerRng::new(20_261_215);
    let scenes = [
        Scene::Flat(0),
        Scene::Flat(128),
        Scene::Flat(255),
        Scene::Noise,
        Scene::Saturated,
        Scene::Leaving(0, 3.0),
        Scene::Leaving(1, 5.0),
        Scene::Leaving(2, 4.0),
        Scene::Leaving(3, 7.0),
        Scene::Jumping,
    ];
    let mut steps = 0usize;
    let mut lost_steps = 0usize;
    for run in 0..60 {
        let scene = scenes[run % scenes.len()];
        let (w, h) = (
            8 + (rng.uniform() * 150.0) as usize,
            8 + (rng.uniform() * 110.0) as usize,
        );
        // boxes from 8 px to the whole frame, anywhere a box can start
        let bw = 8.0 + rng.uniform() * (w as f32 - 8.0);
        let bh = 8.0 + rng.uniform() * (h as f32 - 8.0);
        let init = BBox::new(
            rng.uniform() * (w as f32 - bw),
            rng.uniform() * (h as f32 - bh),
            bw,
            bh,
        );
        let preset = if run % 3 == 0 {
            Preset::Paper
        } else {
            Preset::Uav
        };
        let params = TrackerParams {
            particles: 40 + (run % 4) * 20,
            template_size: [8, 12, 16, 32][run % 4],
            model: [Model::Full, Model::L1, Model::Temporal, Model::Occlusion][(run / 4) % 4],
            seed: run as u64,
            lost_frames: 1 + (run % 3) as u32,
            ..TrackerParams::preset(preset)
        };
        let first = render(scene, w, h, 0, &mut rng);
        let view = LumaView::from_u8(&first, w, h, w).unwrap();
        let mut t = Tracker::new(params, &view, init)
            .unwrap_or_else(|e| panic!("run {run}: {init:?} in {w}x{h}: {e}"));
        for k in 1..80 {
            // now and then a frame of another size, sometimes below the minimum
            let (fw, fh) = match k % 37 {
                11 => (1, 1),
                23 => (w / 2 + 1, h / 3 + 1),
                31 => (w + 40, h + 17),
                _ => (w, h),
            };
            let frame = render(scene, fw, fh, k, &mut rng);
            let view = LumaView::from_u8(&frame, fw, fh, fw).unwrap();
            let out = t.step(&view);
            let what = format!("run {run} ({scene:?}) step {k} in {fw}x{fh}");
            if fw >= gstsparsetrack::tracking::MIN_FRAME_SIDE
                && fh >= gstsparsetrack::tracking::MIN_FRAME_SIDE
            {
                check(out.bbox, out.confidence, out.occlusion, fw, fh, &what);
            } else {
                assert_eq!(out.state, TrackState::Lost, "{what}");
            }
            steps += 1;
            lost_steps += (out.state == TrackState::Lost) as usize;
        }
    }
    println!("{steps} steps, {lost_steps} of them lost");
    assert!(steps >= 4000);
    // the run must really exercise the lost state and its wide search
    assert!(
        lost_steps > steps / 4,
        "only {lost_steps} of {steps} steps were lost"
    );
}
