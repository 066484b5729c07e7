// SPDX-License-Identifier: MIT OR Apache-2.0
//! Tracker parameters: Table III of the paper plus the choices the paper leaves open.
//!
//! | Name | Default | Purpose | Range |
//! |---|---|---|---|
//! | `lambda` λ | 1e-4 | L1 weight of eq. 17 | ≥ 0 |
//! | `gamma` γ | 1e-3 | temporal-consistency weight of eq. 9 | ≥ 0 |
//! | `tau_deg` τ | 35° | template-update angle threshold (eq. 28) | 0..=90 |
//! | `xi` ξ | 0.1 | occluded fraction above which templates are not updated | 0..=1 |
//! | `omega` ω | 0.3 | maximum template weight ζ | (0, 1] |
//! | `particles` P | 600 | particle count | 1..=100000 |
//! | `r1` | 4 px | positive sampling radius (eq. 3) | ≥ 0 |
//! | `r2`, `r3` | 8, 30 px | negative sampling annulus (eq. 5) | 0 ≤ r2 < r3 |
//! | `positive_templates` Np | 10 | | 1..=64 |
//! | `negative_templates` Nn | 15 | | 0..=64 |
//! | `beta` β, `kappa` κ | 50, 0.7 | likelihood of eq. 26 | β > 0, κ ≥ 0 |
//! | `template_size` | 32 | template side in pixels (q = side²) | 4..=64 |
//!
//! The remaining fields are not in Table III; each says why it exists.

use super::error::TrackerError;

/// The paper's ablation models (Section IV.H).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
pub enum Model {
    /// Model A: L1 + temporal consistency + contiguous occlusion (eq. 31).
    #[default]
    Full,
    /// Model B: plain non-negative L1 (eq. 32).
    L1,
    /// Model C: L1 + temporal consistency (eq. 33).
    Temporal,
    /// Model D: L1 + contiguous occlusion (eq. 34).
    Occlusion,
}

impl Model {
    /// The element's nick: `full`, `l1`, `temporal`, `occlusion`.
    pub fn from_name(s: &str) -> Option<Model> {
        match s {
            "full" => Some(Model::Full),
            "l1" => Some(Model::L1),
            "temporal" => Some(Model::Temporal),
            "occlusion" => Some(Model::Occlusion),
            _ => None,
        }
    }

    pub fn uses_temporal(self) -> bool {
        matches!(self, Model::Full | Model::Temporal)
    }
    pub fn uses_occlusion(self) -> bool {
        matches!(self, Model::Full | Model::Occlusion)
    }
}

/// Parameter presets.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
pub enum Preset {
    /// Table III and the paper's mechanisms, for reproduction.
    Paper,
    /// The paper's appearance model with the motion, loss and scale handling that UAV video
    /// needs (see [`Extensions`]); chosen by measurement over seeds 1-3 on the shared set.
    #[default]
    Uav,
}

impl Preset {
    pub const ALL: [Preset; 2] = [Preset::Paper, Preset::Uav];

    pub fn name(self) -> &'static str {
        match self {
            Preset::Paper => "paper",
            Preset::Uav => "uav",
        }
    }

    pub fn from_name(s: &str) -> Option<Preset> {
        Preset::ALL.into_iter().find(|p| p.name() == s)
    }
}

/// Standard deviations of the Gaussian random walk over the affine state (eq. 24).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct MotionParams {
    /// Translation spread in frame pixels (a floor when `translation_rel` is set).
    pub translation: f32,
    /// Translation spread as a fraction of the target's geometric size sqrt(w h); 0 = off.
    pub translation_rel: f32,
    /// Spread of log(scale).
    pub scale: f32,
    /// Spread of log(aspect).
    pub aspect: f32,
    /// Spread of the rotation, radians.
    pub rotation: f32,
    /// Spread of the skew.
    pub skew: f32,
}

