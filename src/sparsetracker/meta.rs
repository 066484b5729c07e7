// SPDX-License-Identifier: MIT OR Apache-2.0
//! Output plumbing: the ROI meta we attach, the upstream ROI we may seed from, the results CSV.

use std::fs::File;
use std::io::{BufWriter, Write};

use gst_video::VideoRegionOfInterestMeta;

use super::engine::{FrameReport, TargetResult};
use super::{EnumNick, SkipReason, SparseTrackerState, TargetEntry, TrackerMessage, MESSAGE_NAME};
use gst::glib::translate::IntoGlib;

use crate::tracking::targets::Detection;
use crate::tracking::BBox;

/// Rounds a (clamped) box to the integer ROI rectangle, kept inside the frame (also for
/// non-finite or huge values: float-to-int casts saturate).
pub fn roi_rect(b: &BBox, width: u32, height: u32) -> (u32, u32, u32, u32) {
    let x0 = b.x.round().clamp(0.0, width as f32) as u32;
    let y0 = b.y.round().clamp(0.0, height as f32) as u32;
    let x1 = (b.x + b.w).round().clamp(0.0, width as f32) as u32;
    let y1 = (b.y + b.h).round().clamp(0.0, height as f32) as u32;
    (x0, y0, x1.saturating_sub(x0), y1.saturating_sub(y0))
}

/// What goes into the ROI meta of a tracked buffer.
#[derive(Debug, Clone, Copy)]
pub struct RoiOutput<'a> {
    pub label: &'a str,
    pub rect: (u32, u32, u32, u32),
    pub track_id: u64,
    pub parent_id: i32,
    pub confidence: f32,
    pub occlusion: f32,
    pub state: SparseTrackerState,
}

/// One ROI meta per tracked target (id = track id, parent id = the id of the upstream ROI
/// that last matched it).
pub fn add_rois(
    buffer: &mut gst::BufferRef,
    targets: &[TargetResult],
    label: &str,
    fw: u32,
    fh: u32,
) {
    for t in targets.iter().filter(|t| t.tracking()) {
        add_roi(
            buffer,
            &RoiOutput {
                label,
                rect: roi_rect(&t.bbox, fw, fh),
                track_id: t.id,
                parent_id: t.parent_id,
                confidence: t.confidence,
                occlusion: t.occlusion,
                state: t.state,
            },
        );
    }
}

/// Attaches one `VideoRegionOfInterestMeta` for a target.
pub fn add_roi(buffer: &mut gst::BufferRef, out: &RoiOutput<'_>) {
    let mut meta = VideoRegionOfInterestMeta::add(buffer, out.label, out.rect);
    // the meta's id is a gint: ids past i32::MAX saturate there (the params carry the id)
    meta.set_id(i32::try_from(out.track_id).unwrap_or(i32::MAX));
    meta.set_parent_id(out.parent_id);
    meta.add_param(
        gst::Structure::builder(MESSAGE_NAME)
            .field("confidence", out.confidence as f64)
            .field("occlusion", out.occlusion as f64)
            .field("state", out.state.nick())
            .field("track-id", out.track_id)
            .build(),
    );
}

/// At most this many upstream ROIs are read per buffer as detections (the manager keeps the
/// most confident 256 of them): a buffer with millions of metas costs a bounded time.
pub const MAX_ROIS_READ: usize = 16_384;

/// The upstream ROIs of type `roi_type` (any when empty) that are not ours, as detections:
/// the box as given (the manager ignores or clamps bad ones), the confidence from the first
/// params structure that has a numeric `confidence` field (1 when none has; NaN stays NaN, and
/// the manager ignores it), the class from the ROI type, the ROI id as the upstream id.
pub fn detections(buffer: &gst::BufferRef, roi_type: &str) -> Vec<Detection> {
    buffer
        .iter_meta::<VideoRegionOfInterestMeta>()
        .filter(|m| {
            (roi_type.is_empty() || m.roi_type() == roi_type) && m.param(MESSAGE_NAME).is_none()
        })
        .take(MAX_ROIS_READ)
        .map(|m| {
            let (x, y, w, h) = m.rect();
            let confidence = m
                .params()
                .find_map(|p| {
                    p.get::<f64>("confidence")
                        .ok()
                        .or_else(|| p.get::<f32>("confidence").ok().map(f64::from))
                })
                .unwrap_or(1.0);
            let class = gst::glib::Quark::from_str(m.roi_type()).into_glib();
            let mut d = Detection::new(
                BBox::new(x as f32, y as f32, w as f32, h as f32),
                confidence as f32,
            )
            .with_class(class);
            // ids are i32 in the meta; the parent id we report back is that same i32
            if let Ok(id) = u64::try_from(m.id()) {
                d = d.with_upstream_id(id);
            }
            d
        })
        .collect()
}

