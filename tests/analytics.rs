// SPDX-License-Identifier: MIT OR Apache-2.0
//! GstAnalytics output and input (feature `analytics`, GStreamer >= 1.24; run in the Debian 13
//! chroot by scripts/analytics-chroot.sh): tracking Mtds related to the right object-detection
//! Mtds, read back from the buffer; upstream detections read with a class filter and fed to the
//! manager; and a buffer with our Mtds drawn by `objectdetectionoverlay`: first through the
//! library's helpers (`gstsparsetrack::sparsetracker::analytics`), then through the element
//! (single target and max-targets > 1, seeded and corrected by upstream object detections,
//! with `analytics-classes`), then the element followed by `objectdetectionoverlay`.

mod element_support;

use element_support::{buffer, drain, rig, scene, target_at, Collected, TS};
use gst::glib;
use gst::prelude::*;
use gst_analytics::{
    AnalyticsMetaRefExt, AnalyticsODMtd, AnalyticsRelationMeta, AnalyticsRelationMetaODExt,
    RelTypes,
};
use gst_video::VideoFormat;
use gstsparsetrack::sparsetracker::analytics::{
    attach_tracks, read_detections, read_tracks, AnalyticsTrack, ClassIds,
};
use gstsparsetrack::sparsetracker::{TargetSource, TrackerEventKind};
use gstsparsetrack::tracking::targets::{FrameTimes, TargetState, Targets, TargetsConfig};
use gstsparsetrack::tracking::{BBox, LumaView, TrackerParams};

fn init() {
    static INIT: std::sync::Once = std::sync::Once::new();
    INIT.call_once(|| gst::init().unwrap());
}

fn q(s: &str) -> glib::Quark {
    glib::Quark::from_str(s)
}

fn track(id: u64, bbox: BBox, upstream_od: Option<u32>, lost: bool) -> AnalyticsTrack {
    AnalyticsTrack {
        id,
        bbox,
        confidence: 0.75,
        class: q("object"),
        first_seen: gst::ClockTime::from_mseconds(100 * id),
        last_seen: gst::ClockTime::from_mseconds(1000),
        lost,
        upstream_od,
    }
}

/// A buffer with two upstream detections (a car and a person), as a detector would leave it.
fn buffer_with_detections() -> (gst::Buffer, u32, u32) {
    let mut buf = gst::Buffer::with_size(160 * 120 * 4).unwrap();
    let (car, person) = {
        let mut meta = AnalyticsRelationMeta::add(buf.get_mut().unwrap());
        let car = meta.add_od_mtd(q("car"), 10, 20, 30, 40, 0.9).unwrap().id();
        let person = meta
            .add_od_mtd(q("person"), 100, 50, 20, 40, 0.6)
            .unwrap()
            .id();
        (car, person)
    };
    (buf, car, person)
}

#[test]
fn tracks_are_related_to_the_matched_detection_or_to_an_own_one() {
    init();
    let (mut buf, car, _) = buffer_with_detections();
    let tracks = [
        track(1, BBox::new(11.0, 21.0, 30.0, 40.0), Some(car), false),
        // no upstream match, partly outside the frame: our own ODMtd, clamped
        track(2, BBox::new(150.4, 60.6, 20.0, 10.2), None, false),
        // lost: a tracking Mtd with the lost flag and no ODMtd
        track(3, BBox::new(60.0, 60.0, 20.0, 20.0), None, true),
        // an upstream id that is no ODMtd of this meta: treated as unmatched
        track(4, BBox::new(40.0, 80.0, 10.0, 10.0), Some(999), false),
    ];
    let attached = attach_tracks(buf.get_mut().unwrap(), &tracks, 160, 120).unwrap();
    assert_eq!(attached.len(), 4);
    assert_eq!(attached[0].od_mtd, Some(car));
    assert!(!attached[0].own_od && attached[1].own_od && attached[3].own_od);
    assert_eq!(attached[2].od_mtd, None);

    // the relation is RELATE_TO from the ODMtd to the tracking Mtd, as ioutracker sets it
    let meta = buf.meta::<AnalyticsRelationMeta>().unwrap();
    for a in &attached {
        if let Some(od) = a.od_mtd {
            assert_eq!(meta.relation(od, a.tracking_mtd), RelTypes::RELATE_TO);
            assert!(meta.exist(od, a.tracking_mtd, 1, RelTypes::RELATE_TO));
        }
    }

    let read = read_tracks(&buf);
    assert_eq!(read.len(), 4);
    let by_id = |id: u64| read.iter().find(|t| t.id == id).unwrap();
    let t1 = by_id(1);
    assert_eq!(t1.first_seen, gst::ClockTime::from_mseconds(100));
    assert_eq!(t1.last_seen, gst::ClockTime::from_mseconds(1000));
    assert!(!t1.lost);
    let (od, class, bbox, conf) = t1.od.unwrap();
    assert_eq!((od, class, bbox), (car, Some(q("car")), [10, 20, 30, 40]));
    assert!((conf - 0.9).abs() < 1e-6);
    let (_, class, bbox, conf) = by_id(2).od.unwrap();
    assert_eq!((class, bbox), (Some(q("object")), [150, 61, 10, 10]));
    assert_eq!(conf, 0.75);
    let t3 = by_id(3);
    assert!(t3.lost && t3.od.is_none());
    assert_eq!(by_id(4).od.unwrap().2, [40, 80, 10, 10]);
}

