// SPDX-License-Identifier: MIT OR Apache-2.0
//! What application threads ask of `sparsetracker` (targets, a reset, a mouse selection),
//! queued until the streaming thread takes it at the next buffer.

use super::engine::{Request, MAX_REQUESTS};
use super::TargetSource;
use crate::tracking::targets::MAX_TARGETS;
use crate::tracking::BBox;

/// A mouse drag in progress: press point and current point, frame pixels.
#[derive(Debug, Clone, Copy)]
pub(super) struct Drag {
    pub x0: f64,
    pub y0: f64,
    pub x1: f64,
    pub y1: f64,
}

/// Requests from application threads, taken by the streaming thread at the next buffer.
#[derive(Debug, Default)]
pub(super) struct PendingRequests {
    /// New targets, in the order asked; with max-targets=1 the last one wins (the first of
    /// an `init-box` list).
    pub targets: Vec<Request>,
    /// `add-target` boxes from before the element started, added first when it starts (so
    /// they get the ids the signal returned).
    pub early_adds: Vec<BBox>,
    pub reset: bool,
    pub drag: Option<Drag>,
    /// The negotiated frame size, to clamp mouse coordinates to.
    pub frame_size: Option<(u32, u32)>,
}

impl PendingRequests {
    /// Queues new targets; `replace_init_box` drops the boxes an earlier `init-box` value
    /// queued (a new value replaces the old one).
    pub fn push(&mut self, reqs: Vec<Request>, replace_init_box: bool) {
        if replace_init_box {
            self.targets.retain(|q| q.source != TargetSource::InitBox);
        }
        self.targets.extend(reqs);
        // an application asking faster than buffers come keeps the newest ones
        let excess = self.targets.len().saturating_sub(MAX_REQUESTS);
        self.targets.drain(..excess);
    }

    /// The reset signal: every target goes at the next buffer, and what was asked before.
    pub fn reset(&mut self) {
        self.reset = true;
        self.targets.clear();
    }

    /// `add-target` before the element starts: kept, and added first when it starts. Ids
    /// count from 1 in a started element, so the one returned is the one the track gets;
    /// with one target (`max` 1) each replaces the one before and takes the next id.
    pub fn add_early(&mut self, bbox: BBox, max: usize) -> Result<u64, String> {
        if max > 1 && self.early_adds.len() >= max.min(MAX_TARGETS) {
            return Err(format!("max-targets ({max}) boxes are already waiting"));
        }
        if self.early_adds.len() >= MAX_TARGETS {
            return Err(format!("{MAX_TARGETS} boxes are already waiting"));
        }
        self.early_adds.push(bbox);
        Ok(self.early_adds.len() as u64)
    }

    /// Mouse selection: button-1 press starts a drag, moves extend it, the release gives
    /// the box. Coordinates are clamped to the frame; releases that moved less than 2 px are
    /// clicks and are ignored.
    pub fn navigate(&mut self, nav: gst_video::NavigationEvent) -> Option<BBox> {
        use gst_video::NavigationEvent as N;
        let r = self;
        let (fw, fh) = r.frame_size.unwrap_or((u32::MAX, u32::MAX));
        let clamp = |x: f64, y: f64| {
            let c = |v: f64, max: u32| {
                if v.is_nan() {
                    0.0
                } else {
                    v.clamp(0.0, max as f64)
                }
            };
            (c(x, fw), c(y, fh))
        };
        match nav {
            N::MouseButtonPress {
                button: 1, x, y, ..
            } => {
                let (x, y) = clamp(x, y);
                r.drag = Some(Drag {
                    x0: x,
                    y0: y,
                    x1: x,
                    y1: y,
                });
            }
            N::MouseMove { x, y, .. } => {
                let (x, y) = clamp(x, y);
                if let Some(d) = r.drag.as_mut() {
                    (d.x1, d.y1) = (x, y);
                }
            }
            N::MouseButtonRelease {
                button: 1, x, y, ..
            } => {
                let (x, y) = clamp(x, y);
                let d = r.drag.take()?;
                let (w, h) = ((x - d.x0).abs(), (y - d.y0).abs());
                if w >= 2.0 || h >= 2.0 {
                    return Some(BBox::new(
                        d.x0.min(x) as f32,
                        d.y0.min(y) as f32,
                        w as f32,
                        h as f32,
                    ));
                }
            }
            _ => (),
        }
        None
    }
}
