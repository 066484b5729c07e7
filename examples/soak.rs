// SPDX-License-Identifier: MIT OR Apache-2.0
//! Memory soak of the element: 1280x720 frames of a moving ball through `sparsetracker` as
//! fast as it goes, re-targeted every few frames (alternately by `set-target` and `init-box`,
//! with a `reset` now and then), for a given time. Samples the resident set size every few
//! seconds and reports its growth in MB/min after the warm-up, by a least-squares line.
//!
//!     cargo run --release --example soak -- [--minutes 30] [--every 5] [--warmup 0.2]
//!
//! (`scripts/soak.sh` runs it.) Prints the samples and one line `growth: X MB/min`.

use std::sync::atomic::{AtomicU64, Ordering};
use std::sync::Arc;
use std::time::{Duration, Instant};

use gst::prelude::*;

fn rss_mb() -> f64 {
    let status = std::fs::read_to_string("/proc/self/status").unwrap_or_default();
    status
        .lines()
        .find_map(|l| l.strip_prefix("VmRSS:"))
        .and_then(|v| v.trim().trim_end_matches("kB").trim().parse::<f64>().ok())
        .map_or(f64::NAN, |kb| kb / 1024.0)
}

/// Slope of the least-squares line through (t, y).
fn slope(points: &[(f64, f64)]) -> f64 {
    let n = points.len() as f64;
    let (mt, my) = points
        .iter()
        .fold((0.0, 0.0), |(a, b), (t, y)| (a + t / n, b + y / n));
    let (num, den) = points.iter().fold((0.0, 0.0), |(a, b), (t, y)| {
        (a + (t - mt) * (y - my), b + (t - mt) * (t - mt))
    });
    num / den
}

fn arg(args: &[String], name: &str, default: f64) -> Result<f64, String> {
    match args.iter().position(|a| a == name) {
        Some(i) => args
            .get(i + 1)
            .and_then(|v| v.parse().ok())
            .ok_or_else(|| format!("{name} needs a number")),
        None => Ok(default),
    }
}

fn main() -> Result<(), Box<dyn std::error::Error>> {
    let args: Vec<String> = std::env::args().skip(1).collect();
    if args.iter().any(|a| a == "--help" || a == "-h") {
        println!("usage: soak [--minutes 30] [--every 5] [--warmup 0.2]");
        return Ok(());
    }
    let minutes = arg(&args, "--minutes", 30.0)?;
    let every = arg(&args, "--every", 5.0)?.max(1.0) as u64;
    let warmup = arg(&args, "--warmup", 0.2)?.clamp(0.0, 0.9);

    gst::init()?;
    gstsparsetrack::plugin_register_static()?;
    let p = gst::parse::launch(
        "videotestsrc pattern=ball motion=sweep ! video/x-raw,format=I420,width=1280,height=720,framerate=30/1 \
         ! sparsetracker name=t init-box=560,280,160,160 post-messages=false ! fakesink sync=false",
    )?
    .downcast::<gst::Pipeline>()
    .map_err(|_| "not a pipeline")?;
    let t = p.by_name("t").ok_or("no tracker")?;
    let frames = Arc::new(AtomicU64::new(0));
    {
        // re-target from the streaming thread every `every` frames (the requests only queue)
        let (frames, tracker) = (frames.clone(), t.clone());
        t.static_pad("src").ok_or("no src pad")?.add_probe(
            gst::PadProbeType::BUFFER,
            move |_, _| {
                let n = frames.fetch_add(1, Ordering::Relaxed) + 1;
                if n % every == 0 {
                    let k = (n / every) % 8;
                    let x = 400.0 + 40.0 * k as f64;
                    match k % 4 {
                        0 => tracker.set_property("init-box", format!("{x},260,160,160")),
                        1 => tracker.emit_by_name::<()>("reset", &[]),
                        _ => tracker.emit_by_name::<()>(
                            "set-target",
                            &[&x, &260.0f64, &160.0f64, &160.0f64],
                        ),
                    }
                }
                gst::PadProbeReturn::Ok
            },
        );
    }
    let bus = p.bus().ok_or("no bus")?;
    p.set_state(gst::State::Playing)?;
    let start = Instant::now();
    let total = Duration::from_secs_f64(minutes * 60.0);
    let step = Duration::from_secs_f64((minutes * 60.0 / 60.0).clamp(1.0, 30.0));
    let mut samples = Vec::new();
    println!("{:>8} {:>10} {:>10}", "t (min)", "frames", "RSS (MB)");
    while start.elapsed() < total {
        if let Some(m) = bus.timed_pop_filtered(
            gst::ClockTime::from_nseconds(step.as_nanos() as u64),
            &[gst::MessageType::Error, gst::MessageType::Eos],
        ) {
            p.set_state(gst::State::Null)?;
            return Err(format!("pipeline stopped: {m:?}").into());
        }
        let t_min = start.elapsed().as_secs_f64() / 60.0;
        let rss = rss_mb();
        println!(
            "{t_min:>8.2} {:>10} {rss:>10.1}",
            frames.load(Ordering::Relaxed)
        );
        samples.push((t_min, rss));
    }
    p.set_state(gst::State::Null)?;
    let after: Vec<_> = samples
        .iter()
        .copied()
        .filter(|(t, _)| *t >= warmup * minutes)
        .collect();
    if after.len() < 3 {
        return Err("too few samples after the warm-up: run longer".into());
    }
    let n = frames.load(Ordering::Relaxed);
    println!(
        "{n} frames, {} re-targets in {minutes} min; RSS {:.1} -> {:.1} MB after the warm-up",
        n / every,
        after[0].1,
        after[after.len() - 1].1
    );
    println!("growth: {:.3} MB/min", slope(&after));
    Ok(())
}
