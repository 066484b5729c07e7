// SPDX-License-Identifier: MIT OR Apache-2.0
//! The tracker core: the sparse-representation tracker of Wan et al., "Unmanned aerial vehicle
//! video-based target tracking algorithm using sparse representation", IEEE Internet of Things
//! Journal, with no GStreamer types. It takes a borrowed grey plane ([`LumaView`]) and returns
//! an estimate ([`TrackOutput`]) per frame.
//!
//! Where each part of the paper lives:
//!
//! | paper | module |
//! |---|---|
//! | eq. 2-6, joint dictionary, positive/negative sampling | [`dictionary`] |
//! | eq. 17-21, Algorithm 1 (APG) | [`apg`]; solved exactly (extension, `uav`) in [`active_set`] |
//! | eq. 12-15, 23, occlusion MRF and η | [`occlusion`], min-cut in [`graphcut`] |
//! | Algorithm 3 lines 8-12 (α/S alternation), ε_p, ε_n | [`coding`] |
//! | eq. 24-27, particle filter | [`particles`] |
//! | eq. 28, Algorithm 2 (template update) | [`update`] |
//! | Algorithm 3 (the whole loop), temporal-term switching | [`tracker`] |
//! | Table III and the ablation models | [`params`] |

mod active_set;
mod apg;
pub mod camera_motion;
mod coast;
mod coding;
pub mod correlation;
mod dictionary;
mod error;
pub mod features;
mod fft;
mod follow;
pub mod geometry;
mod graphcut;
pub mod image;
mod occlusion;
pub mod params;
mod particles;
mod per_thread;
mod redetect;
pub mod rng;
mod scale;
pub mod targets;
mod tracker;
mod update;

pub use error::TrackerError;
pub use geometry::{BBox, Pose};
pub use image::{ChromaView, LumaData, LumaView};
pub use params::{Extensions, Model, MotionParams, PerFrame, Preset, TrackerParams};
pub use tracker::{build_pool, StepProfile, TrackOutput, TrackState, Tracker, MIN_FRAME_SIDE};
