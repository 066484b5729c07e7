// SPDX-License-Identifier: MIT OR Apache-2.0
//! Speed of the multi-target manager: frames/s with 1, 4 and 16 targets on synthetic 1280x720
//! frames (textured 64x48 objects moving over a textured background), default parameters
//! (P = 600 per target, `uav` preset), rayon's global pool, a detection of every object on the
//! last frame of each run. The cost should grow linearly with the targets.
//!
//! `cargo bench --bench targets` (criterion prints the throughput as elem/s = frames/s).
//!
//! Synthetic rather than CarChase2 frames: a shared sequence has one target, and the cost per
//! target depends on P and the template size, not on what the box shows.

use std::time::Duration;

use criterion::{criterion_group, criterion_main, BatchSize, Criterion, Throughput};
use gstsparsetrack::tracking::targets::{Detection, FrameTimes, Targets, TargetsConfig};
use gstsparsetrack::tracking::{BBox, LumaView, TrackerParams};

const W: usize = 1280;
const H: usize = 720;
const FRAMES: usize = 10;
const OBJ_W: usize = 64;
const OBJ_H: usize = 48;

/// Top-left corner of object `i` (of 16, on a 4x4 grid) on frame `k`.
fn position(i: usize, k: usize) -> (usize, usize) {
    let (gx, gy) = (i % 4, i / 4);
    (100 + gx * 300 + 3 * k, 60 + gy * 160 + (k * (i % 3)))
}

fn frame(k: usize) -> Vec<u8> {
    let mut d: Vec<u8> = (0..W * H)
        .map(|p| {
            let (x, y) = (p % W, p / W);
            (60 + (x * 7 + y * 13) % 23 + ((x / 16 + y / 16) % 2) * 20) as u8
        })
        .collect();
    for i in 0..16 {
        let (x0, y0) = position(i, k);
        for y in y0..y0 + OBJ_H {
            for x in x0..x0 + OBJ_W {
                let (u, v) = (x - x0, y - y0);
                d[y * W + x] = if (u / 8 + v / 8 + i).is_multiple_of(2) {
                    230
                } else {
                    140
                };
            }
        }
    }
    d
}

fn bbox(i: usize, k: usize) -> BBox {
    let (x, y) = position(i, k);
    BBox::new(x as f32, y as f32, OBJ_W as f32, OBJ_H as f32)
}

fn bench_targets(c: &mut Criterion) {
    let frames: Vec<Vec<u8>> = (0..=FRAMES).map(frame).collect();
    let view = |k: usize| LumaView::from_u8(&frames[k], W, H, W).unwrap();
    let params = TrackerParams {
        seed: 1,
        ..TrackerParams::default()
    };
    let mut group = c.benchmark_group("targets-1280x720-P600");
    group.sample_size(10);
    group.measurement_time(Duration::from_secs(20));
    group.throughput(Throughput::Elements(FRAMES as u64));
    for n in [1usize, 4, 16] {
        group.bench_function(format!("{n}-targets"), |b| {
            b.iter_batched(
                || {
                    let config = TargetsConfig {
                        max_targets: 16,
                        ..TargetsConfig::default()
                    };
                    let mut t = Targets::new(params.clone(), config).unwrap();
                    for i in 0..n {
                        t.add_target(bbox(i, 0)).unwrap();
                    }
                    t.update(&view(0), &[], FrameTimes::default());
                    t
                },
                |mut t| {
                    for k in 1..=FRAMES {
                        let dets: Vec<Detection> = if k == FRAMES {
                            (0..n).map(|i| Detection::new(bbox(i, k), 0.9)).collect()
                        } else {
                            Vec::new()
                        };
                        std::hint::black_box(t.update(&view(k), &dets, FrameTimes::default()));
                    }
                    t
                },
                BatchSize::PerIteration,
            )
        });
    }
    group.finish();
}

criterion_group!(benches, bench_targets);
criterion_main!(benches);
