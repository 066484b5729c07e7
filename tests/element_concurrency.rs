// SPDX-License-Identifier: MIT OR Apache-2.0
//! Concurrency: targets, resets and property writes from several threads while PLAYING,
//! 200 state-change cycles NULL <-> PLAYING with and without a target, and two drawing
//! trackers behind a tee (each draws on its own copy; the other branch is untouched).

mod element_support;

use std::sync::Arc;

use element_support::*;
use gst::prelude::*;
use gst_video::VideoRegionOfInterestMeta;

use gstsparsetrack::sparsetracker::SparseTrackerState;

/// The output invariant of every reported box.
fn assert_sane(c: &Collected, w: f64, h: f64) {
    let (w, h) = (w as f32, h as f32);
    assert!(c.errors.is_empty(), "{:?}", c.errors);
    for m in &c.frames {
        if let Some(b) = m.bbox {
            assert!(
                b.x >= 0.0 && b.y >= 0.0 && b.x + b.w <= w && b.y + b.h <= h,
                "{m:?}"
            );
            assert!(b.w >= 4.0 && b.h >= 4.0, "{m:?}");
            assert_eq!(m.state, SparseTrackerState::Tracking, "{m:?}");
        }
    }
}

#[test]
fn targets_resets_and_property_writes_from_four_threads_while_playing() {
    init();
    let p = gst::parse::launch(
        "videotestsrc num-buffers=60 pattern=ball ! video/x-raw,format=NV12,width=96,height=72 \
         ! sparsetracker post-messages=true name=t particles=60 ! fakesink",
    )
    .unwrap()
    .downcast::<gst::Pipeline>()
    .unwrap();
    let t = p.by_name("t").unwrap();
    // a fixed amount of work per thread, whether or not the stream is still running: the
    // assertions do not depend on how the threads interleave
    let workers: Vec<_> = (0..4u32)
        .map(|k| {
            let t = t.clone();
            std::thread::spawn(move || {
                for n in 0..250u32 {
                    let v = ((n * 7 + k * 13) % 40) as f64;
                    match (n + k) % 6 {
                        0 => t.emit_by_name::<()>("set-target", &[&v, &v, &20.0f64, &20.0f64]),
                        1 => t.set_property("init-box", format!("{},{},16,16", 40.0 - v, v)),
                        2 => t.set_property("particles", 50 + n % 20),
                        3 => t.set_property("draw", n % 2 == 0),
                        4 => t.set_property_from_str(
                            "tracker-params",
                            &format!("params, tau={}", 20 + n % 30),
                        ),
                        _ => t.emit_by_name::<()>("reset", &[]),
                    }
                    let _ = t.property::<SparseTrackerState>("state");
                    let _ = t.property::<u64>("track-id");
                    std::thread::yield_now();
                }
            })
        })
        .collect();
    let c = run_pipeline(&p);
    for w in workers {
        w.join().expect("no panic in a writer thread");
    }
    assert_eq!(c.frames.len(), 60);
    assert_sane(&c, 96.0, 72.0);
}

#[test]
fn two_hundred_state_cycles_with_and_without_a_target() {
    init();
    for with_target in [false, true] {
        let boxed = if with_target {
            "init-box=30,20,24,24"
        } else {
            ""
        };
        let p = gst::parse::launch(&format!(
            "videotestsrc pattern=ball ! video/x-raw,format=I420,width=64,height=48 \
             ! sparsetracker post-messages=true name=t particles=20 {boxed} ! fakesink"
        ))
        .unwrap();
        let t = p.downcast_ref::<gst::Bin>().unwrap().by_name("t").unwrap();
        for i in 0..100 {
            p.set_state(gst::State::Playing).unwrap();
            // wait for the state change to complete (preroll), not for any time
            let (res, _, _) = p.state(gst::ClockTime::from_seconds(10));
            res.unwrap_or_else(|e| panic!("cycle {i}: {e:?}"));
            p.set_state(gst::State::Null).unwrap();
            assert_eq!(
                t.property::<SparseTrackerState>("state"),
                SparseTrackerState::Idle
            );
            assert_eq!(t.property::<u64>("track-id"), 0);
        }
        let bus = p.bus().unwrap();
        while let Some(m) = bus.pop() {
            assert!(
                !matches!(m.view(), gst::MessageView::Error(_)),
                "error after cycling: {m:?}"
            );
        }
    }
}

#[test]
fn two_drawing_trackers_behind_a_tee_draw_on_their_own_copies() {
    init();
    let p = gst::parse::launch(
        "videotestsrc num-buffers=10 pattern=ball ! video/x-raw,format=I420,width=96,height=72 ! tee name=tee \
         tee. ! queue ! sparsetracker post-messages=true name=a init-box=30,20,24,24 particles=60 draw=true ! appsink name=sa sync=false \
         tee. ! queue ! sparsetracker post-messages=true name=b init-box=10,10,30,30 particles=60 draw=true draw-label=true ! appsink name=sb sync=false \
         tee. ! queue ! appsink name=raw sync=false",
    )
    .unwrap()
    .downcast::<gst::Pipeline>()
    .unwrap();
    let collect = |name: &str| {
        let sink = p
            .by_name(name)
            .unwrap()
            .downcast::<gst_app::AppSink>()
            .unwrap();
        let out = Arc::new(std::sync::Mutex::new(Vec::new()));
        let o = out.clone();
        sink.set_callbacks(
            gst_app::AppSinkCallbacks::builder()
                .new_sample(move |s| {
                    let sample = s.pull_sample().map_err(|_| gst::FlowError::Eos)?;
                    let buf = sample.buffer().unwrap();
                    let rois: Vec<_> = buf
                        .iter_meta::<VideoRegionOfInterestMeta>()
                        .map(|m| m.rect())
                        .collect();
                    o.lock()
                        .unwrap()
                        .push((buf.map_readable().unwrap().to_vec(), rois));
                    Ok(gst::FlowSuccess::Ok)
                })
                .build(),
        );
        out
    };
    let (a, b, raw) = (collect("sa"), collect("sb"), collect("raw"));
    let c = run_pipeline(&p);
    assert_sane(&c, 96.0, 72.0);
    let (a, b, raw) = (a.lock().unwrap(), b.lock().unwrap(), raw.lock().unwrap());
    assert_eq!((a.len(), b.len(), raw.len()), (10, 10, 10));
    for i in 0..10 {
        // each branch carries only its own tracker's ROI and drawing; the raw branch neither
        assert_eq!(a[i].1.len(), 1, "frame {i}");
        assert_eq!(b[i].1.len(), 1, "frame {i}");
        assert!(
            raw[i].1.is_empty(),
            "frame {i}: a ROI leaked into the raw branch"
        );
        assert_ne!(a[i].0, raw[i].0, "frame {i}: a drew nothing");
        assert_ne!(b[i].0, raw[i].0, "frame {i}: b drew nothing");
        assert_ne!(a[i].0, b[i].0, "frame {i}: both drew on one buffer");
    }
}
