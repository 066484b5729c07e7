// SPDX-License-Identifier: MIT OR Apache-2.0
//! The tracker core run over decoded frames through the element's own engine
//! ([`Engine`](crate::sparsetracker::engine::Engine), one target), reported as the element
//! reports it (rounded, clamped boxes; none while lost; repeated pictures skipped; the frame
//! interval paced by the buffers' timestamps), so a core run's scores equal the pipeline's.
//! Used by `track_core`, the core tests and benches.

use crate::eval::frames::GreyFrame;
use crate::sparsetracker::engine::{Engine, FrameInput, Picture, Request};
use crate::sparsetracker::{SparseTrackerState, TargetSource};
use crate::tracking::targets::FrameTimes;
use crate::tracking::{BBox, LumaView, Preset, TrackOutput, TrackerParams};

/// The initial box as the evaluate tool gives it to the element: rounded to whole pixels.
pub fn rounded_init(r: &BBox) -> BBox {
    BBox::new(
        r.x.round().max(0.0),
        r.y.round().max(0.0),
        r.w.round().max(1.0),
        r.h.round().max(1.0),
    )
}

/// The element's ROI rectangle for a box (its own rule, `meta::roi_rect`: rounded edges,
/// clamped to the frame), as a box.
pub fn roi_rect(b: &BBox, width: usize, height: usize) -> BBox {
    let side = |n: usize| u32::try_from(n).unwrap_or(u32::MAX);
    let (x, y, w, h) = crate::sparsetracker::roi_rect(b, side(width), side(height));
    BBox::new(x as f32, y as f32, w as f32, h as f32)
}

/// What one core run gives, reported as the element and the evaluate tool report it.
pub struct CoreRun {
    /// One box per frame: the ROI rectangle while tracking, the previous box otherwise.
    pub boxes: Vec<Option<BBox>>,
    /// Frames (after the first) without a reported box (state lost).
    pub failures: usize,
    /// The core's output on every frame (a skipped frame repeats the last one).
    pub outputs: Vec<TrackOutput>,
    /// Wall time of the run after the first frame, seconds.
    pub seconds: f64,
}

/// How the element paces a stream of frames 1/30 s apart, for [`track_like_element`].
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum Pacing {
    /// The default: a frame that repeats the last tracked picture is skipped (`skip-repeats`)
    /// and the next one's frame interval counts the time since the last tracked one.
    Rate,
    /// As [`Pacing::Rate`], but the interval stays the parameter's: the `paper` preset, or
    /// `frame-interval` set in `tracker-params`.
    Fixed,
}

impl Pacing {
    /// The element's pacing for these parameters: fixed for the paper's tracker (its
    /// extensions off), or when `frame_interval_set` says `frame-interval` was given.
    pub fn of(preset: Preset, frame_interval_set: bool) -> Self {
        if preset == Preset::Paper || frame_interval_set {
            Pacing::Fixed
        } else {
            Pacing::Rate
        }
    }
}

/// Runs the element's engine from the rounded first box over `frames`, reporting boxes as
/// the element does (rounded, clamped, none while lost, the previous box kept by the
/// evaluate tool), so its scores equal the pipeline's.
pub fn track_like_element(
    params: &TrackerParams,
    frames: &[GreyFrame],
    init: &BBox,
    pacing: Pacing,
) -> CoreRun {
    track_views_like_element(params, frames.len(), |i| frames[i].view(), init, pacing)
}

/// [`track_like_element`] over `count` frames given as views (16-bit ones, say). The frames
/// are timed as a stream of `params.frame_interval` tuned frames each (1/30 s for 1), so that
/// with [`Pacing::Rate`] the engine derives the parameter's interval from the timestamps.
pub fn track_views_like_element<'a>(
    params: &TrackerParams,
    count: usize,
    view: impl Fn(usize) -> LumaView<'a>,
    init: &BBox,
    pacing: Pacing,
) -> CoreRun {
    let mut engine = Engine::one_target(params.clone()).expect("valid tracker parameters");
    let frame_ns = f64::from(params.frame_interval) / 30.0 * 1e9;
    let mut run = CoreRun {
        boxes: Vec::with_capacity(count),
        failures: 0,
        outputs: Vec::with_capacity(count),
        seconds: 0.0,
    };
    let mut last = None;
    let mut t0 = std::time::Instant::now();
    for i in 0..count {
        let f = view(i);
        // as caps: a new size restarts the track at its box scaled
        let _ = engine.resize(f.width() as u32, f.height() as u32);
        let pts = (i as f64 * frame_ns).round() as u64;
        let requests = if i == 0 {
            vec![Request::new(rounded_init(init), TargetSource::InitBox)]
        } else {
            Vec::new()
        };
        let report = engine.on_frame(FrameInput {
            picture: Picture::Frame(&f),
            discont: false,
            pts: Some(pts),
            requests,
            reset: false,
            detections: Vec::new(),
            n_rois: 0,
            times: FrameTimes {
                stream_time: Some(pts),
                running_time: Some(pts),
            },
            rate_interval: Some(params.frame_interval),
            adapt_interval: pacing == Pacing::Rate,
            skip_repeats: true,
            mask_cells: false,
            inject_fault: false,
        });
        let target = report.first();
        if let Some(t) = target.filter(|t| t.state == SparseTrackerState::Tracking) {
            last = Some(roi_rect(&t.bbox, f.width(), f.height()));
        } else if i > 0 {
            run.failures += 1;
        }
        run.boxes.push(last);
        let output = target.and_then(|t| t.output);
        if let Some(o) = output.or_else(|| run.outputs.last().copied()) {
            run.outputs.push(o);
        }
        if i == 0 {
            t0 = std::time::Instant::now();
        }
    }
    run.seconds = t0.elapsed().as_secs_f64();
    run
}
