// SPDX-License-Identifier: MIT OR Apache-2.0
//! Shared by the core's integration tests: the library's frame decoding and core runs
//! ([`gstsparsetrack::eval::frames`], [`gstsparsetrack::core_run`]) under the names the tests
//! use, and `name=value` parameter overrides.
#![allow(dead_code, unused_imports)]

pub use gstsparsetrack::core_run::{
    roi_rect, rounded_init, track_like_element, track_views_like_element, CoreRun, Pacing,
};
pub use gstsparsetrack::eval::frames::{
    choose_decoder, jpeg_layout, load_grey, try_load_grey, GreyFrame,
};
pub use gstsparsetrack::eval::sequences_dir;
use gstsparsetrack::tracking::TrackerParams;

/// Sets one parameter by its element property name; panics with the error (tools and tests).
pub fn set_param(p: &mut TrackerParams, name: &str, value: &str) {
    p.set(name, value).unwrap_or_else(|e| panic!("{e}"));
}