#[test]
fn a_buffer_without_relation_meta_gets_one() {
    init();
    let mut buf = gst::Buffer::new();
    let attached = attach_tracks(
        buf.get_mut().unwrap(),
        &[track(7, BBox::new(1.0, 1.0, 5.0, 5.0), None, false)],
        16,
        16,
    )
    .unwrap();
    assert!(attached[0].own_od);
    assert_eq!(read_tracks(&buf)[0].id, 7);
    assert!(attach_tracks(buf.get_mut().unwrap(), &[], 16, 16)
        .unwrap()
        .is_empty());
}

#[test]
fn upstream_detections_are_read_with_a_class_filter() {
    init();
    let (buf, car, person) = buffer_with_detections();
    let mut ids = ClassIds::default();
    let all = read_detections(&buf, &[], &mut ids);
    assert_eq!(all.od_ids, [car, person]);
    assert_eq!(all.detections[0].bbox, BBox::new(10.0, 20.0, 30.0, 40.0));
    assert!((all.detections[0].confidence - 0.9).abs() < 1e-6);
    let car_class = all.detections[0].class.unwrap();
    assert_eq!(ids.class(car_class), Some(q("car")));
    assert_ne!(all.detections[1].class, Some(car_class));
    let people = read_detections(&buf, &[q("person")], &mut ids);
    assert_eq!(people.detections[0].class, all.detections[1].class);
    assert_eq!(people.od_ids, [person]);
    assert_eq!(people.od_id(0), Some(person));
    assert_eq!(people.od_id(1), None);
    assert!(read_detections(&buf, &[q("bicycle")], &mut ids)
        .detections
        .is_empty());
    assert!(read_detections(&gst::Buffer::new(), &[], &mut ids)
        .detections
        .is_empty());
}

/// A textured square on a textured grey frame, as GRAY8.
fn frame(x0: usize, y0: usize) -> Vec<u8> {
    let (w, h) = (160, 120);
    (0..w * h)
        .map(|i| {
            let (x, y) = (i % w, i / w);
            if (x0..x0 + 24).contains(&x) && (y0..y0 + 24).contains(&y) {
                if ((x - x0) / 4 + (y - y0) / 4).is_multiple_of(2) {
                    240
                } else {
                    120
                }
            } else {
                (70 + (x * 7 + y * 13) % 11) as u8
            }
        })
        .collect()
}