pub const CSV_HEADER: &str =
    "frame,pts_ns,x,y,w,h,confidence,occlusion,state,skipped,track_id,loss_threshold";

/// One CSV row: what the element reported for a buffer.
#[derive(Debug, Clone, Copy)]
pub struct ResultsRow {
    pub frame: u64,
    pub pts: Option<gst::ClockTime>,
    pub bbox: Option<BBox>,
    pub confidence: f32,
    pub occlusion: f32,
    /// A tracking row whose confidence is under this counts towards loss (NaN: no tracker).
    pub loss_threshold: f32,
    pub state: SparseTrackerState,
    pub skipped: Option<SkipReason>,
    /// 0 while idle.
    pub track_id: u64,
}

/// One MOT Challenge row (`max-targets` > 1): a tracked target on a frame.
#[derive(Debug, Clone, Copy)]
pub struct MotRow {
    pub frame: u64,
    pub id: u64,
    pub bbox: BBox,
    pub confidence: f32,
}

/// The results file of `results-location`, switched when the property changes.
#[derive(Default)]
pub struct Results {
    writer: Option<ResultsWriter>,
    /// The location the file was opened for; another value switches files.
    location: Option<String>,
}

impl Results {
    /// Opens the file for `location` (MOT layout when `mot`) when it differs from the open
    /// one; the error text when it cannot be created.
    pub fn switch(&mut self, location: &Option<String>, mot: bool) -> Option<String> {
        if self.location == *location {
            return None;
        }
        self.location = location.clone();
        self.writer = None;
        match ResultsWriter::create(location.as_ref()?, mot) {
            Ok(w) => {
                self.writer = Some(w);
                None
            }
            Err(e) => Some(format!("{e}; no results are written")),
        }
    }

    /// Writes a frame's rows ([`ResultsWriter::write`]); after the first error, the text
    /// of it, no more rows go to that file.
    pub fn write(
        &mut self,
        r: &FrameReport,
        pts: Option<gst::ClockTime>,
        single: bool,
    ) -> Result<(), String> {
        let Some(w) = self.writer.as_mut() else {
            return Ok(());
        };
        w.write(r, pts, single).map_err(|e| {
            self.writer = None;
            format!("{e}; no more rows are written")
        })
    }
}

/// The `results-location` CSV: a header, then one row per buffer, flushed as it is written
/// (so `tail -f` follows it and a killed process loses nothing). NaN box fields while not
/// tracking, `pts_ns` empty when the buffer has no timestamp, `skipped` empty for a tracked
/// buffer.
#[derive(Debug)]
pub struct ResultsWriter {
    path: String,
    out: BufWriter<File>,
}

impl ResultsWriter {
    /// Creates (truncates) `path` and writes the header (none in the MOT layout, whose
    /// readers expect numbers from the first line); the error says what failed.
    pub fn create(path: &str, mot: bool) -> Result<Self, String> {
        let file = File::create(path)
            .map_err(|e| format!("results-location {path}: cannot create the file: {e}"))?;
        let mut w = ResultsWriter {
            path: path.to_string(),
            out: BufWriter::new(file),
        };
        if !mot {
            w.line(format_args!("{CSV_HEADER}"))?;
        }
        Ok(w)
    }

    /// `frame,id,x,y,w,h,conf,-1,-1,-1`: MOT Challenge 2D ground-truth/result layout (the last
    /// three are the unused 3-D world coordinates).
    pub fn mot_row(&mut self, r: &MotRow) -> Result<(), String> {
        let b = r.bbox;
        self.line(format_args!(
            "{},{},{:.2},{:.2},{:.2},{:.2},{:.4},-1,-1,-1",
            r.frame, r.id, b.x, b.y, b.w, b.h, r.confidence
        ))
    }

    fn line(&mut self, args: std::fmt::Arguments<'_>) -> Result<(), String> {
        self.out
            .write_fmt(args)
            .and_then(|()| self.out.write_all(b"\n"))
            .and_then(|()| self.out.flush())
            .map_err(|e| format!("results-location {}: cannot write: {e}", self.path))
    }

