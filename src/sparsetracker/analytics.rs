// SPDX-License-Identifier: MIT OR Apache-2.0
//! GstAnalytics (GStreamer ≥ 1.24, cargo feature `analytics`): our tracks out as
//! `GstAnalyticsRelationMeta` tracking Mtds, and upstream object-detection Mtds in as
//! detections for the [`Targets`](crate::tracking::targets::Targets) manager.
//!
//! Per track and buffer, [`attach_tracks`] adds to the buffer's relation meta (the upstream
//! one when there is one, since Mtd ids only mean something inside one meta):
//!
//! - a TrackingMtd (track id, first seen and last seen in running time, lost flag);
//! - unless the track is lost, the relation `RELATE_TO` from an ODMtd to it (the direction
//!   `ioutracker` uses and `objectdetectionoverlay` and other consumers look up): the upstream
//!   ODMtd the track was matched to on this buffer, or else an ODMtd of our own with the
//!   track's box (rounded, clamped to the frame), confidence and class.
//!
//! A lost track gets no ODMtd: its box is where the tracker searches, not an object.
//!
//! Unlike the ROI meta's params, an ODMtd is rescaled by videoscale/videoconvertscale.

#![cfg(feature = "analytics")]

use gst::glib;
use gst_analytics::{
    AnalyticsMetaRefExt, AnalyticsMetaRefMutExt, AnalyticsODMtd, AnalyticsRelationMeta,
    AnalyticsRelationMetaODExt, AnalyticsRelationMetaTrackingExt, AnalyticsTrackingMtd, RelTypes,
};

use crate::tracking::targets::{Detection, TargetState, TrackReport};
use crate::tracking::BBox;

/// One track of a frame, as written into the relation meta.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct AnalyticsTrack {
    /// The track id (the TrackingMtd's tracking id).
    pub id: u64,
    /// Frame pixels; rounded and clamped to the frame for our own ODMtd.
    pub bbox: BBox,
    /// In [0, 1].
    pub confidence: f32,
    /// Class of our own ODMtd (e.g. the element's `label`, or the detection's class).
    pub class: glib::Quark,
    /// Running time of the track's first frame.
    pub first_seen: gst::ClockTime,
    /// Running time of the last frame it was tracked.
    pub last_seen: gst::ClockTime,
    /// The tracker searches for it (the TrackingMtd's lost flag; no ODMtd).
    pub lost: bool,
    /// The upstream ODMtd (id in this buffer's relation meta) the track was matched to.
    pub upstream_od: Option<u32>,
}

impl AnalyticsTrack {
    /// From the manager's report of a confirmed track (`None` for a tentative one). `od_id`
    /// is the id of the upstream ODMtd behind the matched detection, if any; `label` is the
    /// class when the track has none.
    pub fn from_report(
        t: &TrackReport,
        od_id: Option<u32>,
        label: glib::Quark,
        ids: &ClassIds,
    ) -> Option<Self> {
        if t.state == TargetState::Tentative {
            return None;
        }
        let first_seen = gst::ClockTime::from_nseconds(t.first_seen.unwrap_or(0));
        Some(AnalyticsTrack {
            id: t.id,
            bbox: t.bbox,
            confidence: if t.confidence.is_finite() {
                t.confidence.clamp(0.0, 1.0)
            } else {
                0.0
            },
            class: t.class.and_then(|c| ids.class(c)).unwrap_or(label),
            first_seen,
            last_seen: t
                .last_seen
                .map(gst::ClockTime::from_nseconds)
                .unwrap_or(first_seen),
            lost: t.state == TargetState::Lost,
            upstream_od: od_id,
        })
    }
}

