// SPDX-License-Identifier: MIT OR Apache-2.0
//! A stream slower than the 30 frames/s the motion spreads were chosen for: boat1 (its boat
//! turns and shrinks from 155x319 to 100x260 px over its first 30 frames) taken every third
//! frame, as a 10 frames/s camera would give it. The core keeps the boat with
//! `frame-interval=3` and loses it with 1; the element takes the interval from the caps'
//! frame rate unless `tracker-params` sets it, and from the gap between two buffers'
//! timestamps when frames were dropped upstream. Skipped, with a message, when the shared
//! sequences are absent; CI always has them.

use std::path::PathBuf;

use gst::prelude::*;
use gstsparsetrack::eval::metrics::summarize;
use gstsparsetrack::eval::otb::read_results_csv;
use gstsparsetrack::eval::Sequence;
use gstsparsetrack::tracking::params::{frame_interval_for, frame_interval_for_gap};
use gstsparsetrack::tracking::{BBox, TrackerParams};
use rayon::prelude::*;

mod common;
use common::frames;

/// boat1's frames 1, 4, 7, ... and their truth, or `None` (with a message) without the data.
fn every_third(test: &str) -> Option<(Vec<PathBuf>, Vec<Option<BBox>>)> {
    let Some(dir) = frames::sequences_dir() else {
        println!("SKIPPED {test}: no shared sequences (../shared/data/sequences or $SPARSETRACK_SEQUENCES)");
        return None;
    };
    let seq = Sequence::open(&dir.join("boat1")).unwrap_or_else(|e| panic!("{e}"));
    let n = seq.len().min(seq.groundtruth.len());
    let paths = (0..n).step_by(3).map(|i| seq.frames[i].clone()).collect();
    let truth = (0..n).step_by(3).map(|i| seq.groundtruth[i]).collect();
    Some((paths, truth))
}

#[test]
fn the_frame_interval_follows_the_stream_rate() {
    assert_eq!(frame_interval_for(10.0), Some(3.0));
    assert_eq!(frame_interval_for(15.0), Some(2.0));
    assert_eq!(frame_interval_for(20.0), Some(1.5));
    // 24, 25 and 29.97 frames/s are tracked as 30, and a faster stream keeps the spreads it
    // was tuned with
    for fps in [21.0, 24.0, 25.0, 30_000.0 / 1001.0] {
        assert_eq!(frame_interval_for(fps), Some(1.0), "{fps}");
    }
    assert_eq!(frame_interval_for(30.0), Some(1.0));
    assert_eq!(frame_interval_for(60.0), Some(1.0));
    assert_eq!(frame_interval_for(0.01), Some(100.0));
    for unknown in [0.0, -5.0, f64::NAN, f64::INFINITY] {
        assert_eq!(frame_interval_for(unknown), None, "{unknown}");
    }
    let m = TrackerParams::default().motion;
    let k = m.over(3.0);
    assert_eq!(
        (k.scale, k.aspect, k.rotation, k.skew),
        (
            3.0 * m.scale,
            3.0 * m.aspect,
            3.0 * m.rotation,
            3.0 * m.skew
        )
    );
    assert_eq!(
        (k.translation, k.translation_rel),
        (m.translation, m.translation_rel)
    );
    assert_eq!(m.over(1.0), m);
}

#[test]
fn the_frame_interval_follows_the_gap_between_buffers() {
    assert_eq!(frame_interval_for_gap(0.1), Some(3.0));
    assert_eq!(frame_interval_for_gap(1.0 / 15.0), Some(2.0));
    // a regular gap of a 25 or 30 frames/s stream, or jitter, is the tuned rate
    for secs in [1.0 / 30.0, 0.04, 0.045] {
        assert_eq!(frame_interval_for_gap(secs), Some(1.0), "{secs}");
    }
    assert_eq!(frame_interval_for_gap(0.05), Some(1.5));
    // a stall is re-detection's work: at most MAX_GAP_INTERVAL
    assert_eq!(frame_interval_for_gap(5.0), Some(10.0));
    for bad in [0.0, -0.1, f64::NAN, f64::INFINITY] {
        assert_eq!(frame_interval_for_gap(bad), None, "{bad}");
    }
}