    /// The rows of a frame's report: with one target (`single`), one row a buffer, idle and
    /// skipped ones included; otherwise the MOT layout, a row per tracked target (none for a
    /// frame skipped with nothing to repeat; a repeated picture has the rows of the last
    /// one), after the rows of the probation of a track confirmed on this frame.
    pub fn write(
        &mut self,
        r: &FrameReport,
        pts: Option<gst::ClockTime>,
        single: bool,
    ) -> Result<(), String> {
        if single {
            let first = r.first();
            // nothing to be confident about while idle
            let or_nan = |v: Option<f32>| v.unwrap_or(f32::NAN);
            return self.row(&ResultsRow {
                frame: r.frame,
                pts,
                bbox: r.bbox(),
                confidence: or_nan(first.map(|t| t.confidence)),
                occlusion: or_nan(first.map(|t| t.occlusion)),
                loss_threshold: or_nan(first.map(|t| t.loss_threshold)),
                state: r.state(),
                skipped: r.skipped,
                track_id: r.track_id(),
            });
        }
        if !r.carries_boxes() {
            return Ok(());
        }
        r.backfill.iter().try_for_each(|row| self.mot_row(row))?;
        r.targets.iter().filter(|t| t.tracking()).try_for_each(|t| {
            self.mot_row(&MotRow {
                frame: r.frame,
                id: t.id,
                bbox: t.bbox,
                confidence: t.confidence,
            })
        })
    }

    pub fn row(&mut self, r: &ResultsRow) -> Result<(), String> {
        let pts = r.pts.map(|t| t.nseconds().to_string()).unwrap_or_default();
        let (frame, conf, occ) = (r.frame, r.confidence, r.occlusion);
        let state = r.state.nick();
        let skipped = r.skipped.map(|s| s.nick()).unwrap_or_default();
        let (id, lt) = (r.track_id, r.loss_threshold);
        match r.bbox {
            Some(b) => self.line(format_args!(
                "{frame},{pts},{:.2},{:.2},{:.2},{:.2},{conf:.4},{occ:.4},{state},{skipped},{id},{lt:.4}",
                b.x, b.y, b.w, b.h
            )),
            None => self.line(format_args!(
                "{frame},{pts},NaN,NaN,NaN,NaN,{conf:.4},{occ:.4},{state},{skipped},{id},{lt:.4}"
            )),
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn roi_rect_stays_inside() {
        assert_eq!(
            roi_rect(&BBox::new(-3.0, 2.4, 20.0, 10.0), 16, 8),
            (0, 2, 16, 6)
        );
        assert_eq!(
            roi_rect(&BBox::new(1.6, 1.4, 3.0, 3.0), 100, 100),
            (2, 1, 3, 3)
        );
    }
}

/// Timestamps of a buffer, carried by every message posted for it.
#[derive(Debug, Clone, Copy, Default)]
pub struct BufferTimes {
    pub pts: Option<gst::ClockTime>,
    pub running_time: Option<gst::ClockTime>,
    pub stream_time: Option<gst::ClockTime>,
    pub duration: Option<gst::ClockTime>,
}

/// The `sparsetracker` frame message of a report (`post-messages=true`): the single-target
/// fields describe the first target ([`FrameReport::first`]), `targets` every one.
pub fn frame_message(r: &FrameReport, times: &BufferTimes, w: u32, h: u32) -> TrackerMessage {
    let first = r.first();
    TrackerMessage {
        timestamp: times.pts,
        stream_time: times.stream_time,
        running_time: times.running_time,
        duration: times.duration,
        frame: r.frame,
        frame_width: w,
        frame_height: h,
        track_id: r.track_id(),
        bbox: r.bbox(),
        confidence: first.map_or(0.0, |t| t.confidence as f64),
        occlusion: first.map_or(0.0, |t| t.occlusion as f64),
        loss_threshold: first.map_or(f64::NAN, |t| t.loss_threshold as f64),
        state: r.state(),
        skipped: r.skipped,
        targets: r
            .targets
            .iter()
            .map(|t| TargetEntry {
                id: t.id,
                state: t.state,
                bbox: t.tracking().then_some(t.bbox),
                confidence: t.confidence as f64,
                occlusion: t.occlusion as f64,
                parent_id: t.parent_id,
            })
            .collect(),
    }
}
