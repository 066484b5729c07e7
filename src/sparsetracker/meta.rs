// SPDX-License-Identifier: MIT OR Apache-2.0
//! Output plumbing: the ROI meta we attach, the upstream ROI we may seed from, the results CSV.

use std::fs::File;
use std::io::{BufWriter, Write};

use gst_video::VideoRegionOfInterestMeta;

use super::{SparseTrackerState, MESSAGE_NAME};
use crate::tracking::BBox;

/// Rounds a (clamped) box to the integer ROI rectangle, kept inside the frame.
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
    pub track_id: i32,
    pub parent_id: i32,
    pub confidence: f32,
    pub occlusion: f32,
    pub state: SparseTrackerState,
}

pub fn add_roi(buffer: &mut gst::BufferRef, out: &RoiOutput<'_>) {
    let mut meta = VideoRegionOfInterestMeta::add(buffer, out.label, out.rect);
    meta.set_id(out.track_id);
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

/// The first upstream ROI of type `seed_type` (any type when empty) that is not one of ours
/// (ours carry a `sparsetracker` params structure); returns its box and id.
pub fn find_seed_roi(buffer: &gst::BufferRef, seed_type: &str) -> Option<(BBox, i32)> {
    buffer
        .iter_meta::<VideoRegionOfInterestMeta>()
        .find(|m| {
            (seed_type.is_empty() || m.roi_type() == seed_type) && m.param(MESSAGE_NAME).is_none()
        })
        .map(|m| {
            let (x, y, w, h) = m.rect();
            (BBox::new(x as f32, y as f32, w as f32, h as f32), m.id())
        })
}

pub const CSV_HEADER: &str = "frame,pts_ns,x,y,w,h,confidence,occlusion,state";

/// The `results-location` CSV: one row per buffer, NaN box fields while not tracking, `pts_ns`
/// empty when the buffer has no timestamp.
#[derive(Debug)]
pub struct ResultsWriter {
    out: BufWriter<File>,
}

impl ResultsWriter {
    pub fn create(path: &str) -> std::io::Result<Self> {
        let mut out = BufWriter::new(File::create(path)?);
        writeln!(out, "{CSV_HEADER}")?;
        Ok(ResultsWriter { out })
    }

    #[allow(clippy::too_many_arguments)]
    pub fn row(
        &mut self,
        frame: u64,
        pts: Option<gst::ClockTime>,
        bbox: Option<BBox>,
        confidence: f32,
        occlusion: f32,
        state: SparseTrackerState,
    ) -> std::io::Result<()> {
        let pts = pts.map(|t| t.nseconds().to_string()).unwrap_or_default();
        match bbox {
            Some(b) => writeln!(
                self.out,
                "{frame},{pts},{:.2},{:.2},{:.2},{:.2},{confidence:.4},{occlusion:.4},{}",
                b.x,
                b.y,
                b.w,
                b.h,
                state.nick()
            ),
            None => writeln!(
                self.out,
                "{frame},{pts},NaN,NaN,NaN,NaN,{confidence:.4},{occlusion:.4},{}",
                state.nick()
            ),
        }
    }

    pub fn flush(&mut self) -> std::io::Result<()> {
        self.out.flush()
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