#[test]
fn a_ten_frames_per_second_boat_is_kept_with_its_frame_interval() {
    let Some((paths, truth)) =
        every_third("a_ten_frames_per_second_boat_is_kept_with_its_frame_interval")
    else {
        return;
    };
    let grey = frames::load_grey(&paths);
    let init = truth[0].expect("first box");
    let jobs: Vec<(f32, u64)> = [3.0, 1.0]
        .iter()
        .flat_map(|&k| [1u64, 2, 3].map(|s| (k, s)))
        .collect();
    let auc: Vec<(f32, u64, f64)> = jobs
        .par_iter()
        .map(|&(k, seed)| {
            let p = TrackerParams {
                seed,
                threads: 1,
                frame_interval: k,
                ..TrackerParams::default()
            };
            let run = frames::track_like_element(&p, &grey, &init, frames::Pacing::Rate);
            (k, seed, summarize(&run.boxes, &truth).auc)
        })
        .collect();
    let mean = |k: f32| auc.iter().filter(|a| a.0 == k).map(|a| a.2).sum::<f64>() / 3.0;
    for (k, seed, a) in &auc {
        println!("boat1 every third frame, frame-interval {k}, seed {seed}: AUC {a:.3}");
    }
    // measured 0.798 / 0.793 / 0.793 against 0.423 / 0.521 / 0.400: at 1 the box keeps its
    // size while the boat shrinks, and the track drifts off it (with freeze-when-lost on, as
    // before the validation set, it was lost by the twelfth frame: 0.125 / 0.140 / 0.142)
    assert!(mean(3.0) >= 0.70, "{auc:?}");
    assert!(mean(1.0) <= mean(3.0) - 0.25, "{auc:?}");
}

/// What happens to the stream between the decoder and the element.
#[derive(Clone, Copy, PartialEq)]
enum Thinning {
    /// Every buffer reaches the element.
    None,
    /// Two of every three buffers dropped (a live source that loses frames).
    Drop,
    /// Two of every three buffers flagged CORRUPTED (a decoder's concealed frames, which the
    /// element skips).
    Corrupt,
    /// `videorate` brings the stream to 30 frames/s by repeating pictures, which it flags GAP.
    Videorate,
    /// The same, with the GAP flag taken off the repeats (a source that sends its last frame
    /// again, duplicated frames in a file): the element tells them by their samples.
    Unflagged,
}

/// Runs `paths` through `multifilesrc ! jpegdec ! sparsetracker` at `fps` from the first box
/// of `truth`, with `extra` properties; the boxes of the results CSV.
fn pipeline_boxes(
    paths: &[PathBuf],
    truth: &[Option<BBox>],
    fps: u32,
    extra: &str,
) -> Vec<Option<BBox>> {
    thinned_pipeline_boxes(paths, truth, fps, extra, Thinning::None)
}

/// Track 1's boxes from a MOT Challenge CSV (`max-targets` > 1) of `frames` frames, `None` on
/// a frame without its row.
fn mot_track_one(csv: &std::path::Path, frames: usize) -> Vec<Option<BBox>> {
    let mut boxes = vec![None; frames];
    for line in std::fs::read_to_string(csv).unwrap().lines() {
        let f: Vec<f32> = line.split(',').map(|v| v.parse().unwrap()).collect();
        let frame = f[0] as usize;
        if f[1] == 1.0 && (1..=frames).contains(&frame) {
            boxes[frame - 1] = Some(BBox::new(f[2], f[3], f[4], f[5]));
        }
    }
    boxes
}