/// The engine's targets of a buffer as tracking Mtds: each tracked one related to the
/// upstream object-detection Mtd matched to it on this buffer (`od_of`, by detection index),
/// or to an object-detection Mtd of our own, of its detection's class (`class_of`, by
/// target) or the `label` (`object` when empty); a lost one where it was last tracked.
pub(crate) fn tracks_of(
    targets: &[super::engine::TargetResult],
    od_of: &[Option<u32>],
    class_of: &[Option<glib::Quark>],
    label: &str,
) -> Vec<AnalyticsTrack> {
    let label = glib::Quark::from_str(if label.is_empty() { "object" } else { label });
    targets
        .iter()
        .enumerate()
        .map(|(i, t)| {
            let first_seen = gst::ClockTime::from_nseconds(t.first_seen.unwrap_or(0));
            let tracked = t.tracking();
            AnalyticsTrack {
                id: t.id,
                bbox: t.bbox,
                confidence: t.confidence.clamp(0.0, 1.0),
                class: class_of.get(i).copied().flatten().unwrap_or(label),
                first_seen,
                last_seen: t
                    .last_seen
                    .map(gst::ClockTime::from_nseconds)
                    .unwrap_or(first_seen),
                lost: !tracked,
                upstream_od: t
                    .matched
                    .and_then(|i| od_of.get(i).copied().flatten())
                    .filter(|_| tracked),
            }
        })
        .collect()
}

/// Most classes an element keeps ids for; later new classes are carried without one (their
/// tracks take the `label`).
pub const MAX_CLASSES: usize = 4096;

/// The classes seen upstream, by the opaque id the core's [`Detection::class`] carries (the
/// index here plus one). A table rather than the quark's own number: turning a number back
/// into a quark needs unsafe FFI, and a number taken from here is always one we handed out.
#[derive(Debug, Clone, Default)]
pub struct ClassIds(Vec<glib::Quark>);

impl ClassIds {
    /// The id of `class`, given on first sight (`None` once [`MAX_CLASSES`] are known).
    pub fn id(&mut self, class: glib::Quark) -> Option<u32> {
        let index = match self.0.iter().position(|&q| q == class) {
            Some(i) => i,
            None if self.0.len() < MAX_CLASSES => {
                self.0.push(class);
                self.0.len() - 1
            }
            None => return None,
        };
        u32::try_from(index + 1).ok()
    }

    /// The class of each target (by its detection's class id).
    pub(crate) fn of(&self, targets: &[super::engine::TargetResult]) -> Vec<Option<glib::Quark>> {
        targets
            .iter()
            .map(|t| t.class.and_then(|c| self.class(c)))
            .collect()
    }

    /// The class of an id handed out by [`ClassIds::id`]; `None` for any other value.
    pub fn class(&self, id: u32) -> Option<glib::Quark> {
        let index = usize::try_from(id.checked_sub(1)?).ok()?;
        self.0.get(index).copied()
    }
}

/// What [`attach_tracks`] added for one track: the TrackingMtd and the ODMtd it is related
/// to (upstream or ours; `None` when lost).
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct AttachedTrack {
    /// The track id.
    pub id: u64,
    /// Id of its TrackingMtd in the buffer's relation meta.
    pub tracking_mtd: u32,
    /// Id of the ODMtd related to it.
    pub od_mtd: Option<u32>,
    /// The ODMtd is ours (no upstream one matched).
    pub own_od: bool,
}

/// Adds `tracks` to the buffer's relation meta (adding one if the buffer has none). A track
/// whose `upstream_od` is not an ODMtd of that meta gets an ODMtd of its own. Fails only when
/// the meta refuses more data; what was added before stays.
pub fn attach_tracks(
    buffer: &mut gst::BufferRef,
    tracks: &[AnalyticsTrack],
    frame_width: u32,
    frame_height: u32,
) -> Result<Vec<AttachedTrack>, glib::BoolError> {
    if buffer.meta::<AnalyticsRelationMeta>().is_none() {
        AnalyticsRelationMeta::add(buffer);
    }
    let mut attached = Vec::with_capacity(tracks.len());
    for t in tracks {
        let (tracking_mtd, od_mtd, own_od) = {
            let mut meta = buffer
                .meta_mut::<AnalyticsRelationMeta>()
                .ok_or_else(|| glib::bool_error!("no relation meta"))?;
            let tracking_mtd = meta.add_tracking_mtd(t.id, t.first_seen)?.id();
            let upstream = t
                .upstream_od
                .filter(|&id| meta.as_ref().mtd::<AnalyticsODMtd>(id).is_some());
            let (od, own) = match (t.lost, upstream) {
                (true, _) => (None, false),
                (false, Some(id)) => (Some(id), false),
                (false, None) => {
                    let [x, y, w, h] = pixel_box(&t.bbox, frame_width, frame_height);
                    let od = meta.add_od_mtd(t.class, x, y, w, h, t.confidence)?.id();
                    (Some(od), true)
                }
            };
            if let Some(od) = od {
                meta.set_relation(RelTypes::RELATE_TO, od, tracking_mtd)?;
            }
            (tracking_mtd, od, own)
        };
        // mtd_mut borrows the meta for as long as the meta itself lives: take it anew
        let mut meta = buffer
            .meta_mut::<AnalyticsRelationMeta>()
            .ok_or_else(|| glib::bool_error!("no relation meta"))?;
        if let Some(mut trk) = meta.mtd_mut::<AnalyticsTrackingMtd>(tracking_mtd) {
            // both only fail for an Mtd that is not in the meta, and this one was just added
            trk.update_last_seen(t.last_seen.max(t.first_seen))?;
            if t.lost {
                trk.set_lost()?;
            }
        }
        attached.push(AttachedTrack {
            id: t.id,
            tracking_mtd,
            od_mtd,
            own_od,
        });
    }
    Ok(attached)
}

