// SPDX-License-Identifier: MIT OR Apache-2.0
//! The tracker core run over decoded frames and reported as the element reports it (rounded,
//! clamped boxes; none while lost; repeated pictures skipped; the frame interval paced), so a
//! core run's scores equal the pipeline's. Used by `track_core`, the core tests and benches.

use crate::eval::frames::GreyFrame;
use crate::sparsetracker::LastPicture;
use crate::tracking::params::frame_interval_for_gap;
use crate::tracking::{BBox, LumaView, Preset, TrackOutput, TrackState, Tracker, TrackerParams};

/// The initial box as the evaluate tool gives it to the element: rounded to whole pixels.
pub fn rounded_init(r: &BBox) -> BBox {
    BBox::new(
        r.x.round().max(0.0),
        r.y.round().max(0.0),
        r.w.round().max(1.0),
        r.h.round().max(1.0),
    )
}

/// The element's ROI rectangle for a box: rounded edges, clamped to the frame.
pub fn roi_rect(b: &BBox, width: usize, height: usize) -> BBox {
    let (w, h) = (width as f32, height as f32);
    let x0 = b.x.round().clamp(0.0, w);
    let y0 = b.y.round().clamp(0.0, h);
    let x1 = (b.x + b.w).round().clamp(0.0, w);
    let y1 = (b.y + b.h).round().clamp(0.0, h);
    BBox::new(x0, y0, (x1 - x0).max(0.0), (y1 - y0).max(0.0))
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
    /// and the next one's frame interval counts it ([`frame_interval_for_gap`]).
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

/// Runs the core from the rounded first box over `frames`, reporting boxes as the element
/// does (rounded, clamped, none while lost or below the minimum size, the previous box kept
/// by the evaluate tool), so its scores equal the pipeline's. A frame that repeats the last
/// tracked picture is skipped as the element skips it (its box the last one), and the next
/// frame's interval counts it as `pacing` says.
pub fn track_like_element(
    params: &TrackerParams,
    frames: &[GreyFrame],
    init: &BBox,
    pacing: Pacing,
) -> CoreRun {
    track_views_like_element(params, frames.len(), |i| frames[i].view(), init, pacing)
}

/// [`track_like_element`] over `count` frames given as views (16-bit ones, say).
pub fn track_views_like_element<'a>(
    params: &TrackerParams,
    count: usize,
    view: impl Fn(usize) -> LumaView<'a>,
    init: &BBox,
    pacing: Pacing,
) -> CoreRun {
    let init = rounded_init(init);
    let first = view(0);
    let (w, h) = (first.width(), first.height());
    let mut t = Tracker::new(params.clone(), &first, init).expect("init");
    let min = params.min_box_size;
    let mut last = roi_rect(&t.initial_output().bbox.clamp_to(w as f32, h as f32), w, h);
    let mut boxes = vec![Some(last)];
    let mut failures = 0;
    let mut outputs = Vec::with_capacity(count);
    outputs.push(t.initial_output());
    // the last tracked frame, its picture (the element's `skip-repeats` test), and whether it
    // gave a box
    let (mut tracked, mut last_sane) = (0, true);
    let mut picture = LastPicture::default();
    picture.keep(&first);
    let t0 = std::time::Instant::now();
    for i in 1..count {
        let f = view(i);
        if picture.repeats(&f) {
            // the element carries the last boxes on a repeat (none while lost)
            failures += usize::from(!last_sane);
            boxes.push(Some(last));
            outputs.push(outputs[outputs.len() - 1]);
            continue;
        }
        if pacing == Pacing::Rate {
            let gap = (i - tracked) as f64 * params.frame_interval as f64 / 30.0;
            let k = frame_interval_for_gap(gap).unwrap_or(params.frame_interval);
            t.set_frame_interval(k);
        }
        tracked = i;
        picture.keep(&f);
        let out = t.step(&f);
        let b = out.bbox.clamp_to(f.width() as f32, f.height() as f32);
        let sane = out.track_state == TrackState::Tracking
            && b.is_finite()
            && b.w >= min
            && b.h >= min
            && out.confidence.is_finite();
        last_sane = sane;
        if sane {
            last = roi_rect(&b, f.width(), f.height());
        } else {
            failures += 1;
        }
        boxes.push(Some(last));
        outputs.push(out);
    }
    CoreRun {
        boxes,
        failures,
        outputs,
        seconds: t0.elapsed().as_secs_f64(),
    }
}
