// SPDX-License-Identifier: MIT OR Apache-2.0
//! Tracker parameters: Table III of the paper plus the choices the paper leaves open.
//!
//! Every parameter is declared once, in [`PARAMS`] (name, type, range, meaning, paper
//! reference); the defaults are the presets' values ([`TrackerParams::preset`]; `Paper` is
//! Table III with every extension off). The text setter, the range checks of
//! [`TrackerParams::validate`], the element's properties and `tracker-params` fields and the
//! reference tables in docs/ are generated from that declaration.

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

/// Names of the models, in [`Model::ALL`] order (the element's enum nicks).
const MODEL_NAMES: [&str; 4] = ["full", "l1", "temporal", "occlusion"];

impl Model {
    /// Models A-D, in the paper's order.
    pub const ALL: [Model; 4] = [Model::Full, Model::L1, Model::Temporal, Model::Occlusion];

    /// `full`, `l1`, `temporal` or `occlusion`.
    pub fn name(self) -> &'static str {
        MODEL_NAMES[self as usize]
    }

    /// The model named by [`Model::name`].
    pub fn from_name(s: &str) -> Option<Model> {
        Model::ALL.into_iter().find(|m| m.name() == s)
    }

    /// True for the models with the temporal term (A, C).
    pub fn uses_temporal(self) -> bool {
        matches!(self, Model::Full | Model::Temporal)
    }
    /// True for the models with the occlusion mask (A, D).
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
    /// Every preset.
    pub const ALL: [Preset; 2] = [Preset::Paper, Preset::Uav];

    /// `paper` or `uav` (the element's enum nicks).
    pub fn name(self) -> &'static str {
        match self {
            Preset::Paper => "paper",
            Preset::Uav => "uav",
        }
    }

    /// The preset named by [`Preset::name`].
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

/// The frame rate of the video the per-frame spreads were chosen for (the shared sequences,
/// like most UAV and OTB video, are 30 frames/s).
pub const TUNED_FRAME_RATE: f64 = 30.0;

/// Below this interval a stream keeps the tuned spreads: 24, 25 and 29.97 frames/s are
/// tracked as 30. On the 30 frames/s sequences an interval of 1.2 (what 25 frames/s would get)
/// measured 0.656 against 0.662 over nine seeds (person11 and S0601 lose a seed each to the
/// wider search of shapes), so a change of 20 % between frames is left to the tuned spreads.
pub const MIN_STREAM_INTERVAL: f64 = 1.5;

/// The [`TrackerParams::frame_interval`] for a stream of `fps` frames per second: the tuned
/// rate over `fps` (3 at 10 frames/s, 1.5 at 20), at most 100; 1 above 20 frames/s (below
/// [`MIN_STREAM_INTERVAL`]; a faster stream keeps the spreads it was tuned with, which are then
/// wide enough); `None` for an unknown or variable rate (0 or not a number), which keeps the
/// parameter as set.
pub fn frame_interval_for(fps: f64) -> Option<f32> {
    if !(fps.is_finite() && fps > 0.0) {
        return None;
    }
    let k = TUNED_FRAME_RATE / fps;
    Some(if k < MIN_STREAM_INTERVAL {
        1.0
    } else {
        k.min(100.0) as f32
    })
}

/// The longest gap between two buffers, in 30 frames/s frames, that
/// [`frame_interval_for_gap`] follows: past a third of a second (a stalled live source, a
/// paused capture) the target may be anywhere, which is re-detection's work, and shape spreads
/// ten times the tuned ones would only scatter the candidates.
pub const MAX_GAP_INTERVAL: f32 = 10.0;

/// The [`TrackerParams::frame_interval`] for one frame that follows the previous one by
/// `secs` seconds of stream time (two buffers' timestamps): as [`frame_interval_for`] at the
/// rate `1 / secs`, at most [`MAX_GAP_INTERVAL`]. A 30 frames/s stream that dropped two frames
/// (a gap of 100 ms) gives 3 for that frame; a regular gap gives what the caps' rate gives.
/// `None` for a gap that is not positive and finite (timestamps out of order).
pub fn frame_interval_for_gap(secs: f64) -> Option<f32> {
    if !(secs.is_finite() && secs > 0.0) {
        return None;
    }
    frame_interval_for(1.0 / secs).map(|k| k.min(MAX_GAP_INTERVAL))
}

/// What [`TrackerParams::frame_interval`] changes, in one place: the random walk's spreads
/// ([`MotionParams::over`]), the scale prior's spread (in proportion) and the scale filter's
/// per-frame limit (compounded over the interval).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct PerFrame {
    /// The random walk's spreads between two tracked frames.
    pub motion: MotionParams,
    /// The scale prior's spread of the log-scale change between two tracked frames.
    pub scale_prior: f32,
    /// The largest scale change between two tracked frames the scale filter may make.
    pub scale_filter_limit: f32,
}

impl TrackerParams {
    /// The per-frame spreads and limits for this [`frame_interval`](Self::frame_interval)
    /// (at 1, the parameters' own values, bit for bit).
    pub fn per_frame(&self) -> PerFrame {
        let n = self.frame_interval;
        let limit = self.extensions.scale_filter_limit;
        PerFrame {
            motion: self.motion.over(n),
            scale_prior: self.extensions.scale_prior * n,
            scale_filter_limit: if n == 1.0 { limit } else { limit.powf(n) },
        }
    }
}