#[test]
fn detections_from_upstream_mtds_drive_the_manager_and_come_back_related() {
    init();
    let params = TrackerParams {
        particles: 100,
        template_size: 16,
        seed: 1,
        ..TrackerParams::default()
    };
    let config = TargetsConfig {
        max_targets: 4,
        probation_frames: 0,
        ..TargetsConfig::default()
    };
    let mut targets = Targets::new(params, config).unwrap();
    let label = q("object");
    let mut ids = ClassIds::default();
    for k in 0..12u64 {
        let x0 = 20 + 2 * k as usize;
        let pixels = frame(x0, 40);
        let mut buf = gst::Buffer::new();
        // a detector on frames 0 and 10 only, plus a "tree" the class filter drops
        let od = if k.is_multiple_of(10) {
            let mut meta = AnalyticsRelationMeta::add(buf.get_mut().unwrap());
            meta.add_od_mtd(q("tree"), 100, 10, 30, 30, 0.99).unwrap();
            Some(
                meta.add_od_mtd(q("car"), x0 as i32, 40, 24, 24, 0.8)
                    .unwrap()
                    .id(),
            )
        } else {
            None
        };
        let upstream = read_detections(&buf, &[q("car")], &mut ids);
        let view = LumaView::from_u8(&pixels, 160, 120, 160).unwrap();
        let t = k * 33_333_333;
        let report = targets.update(
            &view,
            &upstream.detections,
            FrameTimes {
                stream_time: Some(t),
                running_time: Some(t),
            },
        );
        let tracks: Vec<AnalyticsTrack> = report
            .tracks
            .iter()
            .filter_map(|r| {
                let od = r.matched.and_then(|i| upstream.od_id(i));
                AnalyticsTrack::from_report(r, od, label, &ids)
            })
            .collect();
        assert_eq!(tracks.len(), 1, "frame {k}: one car, no tree");
        assert_eq!(report.tracks[0].state, TargetState::Tracking);
        let attached = attach_tracks(buf.get_mut().unwrap(), &tracks, 160, 120).unwrap();
        let read = read_tracks(&buf);
        assert_eq!(read.len(), 1);
        assert_eq!(read[0].id, 1, "frame {k}: the id stays");
        assert_eq!(read[0].first_seen, gst::ClockTime::ZERO);
        assert_eq!(read[0].last_seen.nseconds(), t);
        let (od_read, class, _, _) = read[0].od.unwrap();
        match od {
            // on detector frames the track is related to the detector's own ODMtd
            Some(od) => {
                assert_eq!(od_read, od);
                assert_eq!(class, Some(q("car")));
                assert!(!attached[0].own_od);
            }
            // in between, to ours, with the class the detection gave the track
            None => {
                assert!(attached[0].own_od);
                assert_eq!(class, Some(q("car")));
            }
        }
    }
}

#[test]
fn objectdetectionoverlay_draws_our_tracks() {
    init();
    let (w, h) = (160u32, 120u32);
    let mut h_ = gst_check::Harness::new("objectdetectionoverlay");
    h_.set_src_caps_str(&format!(
        "video/x-raw,format=BGRA,width={w},height={h},framerate=30/1"
    ));
    let mut buf = gst::Buffer::from_mut_slice(vec![0u8; (w * h * 4) as usize]);
    {
        let b = buf.get_mut().unwrap();
        b.set_pts(gst::ClockTime::ZERO);
        let tracks = [
            track(1, BBox::new(20.0, 30.0, 40.0, 30.0), None, false),
            // lost: nothing to draw
            track(2, BBox::new(100.0, 30.0, 40.0, 30.0), None, true),
        ];
        attach_tracks(b, &tracks, w, h).unwrap();
    }
    let out = h_.push_and_pull(buf).unwrap();
    assert_eq!(read_tracks(&out).len(), 2, "the meta passes through");
    let map = out.map_readable().unwrap();
    let px = |x: u32, y: u32| {
        let i = ((y * w + x) * 4) as usize;
        map[i..i + 3].iter().any(|&c| c != 0)
    };
    let column_drawn = |x0: u32, x1: u32, y: u32| (x0..x1).filter(|&x| px(x, y)).count();
    // the top edge of track 1's box is drawn, the lost track's is not, the centre stays black
    assert!(column_drawn(20, 60, 30) > 30, "top edge of the tracked box");
    assert_eq!(column_drawn(100, 140, 30), 0, "lost track drawn");
    assert!(!px(40, 45), "inside the box");
}

// ---- through the element ----

const EW: u32 = 128;
const EH: u32 = 96;

/// The scene of frame `i` with upstream ODMtds on it when `detect`: the car where it is and
/// a "tree" in a corner (which `analytics-classes=car` must leave alone). Returns the
/// buffer and the car's ODMtd id.
fn scene_buffer(info: &gst_video::VideoInfo, i: u32, detect: bool) -> (gst::Buffer, Option<u32>) {
    let (tx, ty) = target_at(i);
    let mut buf = buffer(info, &scene(EW, EH, tx, ty, TS), i as u64);
    let car = detect.then(|| {
        let mut meta = AnalyticsRelationMeta::add(buf.get_mut().unwrap());
        meta.add_od_mtd(q("tree"), 100, 70, 20, 20, 0.99).unwrap();
        meta.add_od_mtd(q("car"), tx as i32, ty as i32, TS as i32, TS as i32, 0.8)
            .unwrap()
            .id()
    });
    (buf, car)
}

fn running_time(i: u32) -> gst::ClockTime {
    gst::ClockTime::from_mseconds(i as u64 * 33)
}