/// As [`pipeline_boxes`], with the stream thinned out (the first of every three buffers kept)
/// or repeated before the element as `thinning` says; the CSV's rows of the buffers that hold
/// a picture of `paths` for the first time (with `max-targets` in `extra`, track 1's rows of
/// the MOT CSV). With `videorate`, checks that every repeated picture carries the boxes of the
/// row before it.
fn thinned_pipeline_boxes(
    paths: &[PathBuf],
    truth: &[Option<BBox>],
    fps: u32,
    extra: &str,
    thinning: Thinning,
) -> Vec<Option<BBox>> {
    let dir = tempfile::tempdir().unwrap();
    for (i, p) in paths.iter().enumerate() {
        std::os::unix::fs::symlink(p, dir.path().join(format!("{:04}.jpg", i + 1))).unwrap();
    }
    let csv = dir.path().join("boat1.csv");
    let b = frames::rounded_init(&truth[0].unwrap());
    let launch = format!(
        "multifilesrc location={}/%04d.jpg index=1 caps=image/jpeg,framerate={fps}/1 ! jpegdec \
         {} ! identity name=thin ! sparsetracker post-messages=true init-box={},{},{},{} seed=1 \
         results-location={} post-messages=false {extra} ! fakesink",
        dir.path().display(),
        match thinning {
            Thinning::Videorate | Thinning::Unflagged => "! videorate ! video/x-raw,framerate=30/1",
            _ => "",
        },
        b.x,
        b.y,
        b.w,
        b.h,
        csv.display()
    );
    let p = gst::parse::launch(&launch).unwrap();
    // the buffers (from 0) that are not repeats, as the element's rows
    let fresh = std::sync::Arc::new(std::sync::Mutex::new(Vec::new()));
    if thinning != Thinning::None {
        let bin = p.clone().downcast::<gst::Bin>().unwrap();
        let pad = bin.by_name("thin").unwrap().static_pad("src").unwrap();
        let n = std::sync::atomic::AtomicUsize::new(0);
        let fresh = fresh.clone();
        pad.add_probe(gst::PadProbeType::BUFFER, move |_, info| {
            let i = n.fetch_add(1, std::sync::atomic::Ordering::Relaxed);
            let Some(buf) = info.buffer_mut() else {
                return gst::PadProbeReturn::Ok;
            };
            match thinning {
                Thinning::Videorate | Thinning::Unflagged => {
                    if !buf.flags().contains(gst::BufferFlags::GAP) {
                        fresh.lock().unwrap().push(i);
                    } else if thinning == Thinning::Unflagged {
                        buf.make_mut().unset_flags(gst::BufferFlags::GAP);
                    }
                    gst::PadProbeReturn::Ok
                }
                _ if i.is_multiple_of(3) => gst::PadProbeReturn::Ok,
                Thinning::Drop => gst::PadProbeReturn::Drop,
                _ => {
                    buf.make_mut().set_flags(gst::BufferFlags::CORRUPTED);
                    gst::PadProbeReturn::Ok
                }
            }
        });
    }
    run_pipeline_to_eos(p);
    let fresh = std::mem::take(&mut *fresh.lock().unwrap());
    // a dropped buffer has no row, a skipped one has its row
    let rows = match thinning {
        Thinning::Drop => paths.len().div_ceil(3),
        Thinning::Videorate | Thinning::Unflagged => {
            assert_eq!(fresh.len(), paths.len(), "{fresh:?}");
            fresh.last().unwrap() + 1
        }
        _ => paths.len(),
    };
    let all = if extra.contains("max-targets") {
        mot_track_one(&csv, rows)
    } else {
        read_results_csv(&csv).unwrap()
    };
    assert!(all.len() >= rows, "{} rows, {rows} expected", all.len());
    match thinning {
        Thinning::Corrupt => all.into_iter().step_by(3).collect(),
        Thinning::Videorate | Thinning::Unflagged => {
            // a repeated picture is where the last boxes were found (unless the element was
            // told to track repeats as frames)
            let tracked = extra.contains("skip-repeats=false");
            for (i, b) in all.iter().enumerate().skip(1) {
                if !fresh.contains(&i) && !tracked {
                    assert_eq!(*b, all[i - 1], "row {}", i + 1);
                }
            }
            fresh.iter().map(|&i| all[i]).collect()
        }
        _ => {
            assert_eq!(all.len(), rows);
            all
        }
    }
}

fn pipeline_auc(paths: &[PathBuf], truth: &[Option<BBox>], fps: u32, extra: &str) -> f64 {
    summarize(&pipeline_boxes(paths, truth, fps, extra), truth).auc
}