impl MotionParams {
    /// The spreads for `interval` frames between two tracked frames (see
    /// [`TrackerParams::frame_interval`]): the shape's spreads (scale, aspect, rotation,
    /// skew) grow in proportion, as a shape changing at a steady rate changes that much more
    /// between frames; the translation's do not, as the velocity, the camera's motion and the
    /// correlation filter already predict or find where the target moved.
    pub fn over(&self, interval: f32) -> MotionParams {
        let k = interval.max(0.0);
        MotionParams {
            scale: self.scale * k,
            aspect: self.aspect * k,
            rotation: self.rotation * k,
            skew: self.skew * k,
            ..*self
        }
    }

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
    /// Which of the paper's Models A-D.
    pub model: Model,
    /// Particle count P.
    pub particles: usize,
    /// Sparsity weight λ of eq. 17.
    pub lambda: f32,
    /// Temporal-term weight γ (eq. 9).
    pub gamma: f32,
    /// Angle threshold τ of the template update (eq. 28), degrees.
    pub tau_deg: f32,
    /// Occluded fraction ξ above which templates are not updated (Table III).
    pub xi: f32,
    /// Largest weight ω of one template (Table III).
    pub omega: f32,
    /// Radius r1 within which positive templates are sampled, pixels.
    pub r1: f32,
    /// Inner radius r2 of the negative-template ring, pixels.
    pub r2: f32,
    /// Outer radius r3 of the negative-template ring, pixels.
    pub r3: f32,
    /// Positive templates n_p.
    pub positive_templates: usize,
    /// Negative templates n_n.
    pub negative_templates: usize,
    /// Likelihood sharpness β of eq. 26.
    pub beta: f32,
    /// Weight κ of the negative error in eq. 26.
    pub kappa: f32,
    /// Template side in pixels (q = side²).
    pub template_size: usize,
    /// Spreads of the random walk, eq. 24, per frame of the video they were chosen for.
    pub motion: MotionParams,
    /// How many frames of that video (30 frames/s) pass between two frames given to the
    /// tracker: 3 for a 10 frames/s stream. The shape's spreads, the scale prior and the scale
    /// filter's per-frame limit grow with it (see [`TrackerParams::per_frame`]); 1 = as tuned.
    pub frame_interval: f32,
    /// Seed of the tracker's random stream (particles and template sampling).
    pub seed: u64,
    /// Worker threads for particle scoring; 0 = rayon's global pool.
    pub threads: usize,
    /// APG: iteration cap and stopping tolerance on ‖α_{k+1} − α_k‖₂ / max(1, ‖α_k‖₂).
    pub apg_max_iters: usize,
    /// See `apg_max_iters`.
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
    /// How much larger the wide particles' translation spread is.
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
    /// Caps r1 (after `relative_radii`) at this fraction of the initial box's smaller side:
    /// the initial views of the target are jittered within it, and a 4 px jitter is a third
    /// of a 12 px target, which blurs where the positive templates say it is. 0 = r1 alone.
    pub r1_fraction: f32,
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
    /// With `camera_motion` and a velocity gain: predict with the scene's or the picture's
    /// motion, whichever predicted the recent results better (see
    /// [`follow`](super::follow)), so a camera that follows its target is not compensated.
    pub camera_follow: bool,
    /// Weight of the correlation filter's response (relative to its peak, so in [0, 1] near
    /// the target) in the log-likelihood of every particle; 0 = no correlation filter.
    pub cf_weight: f32,
    /// Fraction of the particles re-centred on the filter's peak (the proposal), when its
    /// peak-to-sidelobe ratio reaches `cf_min_psr`.
    pub cf_proposal: f32,
    /// How far the result's centre moves from the particles' estimate to the filter's peak
    /// on a frame where the filter is sure (not while coasting, nor on a jump, nor where a
    /// pixel of the result's patch is occluded): 0 = the particles' estimate, 1 = the peak.
    pub cf_position: f32,
    /// Learning rate η of the filter.
    pub cf_learning_rate: f32,
    /// Search window side over the target's geometric size sqrt(w h).
    pub cf_padding: f32,
    /// Feature cells per window side (the target covers `cf_cells / cf_padding` cells).
    pub cf_cells: usize,
    /// The correlation filter also sees colour: each cell's mean Cb and Cr beside fHOG and
    /// grey, on frames that carry chroma (grey and infrared frames keep the grey features).
    pub colour: bool,
    /// Peak-to-sidelobe ratio below which the filter's peak is not trusted (no proposal, no
    /// filter update).
    pub cf_min_psr: f32,
    /// The filter's peak is also not trusted below this fraction of its typical PSR while
    /// tracking (see `Tracker::cf_sure_psr`); 0 = the absolute floor only.
    pub cf_relative_psr: f32,
    /// Estimate the scale change with a DSST-style 1-D scale filter at the located centre
    /// (see [`scale`](super::scale)) instead of taking the MAP particle's scale.
    pub scale_filter: bool,
    /// Largest scale change per frame that the scale filter may make, as a factor (1.02 =
    /// 2 %). The filter's estimate is clamped to it: one frame's wrong peak (a wake taken for
    /// the boat) must not blow the box up, and real approach and recession are slower.
    pub scale_filter_limit: f32,
    /// The scale filter decides only on targets whose sides are all at least this many pixels
    /// (below, the particles' scale is kept).
    pub scale_filter_min_size: f32,
    /// The scale filter's size is taken only when the sparse confidence there is at most this
    /// much below the confidence at the particles' size; 1 = always (confidences are in
    /// [0, 1]).
    pub scale_filter_margin: f32,
    /// While lost, search a window three times wider than the tracking window with the
    /// correlation filter, alternately around the last position and over tiles of the whole
    /// frame, and move to a peak that both models accept (see [`redetect`](super::redetect)).
    pub redetect: bool,
    /// While tracking, search as when lost once the filter's peak has not been trusted for
    /// this many frames in a row, and move to a peak that both models accept and the sparse
    /// model scores above the current position (a track that slid onto background at an
    /// occlusion and scores it just above the loss threshold); 0 = only while lost.
    pub redetect_unsure: u32,
    /// With `redetect_unsure`: a candidate found while tracking is taken only if it holds on
    /// the next frame (a detection centred on it still passes) and that frame's search found
    /// no better one elsewhere, which would wait in its turn (see
    /// [`Redetector::confirm`](super::redetect::Redetector::confirm)).
    pub redetect_confirm: bool,
    /// With `redetect`: a candidate is taken only if the positive templates reconstruct it
    /// with no more error (ε_p of eq. 26) than the track's current position. The sparse
    /// confidence correlates after removing mean and contrast, so a look-alike of another
    /// contrast (a second gull, another pedestrian) can score as well as the target; its
    /// unit-norm patch is still reconstructed worse (see `Tracker::reconstructs_as_well`).
    pub redetect_reconstruct: bool,
    /// While tracking on a peak weaker than the typical one, a second peak of the filter's
    /// window (at least half the main peak) that the sparse model scores this much above the
    /// result takes the track (see `Tracker::rival`): the filter has learnt an occluder
    /// the target passed behind; 0 = off.
    pub rival_margin: f32,
    /// A frame that counts towards loss and whose confidence falls below this fraction of its
    /// recent confidence (a sudden drop) is not trusted for position: the target coasts on its
    /// predicted motion (see [`coast`](super::coast)); 0 = off.
    pub coast_below: f32,
    /// At most this many coasted frames in a row.
    pub coast_frames: u32,
    /// Solve each candidate's coding problem (eq. 17) exactly by an active set
    /// ([`active_set`](super::active_set)) instead of by at most `apg_max_iters` APG
    /// iterations.
    pub exact_coding: bool,
    /// With `exact_coding`: the ridge weight μ of `+ μ‖α‖²` in the coding problem, standing in
    /// for the shrinkage that stopping APG early gave; 0 = eq. 17 as printed.
    pub coding_ridge: f32,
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
        r1_fraction: 0.0,
        estimate_top: 0,
        scale_prior: 0.0,
        refine_particles: 0,
        position_prior: 0.0,
        structure_weight: 0.0,
        camera_motion: false,
        camera_follow: false,
        cf_weight: 0.0,
        cf_proposal: 0.0,
        cf_position: 0.0,
        cf_learning_rate: 0.02,
        cf_padding: 4.0,
        cf_cells: 48,
        colour: false,
        cf_min_psr: 6.0,
        cf_relative_psr: 0.0,
        scale_filter: false,
        scale_filter_limit: 1.02,
        scale_filter_min_size: 24.0,
        scale_filter_margin: 0.0,
        redetect: false,
        redetect_unsure: 0,
        redetect_confirm: false,
        redetect_reconstruct: false,
        rival_margin: 0.0,
        coast_below: 0.0,
        coast_frames: 10,
        exact_coding: false,
        coding_ridge: 0.0,
    };
}

