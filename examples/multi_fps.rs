// SPDX-License-Identifier: MIT OR Apache-2.0
//! Element frames/s with 1, 4 and 16 targets at 1280x720 (results: docs/speed.md):
//! `appsrc ! sparsetracker max-targets=N ! fakesink`, the targets given by `add-target` on a
//! grid over a textured world seen by a slowly panning camera, particles per target as the
//! preset configures.
//!
//! ```text
//! cargo run --release --example multi_fps -- [--targets 1,4,16] [--frames 60] [--threads 0]
//! ```
//!
//! The first 5 frames (trackers starting) are not timed.

use std::time::Instant;

use gst::prelude::*;

const W: usize = 1280;
const H: usize = 720;
const WARMUP: u64 = 5;

/// Value noise on a `cell`-pixel lattice, in [0, 255].
fn noise(x: usize, y: usize, cell: usize, salt: u32) -> f32 {
    let h = |i: usize, j: usize| {
        let mut v = (i as u32).wrapping_mul(374_761_393)
            ^ (j as u32).wrapping_mul(668_265_263)
            ^ salt.wrapping_mul(2_246_822_519);
        v = (v ^ (v >> 13)).wrapping_mul(1_274_126_177);
        ((v ^ (v >> 16)) & 0xff) as f32
    };
    let (i, j) = (x / cell, y / cell);
    let (fx, fy) = (
        (x % cell) as f32 / cell as f32,
        (y % cell) as f32 / cell as f32,
    );
    let top = h(i, j) + fx * (h(i + 1, j) - h(i, j));
    let bot = h(i, j + 1) + fx * (h(i + 1, j + 1) - h(i, j + 1));
    top + fy * (bot - top)
}

fn main() -> Result<(), Box<dyn std::error::Error>> {
    let args: Vec<String> = std::env::args().skip(1).collect();
    let arg = |name: &str, default: &str| {
        args.iter()
            .position(|a| a == name)
            .and_then(|i| args.get(i + 1).cloned())
            .unwrap_or_else(|| default.to_string())
    };
    let counts: Vec<u32> = arg("--targets", "1,4,16")
        .split(',')
        .map(|s| s.trim().parse())
        .collect::<Result<_, _>>()?;
    let frames: u64 = arg("--frames", "60").parse()?;
    let threads: u32 = arg("--threads", "0").parse()?;

    gst::init()?;
    gstsparsetrack::plugin_register_static()?;
    let world_w = W + 2 * frames as usize;
    let world: Vec<u8> = (0..H * world_w)
        .map(|i| {
            let (x, y) = (i % world_w, i / world_w);
            (0.6 * noise(x, y, 23, 1) + 0.4 * noise(x, y, 6, 2)) as u8
        })
        .collect();
    println!("{W}x{H} GRAY8, {frames} frames ({WARMUP} not timed), threads={threads}");
    for &n in &counts {
        let pipeline = gst::parse::launch(&format!(
            "appsrc name=src format=time block=true max-buffers=4 \
               caps=video/x-raw,format=GRAY8,width={W},height={H},framerate=30/1 \
             ! sparsetracker name=t max-targets={n} threads={threads} post-messages=false \
             ! fakesink name=sink sync=false"
        ))?
        .downcast::<gst::Pipeline>()
        .map_err(|_| "not a pipeline")?;
        let src = pipeline
            .by_name("src")
            .ok_or("no appsrc")?
            .downcast::<gst_app::AppSrc>()
            .map_err(|_| "not an appsrc")?;
        let tracker = pipeline.by_name("t").ok_or("no tracker")?;
        let particles: u32 = tracker.property("particles");
        let sink = pipeline.by_name("sink").ok_or("no sink")?;
        let started = std::sync::Arc::new(std::sync::Mutex::new(None::<Instant>));
        {
            let started = started.clone();
            let pad = sink.static_pad("sink").ok_or("no sink pad")?;
            pad.add_probe(gst::PadProbeType::BUFFER, move |_, info| {
                if let Some(b) = info.buffer() {
                    if b.offset() == WARMUP {
                        *started.lock().unwrap() = Some(Instant::now());
                    }
                }
                gst::PadProbeReturn::Ok
            });
        }
        pipeline.set_state(gst::State::Playing)?;
        // a grid of 64x64 boxes, well apart
        let cols = (n as f64).sqrt().ceil() as u32;
        for i in 0..n {
            let (c, r) = (i % cols, i / cols);
            let x = 100.0 + c as f64 * (1000.0 / cols as f64);
            let y = 60.0 + r as f64 * (560.0 / cols as f64);
            let id = tracker.emit_by_name::<u64>("add-target", &[&x, &y, &64.0f64, &64.0f64]);
            if id == 0 && n > 1 {
                return Err(format!("add-target {i} refused").into());
            }
        }
        if n == 1 {
            tracker.set_property("init-box", "100,60,64,64");
        }
        for k in 0..frames {
            let off = 2 * k as usize;
            let mut data = Vec::with_capacity(W * H);
            for y in 0..H {
                data.extend_from_slice(&world[y * world_w + off..y * world_w + off + W]);
            }
            let mut buf = gst::Buffer::from_mut_slice(data);
            {
                let b = buf.get_mut().ok_or("buffer not writable")?;
                b.set_pts(gst::ClockTime::from_nseconds(k * 33_333_333));
                b.set_offset(k);
            }
            src.push_buffer(buf)?;
        }
        src.end_of_stream()?;
        let bus = pipeline.bus().ok_or("no bus")?;
        for m in bus.iter_timed(gst::ClockTime::NONE) {
            match m.view() {
                gst::MessageView::Eos(_) => break,
                gst::MessageView::Error(e) => return Err(e.error().to_string().into()),
                _ => (),
            }
        }
        let elapsed = started
            .lock()
            .unwrap()
            .map(|t| t.elapsed().as_secs_f64())
            .ok_or("warm-up frame never reached the sink")?;
        let n_reported: u32 = tracker.property("n-targets");
        pipeline.set_state(gst::State::Null)?;
        let timed = (frames - WARMUP - 1) as f64;
        println!(
            "{n:>3} targets ({n_reported} at the end), {particles} particles each: {:.2} frames/s ({:.1} ms/frame)",
            timed / elapsed,
            1000.0 * elapsed / timed
        );
    }
    Ok(())
}