impl MotionParams {
    /// Translation spread in pixels for a target of geometric size `size` = sqrt(w h).
    pub fn translation_sigma(&self, size: f32) -> f32 {
        self.translation.max(self.translation_rel * size)
    }
}

impl Default for MotionParams {
    fn default() -> Self {
        // The paper gives no spreads ("adjusting the translation parameters"); these are the
        // IVT-style values of the reference sketch.
        MotionParams {
            translation: 4.0,
            translation_rel: 0.0,
            scale: 0.015,
            aspect: 0.005,
            rotation: 0.005,
            skew: 0.001,
        }
    }
}

/// All parameters of a [`Tracker`](super::Tracker). Build with [`TrackerParams::default`] or
/// [`TrackerParams::preset`], adjust fields, and [`TrackerParams::validate`].
#[derive(Debug, Clone, PartialEq)]
pub struct TrackerParams {
    pub model: Model,
    pub particles: usize,
    pub lambda: f32,
    pub gamma: f32,
    pub tau_deg: f32,
    pub xi: f32,
    pub omega: f32,
    pub r1: f32,
    pub r2: f32,
    pub r3: f32,
    pub positive_templates: usize,
    pub negative_templates: usize,
    pub beta: f32,
    pub kappa: f32,
    pub template_size: usize,
    pub motion: MotionParams,
    /// Seed of the tracker's random stream (particles and template sampling).
    pub seed: u64,
    /// Worker threads for particle scoring; 0 = rayon's global pool.
    pub threads: usize,
    /// APG: iteration cap and stopping tolerance on ‖α_{k+1} − α_k‖₂ / max(1, ‖α_k‖₂).
    pub apg_max_iters: usize,
    pub apg_tol: f32,
    /// Bound on the α/S alternation rounds of Algorithm 3 (lines 8-12).
    pub occlusion_rounds: usize,
    /// Smoothness ς of eq. 23 relative to η (ς = `occlusion_smoothness` · η).
    pub occlusion_smoothness: f32,
    /// Run the occlusion alternation only for the best `occlusion_candidates` particles of an
    /// occlusion-free first pass; 0 = every particle, as the paper.
    pub occlusion_candidates: usize,
    /// Block-average the frame before warping when the box is much larger than the template.
    pub antialias: bool,
    /// Boxes smaller than this (either side, frame pixels) are rejected or reported lost.
    pub min_box_size: f32,
    /// Below this confidence a frame counts towards loss.
    pub lost_confidence: f32,
    /// Consecutive low-confidence frames before the state becomes lost.
    pub lost_frames: u32,
    /// Confidence at which a lost target is reacquired (a floor, see [`TrackState`](super::TrackState)).
    pub reacquire_confidence: f32,
    /// Loss threshold relative to the running typical confidence; 0 = absolute only.
    pub lost_relative: f32,
    /// Additions beyond the paper (all off in the `paper` preset).
    pub extensions: Extensions,
}