fn centre_err(b: [i32; 4], i: u32) -> f32 {
    let (tx, ty) = target_at(i);
    let (cx, cy) = (
        b[0] as f32 + b[2] as f32 / 2.0,
        b[1] as f32 + b[3] as f32 / 2.0,
    );
    let (ex, ey) = (tx as f32 + TS as f32 / 2.0, ty as f32 + TS as f32 / 2.0);
    ((cx - ex).powi(2) + (cy - ey).powi(2)).sqrt()
}

#[test]
fn the_element_with_an_init_box_writes_one_tracking_mtd_per_buffer() {
    let (tx, ty) = target_at(0);
    let mut r = rig(
        VideoFormat::Gray8,
        EW,
        EH,
        &[
            ("init-box", format!("{tx},{ty},{TS},{TS}").to_value()),
            ("label", "boat".to_value()),
        ],
    );
    for i in 0..20 {
        let (buf, _) = scene_buffer(&r.info, i, false);
        r.h.push(buf).unwrap();
        let out = r.h.pull().unwrap();
        let tracks = read_tracks(&out);
        assert_eq!(tracks.len(), 1, "frame {i}");
        let t = tracks[0];
        assert_eq!(t.id, 1);
        assert!(!t.lost);
        assert_eq!(t.first_seen, gst::ClockTime::ZERO);
        assert_eq!(t.last_seen, running_time(i), "frame {i}");
        // our own ODMtd, with the label as class, where the ROI meta is
        let (_, class, b, conf) = t.od.expect("an ODMtd related to the track");
        assert_eq!(class, Some(q("boat")));
        assert!((0.0..=1.0).contains(&conf));
        assert!(centre_err(b, i) < 3.0, "frame {i}: {b:?}");
        let rois = element_support::rois(&out, EW, EH);
        assert_eq!(rois.len(), 1);
        let (x, y, w, h, ..) = rois[0];
        assert_eq!(b, [x as i32, y as i32, w as i32, h as i32], "frame {i}");
    }
    let c = drain(&r.bus);
    assert!(c.errors.is_empty() && c.warnings.is_empty(), "{c:?}");
}

#[test]
fn a_gap_buffer_repeats_the_last_tracking_mtd() {
    let (tx, ty) = target_at(0);
    let mut r = rig(
        VideoFormat::Gray8,
        EW,
        EH,
        &[("init-box", format!("{tx},{ty},{TS},{TS}").to_value())],
    );
    let mut last = Vec::new();
    for i in 0..4 {
        let (buf, _) = scene_buffer(&r.info, i, false);
        r.h.push(buf).unwrap();
        last = read_tracks(&r.h.pull().unwrap());
    }
    // frame 3's picture again, flagged GAP as videorate does, at frame 4's time: the same
    // track, seen last on frame 3, with an ODMtd of its own where frame 3's was
    let (mut buf, _) = scene_buffer(&r.info, 3, false);
    {
        let b = buf.get_mut().unwrap();
        b.set_flags(gst::BufferFlags::GAP);
        b.set_pts(gst::ClockTime::from_mseconds(4 * 33));
    }
    r.h.push(buf).unwrap();
    let repeated = read_tracks(&r.h.pull().unwrap());
    assert_eq!(repeated.len(), 1);
    let (t, before) = (&repeated[0], &last[0]);
    assert_eq!(
        (t.id, t.lost, t.first_seen, t.last_seen),
        (before.id, before.lost, before.first_seen, running_time(3))
    );
    let (od, before_od) = (t.od.unwrap(), before.od.unwrap());
    assert_eq!((od.1, od.2, od.3), (before_od.1, before_od.2, before_od.3));
    let c = drain(&r.bus);
    assert!(c.errors.is_empty() && c.warnings.is_empty(), "{c:?}");
}

