// SPDX-License-Identifier: MIT OR Apache-2.0
//! Concurrency: targets, resets and property writes from other threads while PLAYING,
//! state-change cycles, two drawing trackers behind a tee.

mod element_support;

use element_support::*;
use gst::prelude::*;

use gstsparsetrack::sparsetracker::SparseTrackerState;

#[test]
fn concurrent_retargeting_while_playing() {
    init();
    let p = gst::parse::launch(
        "videotestsrc num-buffers=40 pattern=ball ! video/x-raw,format=NV12,width=96,height=72 ! sparsetracker name=t particles=60 ! fakesink",
    )
    .unwrap()
    .downcast::<gst::Pipeline>()
    .unwrap();
    let t = p.by_name("t").unwrap();
    let stop = std::sync::Arc::new(std::sync::atomic::AtomicBool::new(false));
    let worker = {
        let (t, stop) = (t.clone(), stop.clone());
        std::thread::spawn(move || {
            let mut n = 0u32;
            while !stop.load(std::sync::atomic::Ordering::SeqCst) && n < 1000 {
                let k = (n % 40) as f64;
                match n % 4 {
                    0 => t.emit_by_name::<()>("set-target", &[&k, &k, &20.0f64, &20.0f64]),
                    1 => t.set_property("init-box", format!("{},{},16,16", 40.0 - k, k)),
                    2 => t.set_property("particles", 50 + n % 20),
                    _ => t.emit_by_name::<()>("reset", &[]),
                }
                let _ = t.property::<SparseTrackerState>("state");
                n += 1;
                std::thread::yield_now();
            }
            n
        })
    };
    let c = run_pipeline(&p);
    stop.store(true, std::sync::atomic::Ordering::SeqCst);
    assert!(worker.join().unwrap() > 0);
    assert_eq!(c.frames.len(), 40);
    for m in &c.frames {
        if let Some(b) = m.bbox {
            assert!(b.x >= 0.0 && b.y >= 0.0 && b.x + b.width <= 96.0 && b.y + b.height <= 72.0);
            assert!(b.width >= 4.0 && b.height >= 4.0);
        }
    }
}