impl Default for TrackerParams {
    fn default() -> Self {
        Self::preset(Preset::default())
    }
}

impl TrackerParams {
    /// The parameters of `preset`.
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
                frame_interval: 1.0,
                seed: 0,
                threads: 0,
                apg_max_iters: 100,
                apg_tol: 1e-4,
                occlusion_rounds: 2,
                occlusion_smoothness: 0.1,
                // 0 runs the S-step for every particle as the paper does; the 30 most likely
                // give the same 3-seed mean AUC on the shared set (0.502 vs 0.497) at twice
                // the speed (docs/tracker-core.md, "Choices the paper leaves open")
                occlusion_candidates: 30,
                antialias: true,
                min_box_size: 4.0,
                lost_confidence: 0.3,
                lost_frames: 5,
                reacquire_confidence: 0.4,
                lost_relative: 0.75,
                extensions: Extensions::NONE,
            },
            // Each part chosen by measurement over several seeds on the shared sequences (the
            // figures: docs/RESULTS.md, "Notes moved from the code"). Velocity and loss handling
            // helped everywhere; wide particles only paid while lost (on every frame they pull
            // Car4 onto look-alike background); the top-k mean estimate, relative radii and the
            // refinement pass measured worse and stay off. Camera motion; the constrained
            // correlation filter, trusted at a fraction of its typical PSR, at weight 8; coasting
            // through occlusion and on a jump off the prediction on frames that count towards
            // loss, which keeps a box off the background when its object leaves the picture
            // (on every dip it lost the validation set); the scale filter only on targets of
            // 24 px and more and only where the sparse model scores its size at least as well as
            // the particles'; re-detection also while tracking, after frames the filter doubts;
            // exact coding with a small ridge (faster, and better than APG's 100 steps); the
            // picture's predictor where the camera follows its target.
            Preset::Uav => TrackerParams {
                motion: MotionParams {
                    translation_rel: 0.1,
                    ..MotionParams::default()
                },
                extensions: Extensions {
                    velocity_gain: 0.3,
                    // off since coasting, which measured better without them (docs/RESULTS.md,
                    // "Notes moved from the code"); a user who sets wide-fraction gets the factor
                    // and delay below
                    wide_fraction: 0.0,
                    wide_factor: 4.0,
                    wide_after: 5,
                    lost_widen: 2.5,
                    // off: learning new views while the confidence is low keeps a pedestrian who
                    // changes as he walks among look-alikes (docs/RESULTS.md, "Notes moved from
                    // the code")
                    freeze_when_lost: false,
                    relative_radii: false,
                    // the initial views of a target under 20 px jittered within a fifth of its
                    // smaller side, not 4 px (a third of a 12 px truck); smaller fractions also
                    // reach 20 px targets among look-alikes, which then lose seeds
                    // (docs/RESULTS.md, "Notes moved from the code")
                    r1_fraction: 0.2,
                    estimate_top: 0,
                    scale_prior: 0.02,
                    refine_particles: 0,
                    position_prior: 2.0,
                    structure_weight: 0.0,
                    camera_motion: true,
                    camera_follow: true,
                    cf_weight: 8.0,
                    cf_proposal: 0.5,
                    // halfway to the filter's peak where no pixel of the result is occluded: the
                    // filter may have learnt the occluder (docs/RESULTS.md, "Notes moved from the
                    // code")
                    cf_position: 0.5,
                    cf_relative_psr: 0.6,
                    redetect: true,
                    redetect_unsure: 5,
                    // a jump while tracking waits a frame: a target that comes out from behind an
                    // occluder among look-alikes may be found a frame after one of them
                    // (docs/RESULTS.md, "Notes moved from the code")
                    redetect_confirm: true,
                    // a far look-alike the sparse confidence takes for the target is refused:
                    // group3_2 and Gull1 (docs/RESULTS.md, update 25)
                    redetect_reconstruct: true,
                    rival_margin: 0.05,
                    coast_below: 0.9,
                    coast_frames: 10,
                    scale_filter: true,
                    exact_coding: true,
                    coding_ridge: 0.01,
                    ..Extensions::NONE
                },
                ..Self::preset(Preset::Paper)
            },
        }
    }

    /// Sets one parameter from text by its name in [`PARAMS`] (`sparsity`, `positive-radius`,
    /// `motion-translation`, `velocity-gain`, ...) or its paper symbol (`lambda`, `r1`). Only
    /// the type is checked here; ranges and the rules between parameters are
    /// [`TrackerParams::validate`]'s.
    pub fn set(&mut self, name: &str, value: &str) -> Result<(), TrackerError> {
        let decl = ParamDecl::find(name)
            .ok_or_else(|| TrackerError::UnknownParameter(name.to_string()))?;
        let v = decl.parse(value).ok_or_else(|| TrackerError::BadValue {
            name: name.to_string(),
            value: value.to_string(),
        })?;
        decl.set(self, v).map_err(|()| TrackerError::BadValue {
            name: name.to_string(),
            value: value.to_string(),
        })
    }

    /// Checks every parameter against its declared range, then the rules between parameters
    /// ([`RULES`]); the first problem is reported.
    pub fn validate(&self) -> Result<(), TrackerError> {
        for decl in PARAMS {
            let v = decl.get(self);
            if !decl.range.contains(v) {
                return Err(TrackerError::InvalidParameter {
                    name: decl.name,
                    value: v.as_f64(),
                    reason: "out of range",
                });
            }
        }
        for rule in RULES {
            if !(rule.holds)(self) {
                return Err(TrackerError::InvalidParameter {
                    name: rule.name,
                    value: ParamDecl::find(rule.name).map_or(f64::NAN, |d| d.get(self).as_f64()),
                    reason: rule.text,
                });
            }
        }
        Ok(())
    }
}