#[test]
fn an_idle_element_is_seeded_by_the_most_confident_object_of_the_classes() {
    let mut r = rig(
        VideoFormat::Gray8,
        EW,
        EH,
        &[("analytics-classes", "bicycle, car".to_value())],
    );
    let mut c = Collected::default();
    for i in 0..12 {
        let (buf, car) = scene_buffer(&r.info, i, i == 2);
        r.h.push(buf).unwrap();
        let out = r.h.pull().unwrap();
        let tracks = read_tracks(&out);
        c.extend(drain(&r.bus));
        if i < 2 {
            assert!(tracks.is_empty(), "frame {i}: nothing to track yet");
            continue;
        }
        assert_eq!(tracks.len(), 1, "frame {i}");
        let (od, class, b, _) = tracks[0].od.unwrap();
        assert!(centre_err(b, i) < 3.0, "frame {i}: {b:?}");
        if let Some(car) = car {
            // the seed frame's track is related to the detector's ODMtd itself
            assert_eq!(od, car);
        }
        // later frames: our own ODMtd, of the class of the detection that started the track
        assert_eq!(class, Some(q("car")), "frame {i}");
        assert_eq!(tracks[0].first_seen, running_time(2));
    }
    let acquired = c.events_of(TrackerEventKind::Acquired);
    assert_eq!(acquired.len(), 1, "{:?}", c.events);
    assert_eq!(acquired[0].source, Some(TargetSource::ObjectDetection));
    assert_eq!(acquired[0].frame, 3);
    assert_eq!(
        r.elem.property::<String>("analytics-classes"),
        "bicycle,car"
    );
}

#[test]
fn many_targets_are_started_and_corrected_by_objects_and_related_to_them() {
    let mut r = rig(
        VideoFormat::Gray8,
        EW,
        EH,
        &[
            ("max-targets", 4u32.to_value()),
            ("probation-frames", 0u32.to_value()),
            ("analytics-classes", "car".to_value()),
        ],
    );
    let mut c = Collected::default();
    for i in 0..31 {
        let detect = i % 10 == 0;
        let (buf, car) = scene_buffer(&r.info, i, detect);
        r.h.push(buf).unwrap();
        let out = r.h.pull().unwrap();
        c.extend(drain(&r.bus));
        let tracks = read_tracks(&out);
        assert_eq!(tracks.len(), 1, "frame {i}: one car, the tree filtered out");
        let t = tracks[0];
        assert_eq!(t.id, 1, "frame {i}: the id stays");
        assert!(!t.lost, "frame {i}");
        assert_eq!(t.first_seen, gst::ClockTime::ZERO);
        assert_eq!(t.last_seen, running_time(i));
        let (od, class, b, _) = t.od.unwrap();
        // the class comes from the detection that started the track
        assert_eq!(class, Some(q("car")));
        match car {
            Some(car) => assert_eq!(od, car, "frame {i}: related to the detector's ODMtd"),
            None => assert!(centre_err(b, i) < 3.0, "frame {i}: {b:?}"),
        }
        // the tree is related to nothing
        let meta = out.meta::<AnalyticsRelationMeta>().unwrap();
        let n_od = meta
            .iter::<AnalyticsODMtd>()
            .filter(|m| m.obj_type() == Some(q("tree")))
            .count();
        assert_eq!(n_od, usize::from(detect));
    }
    assert!(c.errors.is_empty() && c.warnings.is_empty(), "{c:?}");
    let acquired = c.events_of(TrackerEventKind::Acquired);
    assert_eq!(acquired.len(), 1, "{:?}", c.events);
    assert_eq!(acquired[0].source, Some(TargetSource::ObjectDetection));
}

#[test]
fn objectdetectionoverlay_draws_the_elements_tracks() {
    element_support::init();
    let (w, h) = (EW, EH);
    let (tx, ty) = target_at(0);
    let mut hr = gst_check::Harness::new_parse(&format!(
        "sparsetracker init-box={tx},{ty},{TS},{TS} particles=120 seed=7 ! objectdetectionoverlay"
    ));
    let info = element_support::info(VideoFormat::Bgra, w, h);
    hr.set_src_caps(info.to_caps().unwrap());
    hr.play();
    for i in 0..6 {
        let input = buffer(
            &info,
            &scene(w, h, target_at(i).0, target_at(i).1, TS),
            i as u64,
        );
        let before = input.map_readable().unwrap().to_vec();
        let out = hr.push_and_pull(input).unwrap();
        let tracks = read_tracks(&out);
        assert_eq!(tracks.len(), 1, "frame {i}: the meta passes the overlay");
        let [bx, by, bw, _] = tracks[0].od.unwrap().2;
        let map = out.map_readable().unwrap();
        let changed = |x: i32, y: i32| {
            let k = ((y as u32 * w + x as u32) * 4) as usize;
            map[k..k + 3] != before[k..k + 3]
        };
        // the overlay drew the top edge of our box; a far corner is untouched
        let drawn = (bx..bx + bw).filter(|&x| changed(x, by)).count();
        assert!(
            drawn as i32 > bw / 2,
            "frame {i}: {drawn} of {bw} top-edge pixels drawn"
        );
        assert!(!changed(w as i32 - 2, h as i32 - 2));
    }
}
