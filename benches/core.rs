// SPDX-License-Identifier: MIT OR Apache-2.0
//! Speed of the tracker core alone (no decoding): frames/s at P=600 on the first 60 frames of
//! CarChase2 (1280x720), single-threaded and with 2 threads, for each preset.
//!
//! `cargo bench --bench core` (criterion prints the throughput as elem/s = frames/s).

use std::time::Duration;

use criterion::{criterion_group, criterion_main, Criterion, Throughput};
use gstsparsetrack::eval::{load_grey, sequences_dir, Sequence};
use gstsparsetrack::tracking::{BBox, LumaView, Preset, Tracker, TrackerParams};

const FRAMES: usize = 60;

fn bench_core(c: &mut Criterion) {
    let Some(dir) = sequences_dir() else {
        eprintln!("SKIPPED core bench: shared sequences not found (set SPARSETRACK_SEQUENCES)");
        return;
    };
    let seq = Sequence::open(&dir.join("CarChase2")).expect("CarChase2");
    let frames = load_grey(&seq.frames[..FRAMES + 1]);
    let r = seq.init_box().unwrap();
    let init = BBox::new(r.x, r.y, r.w, r.h);
    let mut group = c.benchmark_group("core-CarChase2-P600");
    group.sample_size(10);
    group.measurement_time(Duration::from_secs(20));
    group.throughput(Throughput::Elements(FRAMES as u64));
    for preset in Preset::ALL {
        for threads in [1usize, 2] {
            let mut params = TrackerParams::preset(preset);
            params.threads = threads;
            params.seed = 1;
            group.bench_function(format!("{}/{}-thread", preset.name(), threads), |b| {
                b.iter(|| {
                    let view = |i: usize| {
                        let f = &frames[i];
                        LumaView::from_u8(&f.data, f.width, f.height, f.width).unwrap()
                    };
                    let mut t = Tracker::new(params.clone(), &view(0), init).unwrap();
                    for i in 1..=FRAMES {
                        std::hint::black_box(t.step(&view(i)));
                    }
                })
            });
        }
    }
    group.finish();
}

/// The warp alone: 600 particle states around the CarChase2 car on its 2x2-decimated plane,
/// each warped to a 32x32 template (the per-particle cost that the fast path exists for).
fn bench_warp(c: &mut Criterion) {
    use gstsparsetrack::tracking::image::{warp_patch, Plane};
    use gstsparsetrack::tracking::Pose;
    let Some(dir) = sequences_dir() else {
        eprintln!("SKIPPED warp bench: shared sequences not found (set SPARSETRACK_SEQUENCES)");
        return;
    };
    let seq = Sequence::open(&dir.join("CarChase2")).expect("CarChase2");
    let f = &load_grey(&seq.frames[..1])[0];
    let view = LumaView::from_u8(&f.data, f.width, f.height, f.width).unwrap();
    let mut plane = Plane::default();
    Plane::decimate(&view, 8, &mut plane);
    let r = seq.init_box().unwrap();
    let base = Pose::from_box(&BBox::new(r.x, r.y, r.w, r.h));
    let states: Vec<Pose> = (0..600)
        .map(|i| {
            let t = i as f32;
            Pose {
                cx: base.cx + 30.0 * (t * 0.37).sin(),
                cy: base.cy + 30.0 * (t * 0.73).cos(),
                scale: 1.0 + 0.05 * (t * 0.11).sin(),
                rotation: 0.01 * (t * 0.5).cos(),
                ..base
            }
        })
        .collect();
    let mut out = vec![0.0f32; 32 * 32];
    let mut group = c.benchmark_group("warp");
    group.bench_function("P600-32x32", |b| {
        b.iter(|| {
            for s in &states {
                warp_patch(&plane, s, r.w, r.h, 32, &mut out);
                std::hint::black_box(&out);
            }
        })
    });
    for factor in [1usize, 8] {
        group.bench_function(format!("decimate-1280x720-by-{factor}"), |b| {
            b.iter(|| Plane::decimate(&view, factor, std::hint::black_box(&mut plane)))
        });
    }
    group.finish();
}

/// The parts added for UAV video, one at a time on CarChase2 frames (1280x720, the 355x255 car):
/// the camera-motion estimate, the pyramid, the correlation filter's detection, training and
/// wide (re-detection) search.
fn bench_parts(c: &mut Criterion) {
    use gstsparsetrack::tracking::camera_motion::CameraMotion;
    use gstsparsetrack::tracking::correlation::{CorrelationFilter, FilterConfig};
    use gstsparsetrack::tracking::features::Pyramid;
    let Some(dir) = sequences_dir() else {
        eprintln!("SKIPPED parts bench: shared sequences not found (set SPARSETRACK_SEQUENCES)");
        return;
    };
    let seq = Sequence::open(&dir.join("CarChase2")).expect("CarChase2");
    let f = load_grey(&seq.frames[..2]);
    let (v0, v1) = (f[0].view(), f[1].view());
    let r = seq.init_box().unwrap();
    let (cx, cy) = (r.x + r.w / 2.0, r.y + r.h / 2.0);
    let size = (r.w * r.h).sqrt();
    let mut group = c.benchmark_group("parts-CarChase2");
    group.bench_function("camera-motion", |b| {
        let mut cm = CameraMotion::new();
        cm.estimate(&v0);
        let mut k = 0;
        b.iter(|| {
            k += 1;
            std::hint::black_box(cm.estimate(if k % 2 == 0 { &v0 } else { &v1 }))
        })
    });
    let mut cf = CorrelationFilter::new(FilterConfig::default());
    let side = cf.window_side(size);
    let base = {
        let step = side / (48.0 * 4.0);
        let mut b = 1;
        while (b * 2) as f32 <= step {
            b *= 2;
        }
        b
    };
    let mut pyr = Pyramid::default();
    group.bench_function("pyramid", |b| b.iter(|| pyr.build(&v1, base)));
    pyr.build(&v1, base);
    cf.train(&pyr, cx, cy, side, (r.w, r.h), 1.0);
    group.bench_function("cf-detect", |b| {
        b.iter(|| std::hint::black_box(cf.detect(&pyr, cx + 3.0, cy, side)))
    });
    group.bench_function("cf-train", |b| {
        b.iter(|| cf.train(&pyr, cx, cy, side, (r.w, r.h), 0.02))
    });
    group.bench_function("cf-wide-search", |b| {
        b.iter(|| std::hint::black_box(cf.detect_wide(&pyr, cx, cy, side, 3)))
    });
    group.finish();
}

criterion_group!(benches, bench_core, bench_warp, bench_parts);
criterion_main!(benches);