/// Mechanisms beyond the paper, each separately switchable so its effect can be measured.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Extensions {
    /// Constant-velocity prediction: every particle is shifted by a smoothed velocity of the
    /// result, `v ← (1 − g) v + g Δc`; `g` is this gain, 0 = off.
    pub velocity_gain: f32,
    /// Fraction of the particles drawn with a `wide_factor` times larger translation spread,
    /// so sudden jumps are still covered without blurring the fine search; 0 = off.
    pub wide_fraction: f32,
    pub wide_factor: f32,
    /// Draw the wide particles only after this many consecutive frames below the loss
    /// threshold (and while lost), so a well-tracked target is searched locally as in the
    /// paper; 0 = on every frame.
    pub wide_after: u32,
    /// Translation spread multiplier while the target is lost (a wider search to reacquire).
    pub lost_widen: f32,
    /// No template update while lost (an occluder must not enter the dictionary).
    pub freeze_when_lost: bool,
    /// Scale r1, r2, r3 by sqrt(w h) / 32 of the initial box, so the annulus of negatives
    /// keeps its place relative to targets from 10 px to 400 px.
    pub relative_radii: bool,
    /// Report the weighted mean state of the best `estimate_top` particles instead of the MAP
    /// particle alone (damps scale drift and jitter); 0 or 1 = MAP.
    pub estimate_top: usize,
    /// Standard deviation of a Gaussian prior on the log-scale change per frame, added to the
    /// log-likelihood; 0 = off.
    pub scale_prior: f32,
    /// A second, fine search (a quarter of the translation spread) with this many particles
    /// around the MAP particle; 0 = off.
    pub refine_particles: usize,
    /// Gaussian prior on the distance from the predicted centre, its standard deviation in
    /// units of the translation spread, added to the log-likelihood so that a far (wide)
    /// particle must explain the target clearly better to win; 0 = off.
    pub position_prior: f32,
    /// Weight of a structure term in the likelihood: `−β w (1 − ZNCC(y, Dp α_p))`, which
    /// rejects flat candidates that unit-norm patches cannot tell from the target; 0 = off.
    pub structure_weight: f32,
    /// Estimate the global frame-to-frame translation (phase correlation, see
    /// [`camera_motion`](super::camera_motion)) and move the state and the particles with it
    /// before the random walk; the velocity is then the target's own motion in the scene.
    pub camera_motion: bool,
    /// Weight of the correlation filter's response (relative to its peak, so in [0, 1] near
    /// the target) in the log-likelihood of every particle; 0 = no correlation filter.
    pub cf_weight: f32,
    /// Fraction of the particles re-centred on the filter's peak (the proposal), when its
    /// peak-to-sidelobe ratio reaches `cf_min_psr`.
    pub cf_proposal: f32,
    /// Learning rate η of the filter.
    pub cf_learning_rate: f32,
    /// Search window side over the target's geometric size sqrt(w h).
    pub cf_padding: f32,
    /// Feature cells per window side (the target covers `cf_cells / cf_padding` cells).
    pub cf_cells: usize,
    /// Peak-to-sidelobe ratio below which the filter's peak is not trusted (no proposal, no
    /// filter update).
    pub cf_min_psr: f32,
    /// The filter's peak is also not trusted below this fraction of its typical PSR while
    /// tracking (see `Tracker::cf_sure_psr`); 0 = the absolute floor only.
    pub cf_relative_psr: f32,
    /// Estimate the scale change with a DSST-style 1-D scale filter at the located centre
    /// (see [`scale`](super::scale)) instead of taking the MAP particle's scale.
    pub scale_filter: bool,
    /// While lost, search a window three times wider than the tracking window with the
    /// correlation filter, alternately around the last position and over tiles of the whole
    /// frame, and move to a peak that both models accept (see [`redetect`](super::redetect)).
    pub redetect: bool,
}

impl Extensions {
    /// Everything off: the paper's tracker.
    pub const NONE: Extensions = Extensions {
        velocity_gain: 0.0,
        wide_fraction: 0.0,
        wide_factor: 1.0,
        wide_after: 1,
        lost_widen: 1.0,
        freeze_when_lost: false,
        relative_radii: false,
        estimate_top: 0,
        scale_prior: 0.0,
        refine_particles: 0,
        position_prior: 0.0,
        structure_weight: 0.0,
        camera_motion: false,
        cf_weight: 0.0,
        cf_proposal: 0.0,
        cf_learning_rate: 0.02,
        cf_padding: 4.0,
        cf_cells: 48,
        cf_min_psr: 6.0,
        cf_relative_psr: 0.0,
        scale_filter: false,
        redetect: false,
    };
}

impl Default for TrackerParams {
    fn default() -> Self {
        Self::preset(Preset::default())
    }
}