// ---------------------------------------------------------------------------------------------
// The declaration of every parameter: name, type, range and meaning, written once. The text
// setter (`TrackerParams::set`), the range checks of `validate`, the element's properties and
// its `tracker-params` fields, and the tables in docs/ are all generated from `PARAMS`.
//
// Adding a parameter is one line in `declare_params!` below:
//     "my-knob" => extensions.my_knob: f32 [0.0, 1.0], "What it does for the user", "paper ref";
// A name says what the parameter does; a parameter the paper names by a symbol gets that
// symbol as an alias, accepted when set but never listed or read back:
//     "sparsity" | "lambda" => lambda: f32 [0, 100], ...
// (the field must exist in `TrackerParams`; its default comes from `TrackerParams::preset`).
// Booleans and `Model` take no range. A rule that ties two parameters goes into `RULES`.
// ---------------------------------------------------------------------------------------------

/// A parameter value, as the declaration table moves it around.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum ParamValue {
    /// A real number.
    Float(f64),
    /// A count or a seed.
    Int(u64),
    /// A switch.
    Bool(bool),
    /// One of the names of [`ParamRange::Choice`].
    Choice(&'static str),
}

impl ParamValue {
    /// The value as a number (for error reports): booleans are 0/1, choices NaN.
    pub fn as_f64(self) -> f64 {
        match self {
            ParamValue::Float(v) => v,
            ParamValue::Int(v) => v as f64,
            ParamValue::Bool(b) => b as u8 as f64,
            ParamValue::Choice(_) => f64::NAN,
        }
    }
}

impl std::fmt::Display for ParamValue {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        match self {
            ParamValue::Float(v) => write!(f, "{v}"),
            ParamValue::Int(v) => write!(f, "{v}"),
            ParamValue::Bool(b) => write!(f, "{b}"),
            ParamValue::Choice(s) => f.write_str(s),
        }
    }
}

/// Type and bounds of a parameter (bounds inclusive; floats must also be finite).
#[derive(Debug, Clone, Copy, PartialEq)]
#[allow(missing_docs)] // min and max are the inclusive bounds
pub enum ParamRange {
    /// A finite real in `[min, max]`.
    Float { min: f64, max: f64 },
    /// A whole number in `[min, max]`.
    Int { min: u64, max: u64 },
    /// true or false.
    Bool,
    /// One of these names.
    Choice(&'static [&'static str]),
}

impl ParamRange {
    /// True when `v` has this type and lies within the bounds.
    pub fn contains(&self, v: ParamValue) -> bool {
        match (*self, v) {
            (ParamRange::Float { min, max }, ParamValue::Float(v)) => {
                v.is_finite() && v >= min && v <= max
            }
            (ParamRange::Int { min, max }, ParamValue::Int(v)) => v >= min && v <= max,
            (ParamRange::Bool, ParamValue::Bool(_)) => true,
            (ParamRange::Choice(names), ParamValue::Choice(s)) => names.contains(&s),
            _ => false,
        }
    }

    /// The rule in words, for messages and the docs: "0 – 100", "true or false", ...
    pub fn describe(&self) -> String {
        match self {
            ParamRange::Float { min, max } => format!("{min} – {max}"),
            ParamRange::Int { min, max } => format!("{min} – {max}"),
            ParamRange::Bool => "true or false".to_string(),
            ParamRange::Choice(names) => names.join(", "),
        }
    }

    /// Short type name: double, uint, uint64, bool, string.
    pub fn type_name(&self) -> &'static str {
        match self {
            ParamRange::Float { .. } => "double",
            ParamRange::Int { max, .. } if *max > u32::MAX as u64 => "uint64",
            ParamRange::Int { .. } => "uint",
            ParamRange::Bool => "bool",
            ParamRange::Choice(_) => "string",
        }
    }
}

/// One tracker parameter. See [`PARAMS`].
#[derive(Clone, Copy)]
pub struct ParamDecl {
    /// Kebab-case name: the `tracker-params` field, the element property (for those that have
    /// one) and the name of [`TrackerParams::set`].
    pub name: &'static str,
    /// The paper's symbol in ASCII (`lambda`, `r1`), accepted in place of `name` when set;
    /// empty when there is none.
    pub alias: &'static str,
    /// Type and bounds.
    pub range: ParamRange,
    /// What it does for the user, one sentence.
    pub doc: &'static str,
    /// Where it comes from in the paper (symbol, equation), empty when the paper has no such
    /// parameter.
    pub paper: &'static str,
    get: fn(&TrackerParams) -> ParamValue,
    set: fn(&mut TrackerParams, ParamValue) -> Result<(), ()>,
}

impl std::fmt::Debug for ParamDecl {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.debug_struct("ParamDecl")
            .field("name", &self.name)
            .field("range", &self.range)
            .finish()
    }
}