fn run_pipeline_to_eos(p: gst::Element) {
    let bus = p.bus().unwrap();
    p.set_state(gst::State::Playing).unwrap();
    for m in bus.iter_timed(gst::ClockTime::from_seconds(300)) {
        match m.view() {
            gst::MessageView::Eos(_) => break,
            gst::MessageView::Error(e) => panic!("{}", e.error()),
            _ => (),
        }
    }
    p.set_state(gst::State::Null).unwrap();
}

#[test]
fn the_element_takes_the_frame_interval_from_the_caps() {
    let Some((paths, truth)) = every_third("the_element_takes_the_frame_interval_from_the_caps")
    else {
        return;
    };
    gst::init().unwrap();
    gstsparsetrack::plugin_register_static().unwrap();
    let at_10 = pipeline_auc(&paths, &truth, 10, "");
    // tracker-params wins over the caps
    let forced = pipeline_auc(
        &paths,
        &truth,
        10,
        "tracker-params=\"params, frame-interval=(double)1\"",
    );
    let at_30 = pipeline_auc(&paths, &truth, 30, "");
    println!("boat1 every third frame through the element: 10/1 {at_10:.3}, 10/1 with frame-interval=1 {forced:.3}, 30/1 {at_30:.3}");
    assert!(at_10 >= 0.70, "{at_10}");
    // measured 0.796 against 0.407
    assert!(forced <= at_10 - 0.25, "{forced}");
    // the same frames announced at 30 frames/s are tracked as the tuned rate
    assert!((at_30 - forced).abs() < 1e-9, "{at_30} {forced}");
}

#[test]
fn the_paper_preset_ignores_the_frame_rate() {
    let Some((paths, truth)) = every_third("the_paper_preset_ignores_the_frame_rate") else {
        return;
    };
    gst::init().unwrap();
    gstsparsetrack::plugin_register_static().unwrap();
    // the paper's tracker as printed whatever the rate (fewer particles: CI time)
    let (paths, truth) = (&paths[..20], &truth[..20]);
    let paper = "preset=paper particles=100";
    let at_10 = pipeline_boxes(paths, truth, 10, paper);
    let at_30 = pipeline_boxes(paths, truth, 30, paper);
    assert_eq!(at_10, at_30);
    // and with the field set, the paper preset adapts too
    let set = pipeline_boxes(
        paths,
        truth,
        30,
        &format!("{paper} tracker-params=\"params, frame-interval=(double)3\""),
    );
    assert_ne!(set, at_30);
}

#[test]
fn dropped_frames_widen_the_frame_interval_from_the_timestamps() {
    let Some((kept, truth)) =
        every_third("dropped_frames_widen_the_frame_interval_from_the_timestamps")
    else {
        return;
    };
    gst::init().unwrap();
    gstsparsetrack::plugin_register_static().unwrap();
    // every frame of boat1 at 30 frames/s, two of every three dropped before the element (a
    // live source that loses frames): the caps say 30/1, the timestamps 100 ms apart
    let dir = frames::sequences_dir().unwrap();
    let seq = Sequence::open(&dir.join("boat1")).unwrap();
    let all = &seq.frames[..(3 * kept.len() - 2).min(seq.frames.len())];
    let run = |extra: &str, thinning| thinned_pipeline_boxes(all, &truth, 30, extra, thinning);
    let dropped = run("", Thinning::Drop);
    let ignored = run(
        "tracker-params=\"params, frame-interval=(double)1\"",
        Thinning::Drop,
    );
    let auc = summarize(&dropped, &truth).auc;
    let auc_ignored = summarize(&ignored, &truth).auc;
    println!("boat1 with two of three frames dropped at 30/1: {auc:.3}; with frame-interval=1 {auc_ignored:.3}");
    // as the same frames announced at 10/1 (0.796 in the test above), and lost without
    assert!(auc >= 0.70, "{auc}");
    assert!(auc_ignored <= auc - 0.25, "{auc_ignored}");
    // the timestamps say what the 10/1 caps say: the same boxes
    assert_eq!(dropped, pipeline_boxes(&kept, &truth, 10, ""));
    // and frames the element skips itself (flagged CORRUPTED) count as dropped
    assert_eq!(run("", Thinning::Corrupt), dropped);
    // the multi-target manager's running track takes the gap too
    let multi = summarize(&run("max-targets=2", Thinning::Drop), &truth).auc;
    let multi_ignored = summarize(
        &run(
            "max-targets=2 tracker-params=\"params, frame-interval=(double)1\"",
            Thinning::Drop,
        ),
        &truth,
    )
    .auc;
    println!("the same with max-targets=2, track 1: {multi:.3}; with frame-interval=1 {multi_ignored:.3}");
    assert!(multi >= 0.70, "{multi}");
    assert!(multi_ignored <= multi - 0.25, "{multi_ignored}");
}