impl TrackerParams {
    pub fn preset(preset: Preset) -> Self {
        match preset {
            Preset::Paper => TrackerParams {
                model: Model::Full,
                particles: 600,
                lambda: 1e-4,
                gamma: 1e-3,
                tau_deg: 35.0,
                xi: 0.1,
                omega: 0.3,
                r1: 4.0,
                r2: 8.0,
                r3: 30.0,
                positive_templates: 10,
                negative_templates: 15,
                beta: 50.0,
                kappa: 0.7,
                template_size: 32,
                motion: MotionParams::default(),
                seed: 0,
                threads: 0,
                apg_max_iters: 100,
                apg_tol: 1e-4,
                occlusion_rounds: 2,
                occlusion_smoothness: 0.1,
                // 0 runs the S-step for every particle as the paper does; the 30 most likely
                // give the same 3-seed mean AUC on the shared set (0.502 vs 0.497) at twice
                // the speed (README, "Choices the paper leaves open")
                occlusion_candidates: 30,
                antialias: true,
                min_box_size: 4.0,
                lost_confidence: 0.3,
                lost_frames: 5,
                reacquire_confidence: 0.4,
                lost_relative: 0.75,
                extensions: Extensions::NONE,
            },
            // Chosen by 3-seed means over the seven shared sequences (docs/RESULTS.md):
            // velocity and loss handling helped everywhere; wide particles only pay while lost
            // (on every frame they pull Car4 onto look-alike background); the top-k mean
            // estimate, relative radii and the refinement pass measured worse and stay off.
            // Issue 9 (3-seed means over all eleven): camera motion, the constrained
            // correlation filter and re-detection; the filter trusted at 0.6 of its typical
            // PSR (0.4 and 1.0 measured worse); the scale filter stays off.
            Preset::Uav => TrackerParams {
                motion: MotionParams {
                    translation_rel: 0.1,
                    ..MotionParams::default()
                },
                extensions: Extensions {
                    velocity_gain: 0.3,
                    wide_fraction: 0.2,
                    wide_factor: 4.0,
                    wide_after: 5,
                    lost_widen: 2.5,
                    freeze_when_lost: true,
                    relative_radii: false,
                    estimate_top: 0,
                    scale_prior: 0.02,
                    refine_particles: 0,
                    position_prior: 2.0,
                    structure_weight: 0.0,
                    camera_motion: true,
                    cf_weight: 5.0,
                    cf_proposal: 0.5,
                    cf_relative_psr: 0.6,
                    redetect: true,
                    ..Extensions::NONE
                },
                ..Self::preset(Preset::Paper)
            },
        }
    }