impl ParamDecl {
    /// The declaration named `name`, or whose [`alias`](Self::alias) `name` is.
    pub fn find(name: &str) -> Option<&'static ParamDecl> {
        PARAMS
            .iter()
            .find(|d| d.name == name || (!d.alias.is_empty() && d.alias == name))
    }

    /// The paper's symbol (`λ`, `r1`, `Np`): the first part of [`paper`](Self::paper) when it
    /// is a symbol, not a section or an equation.
    pub fn symbol(&self) -> Option<&'static str> {
        let first = self.paper.split(',').next()?.trim();
        (!first.is_empty() && !first.contains(' ')).then_some(first)
    }

    /// The parameter's value in `p`.
    pub fn get(&self, p: &TrackerParams) -> ParamValue {
        (self.get)(p)
    }

    /// Stores `v` (type-converted, not range-checked); `Err` if it does not fit the field.
    #[allow(clippy::result_unit_err)]
    pub fn set(&self, p: &mut TrackerParams, v: ParamValue) -> Result<(), ()> {
        (self.set)(p, v)
    }

    /// Reads text as this parameter's type ("0.5", "300", "true", "l1"); `None` if it is not.
    pub fn parse(&self, text: &str) -> Option<ParamValue> {
        let t = text.trim();
        match self.range {
            ParamRange::Float { .. } => t.parse().ok().map(ParamValue::Float),
            ParamRange::Int { .. } => t.parse().ok().map(ParamValue::Int),
            ParamRange::Bool => match t {
                "true" | "1" | "yes" => Some(ParamValue::Bool(true)),
                "false" | "0" | "no" => Some(ParamValue::Bool(false)),
                _ => None,
            },
            ParamRange::Choice(names) => names
                .iter()
                .find(|n| **n == t)
                .map(|n| ParamValue::Choice(n)),
        }
    }
}

/// How a field type travels through [`ParamValue`]; `RANGE` is its range kind, with the
/// bounds filled in by [`with_bounds`].
trait ParamField: Sized + Copy {
    const RANGE: ParamRange;
    fn to_param(self) -> ParamValue;
    fn from_param(v: ParamValue) -> Option<Self>;
}

const fn with_bounds(kind: ParamRange, min: f64, max: f64) -> ParamRange {
    match kind {
        ParamRange::Float { .. } => ParamRange::Float { min, max },
        ParamRange::Int { .. } => ParamRange::Int {
            min: min as u64,
            max: max as u64,
        },
        other => other,
    }
}

impl ParamField for f32 {
    const RANGE: ParamRange = ParamRange::Float { min: 0.0, max: 0.0 };
    fn to_param(self) -> ParamValue {
        // the f64 nearest the shortest decimal of the f32 (0.3, not 0.30000001192092896),
        // so defaults and read-back values print as they were written
        ParamValue::Float(self.to_string().parse().unwrap_or(self as f64))
    }
    fn from_param(v: ParamValue) -> Option<Self> {
        match v {
            ParamValue::Float(v) => Some(v as f32),
            ParamValue::Int(v) => Some(v as f32),
            _ => None,
        }
    }
}

macro_rules! int_field {
    ($($t:ty),*) => {$(
        impl ParamField for $t {
            const RANGE: ParamRange = ParamRange::Int { min: 0, max: 0 };
            fn to_param(self) -> ParamValue {
                ParamValue::Int(self as u64)
            }
            fn from_param(v: ParamValue) -> Option<Self> {
                match v {
                    ParamValue::Int(v) => v.try_into().ok(),
                    _ => None,
                }
            }
        }
    )*};
}
int_field!(usize, u32, u64);

impl ParamField for bool {
    const RANGE: ParamRange = ParamRange::Bool;
    fn to_param(self) -> ParamValue {
        ParamValue::Bool(self)
    }
    fn from_param(v: ParamValue) -> Option<Self> {
        match v {
            ParamValue::Bool(b) => Some(b),
            _ => None,
        }
    }
}

impl ParamField for Model {
    const RANGE: ParamRange = ParamRange::Choice(&MODEL_NAMES);
    fn to_param(self) -> ParamValue {
        ParamValue::Choice(self.name())
    }
    fn from_param(v: ParamValue) -> Option<Self> {
        match v {
            ParamValue::Choice(s) => Model::from_name(s),
            _ => None,
        }
    }
}

macro_rules! declare_params {
    ($($name:literal $(| $alias:literal)? => $($path:ident).+ : $ty:ty $([$min:expr, $max:expr])?, $doc:literal, $paper:literal;)*) => {
        /// Every tracker parameter, in the order of the docs/tracker-params.md table.
        pub static PARAMS: &[ParamDecl] = &[$(
            ParamDecl {
                name: $name,
                alias: declare_params!(@alias $($alias)?),
                range: declare_params!(@range $ty $(, $min, $max)?),
                doc: $doc,
                paper: $paper,
                get: |p| p.$($path).+.to_param(),
                set: |p, v| {
                    p.$($path).+ = <$ty as ParamField>::from_param(v).ok_or(())?;
                    Ok(())
                },
            },
        )*];
    };
    (@range $ty:ty, $min:expr, $max:expr) => { with_bounds(<$ty as ParamField>::RANGE, $min as f64, $max as f64) };
    (@range $ty:ty) => { <$ty as ParamField>::RANGE };
    (@alias $alias:literal) => { $alias };
    (@alias) => { "" };
}