#[test]
fn videorate_repeats_carry_the_last_boxes_and_widen_the_frame_interval() {
    let Some((paths, truth)) =
        every_third("videorate_repeats_carry_the_last_boxes_and_widen_the_frame_interval")
    else {
        return;
    };
    gst::init().unwrap();
    gstsparsetrack::plugin_register_static().unwrap();
    // boat1's frames at 10/1 brought to 30/1 by videorate, which repeats each picture two or
    // three times and flags the repeats GAP: the element skips them (so the next picture's
    // gap counts them) and gives them the boxes of the picture they repeat (checked row by
    // row in thinned_pipeline_boxes)
    let repeated = thinned_pipeline_boxes(&paths, &truth, 10, "", Thinning::Videorate);
    let auc = summarize(&repeated, &truth).auc;
    let at_10 = pipeline_auc(&paths, &truth, 10, "");
    println!("boat1 at 10/1 through videorate to 30/1: {auc:.3} ({at_10:.3} without videorate)");
    // videorate shows the second picture a frame early (the first gap is 2 frames, then 3):
    // not bit for bit the 10/1 boxes (measured 0.793 against 0.796), but as good. Tracking
    // the repeats as frames instead gives 0.808 here, but 0.490 against 0.524 over ten
    // sequences (docs/RESULTS.md, update 16): truck2 loses its truck on all three seeds
    assert!(auc >= 0.70 && (auc - at_10).abs() <= 0.03, "{auc} {at_10}");
}

#[test]
fn unflagged_repeats_are_told_by_their_samples() {
    let Some((paths, truth)) = every_third("unflagged_repeats_are_told_by_their_samples") else {
        return;
    };
    gst::init().unwrap();
    gstsparsetrack::plugin_register_static().unwrap();
    // the videorate stream of the test above with the GAP flag taken off its repeats: the
    // element finds them by their samples (skip-repeats), carries the last boxes on them
    // (checked row by row in thinned_pipeline_boxes) and counts them in the next gap, so the
    // boxes are those of the flagged stream, bit for bit
    let flagged = thinned_pipeline_boxes(&paths, &truth, 10, "", Thinning::Videorate);
    let unflagged = thinned_pipeline_boxes(&paths, &truth, 10, "", Thinning::Unflagged);
    assert_eq!(unflagged, flagged);
    // told to track them, the element sees a boat that stops and jumps: other boxes
    let tracked = thinned_pipeline_boxes(
        &paths,
        &truth,
        10,
        "skip-repeats=false",
        Thinning::Unflagged,
    );
    let (auc, auc_tracked) = (
        summarize(&unflagged, &truth).auc,
        summarize(&tracked, &truth).auc,
    );
    println!(
        "boat1 through videorate, repeats unflagged: {auc:.3}; tracked as frames {auc_tracked:.3}"
    );
    assert_ne!(tracked, unflagged);
    // and with max-targets, the running track skips them as well
    let multi =
        |extra: &str| thinned_pipeline_boxes(&paths, &truth, 10, extra, Thinning::Unflagged);
    assert_eq!(
        multi("max-targets=2"),
        thinned_pipeline_boxes(&paths, &truth, 10, "max-targets=2", Thinning::Videorate)
    );
}