/// The box in whole pixels inside a `w x h` frame (GstAnalytics boxes are integers).
fn pixel_box(b: &BBox, w: u32, h: u32) -> [i32; 4] {
    let c = b.clamp_to(w as f32, h as f32);
    let x0 = c.x.round();
    let y0 = c.y.round();
    let x1 = (c.x + c.w).round();
    let y1 = (c.y + c.h).round();
    // finite and within 0..=65535 x 65535 frames after the clamp, so the casts are exact
    let fin = |v: f32| if v.is_finite() { v as i32 } else { 0 };
    [fin(x0), fin(y0), fin(x1 - x0), fin(y1 - y0)]
}

/// The upstream object detections of a buffer, as detections for the manager, with the ODMtd
/// behind each (same order).
#[derive(Debug, Clone, Default, PartialEq)]
pub struct UpstreamObjects {
    /// The objects as detections for the manager.
    pub detections: Vec<Detection>,
    /// The ODMtd id behind each detection.
    pub od_ids: Vec<u32>,
}

impl UpstreamObjects {
    /// The ODMtd behind detection `index` (a [`TrackReport::matched`] when these detections
    /// were the ones given to the manager, in this order).
    pub fn od_id(&self, index: usize) -> Option<u32> {
        self.od_ids.get(index).copied()
    }
}

/// Reads the buffer's ODMtds: box, confidence and class (its id in `ids`). Only classes in
/// `classes` are kept (all when empty). ODMtds that are ours (related to a TrackingMtd, e.g.
/// from a tracker earlier in the pipeline) are read like any other. Bad boxes are left to the
/// manager's rules (ignored or clamped there).
pub fn read_detections(
    buffer: &gst::BufferRef,
    classes: &[glib::Quark],
    ids: &mut ClassIds,
) -> UpstreamObjects {
    let mut out = UpstreamObjects::default();
    let Some(meta) = buffer.meta::<AnalyticsRelationMeta>() else {
        return out;
    };
    for od in meta.iter::<AnalyticsODMtd>().take(MAX_OBJECTS_READ) {
        let class = od.obj_type();
        if !classes.is_empty() && !class.is_some_and(|c| classes.contains(&c)) {
            continue;
        }
        let Ok(loc) = od.location() else {
            continue;
        };
        let bbox = BBox::new(loc.x as f32, loc.y as f32, loc.w as f32, loc.h as f32);
        out.detections.push(Detection {
            bbox,
            confidence: loc.loc_conf_lvl,
            class: class.and_then(|c| ids.id(c)),
            upstream_id: None,
        });
        out.od_ids.push(od.id());
    }
    out
}

/// At most this many upstream ODMtds are read per buffer (as for ROI metas, see
/// [`MAX_ROIS_READ`](super::meta::MAX_ROIS_READ)): a buffer with huge metas costs a bounded time.
pub const MAX_OBJECTS_READ: usize = 16_384;

/// Two boxes this close are one object given twice (an ROI meta and an ODMtd from the same
/// detector): the ODMtd is then kept as the ROI detection's, not read a second time.
const SAME_OBJECT_IOU: f32 = 0.9;