declare_params! {
    // what to track with
    "model" => model: Model, "Appearance model: full = sparse coding with temporal consistency and occlusion handling; l1, temporal and occlusion leave parts out", "Models A (full), B (l1), C (temporal), D (occlusion), Sec. IV.H";
    "particles" => particles: usize [1, 100_000], "Candidate boxes scored per frame; more search better and cost time in proportion", "P, Table III";
    "threads" => threads: usize [0, 256], "Threads scoring the candidates; 0 = one per core, shared with other elements; results do not depend on it", "";
    "seed" => seed: u64 [0, u64::MAX], "Seed of the random numbers; the same seed on the same input gives the same boxes", "";
    "frame-interval" => frame_interval: f32 [0.1, 100], "Frames of a 30 frames/s video between two frames given to the tracker (3 at 10 frames/s): the candidates' changes of size and shape, the scale prior and the scale filter's limit grow with it. With the uav preset the element sets it for each buffer from the gap to the last tracked buffer's timestamp, or the caps' frame rate (30 / fps at 20 frames/s or less, else 1), unless given here", "";
    "template-size" => template_size: usize [4, 64], "Side in pixels of the patch the target is compared at; larger is finer and slower", "q = side²";
    "positive-templates" => positive_templates: usize [1, 64], "How many views of the target are remembered", "Np, Table III";
    "negative-templates" => negative_templates: usize [0, 64], "How many background patches around the target are compared against", "Nn, Table III";
    "sparsity" | "lambda" => lambda: f32 [0, 100], "Sparsity weight: higher explains a candidate with fewer templates", "λ, eq. 17";
    "temporal-weight" | "gamma" => gamma: f32 [0, 100], "Weight keeping the explanation of a candidate close to the previous frame's", "γ, eq. 9";
    "update-angle" | "tau" => tau_deg: f32 [0, 90], "A template is replaced when the result differs from the templates by more than this angle in degrees", "τ, eq. 28";
    "update-max-occlusion" | "xi" => xi: f32 [0, 1], "Templates are not updated when more than this fraction of the target is occluded", "ξ, Table III";
    "max-template-weight" | "omega" => omega: f32 [1e-6, 1], "Largest weight one template may have; max-template-weight x positive-templates must be at least 1", "ω, Table III";
    "positive-radius" | "r1" => r1: f32 [0, 1000], "Radius in pixels around the target where its views are sampled", "r1, eq. 3";
    "negative-inner-radius" | "r2" => r2: f32 [0, 1000], "Inner radius in pixels of the ring where background patches are sampled; below negative-outer-radius", "r2, eq. 5";
    "negative-outer-radius" | "r3" => r3: f32 [0, 1000], "Outer radius in pixels of the ring where background patches are sampled; above negative-inner-radius", "r3, eq. 5";
    "score-sharpness" | "beta" => beta: f32 [1e-6, 1e6], "Sharpness of the candidate scores: higher trusts the best candidate more", "β, eq. 26";
    "background-weight" | "kappa" => kappa: f32 [0, 100], "How much resembling the background counts against a candidate", "κ, eq. 26";
    // how the candidates move
    "motion-translation" => motion.translation: f32 [0, 1000], "Spread in pixels of the candidates' position from one frame to the next (a floor when motion-translation-rel is set)", "random walk, eq. 24";
    "motion-translation-rel" => motion.translation_rel: f32 [0, 10], "Position spread as a fraction of the target size sqrt(w x h): large targets move more pixels; 0 = off", "";
    "motion-scale" => motion.scale: f32 [0, 10], "Spread of the candidates' log scale per frame", "random walk, eq. 24";
    "motion-aspect" => motion.aspect: f32 [0, 10], "Spread of the candidates' log aspect ratio per frame", "random walk, eq. 24";
    "motion-rotation" => motion.rotation: f32 [0, 10], "Spread of the candidates' rotation per frame, radians", "random walk, eq. 24";
    "motion-skew" => motion.skew: f32 [0, 10], "Spread of the candidates' skew per frame", "random walk, eq. 24";
    // the solver
    "apg-max-iters" => apg_max_iters: usize [1, 100_000], "Iteration cap of the sparse-coding solver (APG); with exact-coding it only bounds the confidence's solve", "Algorithm 1";
    "apg-tol" => apg_tol: f32 [0, 1], "The sparse-coding solver stops when a step changes the solution by less than this fraction", "Algorithm 1";
    "occlusion-rounds" => occlusion_rounds: usize [1, 100], "Rounds of alternating sparse coding and occlusion mask per candidate", "Algorithm 3, lines 8-12";
    "occlusion-smoothness" => occlusion_smoothness: f32 [0, 100], "How strongly the occlusion mask prefers contiguous regions, relative to its threshold", "ς, eq. 23";
    "occlusion-candidates" => occlusion_candidates: usize [0, 100_000], "Occlusion handling runs only for this many most likely candidates; 0 = all of them (slow)", "";
    "antialias" => antialias: bool, "Average the picture down before comparing boxes much larger than the template, so fine texture does not alias", "";
    // loss handling
    "min-size" => min_box_size: f32 [1, 65536], "Smallest box side in pixels accepted as a target or reported as tracked", "";
    "lost-confidence" => lost_confidence: f32 [0, 1], "Confidence below which a frame counts towards losing the target (a floor under lost-relative)", "";
    "lost-frames" => lost_frames: u32 [1, 100_000], "Consecutive low-confidence frames before the target is reported lost", "";
    "lost-relative" => lost_relative: f32 [0, 1], "Loss threshold as a fraction of the target's typical confidence so far; 0 = lost-confidence only", "";
    "reacquire-confidence" => reacquire_confidence: f32 [0, 1], "Confidence at which a lost target counts as found again (at least the loss threshold + 0.1)", "";
    // extensions beyond the paper (all off in the paper preset)
    "velocity-gain" => extensions.velocity_gain: f32 [0, 1], "Predict the next position from the smoothed velocity, with this smoothing gain; 0 = off", "";
    "wide-fraction" => extensions.wide_fraction: f32 [0, 1], "Fraction of the candidates searching a wider area, to catch sudden jumps; 0 = off", "";
    "wide-factor" => extensions.wide_factor: f32 [1, 100], "How much wider the wide candidates search", "";
    "wide-after" => extensions.wide_after: u32 [0, 100_000], "Search wide only after this many low-confidence frames (and while lost); 0 = on every frame", "";
    "lost-widen" => extensions.lost_widen: f32 [1, 100], "Search area multiplier while the target is lost; 1 = off", "";
    "freeze-when-lost" => extensions.freeze_when_lost: bool, "Do not learn new views of the target while its confidence is low, so an occluder is never learnt", "";
    "relative-radii" => extensions.relative_radii: bool, "Scale positive-radius and the negative ring's radii with the size of the initial box (relative to 32 px)", "";
    "positive-radius-fraction" | "r1-fraction" => extensions.r1_fraction: f32 [0, 10], "Sample the target's initial views within at most this fraction of its smaller side (positive-radius still caps it), so a small target's views are not shifted by a third of its size; 0 = positive-radius alone", "";
    "estimate-top" => extensions.estimate_top: usize [0, 100_000], "Report the weighted mean of the best N candidates instead of the best one; 0 = the best; at most particles", "";
    "scale-prior" => extensions.scale_prior: f32 [0, 10], "Damps scale changes: spread of the expected log-scale change per frame; 0 = off", "";
    "refine-particles" => extensions.refine_particles: usize [0, 100_000], "Candidates of a second, finer search around the best one; 0 = off", "";
    "position-prior" => extensions.position_prior: f32 [0, 1000], "Prefers candidates near the predicted position: spread in units of the position spread; 0 = off", "";
    "structure-weight" => extensions.structure_weight: f32 [0, 100], "Weight of a term that rejects flat, featureless candidates; 0 = off", "";
    // added for real UAV video
    "camera-motion" => extensions.camera_motion: bool, "Follow the camera: estimate the global shift between frames and move the search with it", "";
    "camera-follow" => extensions.camera_follow: bool, "With camera-motion: predict with the scene's or the picture's motion, whichever predicted recent frames better, so a camera that follows its target is not compensated", "";
    "cf-weight" => extensions.cf_weight: f32 [0, 1000], "Weight of the correlation filter (gradient features, discriminative) in the candidate scores; 0 = no filter, no re-detection", "";
    "cf-proposal" => extensions.cf_proposal: f32 [0, 1], "Fraction of the candidates placed at the correlation filter's peak when the filter is sure", "";
    "cf-position" => extensions.cf_position: f32 [0, 1], "Where the correlation filter is sure and no pixel of the result is occluded, move the reported centre this far from the candidates' best towards the filter's peak; 0 = the candidates' best, 1 = the peak", "";
    "cf-learning-rate" => extensions.cf_learning_rate: f32 [0, 1], "How fast the correlation filter follows appearance changes", "";
    "cf-padding" => extensions.cf_padding: f32 [1.5, 10], "Correlation filter search window side over the target size", "";
    "colour" => extensions.colour: bool, "The correlation filter also sees colour (each cell's mean Cb and Cr) on frames with chroma; grey and infrared frames keep the grey features", "";
    "cf-cells" => extensions.cf_cells: usize [8, 128], "Feature cells per side of the correlation filter's window (finer is slower)", "";
    "cf-min-psr" => extensions.cf_min_psr: f32 [0, 1000], "Peak-to-sidelobe ratio below which the correlation filter is never trusted", "";
    "cf-relative-psr" => extensions.cf_relative_psr: f32 [0, 1], "The correlation filter is trusted above this fraction of its typical peak-to-sidelobe ratio; 0 = the floor only", "";
    "scale-filter" => extensions.scale_filter: bool, "Estimate scale with a separate 1-D scale filter instead of the candidates' scale", "";
    "scale-filter-limit" => extensions.scale_filter_limit: f32 [1, 2], "Largest scale change per frame the scale filter may make, as a factor (1.02 = 2 %)", "";
    "scale-filter-min-size" => extensions.scale_filter_min_size: f32 [0, 10000], "The scale filter decides only on targets whose sides are all at least this many pixels", "";
    "scale-filter-margin" => extensions.scale_filter_margin: f32 [0, 1], "The scale filter's size is taken only when the sparse confidence there is at most this much below that at the particles' size; 1 = always", "";
    "redetect" => extensions.redetect: bool, "While lost, search the whole frame with the correlation filter and reacquire where both models agree", "";
    "redetect-unsure" => extensions.redetect_unsure: u32 [0, 100_000], "While tracking, search as when lost after this many frames in a row on which the correlation filter is not sure, and move where both models score better; 0 = only while lost", "";
    "redetect-confirm" => extensions.redetect_confirm: bool, "With redetect-unsure: move only to a candidate that holds on the next frame, where no better one was found elsewhere", "";
    "redetect-reconstruct" => extensions.redetect_reconstruct: bool, "With redetect: move only to a candidate that the target's templates reconstruct at least as well as the current position", "";
    "rival-margin" => extensions.rival_margin: f32 [0, 1], "While tracking on a weaker peak than usual, move to a second peak of the correlation filter that the sparse model scores this much higher (the filter learnt an occluder); 0 = off", "";
    "coast-below" => extensions.coast_below: f32 [0, 1], "Coast through occlusion and exit: on a frame that counts towards loss, below this fraction of the recent confidence (a sudden drop) the target moves on by its predicted motion instead of the best candidate; 0 = off", "";
    "coast-frames" => extensions.coast_frames: u32 [0, 100_000], "At most this many coasted frames in a row", "";
    "exact-coding" => extensions.exact_coding: bool, "Solve each candidate's sparse code exactly, by an active set, instead of by at most apg-max-iters solver steps: the largest part of a frame becomes a small one", "eq. 17";
    "coding-ridge" => extensions.coding_ridge: f32 [0, 10], "With exact-coding: weight of a ridge term on the sparse code, the shrinkage that stopping the solver early gave; 0 = the paper's problem as printed", "";
}

