// SPDX-License-Identifier: MIT OR Apache-2.0
//! Allocations per frame in the steady state, counted by a global allocator that wraps the
//! system one. The particle loop keeps its coding scratch in the tracker (one slot per pool
//! thread), so a frame allocates a small, fixed number of buffers whatever the particle count,
//! not a scratch per rayon job (about 970 allocations, 5.7 MiB a frame before).
//!
//! One test function only: the counter is process-wide, and a second test running beside it
//! would count its own allocations.

use std::alloc::{GlobalAlloc, Layout, System};
use std::sync::atomic::{AtomicUsize, Ordering};

mod common;
use common::scenes;
use gstsparsetrack::tracking::{BBox, LumaView, Preset, Tracker, TrackerParams};

struct Counting;

static ALLOCATIONS: AtomicUsize = AtomicUsize::new(0);
static BYTES: AtomicUsize = AtomicUsize::new(0);

// SAFETY: forwards every call to the system allocator unchanged; only counts.
unsafe impl GlobalAlloc for Counting {
    unsafe fn alloc(&self, layout: Layout) -> *mut u8 {
        ALLOCATIONS.fetch_add(1, Ordering::Relaxed);
        BYTES.fetch_add(layout.size(), Ordering::Relaxed);
        // SAFETY: the caller upholds GlobalAlloc::alloc's contract, passed on as it is
        unsafe { System.alloc(layout) }
    }
    unsafe fn dealloc(&self, ptr: *mut u8, layout: Layout) {
        // SAFETY: ptr came from System.alloc/realloc above with this layout
        unsafe { System.dealloc(ptr, layout) }
    }
    unsafe fn realloc(&self, ptr: *mut u8, layout: Layout, new_size: usize) -> *mut u8 {
        ALLOCATIONS.fetch_add(1, Ordering::Relaxed);
        BYTES.fetch_add(new_size, Ordering::Relaxed);
        // SAFETY: ptr came from System with this layout; the caller upholds realloc's contract
        unsafe { System.realloc(ptr, layout, new_size) }
    }
}

#[global_allocator]
static GLOBAL: Counting = Counting;

const W: usize = 640;
const H: usize = 360;
const SIDE: f32 = 40.0;

fn view(d: &[u8]) -> LumaView<'_> {
    LumaView::from_u8(d, W, H, W).unwrap()
}

/// Steady-state allocations and bytes per frame of `params` on a target moving 2 px a frame
/// over a textured world.
fn per_frame(params: TrackerParams) -> (f64, f64) {
    let at = |k: usize| (200.0 + 2.0 * k as f32, 150.0 + k as f32);
    let frames: Vec<Vec<u8>> = (0..24)
        .map(|k| scenes::render(W, H, (0.0, 0.0), Some(at(k)), SIDE))
        .collect();
    let (x, y) = at(0);
    let mut t = Tracker::new(params, &view(&frames[0]), BBox::new(x, y, SIDE, SIDE)).unwrap();
    // warm-up: the pool's threads, the scratch slots, the filter's plans
    for f in &frames[1..10] {
        t.step(&view(f));
    }
    let (a0, b0) = (
        ALLOCATIONS.load(Ordering::Relaxed),
        BYTES.load(Ordering::Relaxed),
    );
    let counted = &frames[10..];
    for f in counted {
        t.step(&view(f));
    }
    let n = counted.len() as f64;
    (
        (ALLOCATIONS.load(Ordering::Relaxed) - a0) as f64 / n,
        (BYTES.load(Ordering::Relaxed) - b0) as f64 / n,
    )
}

#[test]
fn a_steady_frame_allocates_a_bounded_handful_of_buffers() {
    // measured: paper 5, uav 8 a frame (each about 75 and 385 KiB) for 1 and 2 threads
    for (name, preset, bound) in [("paper", Preset::Paper, 12.0), ("uav", Preset::Uav, 16.0)] {
        for threads in [1, 2] {
            let mut p = TrackerParams::preset(preset);
            p.threads = threads;
            let (allocs, bytes) = per_frame(p.clone());
            println!(
                "{name}, {threads} thread(s), {} particles: {allocs:.1} allocations, {:.1} KiB a frame",
                p.particles,
                bytes / 1024.0
            );
            assert!(
                allocs <= bound,
                "{name} with {threads} thread(s): {allocs:.1} allocations a frame (bound {bound})"
            );
            if threads == 1 {
                continue;
            }
            // doubling the particles must not add allocations per particle
            let mut more = p.clone();
            more.particles *= 2;
            let (allocs2, _) = per_frame(more);
            assert!(
                allocs2 <= allocs + 8.0,
                "{name}: {allocs2:.1} allocations a frame with twice the particles vs {allocs:.1}"
            );
        }
    }
}
