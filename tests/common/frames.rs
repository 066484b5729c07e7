// SPDX-License-Identifier: MIT OR Apache-2.0
//! Shared by the core's integration tests, bench and examples: JPEG frames decoded to grey, the
//! shared-sequence location, and `name=value` parameter overrides.
#![allow(dead_code)]

use std::path::{Path, PathBuf};

use gstsparsetrack::tracking::{Model, Preset, TrackerParams};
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

/// Sets one parameter by its element property name.
pub fn set_param(p: &mut TrackerParams, name: &str, value: &str) {
    let f = || {
        value
            .parse::<f32>()
            .unwrap_or_else(|_| panic!("{name}={value}"))
    };
    let u = || {
        value
            .parse::<usize>()
            .unwrap_or_else(|_| panic!("{name}={value}"))
    };
    let b = || matches!(value, "true" | "1" | "yes");
    match name {
        "model" => {
            p.model = match value {
                "full" => Model::Full,
                "l1" => Model::L1,
                "temporal" => Model::Temporal,
                "occlusion" => Model::Occlusion,
                _ => panic!("model {value}"),
            }
        }
        "particles" => p.particles = u(),
        "lambda" => p.lambda = f(),
        "gamma" => p.gamma = f(),
        "tau" => p.tau_deg = f(),
        "xi" => p.xi = f(),
        "omega" => p.omega = f(),
        "r1" => p.r1 = f(),
        "r2" => p.r2 = f(),
        "r3" => p.r3 = f(),
        "positive-templates" => p.positive_templates = u(),
        "negative-templates" => p.negative_templates = u(),
        "beta" => p.beta = f(),
        "kappa" => p.kappa = f(),
        "template-size" => p.template_size = u(),
        "motion-translation" => p.motion.translation = f(),
        "motion-translation-rel" => p.motion.translation_rel = f(),
        "motion-scale" => p.motion.scale = f(),
        "motion-aspect" => p.motion.aspect = f(),
        "motion-rotation" => p.motion.rotation = f(),
        "motion-skew" => p.motion.skew = f(),
        "apg-max-iters" => p.apg_max_iters = u(),
        "apg-tol" => p.apg_tol = f(),
        "occlusion-rounds" => p.occlusion_rounds = u(),
        "occlusion-smoothness" => p.occlusion_smoothness = f(),
        "occlusion-candidates" => p.occlusion_candidates = u(),
        "antialias" => p.antialias = b(),
        "lost-confidence" => p.lost_confidence = f(),
        "lost-frames" => p.lost_frames = u() as u32,
        "reacquire-confidence" => p.reacquire_confidence = f(),
        "lost-relative" => p.lost_relative = f(),
        "velocity-gain" => p.extensions.velocity_gain = f(),
        "wide-fraction" => p.extensions.wide_fraction = f(),
        "wide-factor" => p.extensions.wide_factor = f(),
        "wide-after" => p.extensions.wide_after = u() as u32,
        "lost-widen" => p.extensions.lost_widen = f(),
        "freeze-when-lost" => p.extensions.freeze_when_lost = b(),
        "relative-radii" => p.extensions.relative_radii = b(),
        "estimate-top" => p.extensions.estimate_top = u(),
        "scale-prior" => p.extensions.scale_prior = f(),
        "refine-particles" => p.extensions.refine_particles = u(),
        "position-prior" => p.extensions.position_prior = f(),
        "structure-weight" => p.extensions.structure_weight = f(),
        _ => panic!("unknown parameter {name}"),
    }
}