    /// Sets one parameter from text, by the element's property name (`lambda`, `r1`,
    /// `motion-translation`, `velocity-gain`, ...): the one name-to-field map shared by the
    /// command-line tools. The element itself maps typed property values in its settings.
    pub fn set(&mut self, name: &str, value: &str) -> Result<(), TrackerError> {
        let bad = || TrackerError::BadValue {
            name: name.to_string(),
            value: value.to_string(),
        };
        fn parse_with<T: std::str::FromStr>(
            v: &str,
            bad: impl Fn() -> TrackerError,
        ) -> Result<T, TrackerError> {
            v.trim().parse().map_err(|_| bad())
        }
        let parse_bool = || match value.trim() {
            "true" | "1" | "yes" => Ok(true),
            "false" | "0" | "no" => Ok(false),
            _ => Err(bad()),
        };
        let p = self;
        match name {
            "model" => p.model = Model::from_name(value).ok_or_else(bad)?,
            "seed" => p.seed = parse_with(value, bad)?,
            "threads" => p.threads = parse_with(value, bad)?,
            "min-size" => p.min_box_size = parse_with(value, bad)?,
            "particles" => p.particles = parse_with(value, bad)?,
            "lambda" => p.lambda = parse_with(value, bad)?,
            "gamma" => p.gamma = parse_with(value, bad)?,
            "tau" => p.tau_deg = parse_with(value, bad)?,
            "xi" => p.xi = parse_with(value, bad)?,
            "omega" => p.omega = parse_with(value, bad)?,
            "r1" => p.r1 = parse_with(value, bad)?,
            "r2" => p.r2 = parse_with(value, bad)?,
            "r3" => p.r3 = parse_with(value, bad)?,
            "positive-templates" => p.positive_templates = parse_with(value, bad)?,
            "negative-templates" => p.negative_templates = parse_with(value, bad)?,
            "beta" => p.beta = parse_with(value, bad)?,
            "kappa" => p.kappa = parse_with(value, bad)?,
            "template-size" => p.template_size = parse_with(value, bad)?,
            "motion-translation" => p.motion.translation = parse_with(value, bad)?,
            "motion-translation-rel" => p.motion.translation_rel = parse_with(value, bad)?,
            "motion-scale" => p.motion.scale = parse_with(value, bad)?,
            "motion-aspect" => p.motion.aspect = parse_with(value, bad)?,
            "motion-rotation" => p.motion.rotation = parse_with(value, bad)?,
            "motion-skew" => p.motion.skew = parse_with(value, bad)?,
            "apg-max-iters" => p.apg_max_iters = parse_with(value, bad)?,
            "apg-tol" => p.apg_tol = parse_with(value, bad)?,
            "occlusion-rounds" => p.occlusion_rounds = parse_with(value, bad)?,
            "occlusion-smoothness" => p.occlusion_smoothness = parse_with(value, bad)?,
            "occlusion-candidates" => p.occlusion_candidates = parse_with(value, bad)?,
            "antialias" => p.antialias = parse_bool()?,
            "lost-confidence" => p.lost_confidence = parse_with(value, bad)?,
            "lost-frames" => p.lost_frames = parse_with(value, bad)?,
            "reacquire-confidence" => p.reacquire_confidence = parse_with(value, bad)?,
            "lost-relative" => p.lost_relative = parse_with(value, bad)?,
            "velocity-gain" => p.extensions.velocity_gain = parse_with(value, bad)?,
            "wide-fraction" => p.extensions.wide_fraction = parse_with(value, bad)?,
            "wide-factor" => p.extensions.wide_factor = parse_with(value, bad)?,
            "wide-after" => p.extensions.wide_after = parse_with(value, bad)?,
            "lost-widen" => p.extensions.lost_widen = parse_with(value, bad)?,
            "freeze-when-lost" => p.extensions.freeze_when_lost = parse_bool()?,
            "relative-radii" => p.extensions.relative_radii = parse_bool()?,
            "estimate-top" => p.extensions.estimate_top = parse_with(value, bad)?,
            "scale-prior" => p.extensions.scale_prior = parse_with(value, bad)?,
            "refine-particles" => p.extensions.refine_particles = parse_with(value, bad)?,
            "position-prior" => p.extensions.position_prior = parse_with(value, bad)?,
            "structure-weight" => p.extensions.structure_weight = parse_with(value, bad)?,
            "camera-motion" => p.extensions.camera_motion = parse_bool()?,
            "cf-weight" => p.extensions.cf_weight = parse_with(value, bad)?,
            "cf-proposal" => p.extensions.cf_proposal = parse_with(value, bad)?,
            "cf-learning-rate" => p.extensions.cf_learning_rate = parse_with(value, bad)?,
            "cf-padding" => p.extensions.cf_padding = parse_with(value, bad)?,
            "cf-cells" => p.extensions.cf_cells = parse_with(value, bad)?,
            "cf-min-psr" => p.extensions.cf_min_psr = parse_with(value, bad)?,
            "cf-relative-psr" => p.extensions.cf_relative_psr = parse_with(value, bad)?,
            "scale-filter" => p.extensions.scale_filter = parse_bool()?,
            "redetect" => p.extensions.redetect = parse_bool()?,
            _ => return Err(TrackerError::UnknownParameter(name.to_string())),
        }
        Ok(())
    }