/// A rule that ties two parameters together, checked by [`TrackerParams::validate`] after the
/// ranges; `name` is the parameter reported when it fails.
pub struct ParamRule {
    /// The parameter named in the refusal.
    pub name: &'static str,
    /// The other parameter of the rule.
    pub other: &'static str,
    /// The rule, as the core's error states it: `says(name, other)`.
    pub text: &'static str,
    /// The rule in words, given how to write each side (`"estimate-top=50"`, `"particles
    /// (10)"`): so a refusal can name both parameters and their values.
    pub says: fn(&str, &str) -> String,
    /// True when `p` keeps the rule.
    pub holds: fn(&TrackerParams) -> bool,
}

impl ParamRule {
    /// The broken rule with both values: "estimate-top=50 must be at most particles (10)".
    pub fn explain(&self, p: &TrackerParams) -> String {
        let value = |n: &str| ParamDecl::find(n).map_or(f64::NAN, |d| d.get(p).as_f64()) as f32;
        (self.says)(
            &format!("{}={}", self.name, value(self.name)),
            &format!("{} ({})", self.other, value(self.other)),
        )
    }
}

/// Every rule, checked in order.
pub static RULES: &[ParamRule] = &[
    ParamRule {
        name: "negative-outer-radius",
        other: "negative-inner-radius",
        text: "negative-outer-radius must exceed negative-inner-radius",
        says: |a, b| format!("{a} must exceed {b}"),
        holds: |p| p.r3 > p.r2,
    },
    ParamRule {
        name: "max-template-weight",
        other: "positive-templates",
        text: "max-template-weight times positive-templates must be at least 1 (the template weights sum to 1)",
        says: |a, b| format!("{a} times {b} must be at least 1 (the template weights sum to 1)"),
        holds: |p| p.omega * (p.positive_templates as f32) >= 1.0 - 1e-6,
    },
    ParamRule {
        name: "estimate-top",
        other: "particles",
        text: "estimate-top must be at most particles",
        says: |a, b| format!("{a} must be at most {b}"),
        holds: |p| p.extensions.estimate_top <= p.particles,
    },
];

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
            ("sparsity", Box::new(|p| p.lambda = -1.0)),
            ("temporal-weight", Box::new(|p| p.gamma = f32::NAN)),
            ("update-angle", Box::new(|p| p.tau_deg = 91.0)),
            ("update-max-occlusion", Box::new(|p| p.xi = 1.5)),
            ("max-template-weight", Box::new(|p| p.omega = 0.0)),
            ("max-template-weight", Box::new(|p| p.omega = 0.05)),
            ("negative-outer-radius", Box::new(|p| p.r3 = 8.0)),
            ("positive-templates", Box::new(|p| p.positive_templates = 0)),
            ("score-sharpness", Box::new(|p| p.beta = 0.0)),
            ("background-weight", Box::new(|p| p.kappa = -0.1)),
            ("template-size", Box::new(|p| p.template_size = 2)),
            ("motion-scale", Box::new(|p| p.motion.scale = -1.0)),
            ("sparsity", Box::new(|p| p.lambda = f32::INFINITY)),
            (
                "estimate-top",
                Box::new(|p| p.extensions.estimate_top = 601),
            ),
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

    #[test]
    fn every_declared_parameter_round_trips_and_both_presets_are_in_range() {
        for preset in Preset::ALL {
            let p = TrackerParams::preset(preset);
            p.validate().unwrap();
            for d in PARAMS {
                let v = d.get(&p);
                assert!(d.range.contains(v), "{preset:?} {}: {v}", d.name);
                // the text setter reads what Display writes, into the same field
                let mut q = TrackerParams::preset(preset);
                q.set(d.name, &v.to_string()).unwrap();
                assert_eq!(q, p, "{}", d.name);
                assert!(!d.doc.is_empty() && !d.doc.contains("eq."), "{}", d.name);
            }
        }
        // names and aliases together are unique, so an alias never shadows a name
        let mut names: Vec<_> = PARAMS
            .iter()
            .flat_map(|d| [d.name, d.alias])
            .filter(|n| !n.is_empty())
            .collect();
        let n = names.len();
        names.sort_unstable();
        names.dedup();
        assert_eq!(names.len(), n, "duplicate names");
        for r in RULES {
            assert_eq!(ParamDecl::find(r.name).map(|d| d.name), Some(r.name));
            assert_eq!(ParamDecl::find(r.other).map(|d| d.name), Some(r.other));
            assert_eq!((r.says)(r.name, r.other), r.text);
        }
        for m in Model::ALL {
            assert_eq!(Model::from_name(m.name()), Some(m));
        }
    }

    #[test]
    fn values_outside_the_declared_range_are_refused_by_validate() {
        for d in PARAMS {
            let bad = match d.range {
                ParamRange::Float { max, .. } => ParamValue::Float(max * 2.0 + 1.0),
                ParamRange::Int { max, .. } if max < u32::MAX as u64 => ParamValue::Int(max + 1),
                _ => continue,
            };
            let mut p = TrackerParams::default();
            d.set(&mut p, bad).unwrap();
            match p.validate() {
                Err(TrackerError::InvalidParameter { name, .. }) => assert_eq!(name, d.name),
                other => panic!("{}: {other:?}", d.name),
            }
            let mut p = TrackerParams::default();
            if let ParamRange::Float { .. } = d.range {
                d.set(&mut p, ParamValue::Float(f64::NAN)).unwrap();
                assert!(p.validate().is_err(), "{}: NaN accepted", d.name);
            }
        }
    }

    #[test]
    fn paper_symbols_are_aliases_of_descriptive_names() {
        // each of the paper's symbols sets the field its descriptive name sets
        for (alias, name, value) in [
            ("lambda", "sparsity", "0.01"),
            ("gamma", "temporal-weight", "0.5"),
            ("tau", "update-angle", "30"),
            ("xi", "update-max-occlusion", "0.2"),
            ("omega", "max-template-weight", "0.5"),
            ("r1", "positive-radius", "3"),
            ("r2", "negative-inner-radius", "9"),
            ("r3", "negative-outer-radius", "25"),
            ("beta", "score-sharpness", "20"),
            ("kappa", "background-weight", "0.5"),
            ("r1-fraction", "positive-radius-fraction", "0.3"),
        ] {
            let d = ParamDecl::find(alias).unwrap();
            assert_eq!((d.name, d.alias), (name, alias));
            let (mut by_alias, mut by_name) = (TrackerParams::default(), TrackerParams::default());
            by_alias.set(alias, value).unwrap();
            by_name.set(name, value).unwrap();
            assert_eq!(by_alias, by_name, "{alias}");
            assert_ne!(by_alias, TrackerParams::default(), "{alias} set nothing");
        }
        // no name is a Greek letter or a letter and a number ("r1", "r1-fraction")
        let greek = [
            "alpha", "beta", "gamma", "delta", "epsilon", "eta", "theta", "kappa", "lambda", "mu",
            "nu", "xi", "rho", "sigma", "tau", "phi", "psi", "omega",
        ];
        for d in PARAMS {
            let head = d.name.split('-').next().unwrap();
            let letter_number = head.len() <= 3 && head.chars().skip(1).all(|c| c.is_ascii_digit());
            assert!(!greek.contains(&head) && !letter_number, "{}", d.name);
        }
        assert_eq!(ParamDecl::find("sparsity").unwrap().symbol(), Some("λ"));
        assert_eq!(
            ParamDecl::find("positive-radius").unwrap().symbol(),
            Some("r1")
        );
        assert_eq!(ParamDecl::find("motion-scale").unwrap().symbol(), None);
        assert_eq!(ParamDecl::find("exact-coding").unwrap().symbol(), None);
    }

    #[test]
    fn a_broken_rule_names_both_parameters_and_their_values() {
        let mut p = TrackerParams {
            particles: 10,
            ..TrackerParams::default()
        };
        p.extensions.estimate_top = 50;
        let rule = RULES.iter().find(|r| !(r.holds)(&p)).unwrap();
        assert_eq!(
            rule.explain(&p),
            "estimate-top=50 must be at most particles (10)"
        );
        match p.validate() {
            Err(TrackerError::InvalidParameter {
                name,
                value,
                reason,
            }) => {
                assert_eq!((name, value, reason), ("estimate-top", 50.0, rule.text))
            }
            other => panic!("{other:?}"),
        }
        let p = TrackerParams {
            r2: 40.0,
            r3: 20.0,
            ..TrackerParams::default()
        };
        let rule = RULES.iter().find(|r| !(r.holds)(&p)).unwrap();
        assert_eq!(
            rule.explain(&p),
            "negative-outer-radius=20 must exceed negative-inner-radius (40)"
        );
    }
}
