// SPDX-License-Identifier: MIT OR Apache-2.0

use std::fmt;

/// Everything that can go wrong when building or running a [`Tracker`](super::Tracker).
/// Each variant's doc says what its fields hold.
#[derive(Debug, Clone, PartialEq)]
#[allow(missing_docs)] // fields named after what they hold (the box, the frame size, the limit)
pub enum TrackerError {
    /// Parameter `name` has `value`, which breaks the rule `reason`.
    InvalidParameter {
        name: &'static str,
        value: f64,
        reason: &'static str,
    },
    /// No parameter has this name.
    UnknownParameter(String),
    /// `value` is not a valid text for parameter `name`.
    BadValue { name: String, value: String },
    /// The pixel buffer does not hold `height` rows of `stride` elements, or stride < width.
    InvalidView {
        width: usize,
        height: usize,
        stride: usize,
        len: usize,
    },
    /// The box `x, y, w, h` does not overlap the `frame_w x frame_h` frame, or is not finite.
    BoxOutsideFrame {
        x: f32,
        y: f32,
        w: f32,
        h: f32,
        frame_w: usize,
        frame_h: usize,
    },
    /// The box is `w x h`, smaller than `min` pixels on a side.
    BoxTooSmall { w: f32, h: f32, min: f32 },
    /// The frame is `width x height`, smaller than `min` pixels on a side.
    FrameTooSmall {
        width: usize,
        height: usize,
        min: usize,
    },
}

impl fmt::Display for TrackerError {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        match self {
            TrackerError::InvalidParameter {
                name,
                value,
                reason,
            } => {
                write!(f, "invalid parameter {name} = {value}: {reason}")
            }
            TrackerError::UnknownParameter(name) => write!(f, "unknown parameter {name}"),
            TrackerError::BadValue { name, value } => {
                write!(f, "bad value {value:?} for parameter {name}")
            }
            TrackerError::InvalidView {
                width,
                height,
                stride,
                len,
            } => write!(
                f,
                "invalid image view {width}x{height} with stride {stride} over {len} elements"
            ),
            TrackerError::BoxOutsideFrame {
                x,
                y,
                w,
                h,
                frame_w,
                frame_h,
            } => write!(
                f,
                "box {x},{y},{w},{h} lies outside the {frame_w}x{frame_h} frame"
            ),
            TrackerError::BoxTooSmall { w, h, min } => {
                write!(f, "box {w}x{h} is smaller than the minimum size {min} px")
            }
            TrackerError::FrameTooSmall { width, height, min } => {
                write!(f, "frame {width}x{height} is smaller than {min}x{min}")
            }
        }
    }
}

impl std::error::Error for TrackerError {}