    /// Checks every range; the first bad value is reported.
    pub fn validate(&self) -> Result<(), TrackerError> {
        fn bad(name: &'static str, value: f64, reason: &'static str) -> TrackerError {
            TrackerError::InvalidParameter {
                name,
                value,
                reason,
            }
        }
        fn finite_min(name: &'static str, v: f32, min: f32) -> Result<(), TrackerError> {
            if !v.is_finite() || v < min {
                return Err(bad(
                    name,
                    v as f64,
                    "must be finite and not below its minimum",
                ));
            }
            Ok(())
        }
        fn in_range(name: &'static str, v: f32, lo: f32, hi: f32) -> Result<(), TrackerError> {
            if !(v.is_finite() && v >= lo && v <= hi) {
                return Err(bad(name, v as f64, "out of range"));
            }
            Ok(())
        }
        fn count(name: &'static str, v: usize, lo: usize, hi: usize) -> Result<(), TrackerError> {
            if v < lo || v > hi {
                return Err(bad(name, v as f64, "out of range"));
            }
            Ok(())
        }
        count("particles", self.particles, 1, 100_000)?;
        finite_min("lambda", self.lambda, 0.0)?;
        finite_min("gamma", self.gamma, 0.0)?;
        in_range("tau", self.tau_deg, 0.0, 90.0)?;
        in_range("xi", self.xi, 0.0, 1.0)?;
        in_range("omega", self.omega, 1e-6, 1.0)?;
        finite_min("r1", self.r1, 0.0)?;
        finite_min("r2", self.r2, 0.0)?;
        finite_min("r3", self.r3, 0.0)?;
        if self.r3 <= self.r2 {
            return Err(bad("r3", self.r3 as f64, "must exceed r2"));
        }
        count("positive-templates", self.positive_templates, 1, 64)?;
        count("negative-templates", self.negative_templates, 0, 64)?;
        if self.omega * (self.positive_templates as f32) < 1.0 - 1e-6 {
            return Err(bad(
                "omega",
                self.omega as f64,
                "omega * positive-templates must be at least 1 (weights sum to 1)",
            ));
        }
        finite_min("beta", self.beta, 1e-6)?;
        finite_min("kappa", self.kappa, 0.0)?;
        count("template-size", self.template_size, 4, 64)?;
        finite_min("motion.translation", self.motion.translation, 0.0)?;
        finite_min("motion.translation-rel", self.motion.translation_rel, 0.0)?;
        finite_min("motion.scale", self.motion.scale, 0.0)?;
        finite_min("motion.aspect", self.motion.aspect, 0.0)?;
        finite_min("motion.rotation", self.motion.rotation, 0.0)?;
        finite_min("motion.skew", self.motion.skew, 0.0)?;
        count("threads", self.threads, 0, 256)?;
        count("apg-max-iters", self.apg_max_iters, 1, 100_000)?;
        finite_min("apg-tol", self.apg_tol, 0.0)?;
        count("occlusion-rounds", self.occlusion_rounds, 1, 100)?;
        finite_min("occlusion-smoothness", self.occlusion_smoothness, 0.0)?;
        finite_min("min-box-size", self.min_box_size, 1.0)?;
        in_range("lost-confidence", self.lost_confidence, 0.0, 1.0)?;
        in_range("reacquire-confidence", self.reacquire_confidence, 0.0, 1.0)?;
        in_range("lost-relative", self.lost_relative, 0.0, 1.0)?;
        let e = &self.extensions;
        in_range("velocity-gain", e.velocity_gain, 0.0, 1.0)?;
        in_range("wide-fraction", e.wide_fraction, 0.0, 1.0)?;
        in_range("wide-factor", e.wide_factor, 1.0, 100.0)?;
        in_range("lost-widen", e.lost_widen, 1.0, 100.0)?;
        count("estimate-top", e.estimate_top, 0, self.particles)?;
        finite_min("scale-prior", e.scale_prior, 0.0)?;
        count("refine-particles", e.refine_particles, 0, 100_000)?;
        finite_min("position-prior", e.position_prior, 0.0)?;
        finite_min("structure-weight", e.structure_weight, 0.0)?;
        in_range("cf-weight", e.cf_weight, 0.0, 1000.0)?;
        in_range("cf-proposal", e.cf_proposal, 0.0, 1.0)?;
        in_range("cf-learning-rate", e.cf_learning_rate, 0.0, 1.0)?;
        in_range("cf-padding", e.cf_padding, 1.5, 10.0)?;
        count("cf-cells", e.cf_cells, 8, 128)?;
        in_range("cf-min-psr", e.cf_min_psr, 0.0, 1000.0)?;
        in_range("cf-relative-psr", e.cf_relative_psr, 0.0, 1.0)?;
        Ok(())
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn paper_defaults_are_table_iii_and_valid() {
        let p = TrackerParams::preset(Preset::Paper);
        assert_eq!(p.extensions, Extensions::NONE);
        assert_eq!(p.particles, 600);
        assert_eq!((p.lambda, p.gamma), (1e-4, 1e-3));
        assert_eq!((p.tau_deg, p.xi, p.omega), (35.0, 0.1, 0.3));
        assert_eq!((p.r1, p.r2, p.r3), (4.0, 8.0, 30.0));
        assert_eq!((p.positive_templates, p.negative_templates), (10, 15));
        assert_eq!((p.beta, p.kappa), (50.0, 0.7));
        p.validate().unwrap();
        TrackerParams::default().validate().unwrap();
        for preset in Preset::ALL {
            assert_eq!(Preset::from_name(preset.name()), Some(preset));
        }
    }

    #[test]
    fn set_by_name_reaches_nested_fields_and_reports_bad_input() {
        let mut p = TrackerParams::default();
        p.set("motion-translation", "7.5").unwrap();
        p.set("velocity-gain", "0.25").unwrap();
        p.set("freeze-when-lost", "false").unwrap();
        p.set("model", "l1").unwrap();
        p.set("particles", " 200 ").unwrap();
        assert_eq!(p.motion.translation, 7.5);
        assert_eq!(p.extensions.velocity_gain, 0.25);
        assert!(!p.extensions.freeze_when_lost);
        assert_eq!((p.model, p.particles), (Model::L1, 200));
        assert!(
            matches!(p.set("draw", "true"), Err(TrackerError::UnknownParameter(n)) if n == "draw")
        );
        assert!(matches!(
            p.set("particles", "-3"),
            Err(TrackerError::BadValue { .. })
        ));
        assert!(matches!(
            p.set("model", "E"),
            Err(TrackerError::BadValue { .. })
        ));
    }

    #[test]
    fn each_bad_value_is_a_typed_error_naming_it() {
        type Mutation = Box<dyn Fn(&mut TrackerParams)>;
        let cases: Vec<(&str, Mutation)> = vec![
            ("particles", Box::new(|p| p.particles = 0)),
            ("lambda", Box::new(|p| p.lambda = -1.0)),
            ("gamma", Box::new(|p| p.gamma = f32::NAN)),
            ("tau", Box::new(|p| p.tau_deg = 91.0)),
            ("xi", Box::new(|p| p.xi = 1.5)),
            ("omega", Box::new(|p| p.omega = 0.0)),
            ("omega", Box::new(|p| p.omega = 0.05)),
            ("r3", Box::new(|p| p.r3 = 8.0)),
            ("positive-templates", Box::new(|p| p.positive_templates = 0)),
            ("beta", Box::new(|p| p.beta = 0.0)),
            ("kappa", Box::new(|p| p.kappa = -0.1)),
            ("template-size", Box::new(|p| p.template_size = 2)),
            ("motion.scale", Box::new(|p| p.motion.scale = -1.0)),
        ];
        for (name, f) in cases {
            let mut p = TrackerParams::default();
            f(&mut p);
            match p.validate() {
                Err(TrackerError::InvalidParameter { name: n, .. }) => assert_eq!(n, name),
                other => panic!("{name}: expected an error, got {other:?}"),
            }
        }
    }
}
