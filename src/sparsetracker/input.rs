// SPDX-License-Identifier: MIT OR Apache-2.0
//! What a buffer gives the engine: whether it is skipped before it is read, its times and
//! flags, and its upstream detections, as an [`engine::FrameInput`](super::engine::FrameInput).

#[cfg(feature = "analytics")]
use super::analytics;
use super::engine::{FrameInput, Picture, Request};
use super::meta::{self, BufferTimes};
use super::settings::Settings;
use super::SkipReason;
use crate::tracking::targets::FrameTimes;

/// Why a buffer is passed on untracked before it is read: a decoder's concealed frame, a
/// repeated one, or one too late on a live source.
pub(super) fn skip_reason(buf: &gst::BufferRef, late: bool) -> Option<SkipReason> {
    if buf.flags().contains(gst::BufferFlags::CORRUPTED) {
        Some(SkipReason::Corrupted)
    } else if buf.flags().contains(gst::BufferFlags::GAP) {
        Some(SkipReason::Gap)
    } else if late {
        Some(SkipReason::Late)
    } else {
        None
    }
}

/// The engine's input for `buf`, its picture not read yet.
pub(super) fn frame_input<'p, 'a>(
    settings: &Settings,
    info: &gst_video::VideoInfo,
    buf: &gst::BufferRef,
    requests: Vec<Request>,
    reset: bool,
    times: &BufferTimes,
) -> FrameInput<'p, 'a> {
    let (adapt_interval, rate_interval) = settings.interval_rule(Some(info));
    FrameInput {
        picture: Picture::Skipped(SkipReason::Corrupted),
        discont: buf.flags().contains(gst::BufferFlags::DISCONT),
        pts: buf.pts().map(|t| t.nseconds()),
        requests,
        reset,
        detections: Vec::new(),
        n_rois: 0,
        times: FrameTimes {
            stream_time: times.stream_time.map(|t| t.nseconds()),
            running_time: times.running_time.map(|t| t.nseconds()),
        },
        rate_interval,
        adapt_interval,
        skip_repeats: settings.skip_repeats,
        mask_cells: settings.draw && settings.draw_mask,
        inject_fault: false,
    }
}

/// The buffer's upstream ROI metas (then, with GstAnalytics, its object-detection Mtds of
/// the classes asked for) as the engine's detections.
/// Returns the object-detection Mtd of each detection (none without GstAnalytics).
pub(super) fn read_detections(
    buf: &gst::BufferRef,
    settings: &Settings,
    #[cfg(feature = "analytics")] ids: &mut analytics::ClassIds,
    input: &mut FrameInput<'_, '_>,
) -> Vec<Option<u32>> {
    let detections = meta::detections(buf, &settings.seed_roi_type);
    input.n_rois = detections.len();
    #[cfg(feature = "analytics")]
    let (detections, od_of) =
        analytics::with_upstream_objects(buf, detections, &settings.analytics_classes, ids);
    #[cfg(not(feature = "analytics"))]
    let od_of = Vec::new();
    input.detections = detections;
    od_of
}