/// The frame's detections for the manager: the ROI detections `rois` first, then the
/// buffer's ODMtds of `classes` (all when empty) that are not an ROI given again, with the
/// ODMtd behind each detection (same order; `None` for an ROI without one).
pub fn with_upstream_objects(
    buffer: &gst::BufferRef,
    mut rois: Vec<Detection>,
    classes: &[glib::Quark],
    ids: &mut ClassIds,
) -> (Vec<Detection>, Vec<Option<u32>>) {
    let n_rois = rois.len();
    let mut od_of = vec![None; n_rois];
    let objects = read_detections(buffer, classes, ids);
    for (d, od) in objects.detections.into_iter().zip(objects.od_ids) {
        let twin = (0..n_rois)
            .find(|&i| od_of[i].is_none() && rois[i].bbox.iou(&d.bbox) >= SAME_OBJECT_IOU);
        match twin {
            Some(i) => od_of[i] = Some(od),
            None => {
                rois.push(d);
                od_of.push(Some(od));
            }
        }
    }
    (rois, od_of)
}

/// One TrackingMtd read back from a buffer, with the ODMtd related to it.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct ReadTrack {
    /// The tracking id.
    pub id: u64,
    /// Running time of the track's first frame.
    pub first_seen: gst::ClockTime,
    /// Running time of the last frame it was seen.
    pub last_seen: gst::ClockTime,
    /// The lost flag.
    pub lost: bool,
    /// The ODMtd with a `RELATE_TO` relation to the tracking Mtd: id, class, box, confidence.
    pub od: Option<(u32, Option<glib::Quark>, [i32; 4], f32)>,
}

/// Every TrackingMtd of the buffer with its related ODMtd (looked up with ANY relation type,
/// as robust consumers do). For tests and applications.
pub fn read_tracks(buffer: &gst::BufferRef) -> Vec<ReadTrack> {
    let Some(meta) = buffer.meta::<AnalyticsRelationMeta>() else {
        return Vec::new();
    };
    let ods: Vec<_> = meta
        .iter::<AnalyticsODMtd>()
        .filter_map(|od| {
            let loc = od.location().ok()?;
            Some((
                od.id(),
                od.obj_type(),
                [loc.x, loc.y, loc.w, loc.h],
                loc.loc_conf_lvl,
            ))
        })
        .collect();
    meta.iter::<AnalyticsTrackingMtd>()
        .map(|trk| {
            let (id, first_seen, last_seen, lost) = trk.info();
            let od = ods.iter().copied().find(|(od, ..)| {
                meta.relation(*od, trk.id()) != RelTypes::NONE
                    || meta.relation(trk.id(), *od) != RelTypes::NONE
            });
            ReadTrack {
                id,
                first_seen,
                last_seen,
                lost,
                od,
            }
        })
        .collect()
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn pixel_boxes_are_rounded_and_clamped() {
        // the edges are rounded (1.4..11.6 -> 1..12), not the size
        assert_eq!(
            pixel_box(&BBox::new(1.4, 2.6, 10.2, 9.9), 100, 100),
            [1, 3, 11, 10]
        );
        assert_eq!(
            pixel_box(&BBox::new(-5.0, 95.0, 20.0, 20.0), 100, 100),
            [0, 95, 15, 5]
        );
        assert_eq!(
            pixel_box(&BBox::new(f32::NAN, 0.0, 1.0, 1.0), 100, 100)[2],
            0
        );
    }

    #[test]
    fn class_ids_round_trip_and_unknown_ids_are_refused() {
        gst::init().unwrap();
        let (car, person) = (
            glib::Quark::from_str("car"),
            glib::Quark::from_str("person"),
        );
        let mut ids = ClassIds::default();
        let c = ids.id(car).unwrap();
        let p = ids.id(person).unwrap();
        assert_ne!(c, p);
        assert_eq!(ids.id(car), Some(c), "a class keeps its id");
        assert_eq!((ids.class(c), ids.class(p)), (Some(car), Some(person)));
        assert_eq!(ids.class(0), None);
        assert_eq!(ids.class(3), None);
        assert_eq!(ids.class(u32::MAX), None);
        let mut full = ClassIds::default();
        for i in 0..MAX_CLASSES {
            assert!(full
                .id(glib::Quark::from_str(format!("class-{i}")))
                .is_some());
        }
        assert_eq!(full.id(glib::Quark::from_str("one-too-many")), None);
        assert_eq!(full.id(glib::Quark::from_str("class-7")), Some(8));
    }
}
