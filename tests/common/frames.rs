// SPDX-License-Identifier: MIT OR Apache-2.0
//! Shared by the core's integration tests, bench and examples: JPEG frames decoded to grey, the
//! shared-sequence location, and `name=value` parameter overrides.
#![allow(dead_code)]

use std::path::{Path, PathBuf};

use gstsparsetrack::tracking::{Preset, TrackerParams};
use rayon::prelude::*;

/// An owned 8-bit grey frame, rows packed (stride = width).
pub struct GreyFrame {
    pub data: Vec<u8>,
    pub width: usize,
    pub height: usize,
}

/// Decodes frames in parallel; BT.601 luma like a decoder's Y plane.
pub fn load_grey(paths: &[PathBuf]) -> Vec<GreyFrame> {
    paths
        .par_iter()
        .map(|p| {
            let img = image::open(p)
                .unwrap_or_else(|e| panic!("{}: {e}", p.display()))
                .to_rgb8();
            let (w, h) = img.dimensions();
            let data = img
                .pixels()
                .map(|px| {
                    let [r, g, b] = px.0;
                    ((66 * r as u32 + 129 * g as u32 + 25 * b as u32 + 128) / 256 + 16).min(255)
                        as u8
                })
                .collect();
            GreyFrame {
                data,
                width: w as usize,
                height: h as usize,
            }
        })
        .collect()
}

/// `../shared/data/sequences` next to the repository, or `$SPARSETRACK_SEQUENCES`.
pub fn sequences_dir() -> Option<PathBuf> {
    let dir = std::env::var_os("SPARSETRACK_SEQUENCES")
        .map(PathBuf::from)
        .unwrap_or_else(|| Path::new(env!("CARGO_MANIFEST_DIR")).join("../shared/data/sequences"));
    dir.is_dir().then_some(dir)
}

pub fn parse_preset(s: &str) -> Preset {
    Preset::from_name(s).unwrap_or_else(|| panic!("unknown preset {s}"))
}

/// Sets one parameter by its element property name; panics with the error (tools and tests).
pub fn set_param(p: &mut TrackerParams, name: &str, value: &str) {
    p.set(name, value).unwrap_or_else(|e| panic!("{e}"));
}
