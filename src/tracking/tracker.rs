// SPDX-License-Identifier: MIT OR Apache-2.0
//! The tracker of Algorithm 3: one [`Tracker`] per target, fed one frame at a time.

use std::sync::{Arc, Mutex};
use std::time::{Duration, Instant};

use rayon::prelude::*;

use super::camera_motion::{CameraMotion, GlobalShift};
use super::coast::{Coast, Observation};
use super::coding::{code_candidate, Coding, CodingOptions, CodingScratch};
use super::correlation::{CorrelationFilter, FilterConfig, Response};
use super::dictionary::Dictionary;
use super::error::TrackerError;
use super::features::Pyramid;
use super::follow::MotionSelect;
use super::geometry::{BBox, Pose};
use super::image::{decimation_factor, warp_patch, LumaView, Plane};
use super::params::{Extensions, ParamDecl, ParamValue, TrackerParams};
use super::particles::{log_likelihood, ParticleSet};
use super::per_thread::PerThread;
use super::redetect::{Hold, Redetector, CANDIDATES, FACTOR};
use super::rng::TrackerRng;
use super::scale::ScaleFilter;
use super::update::{update_templates, UpdateRule};

/// Scales and their ratio searched by the scale filter (DSST's 33 scales of 2 %).
const SCALES: usize = 33;
const SCALE_STEP: f32 = 1.02;
/// Second peaks of the filter's window that extension `rival_margin` checks.
const RIVALS: usize = 3;

/// Frames smaller than this on either side are refused.
pub const MIN_FRAME_SIDE: usize = 8;

/// Whether the tracker believes it sees the target.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum TrackState {
    /// Confidence is above the loss threshold (or has not stayed below it long enough).
    Tracking,
    /// Confidence stayed below the loss threshold for `lost_frames` frames, or the box left
    /// the frame. The loss threshold is `max(lost_confidence, lost_relative · typical)`, where
    /// `typical` is a running mean of the confidence while tracking (targets differ: a car
    /// under changing light scores 0.4-0.7, a jogger 0.7-0.85). Lost ends when confidence
    /// reaches `max(reacquire_confidence, threshold + 0.1)`.
    Lost,
}

/// Time spent in each part of a step (wall-clock; the particle parts are summed over threads,
/// and the camera estimate runs beside the plane and the pyramid, so the parts can add up to
/// more than `total`).
#[derive(Debug, Clone, Copy, Default, PartialEq)]
pub struct StepProfile {
    /// Decimating the frame and drawing the particles.
    pub prepare: Duration,
    /// Warping the candidate patches.
    pub warp: Duration,
    /// The sparse-coding solves.
    pub apg: Duration,
    /// The occlusion masks (residuals and min-cuts).
    pub graph_cut: Duration,
    /// Scoring and choosing the result, the parts above excluded.
    pub likelihood: Duration,
    /// Template update and negative resampling.
    pub update: Duration,
    /// Extension: the camera-motion estimate.
    pub camera: Duration,
    /// Extension: the correlation filter (pyramid, detection and training).
    pub cf: Duration,
    /// Extension: the scale filter.
    pub scale: Duration,
    /// The whole step.
    pub total: Duration,
    /// APG iterations summed over the candidates coded.
    pub apg_iterations: u64,
    /// α/S rounds summed over the candidates coded.
    pub rounds: u64,
    /// Candidates coded.
    pub candidates: u64,
}

impl StepProfile {
    /// Adds the coded candidates' times and iteration counts.
    fn count_all(&mut self, coded: &[Candidate]) {
        for c in coded {
            self.warp += c.warp;
            self.apg += c.coding.apg_time;
            self.graph_cut += c.coding.cut_time;
            self.apg_iterations += c.coding.apg_iterations as u64;
            self.rounds += c.coding.rounds as u64;
            self.candidates += 1;
        }
    }
}

impl std::ops::AddAssign for StepProfile {
    fn add_assign(&mut self, o: Self) {
        self.prepare += o.prepare;
        self.warp += o.warp;
        self.apg += o.apg;
        self.graph_cut += o.graph_cut;
        self.likelihood += o.likelihood;
        self.update += o.update;
        self.camera += o.camera;
        self.cf += o.cf;
        self.scale += o.scale;
        self.total += o.total;
        self.apg_iterations += o.apg_iterations;
        self.rounds += o.rounds;
        self.candidates += o.candidates;
    }
}

/// The estimate for one frame.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct TrackOutput {
    /// 1 for the initialisation frame.
    pub frame: u64,
    /// Axis-aligned box in frame pixels, clamped to the frame.
    pub bbox: BBox,
    /// The MAP particle's affine state.
    pub pose: Pose,
    /// In [0, 1], see [`Tracker::confidence`].
    pub confidence: f32,
    /// Occluded fraction of the result's template, ones(S) / q.
    pub occlusion: f32,
    /// A positive template was replaced this frame.
    pub templates_updated: bool,
    /// Tracking or lost after this frame.
    pub state: TrackState,
    /// The result's reconstruction error over the positive templates, ε_p (eq. 26).
    pub eps_p: f32,
    /// The result's reconstruction error over the negative templates, ε_n (eq. 26).
    pub eps_n: f32,
    /// Peak-to-sidelobe ratio of the correlation filter this frame (0 without one).
    pub cf_psr: f32,
    /// The global shift applied for camera motion this frame, frame pixels (none while the
    /// picture's predictor leads, extension `camera_follow`).
    pub camera_shift: (f32, f32),
    /// Re-detection moved the track this frame while it was still tracking (extension
    /// `redetect_unsure`): the box jumped to a verified peak elsewhere instead of following
    /// the local search. Never set while lost (that is a reacquisition).
    pub relocated: bool,
    /// Where the step's time went.
    pub profile: StepProfile,
}

/// One target's tracker (Algorithm 3): built on the first frame and its box by
/// [`Tracker::new`], then [`Tracker::step`] once per frame.
pub struct Tracker {
    params: TrackerParams,
    w0: f32,
    h0: f32,
    frame_w: usize,
    frame_h: usize,
    pose: Pose,
    particles: ParticleSet,
    dict: Dictionary,
    rng: TrackerRng,
    /// α of the previous result; `None` until frame 2 has run (temporal term off in frame 2).
    alpha0: Option<Vec<f32>>,
    /// Cleared right after a positive-template update (§III.A.2, special case 2).
    temporal_next: bool,
    frame: u64,
    plane: Plane,
    /// Shared: the element builds one pool per element and hands it to every tracker it
    /// starts (a pool per re-initialisation cost thread start-ups on every re-target).
    pool: Option<Arc<rayon::ThreadPool>>,
    state: TrackState,
    low_frames: u32,
    /// Consecutive frames the sparse model doubted (confidence below the loss threshold),
    /// whatever the correlation filter said.
    doubt_frames: u32,
    /// Consecutive tracked frames on which the correlation filter's peak was not trusted
    /// (extension `redetect_unsure`).
    unsure_frames: u32,
    /// Running mean of the confidence over tracked frames.
    typical_confidence: f32,
    log_w: Vec<f32>,
    /// The smoothed centre velocity (extension `velocity_gain`): in the scene, and in the
    /// picture for extension `camera_follow`, whose predictor leads.
    motion: MotionSelect,
    /// r1, r2, r3 after the optional scaling with the target size.
    radii: (f32, f32, f32),
    /// Occlusion mask S of the last result, template grid, row-major.
    mask: Vec<bool>,
    /// Extension `camera_motion`.
    camera: CameraMotion,
    /// Extension `coast_below`.
    coast: Coast,
    /// Extension `cf_weight`: the filter and the pyramid its windows are sampled from.
    cf: Option<CorrelationFilter>,
    pyramid: Pyramid,
    /// Extension `scale_filter` (needs the pyramid, so only with the correlation filter).
    scale_filter: Option<ScaleFilter>,
    /// Extension `redetect`.
    redetector: Redetector,
    /// Running mean of the filter's PSR on confident frames (0 before the first).
    typical_psr: f32,
    /// Coding scratch, one slot per thread of the pool that scores the particles, kept from
    /// frame to frame so the particle loop allocates nothing in the steady state.
    scratch: PerThread<CodingScratch>,
    /// The same for coding the result, kept between frames (taken out while a step runs).
    result_scratch: Option<CodingScratch>,
    /// Buffers of [`Tracker::confidence`] (behind a lock because it takes `&self`).
    confidence_scratch: Mutex<ConfidenceScratch>,
    /// The patch of [`Tracker::confidence_at`], kept between calls.
    probe_patch: Vec<f32>,
}

/// Buffers of one confidence computation.
#[derive(Default)]
struct ConfidenceScratch {
    gram: Vec<f32>,
    corr: Vec<f32>,
    norm: Vec<f32>,
    alpha: Vec<f32>,
    rec: Vec<f32>,
    apg: super::apg::ApgScratch,
}

impl std::fmt::Debug for Tracker {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.debug_struct("Tracker")
            .field("frame", &self.frame)
            .field("pose", &self.pose)
            .field("state", &self.state)
            .finish()
    }
}

impl Tracker {
    /// Checks `init` against the frame: it must be finite, overlap the frame, and keep at least
    /// `min_box_size` on both sides once clamped. Returns the clamped box.
    pub fn validate_box(
        params: &TrackerParams,
        width: usize,
        height: usize,
        init: BBox,
    ) -> Result<BBox, TrackerError> {
        if width < MIN_FRAME_SIDE || height < MIN_FRAME_SIDE {
            return Err(TrackerError::FrameTooSmall {
                width,
                height,
                min: MIN_FRAME_SIDE,
            });
        }
        let outside = TrackerError::BoxOutsideFrame {
            x: init.x,
            y: init.y,
            w: init.w,
            h: init.h,
            frame_w: width,
            frame_h: height,
        };
        if !init.is_finite() {
            return Err(outside);
        }
        if init.w < params.min_box_size || init.h < params.min_box_size {
            return Err(TrackerError::BoxTooSmall {
                w: init.w,
                h: init.h,
                min: params.min_box_size,
            });
        }
        let c = init.clamp_to(width as f32, height as f32);
        if c.w <= 0.0 || c.h <= 0.0 {
            return Err(outside);
        }
        if c.w < params.min_box_size || c.h < params.min_box_size {
            return Err(TrackerError::BoxTooSmall {
                w: c.w,
                h: c.h,
                min: params.min_box_size,
            });
        }
        Ok(c)
    }

    /// Initialises on `frame` with the target in `init` (Algorithm 3, lines 1-2), with a pool
    /// of `params.threads` workers of its own (0: rayon's current pool). When that pool cannot
    /// be started the tracker runs on rayon's current pool, with the same boxes; the element
    /// builds its pool once with [`build_pool`] and passes it to [`Tracker::with_pool`].
    pub fn new(
        params: TrackerParams,
        frame: &LumaView<'_>,
        init: BBox,
    ) -> Result<Self, TrackerError> {
        params.validate()?;
        let pool = if params.threads > 0 {
            build_pool(params.threads).ok().map(Arc::new)
        } else {
            None
        };
        Self::with_pool(params, frame, init, pool)
    }

    /// [`new`](Self::new) on a given pool (`None` = rayon's current pool) instead of one built
    /// for this tracker from `params.threads`: the boxes are the same on any pool.
    pub fn with_pool(
        params: TrackerParams,
        frame: &LumaView<'_>,
        init: BBox,
        pool: Option<Arc<rayon::ThreadPool>>,
    ) -> Result<Self, TrackerError> {
        params.validate()?;
        let init = Self::validate_box(&params, frame.width(), frame.height(), init)?;
        let mut rng = TrackerRng::new(params.seed);
        let state = Pose::from_box(&init);
        let radii = initial_radii(&params, &init);
        let mut plane = Plane::default();
        let factor = if params.antialias {
            decimation_factor(init.w, init.h, params.template_size)
        } else {
            1
        };
        Plane::decimate(frame, factor, &mut plane);
        let dict = Dictionary::new(
            &plane,
            &state,
            init.w,
            init.h,
            params.template_size,
            params.positive_templates,
            params.negative_templates,
            radii.0,
            radii.1,
            radii.2,
            &mut rng,
        );
        let ext = params.extensions;
        let mut camera = CameraMotion::new();
        if ext.camera_motion {
            camera.estimate(frame);
        }
        let Filters {
            cf,
            pyramid,
            scale_filter,
        } = Filters::initial(&ext, frame, init, pool.as_deref());
        Ok(Tracker {
            camera,
            coast: Coast::default(),
            cf,
            pyramid,
            scale_filter,
            redetector: Redetector::default(),
            typical_psr: 0.0,
            particles: ParticleSet::new(state, params.particles),
            w0: init.w,
            h0: init.h,
            frame_w: frame.width(),
            frame_h: frame.height(),
            pose: state,
            dict,
            rng,
            alpha0: None,
            temporal_next: false,
            frame: 1,
            plane,
            pool,
            state: TrackState::Tracking,
            low_frames: 0,
            doubt_frames: 0,
            unsure_frames: 0,
            typical_confidence: 1.0,
            log_w: Vec::with_capacity(params.particles),
            motion: MotionSelect::default(),
            radii,
            mask: vec![false; params.template_size * params.template_size],
            scratch: PerThread::new(),
            result_scratch: None,
            confidence_scratch: Mutex::default(),
            probe_patch: Vec::new(),
            params,
        })
    }

    /// The parameters it was built with.
    pub fn params(&self) -> &TrackerParams {
        &self.params
    }

    /// Frames seen, the initial one included.
    pub fn frame_index(&self) -> u64 {
        self.frame
    }

    /// Width and height of the last frame.
    pub fn frame_size(&self) -> (usize, usize) {
        (self.frame_w, self.frame_h)
    }

    /// The current affine state.
    pub fn pose(&self) -> Pose {
        self.pose
    }

    /// Tracking or lost.
    pub fn state(&self) -> TrackState {
        self.state
    }

    /// The current box, unclamped.
    pub fn bbox(&self) -> BBox {
        self.pose.to_box(self.w0, self.h0)
    }

    /// The occlusion mask S of the last result on the `side x side` template grid (row-major),
    /// and `side`.
    pub fn occlusion_mask(&self) -> (&[bool], usize) {
        (&self.mask, self.dict.side)
    }

    /// The occluded template cells of the last result as frame-pixel boxes (the axis-aligned
    /// box split into `side x side` cells; rotation and skew are ignored), for drawing.
    pub fn occluded_cells(&self) -> Vec<BBox> {
        let b = self.bbox();
        let side = self.dict.side;
        let (cw, ch) = (b.w / side as f32, b.h / side as f32);
        self.mask
            .iter()
            .enumerate()
            .filter(|(_, &m)| m)
            .map(|(i, _)| {
                let (cx, cy) = ((i % side) as f32, (i / side) as f32);
                BBox::new(b.x + cx * cw, b.y + cy * ch, cw, ch)
            })
            .collect()
    }

    /// The output for the initialisation frame (reports the initial box).
    pub fn initial_output(&self) -> TrackOutput {
        TrackOutput {
            frame: self.frame,
            bbox: self.bbox(),
            pose: self.pose,
            confidence: 1.0,
            occlusion: 0.0,
            templates_updated: false,
            state: TrackState::Tracking,
            eps_p: 0.0,
            eps_n: 0.0,
            cf_psr: 0.0,
            camera_shift: (0.0, 0.0),
            relocated: false,
            profile: StepProfile::default(),
        }
    }

    /// Confidence of a result patch `y` (occluded pixels in `mask` left out): the zero-mean
    /// normalised correlation between `y` and its best non-negative reconstruction from the
    /// positive templates alone, clamped to [0, 1].
    ///
    /// Why not the likelihood of eq. 26 itself: its scale moves with the negative templates,
    /// which are redrawn every frame, so ε_p − κ ε_n of a well-tracked target drifts by more
    /// than the gap between target and background (measured on Car4). The positive-only
    /// reconstruction is the likelihood's ε_p term with the background removed; correlating
    /// after removing the mean makes it insensitive to the brightness offset that unit-L2
    /// patches keep.
    pub fn confidence(&self, y: &[f32], mask: &[bool]) -> f32 {
        let d = &self.dict;
        let (n, np) = (d.n(), d.np);
        // the buffers are kept between calls (several a frame: the result, the scale filter's
        // verification, re-detection); a poisoned lock only means an earlier call panicked
        // mid-way, and every buffer is rewritten before use
        let mut guard = self
            .confidence_scratch
            .lock()
            .unwrap_or_else(|e| e.into_inner());
        let ConfidenceScratch {
            gram,
            corr,
            norm,
            alpha,
            rec,
            apg,
        } = &mut *guard;
        gram.clear();
        for i in 0..np {
            gram.extend_from_slice(&d.gram[i * n..i * n + np]);
        }
        corr.clear();
        corr.resize(np, 0.0);
        super::apg::dots(&d.atoms, y, corr);
        let gram_norm = super::apg::spectral_norm(gram, np, norm);
        let problem = super::apg::ApgProblem {
            gram,
            corr,
            ctc: 1.0,
            gram_norm,
            lambda: self.params.lambda,
            gamma: 0.0,
            alpha0: &[],
        };
        alpha.clear();
        alpha.resize(np, 0.0);
        super::apg::solve(
            &problem,
            self.params.apg_max_iters,
            self.params.apg_tol,
            alpha,
            apg,
        );
        rec.clear();
        rec.resize(d.q, 0.0);
        for (k, &a) in alpha.iter().enumerate() {
            for (r, v) in rec.iter_mut().zip(d.atom(k)) {
                *r += a * v;
            }
        }
        let c = zncc(y, rec, mask);
        if c.is_finite() {
            c.clamp(0.0, 1.0)
        } else {
            0.0
        }
    }

    /// [`Tracker::confidence`] of the patch of `pose` in this frame, nothing masked: how a
    /// candidate that is not a particle (a re-detection peak, the scale filter's size) is
    /// checked against the sparse model.
    fn confidence_at(&mut self, pose: &Pose) -> f32 {
        let mut y = std::mem::take(&mut self.probe_patch);
        y.resize(self.dict.q, 0.0);
        warp_patch(&self.plane, pose, self.w0, self.h0, self.dict.side, &mut y);
        let c = self.confidence(&y, &[]);
        self.probe_patch = y;
        c
    }

    fn coding_options(&self, occlusion: bool) -> CodingOptions {
        let p = &self.params;
        let temporal = p.model.uses_temporal() && self.alpha0.is_some() && self.temporal_next;
        CodingOptions {
            lambda: p.lambda,
            gamma: if temporal { p.gamma } else { 0.0 },
            occlusion,
            rounds: p.occlusion_rounds,
            smoothness: p.occlusion_smoothness,
            apg_max_iters: p.apg_max_iters,
            apg_tol: p.apg_tol,
            exact: p.extensions.exact_coding,
            ridge: p.extensions.coding_ridge,
        }
    }

    /// Sets [`TrackerParams::frame_interval`] for the frames from the next one on: the
    /// time since the previous frame, in 30 frames/s frames (see
    /// [`frame_interval_for_gap`](super::params::frame_interval_for_gap)). A value outside
    /// the parameter's range (or not a number) is ignored and returns false.
    pub fn set_frame_interval(&mut self, interval: f32) -> bool {
        let ok = Self::valid_frame_interval(interval);
        if ok {
            self.params.frame_interval = interval;
        }
        ok
    }

    /// True for a [`TrackerParams::frame_interval`] in the range `frame-interval` is declared
    /// with (the one `validate` checks).
    pub fn valid_frame_interval(interval: f32) -> bool {
        ParamDecl::find("frame-interval")
            .is_some_and(|d| d.range.contains(ParamValue::Float(f64::from(interval))))
    }

    /// Tracks the target into `frame` (Algorithm 3, lines 4-16).
    ///
    /// A frame smaller than [`MIN_FRAME_SIDE`] on either side is not searched: the output
    /// repeats the last state, clamped to that frame, with [`TrackState::Lost`], and the
    /// tracker goes on from there with the next usable frame.
    pub fn step(&mut self, frame: &LumaView<'_>) -> TrackOutput {
        self.frame += 1;
        if frame.width() < MIN_FRAME_SIDE || frame.height() < MIN_FRAME_SIDE {
            return self.skip(frame);
        }
        let (mut out, total) = clocked(|| self.track(frame));
        out.profile.total = total;
        out
    }

    /// The output for a frame too small to search: the last state, clamped to it, lost.
    fn skip(&mut self, frame: &LumaView<'_>) -> TrackOutput {
        self.state = TrackState::Lost;
        self.low_frames = self.params.lost_frames;
        let bbox = self
            .bbox()
            .clamp_to(frame.width() as f32, frame.height() as f32);
        TrackOutput {
            bbox,
            confidence: 0.0,
            state: TrackState::Lost,
            ..self.initial_output()
        }
    }

    /// The phases of one step on a usable frame, in the algorithm's order, each timed into
    /// the profile here (the extensions' parts are reported on their own).
    fn track(&mut self, frame: &LumaView<'_>) -> TrackOutput {
        let mut prof = StepProfile::default();
        self.frame_w = frame.width();
        self.frame_h = frame.height();
        self.fit_scratch();
        let before = self.before();
        // the passes over the frame, then the camera's shift of the search
        let look = self.look(frame, &before);
        prof += look.profile;
        let mut moved = timed(&mut prof.prepare, || self.follow_camera(look.shift));
        // the filter's search (after a re-detection), then line 4: the particles
        let mut search = timed(&mut prof.cf, || self.search(&before, &mut moved));
        timed(&mut prof.prepare, || self.predict(&before, &search));
        // lines 5-13: code every particle
        let scored = self.score_particles();
        prof.count_all(&scored.candidates);
        // lines 14 and 16: the weights and the MAP estimate, sized by the scale filter; a rival
        // peak of the filter may take it
        let weighed = timed(&mut prof.likelihood, || self.weigh(&scored, &search));
        prof.count_all(&weighed.refined);
        let sized = if self.scale_filter.is_some() {
            timed(&mut prof.scale, || {
                self.scale_from_filter(weighed.pose, before.cur)
            })
        } else {
            weighed.pose
        };
        let best = timed(&mut prof.likelihood, || {
            self.take_rival(sized, &mut search, &mut moved)
        });
        // line 15: code and judge the result, then learn from it
        let coded = timed(&mut prof.update, || {
            self.code_result(&best, scored.occlusion)
        });
        let verdict = timed(&mut prof.update, || {
            self.judge(&before, &search, &moved, &coded, best)
        });
        let updated = timed(&mut prof.update, || {
            self.update_model(&before, &coded, &verdict)
        });
        prof += self.train_filters(&search, &coded, &verdict);
        let (coding, confidence) = (coded.coding, coded.confidence);
        timed(&mut prof.update, || self.carry_over(coded.scratch));
        TrackOutput {
            frame: self.frame,
            bbox: verdict.clamped,
            pose: self.pose,
            confidence,
            occlusion: coding.occluded as f32 / self.dict.q as f32,
            templates_updated: updated,
            state: self.state,
            eps_p: coding.eps_p,
            eps_n: coding.eps_n,
            cf_psr: search.cf_psr(),
            camera_shift: moved.camera_shift,
            relocated: search.relocated && self.state == TrackState::Tracking,
            profile: prof,
        }
    }

    /// The track as this frame finds it, before anything moves.
    fn before(&self) -> Before {
        let cur = self.pose.to_box(self.w0, self.h0);
        Before {
            cur,
            size: (cur.w * cur.h).sqrt(),
            lost: self.state == TrackState::Lost,
        }
    }

    /// The three passes over the whole frame: the camera estimate, the sparse model's plane
    /// and the filter's pyramid. They only read the frame, so they run side by side, each into
    /// its own state, and the numbers do not depend on the thread count. The camera shift
    /// moves the box, never its size, so the decimation factor and the filter's pyramid level
    /// are known before it.
    fn look(&mut self, frame: &LumaView<'_>, before: &Before) -> Look {
        let p = &self.params;
        let camera_motion = p.extensions.camera_motion;
        let factor = if p.antialias {
            decimation_factor(before.cur.w, before.cur.h, p.template_size)
        } else {
            1
        };
        let size = before.size;
        let (camera, plane, pyramid) = (&mut self.camera, &mut self.plane, &mut self.pyramid);
        let cf = self.cf.as_ref();
        let ((shift, camera), (plane, pyramid)) = install(self.pool.as_deref(), || {
            rayon::join(
                || {
                    clocked(|| {
                        if camera_motion {
                            camera.estimate(frame)
                        } else {
                            None
                        }
                    })
                },
                || {
                    let (_, plane) = clocked(|| Plane::decimate(frame, factor, plane));
                    let (_, pyramid) = clocked(|| {
                        if let Some(cf) = cf {
                            build_pyramid(pyramid, frame, cf, cf.window_side(size));
                        }
                    });
                    (plane, pyramid)
                },
            )
        });
        Look {
            shift,
            profile: StepProfile {
                camera,
                prepare: plane,
                cf: pyramid,
                ..StepProfile::default()
            },
        }
    }

    /// Moves the last position and every hypothesis about it by the scene's shift (the scene
    /// moved, and the target with it), except while the camera follows the target: then the
    /// scene's shift does not move the search.
    fn follow_camera(&mut self, shift: Option<GlobalShift>) -> Moved {
        let mut moved = Moved {
            camera_shift: (0.0, 0.0),
            last: (self.pose.cx, self.pose.cy),
            measured: shift.map_or((0.0, 0.0), |g| (g.dx, g.dy)),
        };
        if let (Some(g), false) = (shift, self.motion.follows()) {
            moved.camera_shift = (g.dx, g.dy);
            self.pose.cx += g.dx;
            self.pose.cy += g.dy;
            self.particles.shift(g.dx, g.dy);
        }
        moved
    }

    /// The correlation filter's search around the predicted centre, after a re-detection
    /// while lost (extension `redetect`), or while tracking on a filter that has not found
    /// its target for a while (`redetect_unsure`).
    fn search(&mut self, before: &Before, moved: &mut Moved) -> Search {
        let ext = self.params.extensions;
        let mut relocated = false;
        if self.state == TrackState::Lost {
            if ext.redetect {
                self.redetect(before.size, None);
            }
        } else if ext.redetect
            && ext.redetect_unsure > 0
            && self.unsure_frames >= ext.redetect_unsure
        {
            // still tracking: a candidate elsewhere must beat where the track is now
            let here = self.pose;
            let now = self.confidence_at(&here);
            relocated = self.redetect(before.size, Some(now));
            if relocated {
                // the predictors learn nothing from a jump that no motion made
                moved.jumped((self.pose.cx, self.pose.cy));
            }
        } else {
            self.redetector.reset();
        }
        let response = self.cf_detect(before.size);
        let sure_psr = self.cf_sure_psr();
        let cf_sure = response
            .as_ref()
            .is_some_and(|r| r.psr >= sure_psr && r.peak > 0.0);
        self.unsure_frames = if self.state == TrackState::Tracking && response.is_some() && !cf_sure
        {
            self.unsure_frames.saturating_add(1)
        } else {
            0
        };
        Search {
            response,
            cf_sure,
            relocated,
        }
    }

    /// Line 4: resample, then the random walk (wider while lost or long doubted), and the
    /// filter's proposal when it is sure: a fraction of the particles, spread evenly over the
    /// set, moves to its peak (keeping its shape), jittered by a cell.
    fn predict(&mut self, before: &Before, search: &Search) {
        let ext = self.params.extensions;
        let per_frame = self.params.per_frame();
        let velocity = self.velocity();
        let widen = if before.lost { ext.lost_widen } else { 1.0 };
        self.particles.resample(&mut self.rng);
        self.particles.propagate(
            &per_frame.motion,
            before.size,
            widen,
            velocity,
            if before.lost || self.low_frames >= ext.wide_after {
                (ext.wide_fraction, ext.wide_factor)
            } else {
                (0.0, 1.0)
            },
            &mut self.rng,
        );
        if let (Some(r), true) = (&search.response, search.cf_sure) {
            let n = self.particles.len();
            let k = ((ext.cf_proposal * n as f32).round() as usize).min(n);
            let jitter = r.cell_px();
            for i in 0..n {
                if k > 0 && (i * k) / n != ((i + 1) * k) / n {
                    let s = &mut self.particles.states[i];
                    s.cx = r.peak_x + jitter * self.rng.normal();
                    s.cy = r.peak_y + jitter * self.rng.normal();
                }
            }
        }
        self.constrain_particles();
    }

    /// Lines 5-13: codes every particle; with `occlusion_candidates`, the occlusion
    /// alternation runs in a second pass for the most likely candidates only.
    fn score_particles(&self) -> Scored {
        let p = &self.params;
        let occlusion = p.model.uses_occlusion();
        let all_occ =
            occlusion && (p.occlusion_candidates == 0 || p.occlusion_candidates >= p.particles);
        let mut results = self.score(&self.particles.states, self.coding_options(all_occ));
        if occlusion && !all_occ {
            let mut order: Vec<usize> = (0..results.len()).collect();
            order.sort_by(|&a, &b| {
                results[b]
                    .log_w
                    .total_cmp(&results[a].log_w)
                    .then(a.cmp(&b))
            });
            order.truncate(p.occlusion_candidates);
            let states: Vec<Pose> = order.iter().map(|&i| self.particles.states[i]).collect();
            let again = self.score(&states, self.coding_options(true));
            for (k, &i) in order.iter().enumerate() {
                results[i] = again[k];
            }
        }
        Scored {
            candidates: results,
            occlusion,
            all_occ,
        }
    }

    /// Lines 14 and 16: the weights (the likelihood, the extensions' priors and the filter's
    /// term) and the MAP particle, after the optional refinement, or the mean of the top ones.
    fn weigh(&mut self, scored: &Scored, search: &Search) -> Weighed {
        let ext = self.params.extensions;
        let prior = self.log_prior();
        self.log_w.clear();
        for (c, st) in scored.candidates.iter().zip(&self.particles.states) {
            let mut lw = c.log_w + prior.at(st);
            if let Some(r) = &search.response {
                lw += ext.cf_weight * cf_term(r, st);
            }
            self.log_w.push(lw);
        }
        let mut best = self.particles.weigh(&self.log_w);
        let mut refined = Vec::new();
        if ext.refine_particles > 0 {
            let r = self.refine(
                best,
                ext.refine_particles,
                scored.all_occ || scored.occlusion,
            );
            best = r.best;
            refined = r.candidates;
        }
        let state = if ext.estimate_top > 1 {
            self.mean_of_top(ext.estimate_top)
        } else {
            self.particles.states[best]
        };
        Weighed {
            pose: state,
            refined,
        }
    }

    /// Extension `rival_margin`: a second peak of the filter that the templates recognise
    /// takes the track from `best` (and the particles move with it), while tracking and
    /// unless re-detection already moved it this frame.
    fn take_rival(&mut self, best: Pose, search: &mut Search, moved: &mut Moved) -> Pose {
        if !(self.params.extensions.rival_margin > 0.0
            && self.state == TrackState::Tracking
            && !search.relocated)
        {
            return best;
        }
        let Some(cand) = search.response.as_ref().and_then(|r| self.rival(r, &best)) else {
            return best;
        };
        let (ox, oy) = (cand.cx - best.cx, cand.cy - best.cy);
        self.particles.shift(ox, oy);
        search.relocated = true;
        moved.jumped((cand.cx, cand.cy));
        cand
    }

    /// Codes the result's patch (with the occlusion model if the model has one) and measures
    /// its confidence; its mask becomes the one reported.
    fn code_result(&mut self, best: &Pose, occlusion: bool) -> Coded {
        let opts = self.coding_options(occlusion);
        let mut s = self
            .result_scratch
            .take()
            .unwrap_or_else(|| CodingScratch::new(self.dict.q, self.dict.n()));
        warp_patch(
            &self.plane,
            best,
            self.w0,
            self.h0,
            self.dict.side,
            &mut s.y,
        );
        let zeros;
        let alpha0: &[f32] = match &self.alpha0 {
            Some(a) => a,
            None => {
                zeros = vec![0.0; self.dict.n()];
                &zeros
            }
        };
        let coding = code_candidate(&self.dict, &opts, alpha0, &mut s);
        let confidence = self.confidence(&s.y, &s.mask);
        self.mask.clear();
        self.mask.extend_from_slice(&s.mask);
        Coded {
            coding,
            confidence,
            scratch: s,
        }
    }

    /// Judges the coded result `best`: whether the frame is doubted, whether the result is
    /// coasted past, what the velocity learns, where the state goes (part of the way to a
    /// sure filter peak) and the track state after this frame.
    fn judge(
        &mut self,
        before: &Before,
        search: &Search,
        moved: &Moved,
        coded: &Coded,
        mut best: Pose,
    ) -> Verdict {
        let ext = self.params.extensions;
        let low = self.is_low(coded.confidence, search);
        let coasting = self.coast(before, coded.confidence, low, &mut best);
        if ext.velocity_gain > 0.0 && !before.lost && !low && !coasting {
            self.learn_velocity(before, moved, &best);
        }
        let sure = (&search.response, search.cf_sure, coasting, search.relocated);
        if let (Some(r), true, false, false) = sure {
            best = self.towards_filter_peak(r, best, coded.coding.occluded);
        }
        self.pose = best;
        let bbox = self.pose.to_box(self.w0, self.h0);
        let clamped = bbox.clamp_to(self.frame_w as f32, self.frame_h as f32);
        let min = self.params.min_box_size;
        let visible = clamped.w >= min && clamped.h >= min;
        let reacquire_psr = self.cf_reacquire_psr();
        let cf_psr = search.cf_psr();
        self.update_state(
            coded.confidence,
            visible,
            search.response.as_ref().map(|_| cf_psr >= reacquire_psr),
            low,
            coasting,
        );
        Verdict {
            bbox,
            clamped,
            coasting,
        }
    }

    /// Whether this frame counts towards loss. With the correlation filter, a frame is low
    /// only when both models doubt it: the sparse confidence alone is flat on blurred,
    /// thermal or tiny targets. The filter's vote bridges a few doubted frames (an occluder,
    /// motion blur) but not for ever: a filter that is no longer trained finds "sure" peaks in
    /// textured background, and a target that has left must be reported lost.
    fn is_low(&mut self, confidence: f32, search: &Search) -> bool {
        let cf_vote = search.response.as_ref().map(|_| search.cf_sure);
        let doubted = confidence < self.loss_threshold();
        self.doubt_frames = if doubted {
            self.doubt_frames.saturating_add(1)
        } else {
            0
        };
        let bridged = cf_vote == Some(true) && self.doubt_frames <= 2 * self.params.lost_frames;
        doubted && !bridged
    }

    /// Extension `coast_below`: true when the result of a frame that counts towards loss
    /// (`low`) is not trusted for position; then `best` and the particles move on by the
    /// predicted motion instead (see `coast`).
    fn coast(&mut self, before: &Before, confidence: f32, low: bool, best: &mut Pose) -> bool {
        let ext = self.params.extensions;
        let coasting = self.coast.decide(
            ext.coast_below,
            ext.coast_frames,
            Observation {
                confidence,
                lost: before.lost,
                velocity: self.velocity(),
                step: (best.cx - self.pose.cx, best.cy - self.pose.cy),
                size: before.size,
                low,
            },
        );
        if coasting {
            let (px, py) = self.predicted_centre();
            let (ox, oy) = (px - best.cx, py - best.cy);
            best.cx = px;
            best.cy = py;
            self.particles.shift(ox, oy);
        }
        coasting
    }

    /// Extension `velocity_gain`, on a confident result: the predictors learn the step to
    /// `best`, never more than a target size per frame, so one bad frame cannot start a
    /// runaway prediction.
    fn learn_velocity(&mut self, before: &Before, moved: &Moved, best: &Pose) {
        let ext = self.params.extensions;
        let g = ext.velocity_gain;
        let lim = before.size;
        let dx = (best.cx - self.pose.cx).clamp(-lim, lim);
        let dy = (best.cy - self.pose.cy).clamp(-lim, lim);
        self.coast.observe((dx, dy), self.velocity());
        let result = (best.cx, best.cy);
        self.motion.observe(
            moved.last,
            moved.measured,
            result,
            g,
            lim,
            ext.camera_follow,
        );
    }

    /// Line 15: the template update on the result; nothing is learnt from a coasted frame,
    /// nor (`freeze_when_lost`) from a doubted one. True when a positive template was replaced,
    /// which switches the next frame's temporal term off.
    fn update_model(&mut self, before: &Before, coded: &Coded, verdict: &Verdict) -> bool {
        let p = &self.params;
        let ext = p.extensions;
        let np = self.dict.np;
        let s = &coded.scratch;
        let outcome = update_templates(
            &mut self.dict,
            &s.y,
            &s.alpha[..np],
            coded.coding.occluded,
            UpdateRule {
                tau_deg: p.tau_deg,
                xi: p.xi,
                omega: p.omega,
            },
            !(verdict.coasting
                || (ext.freeze_when_lost
                    && (before.lost
                        || self.state == TrackState::Lost
                        || coded.confidence < p.lost_confidence))),
        );
        let updated = outcome.replaced.is_some();
        self.temporal_next = !updated;
        updated
    }

    /// Extensions `cf_weight` and `scale_filter`: the filters learn only from confident
    /// results, so an occluder or a distractor does not become the model. The two learn side
    /// by side, each from the pyramid into its own model; the typical PSR follows. Returns
    /// their times (under `cf` and `scale`), zero when they did not learn.
    fn train_filters(&mut self, search: &Search, coded: &Coded, verdict: &Verdict) -> StepProfile {
        if !(self.cf.is_some()
            && search.cf_sure
            && !verdict.coasting
            && self.state == TrackState::Tracking
            && coded.confidence >= self.loss_threshold())
        {
            return StepProfile::default();
        }
        let bbox = verdict.bbox;
        let side = self.cf_side(bbox.w * bbox.h);
        let (cx, cy) = (self.pose.cx, self.pose.cy);
        let (pyr, rate) = (&self.pyramid, self.params.extensions.cf_learning_rate);
        let (cf, sf) = (self.cf.as_mut(), self.scale_filter.as_mut());
        let ((_, cf), (_, scale)) = install(self.pool.as_deref(), || {
            rayon::join(
                || {
                    clocked(|| {
                        if let Some(cf) = cf {
                            cf.train(pyr, cx, cy, side, (bbox.w, bbox.h), rate);
                        }
                    })
                },
                || {
                    clocked(|| {
                        if let Some(sf) = sf {
                            sf.train(pyr, cx, cy, bbox.w, bbox.h, rate);
                        }
                    })
                },
            )
        });
        // the running typical PSR while tracking well, fast at first
        let cf_psr = search.cf_psr();
        let g = if self.frame <= 6 { 0.5 } else { 0.05 };
        self.typical_psr = if self.typical_psr > 0.0 {
            (1.0 - g) * self.typical_psr + g * cf_psr
        } else {
            cf_psr
        };
        StepProfile {
            cf,
            scale,
            ..StepProfile::default()
        }
    }

    /// The result's code becomes the next frame's α₀ (its scratch is kept for the next
    /// result), and the negative templates are redrawn around the new state.
    fn carry_over(&mut self, s: CodingScratch) {
        match self.alpha0.as_mut() {
            Some(a) => {
                a.clear();
                a.extend_from_slice(&s.alpha);
            }
            None => self.alpha0 = Some(s.alpha.clone()),
        }
        self.result_scratch = Some(s);
        let (w0, h0) = (self.w0, self.h0);
        let (_, r2, r3) = self.radii;
        self.dict
            .resample_negatives(&self.plane, &self.pose, w0, h0, r2, r3, &mut self.rng);
    }

    /// Extension `redetect`: one wide search while lost (see [`super::redetect`]). Each of
    /// the best peaks is verified by a normal detection centred on it (a clear peak) and by
    /// the sparse model (its confidence at least the loss threshold); the state and all
    /// particles move to the most confident one, and the velocity is forgotten. While still
    /// tracking (`beat` = the confidence at the current position, extension
    /// `redetect_unsure`), a candidate must also score above `beat`, and with
    /// `redetect_confirm` it must hold over two frames ([`Redetector::confirm`]). With
    /// `redetect_reconstruct`, a candidate must also pass [`Tracker::reconstructs_as_well`]
    /// (the one that waited passed it on its own frame). True when the state moved.
    fn redetect(&mut self, size: f32, beat: Option<f32>) -> bool {
        let Some(mut cf) = self.cf.take() else {
            return false;
        };
        let side = cf.window_side(size);
        let centre = self.redetector.next_centre(
            (self.pose.cx, self.pose.cy),
            side * FACTOR as f32,
            self.frame_w,
            self.frame_h,
        );
        let min_psr = self.cf_reacquire_psr();
        let threshold = self.loss_threshold();
        let mut best: Option<(f32, Pose)> = None;
        let pyr = &self.pyramid;
        let wide = install(self.pool.as_deref(), || {
            cf.detect_wide(pyr, centre.0, centre.1, side, FACTOR)
        });
        let shape = self.pose;
        let accepted = |conf: f32| conf >= threshold && beat.is_none_or(|b| conf > b);
        // the current position's error is computed once, and only if a candidate needs it
        let mut here_error = None;
        if let Some(wide) = wide {
            for (x, yy, _) in wide.peaks(CANDIDATES, (cf.config().cells / 4).max(2)) {
                let Some((conf, cand)) = self.verify_peak(&mut cf, (x, yy), side, &shape, min_psr)
                else {
                    continue;
                };
                // the cheap tests first: a candidate they refuse is not coded
                if accepted(conf)
                    && best.is_none_or(|(c, _)| conf > c)
                    && (!self.params.extensions.redetect_reconstruct
                        || self.reconstructs_as_well(&cand, &shape, &mut here_error))
                {
                    best = Some((conf, cand));
                }
            }
        }
        let target = if beat.is_some() && self.params.extensions.redetect_confirm {
            // the candidate that waited from the previous frame, checked again by a detection
            // centred on it, with this frame's acceptance
            let held = self.redetector.take_pending().and_then(|at| {
                self.verify_peak(&mut cf, at, side, &shape, min_psr)
                    .filter(|&(c, _)| accepted(c))
            });
            match self.redetector.confirm(held, best, 0.25 * side) {
                Hold::Jump(cand) => Some(cand),
                Hold::Wait(_) | Hold::Nothing => None,
            }
        } else {
            self.redetector.take_pending();
            best.map(|(_, cand)| cand)
        };
        self.cf = Some(cf);
        if let Some(cand) = target {
            self.pose = cand;
            self.particles.reset(cand);
            self.motion.stop();
            return true;
        }
        false
    }

    /// Extension `redetect_reconstruct`: whether the positive templates reconstruct `cand`
    /// with no more error ε_p (eq. 26, coded over the whole dictionary without the occlusion
    /// mask) than `here`, the track's current position. `here_error` caches `here`'s error
    /// within one search. A candidate whose error is not a number is refused.
    fn reconstructs_as_well(&self, cand: &Pose, here: &Pose, here_error: &mut Option<f32>) -> bool {
        let opts = self.coding_options(false);
        let error = |pose: &Pose| {
            self.score(std::slice::from_ref(pose), opts)
                .first()
                .map_or(f32::NAN, |c| c.coding.eps_p)
        };
        let here = *here_error.get_or_insert_with(|| error(here));
        // NaN on either side compares false: the track stays
        error(cand) <= here
    }

    /// Extension `rival_margin`: while the filter's peak `r` is weaker than its typical PSR, the
    /// best of up to `RIVALS` other local maxima of its window, at least half a target from
    /// `result` and half the main peak high, that the sparse model scores `rival_margin` above
    /// `result` (and at least the loss threshold) at `result`'s shape, and still does at the
    /// peak of a clear detection centred on it; `None` when there is none. An occluder the
    /// target passed behind keeps a peak in the filter it was learnt into, while the target,
    /// out again, is a second peak that the templates recognise.
    fn rival(&mut self, r: &Response, result: &Pose) -> Option<Pose> {
        if !(r.peak > 0.0 && r.psr < self.typical_psr) {
            return None;
        }
        let sep_cells = (r.cells / 8).max(2);
        let sep = sep_cells as f32 * r.cell_px();
        let threshold = self.loss_threshold();
        // the result's own confidence is computed only if there is a second peak to weigh
        let mut beat = None;
        let mut best: Option<(f32, Pose)> = None;
        for (x, y, v) in r.peaks(RIVALS + 1, sep_cells) {
            let cand = Pose {
                cx: x,
                cy: y,
                ..*result
            };
            if v < 0.5 * r.peak || cand.centre_gap(result) < sep {
                continue;
            }
            let floor = *beat.get_or_insert_with(|| {
                self.confidence_at(result) + self.params.extensions.rival_margin
            });
            let c = self.confidence_at(&cand);
            if c > floor && c >= threshold && best.is_none_or(|(b, _)| c > b) {
                best = Some((c, cand));
            }
        }
        // the winner must also be a clear peak of the filter centred on it, as a
        // re-detection must, and keep its lead at that peak
        let (_, cand) = best?;
        let floor = beat?;
        let min_psr = self.cf_reacquire_psr();
        let b = result.to_box(self.w0, self.h0);
        let mut cf = self.cf.take()?;
        let side = cf.window_side((b.w * b.h).sqrt());
        let verified = self.verify_peak(&mut cf, (cand.cx, cand.cy), side, result, min_psr);
        self.cf = Some(cf);
        let (c, cand) = verified?;
        (c > floor && c >= threshold).then_some(cand)
    }

    /// A candidate peak near `(x, y)`, checked as a re-detection checks one: a detection of
    /// `cf` (taken out of `self` by the caller) centred there must be clear, its PSR at least
    /// `min_psr`; `shape` moved to that detection's peak comes back with its sparse confidence.
    fn verify_peak(
        &mut self,
        cf: &mut CorrelationFilter,
        (x, y): (f32, f32),
        side: f32,
        shape: &Pose,
        min_psr: f32,
    ) -> Option<(f32, Pose)> {
        let pyr = &self.pyramid;
        let r = install(self.pool.as_deref(), || cf.detect(pyr, x, y, side))?;
        if r.psr.is_nan() || r.psr < min_psr {
            return None;
        }
        let cand = Pose {
            cx: r.peak_x,
            cy: r.peak_y,
            ..*shape
        };
        Some((self.confidence_at(&cand), cand))
    }

    /// Extension `cf_position`, on a frame where the filter is sure of its peak `r`: the result
    /// `best` moved `cf_position` of the way to the peak, unless the result's patch has
    /// `occluded` pixels. The filter's sub-cell peak locates the centre more precisely than the
    /// best of particles jittered by a cell around it; but an occluder in the window is what the
    /// filter may have learnt (a palm tree kept truck4_2's track on some seeds when the move was
    /// not held back there; docs/RESULTS.md, "Notes moved from the code").
    fn towards_filter_peak(&self, r: &Response, best: Pose, occluded: usize) -> Pose {
        if occluded > 0 {
            return best;
        }
        let w = self.params.extensions.cf_position;
        Pose {
            cx: best.cx + w * (r.peak_x - best.cx),
            cy: best.cy + w * (r.peak_y - best.cy),
            ..best
        }
    }

    /// Extension `scale_filter`: the scale filter's size for the located candidate `best`
    /// (the particles' size `cur` before this frame), or `best` unchanged. The filter decides
    /// only while tracking, only on targets whose sides are all at least
    /// `scale_filter_min_size` (on a 16 px truck its 33 samples are a few fHOG cells and its
    /// peak is noise), changes the size by at most `scale_filter_limit` a frame, and its size
    /// must be verified by the sparse model: its confidence at most `scale_filter_margin`
    /// below that of the particles' size (a wake taken for the boat, a background that grows
    /// the box, scores lower).
    fn scale_from_filter(&mut self, best: Pose, cur: BBox) -> Pose {
        let ext = &self.params.extensions;
        let (limit, margin) = (
            self.params.per_frame().scale_filter_limit,
            ext.scale_filter_margin,
        );
        // nothing to size while lost: the box is on background, and a size drifted there
        // slows the reacquisition
        if self.state == TrackState::Lost || cur.w.min(cur.h) < ext.scale_filter_min_size {
            return best;
        }
        let Some(sf) = self.scale_filter.as_mut() else {
            return best;
        };
        // a response that is not a number (a degenerate frame) leaves the size to the particles
        let pyr = &self.pyramid;
        let Some(f) = install(self.pool.as_deref(), || {
            sf.detect(pyr, best.cx, best.cy, cur.w, cur.h)
        })
        .filter(|f| f.is_finite() && *f > 0.0) else {
            return best;
        };
        // the filter is 1-D: its size keeps the previous aspect
        let cand = Pose {
            scale: self.pose.scale * f.clamp(1.0 / limit, limit),
            aspect: self.pose.aspect,
            ..best
        };
        if margin >= 1.0 {
            // confidences are in [0, 1]: nothing to verify
            return cand;
        }
        if self.confidence_at(&cand) >= self.confidence_at(&best) - margin {
            cand
        } else {
            best
        }
    }

    /// The PSR at which the filter's peak is trusted: `cf_min_psr`, or a fraction
    /// `cf_relative_psr` of the typical PSR while tracking if that is higher (a well-textured
    /// target peaks at 30, while the filter on plain background still gives 6-8).
    fn cf_sure_psr(&self) -> f32 {
        let e = &self.params.extensions;
        e.cf_min_psr.max(e.cf_relative_psr * self.typical_psr)
    }

    /// The PSR a peak needs to reacquire on: 1.5x the absolute floor, and at least the
    /// trusted level (the relative part is already a margin over background).
    fn cf_reacquire_psr(&self) -> f32 {
        (1.5 * self.params.extensions.cf_min_psr).max(self.cf_sure_psr())
    }

    /// Window side of the correlation filter for a target of area `area`.
    fn cf_side(&self, area: f32) -> f32 {
        self.cf
            .as_ref()
            .map_or(0.0, |cf| cf.window_side(area.max(1.0).sqrt()))
    }

    /// The predicted centre: the state (already moved by the camera) plus the target's own
    /// velocity. The filter searches around it, the position prior centres on it and a
    /// coasted frame goes there.
    fn predicted_centre(&self) -> (f32, f32) {
        let v = self.velocity();
        (self.pose.cx + v.0, self.pose.cy + v.1)
    }

    /// The leading predictor's velocity, pixels per frame.
    fn velocity(&self) -> (f32, f32) {
        self.motion.velocity()
    }

    /// Runs the filter on this frame's pyramid around the predicted centre (the state,
    /// already moved by the camera, plus the target's own velocity).
    fn cf_detect(&mut self, size: f32) -> Option<Response> {
        let (px, py) = self.predicted_centre();
        let cf = self.cf.as_mut()?;
        let side = cf.window_side(size);
        let pyr = &self.pyramid;
        install(self.pool.as_deref(), || cf.detect(pyr, px, py, side))
    }

    /// The log-priors that the extensions `scale_prior` (on the log-scale change) and
    /// `position_prior` (on the distance from the predicted centre, in units of the translation
    /// spread) add to the likelihood; both 0 in the paper. Built once per frame.
    fn log_prior(&self) -> LogPrior {
        let e = &self.params.extensions;
        let cur = self.pose.to_box(self.w0, self.h0);
        let sigma = self.params.motion.translation_sigma((cur.w * cur.h).sqrt()) * e.position_prior;
        LogPrior {
            scale: self.pose.scale,
            scale_sigma: self.params.per_frame().scale_prior,
            centre: self.predicted_centre(),
            position_sigma: sigma,
        }
    }

    /// Extension `refine_particles`: a second, fine search around the MAP particle. The refined
    /// candidates replace the lightest particles (so the next frame's resampling sees them) and
    /// the weights are recomputed; returns the new MAP index and the candidates that entered.
    fn refine(&mut self, best: usize, count: usize, occlusion: bool) -> Refined {
        let p = &self.params;
        let centre = self.particles.states[best];
        let cur = centre.to_box(self.w0, self.h0);
        let sigma_t = 0.25 * p.motion.translation_sigma((cur.w * cur.h).sqrt());
        let sigma_s = 0.5 * p.per_frame().motion.scale;
        let count = count.min(self.particles.len());
        let mut states = Vec::with_capacity(count);
        for _ in 0..count {
            let mut s = centre;
            s.cx += sigma_t * self.rng.normal();
            s.cy += sigma_t * self.rng.normal();
            s.scale *= (sigma_s * self.rng.normal()).exp();
            states.push(s);
        }
        let mut scored = self.score(&states, self.coding_options(occlusion));
        let prior = self.log_prior();
        let w = &self.particles.weights;
        let mut order: Vec<usize> = (0..w.len()).collect();
        order.sort_by(|&a, &b| w[a].total_cmp(&w[b]).then(a.cmp(&b)));
        let mut entered = 0;
        for (k, &slot) in order.iter().filter(|&&i| i != best).take(count).enumerate() {
            self.log_w[slot] = scored[k].log_w + prior.at(&states[k]);
            self.particles.states[slot] = states[k];
            entered = k + 1;
        }
        scored.truncate(entered);
        Refined {
            best: self.particles.weigh(&self.log_w),
            candidates: scored,
        }
    }

    /// Weighted mean state of the `k` heaviest particles (scale and aspect averaged in log).
    fn mean_of_top(&self, k: usize) -> Pose {
        let w = &self.particles.weights;
        let mut order: Vec<usize> = (0..w.len()).collect();
        order.sort_by(|&a, &b| w[b].total_cmp(&w[a]).then(a.cmp(&b)));
        order.truncate(k.max(1));
        let total: f32 = order.iter().map(|&i| w[i]).sum();
        let mut m = Pose {
            cx: 0.0,
            cy: 0.0,
            scale: 0.0,
            aspect: 0.0,
            rotation: 0.0,
            skew: 0.0,
        };
        for &i in &order {
            let s = &self.particles.states[i];
            let f = if total > 0.0 {
                w[i] / total
            } else {
                1.0 / order.len() as f32
            };
            m.cx += f * s.cx;
            m.cy += f * s.cy;
            m.scale += f * s.scale.ln();
            m.aspect += f * s.aspect.ln();
            m.rotation += f * s.rotation;
            m.skew += f * s.skew;
        }
        m.scale = m.scale.exp();
        m.aspect = m.aspect.exp();
        m
    }

    /// Keeps particles finite and their boxes between the minimum size and twice the frame.
    fn constrain_particles(&mut self) {
        let min_scale = (self.params.min_box_size / self.w0.min(self.h0)).min(1.0);
        let max_scale = 2.0 * (self.frame_w as f32 / self.w0).max(self.frame_h as f32 / self.h0);
        let fw = self.frame_w as f32;
        let fh = self.frame_h as f32;
        let fallback = self.pose;
        for s in self.particles.states.iter_mut() {
            if !s.is_finite() {
                *s = fallback;
            }
            s.scale = s.scale.clamp(min_scale, max_scale.max(min_scale));
            s.aspect = s.aspect.clamp(0.2, 5.0);
            s.cx = s.cx.clamp(0.0, fw);
            s.cy = s.cy.clamp(0.0, fh);
        }
    }

    /// Confidence below which a frame counts towards loss.
    pub fn loss_threshold(&self) -> f32 {
        let p = &self.params;
        p.lost_confidence
            .max(p.lost_relative * self.typical_confidence)
    }

    /// `cf_strong`: with a correlation filter, whether its peak is clear enough to reacquire
    /// on; `low`: whether this frame counts towards loss; `coasting`: the frame's result was
    /// not trusted (it does not enter the typical confidence).
    fn update_state(
        &mut self,
        confidence: f32,
        visible: bool,
        cf_strong: Option<bool>,
        low: bool,
        coasting: bool,
    ) {
        let threshold = self.loss_threshold();
        let p = &self.params;
        if !visible {
            self.state = TrackState::Lost;
            self.low_frames = p.lost_frames;
            return;
        }
        if low {
            self.low_frames = self.low_frames.saturating_add(1);
        } else {
            self.low_frames = 0;
            if self.state == TrackState::Tracking && confidence >= threshold && !coasting {
                // the first frames set the scale quickly, later ones slowly
                let g = if self.frame <= 6 { 0.5 } else { 0.05 };
                let t = if self.frame == 2 {
                    confidence
                } else {
                    self.typical_confidence
                };
                self.typical_confidence = (1.0 - g) * t + g * confidence;
            }
        }
        let reacquire = p.reacquire_confidence.max(threshold + 0.1);
        // a clear filter peak on a candidate the sparse model does not reject is the target
        let by_filter = cf_strong == Some(true) && confidence >= threshold;
        self.state = match self.state {
            TrackState::Tracking if self.low_frames >= p.lost_frames => TrackState::Lost,
            TrackState::Lost if confidence >= reacquire || by_filter => TrackState::Tracking,
            s => s,
        };
    }

    /// Scores candidate states in parallel. Each is independent and written to its own slot,
    /// so the result does not depend on the thread count.
    /// [`Tracker::fit_scratch`] must have run in this step.
    fn score(&self, states: &[Pose], opts: CodingOptions) -> Vec<Candidate> {
        let slots = &self.scratch;
        let dict = &self.dict;
        let plane = &self.plane;
        let (w0, h0) = (self.w0, self.h0);
        let (beta, kappa) = (self.params.beta, self.params.kappa);
        let structure = self.params.extensions.structure_weight;
        let zeros;
        let alpha0: &[f32] = match &self.alpha0 {
            Some(a) => a,
            None => {
                zeros = vec![0.0; dict.n()];
                &zeros
            }
        };
        let work = || {
            states
                .par_iter()
                .map(|st| {
                    // `fit_scratch` ran in this step
                    slots.with(
                        || CodingScratch::new(dict.q, dict.n()),
                        |s| {
                            let (_, warp) =
                                clocked(|| warp_patch(plane, st, w0, h0, dict.side, &mut s.y));
                            let coding = code_candidate(dict, &opts, alpha0, s);
                            let mut log_w = log_likelihood(coding.eps_p, coding.eps_n, beta, kappa);
                            if structure > 0.0 {
                                log_w -= beta * structure * (1.0 - positive_structure(dict, s));
                            }
                            Candidate {
                                log_w,
                                coding,
                                warp,
                            }
                        },
                    )
                })
                .collect()
        };
        match &self.pool {
            Some(pool) => pool.install(work),
            None => work(),
        }
    }
}

impl Tracker {
    /// One scratch slot per thread of the pool the particles are scored on (the tracker's own
    /// or, without one, the pool it is called from: the multi-target manager's).
    fn fit_scratch(&mut self) {
        let (q, n) = (self.dict.q, self.dict.n());
        let scratch = &mut self.scratch;
        install(self.pool.as_deref(), || {
            scratch.fit(|| CodingScratch::new(q, n))
        });
    }
}

/// A worker pool of `threads` threads named like the tracker's.
pub fn build_pool(threads: usize) -> Result<rayon::ThreadPool, rayon::ThreadPoolBuildError> {
    rayon::ThreadPoolBuilder::new()
        .num_threads(threads)
        .thread_name(|i| format!("sparsetrack-{i}"))
        .build()
}

/// Runs `f` on the tracker's own pool when it has one (the `threads` parameter), else on
/// rayon's current pool; the filter's parallel parts write their own slots, so the result is
/// the same either way.
fn install<R: Send>(pool: Option<&rayon::ThreadPool>, f: impl FnOnce() -> R + Send) -> R {
    match pool {
        Some(p) => p.install(f),
        None => f(),
    }
}

/// r1, r2, r3 for the initial box: scaled with its size (extension `relative_radii`), r1 at
/// most a fraction of its smaller side (`r1_fraction`).
fn initial_radii(params: &TrackerParams, init: &BBox) -> (f32, f32, f32) {
    let rs = if params.extensions.relative_radii {
        (init.w * init.h).sqrt() / 32.0
    } else {
        1.0
    };
    let mut radii = (params.r1 * rs, params.r2 * rs, params.r3 * rs);
    if params.extensions.r1_fraction > 0.0 {
        radii.0 = radii
            .0
            .min(params.extensions.r1_fraction * init.w.min(init.h));
    }
    radii
}

/// Extensions `cf_weight` and `scale_filter`: the filters and the pyramid their windows are
/// sampled from.
struct Filters {
    cf: Option<CorrelationFilter>,
    pyramid: Pyramid,
    scale_filter: Option<ScaleFilter>,
}

impl Filters {
    /// The filters trained on the first frame's box (none without `cf_weight`; the scale
    /// filter needs the pyramid, so only with the correlation filter).
    fn initial(
        ext: &Extensions,
        frame: &LumaView<'_>,
        init: BBox,
        pool: Option<&rayon::ThreadPool>,
    ) -> Self {
        let mut pyramid = Pyramid::default();
        let cf = (ext.cf_weight > 0.0).then(|| {
            let mut cf = CorrelationFilter::new(FilterConfig {
                cells: ext.cf_cells,
                padding: ext.cf_padding,
                colour: ext.colour,
                ..FilterConfig::default()
            });
            let (cx, cy) = init.centre();
            let side = cf.window_side((init.w * init.h).sqrt());
            build_pyramid(&mut pyramid, frame, &cf, side);
            install(pool, || {
                cf.train(&pyramid, cx, cy, side, (init.w, init.h), 1.0)
            });
            cf
        });
        let scale_filter = (cf.is_some() && ext.scale_filter).then(|| {
            let mut sf = ScaleFilter::new(init.w, init.h, SCALES, SCALE_STEP);
            let (cx, cy) = init.centre();
            install(pool, || sf.train(&pyramid, cx, cy, init.w, init.h, 1.0));
            sf
        });
        Filters {
            cf,
            pyramid,
            scale_filter,
        }
    }
}

/// Runs `f` and adds its wall-clock time to `slot`: how [`Tracker::step`] fills its profile,
/// one phase at a time.
fn timed<R>(slot: &mut Duration, f: impl FnOnce() -> R) -> R {
    let (r, t) = clocked(f);
    *slot += t;
    r
}

/// Runs `f` and returns its result with its wall-clock time (for the parts that run beside
/// others, whose times are reported on their own).
fn clocked<R>(f: impl FnOnce() -> R) -> (R, Duration) {
    let t = Instant::now();
    let r = f();
    (r, t.elapsed())
}

/// The track as a frame finds it: the last state's box, its size (the square root of its
/// area: the scale of the random walk, the filter's window and the velocity's limit), and
/// whether the track was lost.
struct Before {
    cur: BBox,
    size: f32,
    lost: bool,
}

/// What the passes over the whole frame give the step: the camera's shift, and their times
/// (the plane's under `prepare`, the pyramid's under `cf`).
struct Look {
    shift: Option<GlobalShift>,
    profile: StepProfile,
}

/// This frame's motion as the velocity predictors see it: the camera shift applied to the
/// search, the position the frame started from, and the camera's measured shift.
struct Moved {
    camera_shift: (f32, f32),
    last: (f32, f32),
    measured: (f32, f32),
}

impl Moved {
    /// The track jumped to `to` (re-detection, a rival peak): the predictors learn nothing
    /// from a move that no motion made.
    fn jumped(&mut self, to: (f32, f32)) {
        self.last = to;
        self.measured = (0.0, 0.0);
    }
}

/// The correlation filter's search this frame.
struct Search {
    /// The filter's response around the predicted centre (`None` without a filter).
    response: Option<Response>,
    /// Its peak is clear enough to trust.
    cf_sure: bool,
    /// The track jumped elsewhere this frame while tracking (re-detection, a rival peak).
    relocated: bool,
}

impl Search {
    /// The filter's PSR this frame, 0 without one.
    fn cf_psr(&self) -> f32 {
        self.response.as_ref().map_or(0.0, |r| r.psr)
    }
}

/// The particles' codes, in the particles' order.
struct Scored {
    candidates: Vec<Candidate>,
    /// The model has the occlusion term.
    occlusion: bool,
    /// Every particle was coded with it (not only the most likely ones).
    all_occ: bool,
}

/// The estimate the weights give, and the refined candidates coded on the way.
struct Weighed {
    pose: Pose,
    refined: Vec<Candidate>,
}

/// The outcome of [`Tracker::refine`].
struct Refined {
    /// The MAP particle's index after the refinement.
    best: usize,
    /// The refined candidates that replaced particles.
    candidates: Vec<Candidate>,
}

/// The result's coding.
struct Coded {
    coding: Coding,
    confidence: f32,
    scratch: CodingScratch,
}

/// The result judged: where it went, and whether it was coasted past.
struct Verdict {
    /// The new state's box, unclamped.
    bbox: BBox,
    /// The same clamped to the frame, as reported.
    clamped: BBox,
    coasting: bool,
}

/// The correlation term of a particle: the filter's response at its centre relative to the
/// peak, floored at 0 (so a particle outside the window costs at most `cf_weight`).
fn cf_term(r: &Response, s: &Pose) -> f32 {
    if r.peak > 0.0 {
        (r.at(s.cx, s.cy) / r.peak).clamp(0.0, 1.0)
    } else {
        0.0
    }
}

/// Builds `pyr` from `frame` with the finest level the filter's window of `side` pixels needs.
fn build_pyramid(pyr: &mut Pyramid, frame: &LumaView<'_>, cf: &CorrelationFilter, side: f32) {
    let c = cf.config();
    let step = side / (c.cells * c.cell) as f32;
    let mut base = 1;
    while ((base * 2) as f32) <= step && base < 64 {
        base *= 2;
    }
    pyr.build_with_colour(frame, base, c.colour);
}

/// Per-frame constants of the extension priors, see [`Tracker::log_prior`].
#[derive(Debug, Clone, Copy)]
struct LogPrior {
    scale: f32,
    scale_sigma: f32,
    centre: (f32, f32),
    position_sigma: f32,
}

impl LogPrior {
    fn at(&self, s: &Pose) -> f32 {
        let mut lp = 0.0;
        if self.scale_sigma > 0.0 {
            let ds = (s.scale / self.scale).ln();
            lp -= 0.5 * (ds / self.scale_sigma).powi(2);
        }
        if self.position_sigma > 0.0 {
            let (dx, dy) = (s.cx - self.centre.0, s.cy - self.centre.1);
            lp -= 0.5 * (dx * dx + dy * dy) / (self.position_sigma * self.position_sigma);
        }
        lp
    }
}

/// A scored candidate: log-weight (likelihood of eq. 26 plus any extension terms), its coding
/// and the time its warp took.
#[derive(Debug, Clone, Copy)]
struct Candidate {
    log_w: f32,
    coding: Coding,
    warp: Duration,
}

/// Extension `structure_weight`: the zero-mean correlation (in [0, 1]) between a coded
/// candidate (`s.y`, masked pixels left out) and its positive part `Dp α_p`. Unit-L2 patches
/// without mean removal make a flat patch (sky, road, the smeared border outside the frame)
/// look like any template; its structure is ~0, a real target's 0.5-0.9.
fn positive_structure(dict: &Dictionary, s: &mut CodingScratch) -> f32 {
    let q = dict.q;
    s.rec.clear();
    s.rec.resize(q, 0.0);
    for k in 0..dict.np {
        let a = s.alpha[k];
        if a != 0.0 {
            for (r, d) in s.rec.iter_mut().zip(dict.atom(k)) {
                *r += a * d;
            }
        }
    }
    zncc(&s.y, &s.rec, &s.mask).clamp(0.0, 1.0)
}

/// Zero-mean normalised cross-correlation of `a` and `b` over the pixels not in `mask`.
pub fn zncc(a: &[f32], b: &[f32], mask: &[bool]) -> f32 {
    let keep = |i: usize| !mask.get(i).copied().unwrap_or(false);
    let mut n = 0.0f32;
    let (mut sa, mut sb) = (0.0f32, 0.0f32);
    for i in (0..a.len()).filter(|&i| keep(i)) {
        sa += a[i];
        sb += b[i];
        n += 1.0;
    }
    if n < 2.0 {
        return 0.0;
    }
    let (ma, mb) = (sa / n, sb / n);
    let (mut ab, mut aa, mut bb) = (0.0f32, 0.0f32, 0.0f32);
    for i in (0..a.len()).filter(|&i| keep(i)) {
        let (x, y) = (a[i] - ma, b[i] - mb);
        ab += x * y;
        aa += x * x;
        bb += y * y;
    }
    if aa <= 0.0 || bb <= 0.0 {
        return 0.0;
    }
    ab / (aa * bb).sqrt()
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::tracking::params::{Model, Preset};

    fn frame(w: usize, h: usize, shift: usize) -> Vec<u8> {
        (0..w * h)
            .map(|i| {
                let (x, y) = (i % w, i / w);
                let inside = (30 + shift..60 + shift).contains(&x) && (20..50).contains(&y);
                if inside {
                    (100 + (x - shift) * 4) as u8
                } else {
                    ((x * 5 + y * 3) % 60) as u8
                }
            })
            .collect()
    }

    /// The initial views of a small target are jittered within a fraction of its smaller
    /// side (`r1-fraction`), of a larger one within r1; the paper preset keeps r1 always.
    #[test]
    fn initial_views_are_jittered_within_a_fraction_of_a_small_target() {
        let (w, h) = (120, 80);
        let f0 = frame(w, h, 0);
        let v0 = LumaView::from_u8(&f0, w, h, w).unwrap();
        let radius = |preset, b: BBox, fraction: Option<f32>| {
            let mut params = TrackerParams {
                particles: 20,
                ..TrackerParams::preset(preset)
            };
            if let Some(f) = fraction {
                params.extensions.r1_fraction = f;
            }
            Tracker::new(params, &v0, b).unwrap().radii.0
        };
        let small = BBox::new(30.0, 20.0, 21.0, 12.0);
        let large = BBox::new(30.0, 20.0, 40.0, 30.0);
        let uav = TrackerParams::preset(Preset::Uav);
        let f = uav.extensions.r1_fraction;
        assert!(f > 0.0 && f * 30.0 >= uav.r1, "{f}: a 30 px side keeps r1");
        assert_eq!(radius(Preset::Uav, small, None), f * 12.0);
        assert_eq!(radius(Preset::Uav, large, None), uav.r1);
        assert_eq!(radius(Preset::Uav, small, Some(0.0)), uav.r1);
        assert_eq!(radius(Preset::Uav, small, Some(0.05)), 0.05 * 12.0);
        let paper = TrackerParams::preset(Preset::Paper);
        assert_eq!(paper.extensions.r1_fraction, 0.0);
        assert_eq!(radius(Preset::Paper, small, None), paper.r1);
    }

    #[test]
    fn temporal_term_is_off_in_frame_two_and_after_an_update() {
        let (w, h) = (120, 80);
        let params = TrackerParams {
            particles: 50,
            template_size: 16,
            model: Model::Full,
            ..TrackerParams::preset(Preset::Paper)
        };
        let f0 = frame(w, h, 0);
        let v0 = LumaView::from_u8(&f0, w, h, w).unwrap();
        let mut t = Tracker::new(params.clone(), &v0, BBox::new(30.0, 20.0, 30.0, 30.0)).unwrap();
        // frame 2 is coded without the temporal term: there is no α₀ yet
        assert_eq!(t.coding_options(false).gamma, 0.0);
        let f1 = frame(w, h, 1);
        let out = t.step(&LumaView::from_u8(&f1, w, h, w).unwrap());
        if !out.templates_updated {
            assert_eq!(t.coding_options(false).gamma, params.gamma);
        }
        // an update switches it off for the next frame
        t.temporal_next = false;
        assert_eq!(t.coding_options(false).gamma, 0.0);
        // models without the temporal term never use it
        t.temporal_next = true;
        t.params.model = Model::Occlusion;
        assert_eq!(t.coding_options(false).gamma, 0.0);
    }

    #[test]
    fn zncc_is_one_for_affine_copies_and_ignores_masked_pixels() {
        let a: Vec<f32> = (0..16).map(|i| (i * i) as f32).collect();
        let b: Vec<f32> = a.iter().map(|v| 2.0 * v + 3.0).collect();
        assert!((zncc(&a, &b, &[false; 16]) - 1.0).abs() < 1e-5);
        let mut c = b.clone();
        c[0] = -1000.0;
        let mut mask = [false; 16];
        assert!(zncc(&a, &c, &mask) < 0.9);
        mask[0] = true;
        assert!((zncc(&a, &c, &mask) - 1.0).abs() < 1e-5);
    }

    /// A square `side` target at `at` (a bright ring, a dark cross) over blocky noise.
    fn scene(w: usize, h: usize, at: (usize, usize), side: usize) -> Vec<u8> {
        (0..w * h)
            .map(|i| {
                let (x, y) = (i % w, i / w);
                if (at.0..at.0 + side).contains(&x) && (at.1..at.1 + side).contains(&y) {
                    let (u, v) = (x as f32 - at.0 as f32, y as f32 - at.1 as f32);
                    let (cu, cv) = (u - side as f32 / 2.0, v - side as f32 / 2.0);
                    let r = (cu * cu + cv * cv).sqrt() / (side as f32 / 2.0);
                    if cu.abs() < 3.0 || cv.abs() < 3.0 {
                        15
                    } else if (0.55..0.85).contains(&r) {
                        245
                    } else {
                        170
                    }
                } else {
                    let b = ((x / 6) as u32).wrapping_mul(374_761_393)
                        ^ ((y / 6) as u32).wrapping_mul(668_265_263);
                    let b = (b ^ (b >> 13)).wrapping_mul(1_274_126_177);
                    (70 + ((b >> 16) % 80)) as u8
                }
            })
            .collect()
    }

    /// Readies the plane and the pyramid for `v` as `step` does before its search.
    fn look(t: &mut Tracker, v: &LumaView<'_>) {
        let cur = t.pose.to_box(t.w0, t.h0);
        let factor = decimation_factor(cur.w, cur.h, t.params.template_size);
        Plane::decimate(v, factor, &mut t.plane);
        let cf = t.cf.as_ref().unwrap();
        build_pyramid(
            &mut t.pyramid,
            v,
            cf,
            cf.window_side((cur.w * cur.h).sqrt()),
        );
    }

    /// A response with the main peak at `main` and a second one, 0.7 as high, at `second`.
    fn two_peaks(t: &Tracker, main: (f32, f32), second: (f32, f32), psr: f32) -> Response {
        let cur = t.pose.to_box(t.w0, t.h0);
        let side = t.cf.as_ref().unwrap().window_side((cur.w * cur.h).sqrt());
        let n = t.params.extensions.cf_cells;
        let cp = side / n as f32;
        let cell = |p: (f32, f32)| {
            (
                (p.0 - main.0) / cp + (n / 2) as f32,
                (p.1 - main.1) / cp + (n / 2) as f32,
            )
        };
        let (a, b) = (cell(main), cell(second));
        let bump =
            |c: (f32, f32), x: f32, y: f32| (-((x - c.0).powi(2) + (y - c.1).powi(2)) / 2.0).exp();
        let map = (0..n * n)
            .map(|i| {
                let (x, y) = ((i % n) as f32, (i / n) as f32);
                bump(a, x, y) + 0.7 * bump(b, x, y)
            })
            .collect();
        Response {
            cx: main.0,
            cy: main.1,
            side,
            cells: n,
            map,
            peak_x: main.0,
            peak_y: main.1,
            peak: 1.0,
            psr,
        }
    }

    /// The default preset (100 particles) on [`scene`] with the target at `a`, after `steps`
    /// frames of it standing still (all tracked); the frame comes back too.
    fn standing(
        w: usize,
        h: usize,
        a: (usize, usize),
        side: usize,
        steps: usize,
    ) -> (Tracker, Vec<u8>) {
        let params = TrackerParams {
            particles: 100,
            seed: 1,
            ..TrackerParams::default()
        };
        let f = scene(w, h, a, side);
        let v = LumaView::from_u8(&f, w, h, w).unwrap();
        let b = BBox::new(a.0 as f32, a.1 as f32, side as f32, side as f32);
        let mut t = Tracker::new(params, &v, b).unwrap();
        for _ in 0..steps {
            assert_eq!(t.step(&v).state, TrackState::Tracking);
        }
        (t, f)
    }

    #[test]
    fn a_second_peak_takes_the_track_only_where_the_templates_recognise_the_target() {
        let (w, h, side) = (320, 240, 40);
        let a = (100, 100);
        let (mut t, f) = standing(w, h, a, side, 8);
        assert!(
            t.params.extensions.rival_margin > 0.0,
            "rival-margin is off in the default preset"
        );
        let v = LumaView::from_u8(&f, w, h, w).unwrap();
        let typical = t.typical_psr;
        assert!(typical > 0.0);
        let here = t.pose;
        let at_a = (a.0 as f32 + 20.0, a.1 as f32 + 20.0);
        let at_b = (at_a.0 + 44.0, at_a.1 + 8.0);
        assert!(
            (here.cx - at_a.0).abs() < 2.0 && (here.cy - at_a.1).abs() < 2.0,
            "{here:?}"
        );

        // the target has moved on to b; at a, where the filter still peaks, is background
        let moved = scene(w, h, (a.0 + 44, a.1 + 8), side);
        let mv = LumaView::from_u8(&moved, w, h, w).unwrap();
        look(&mut t, &mv);
        let r = two_peaks(&t, at_a, at_b, 0.5 * typical);
        let got = t
            .rival(&r, &here)
            .expect("the target at the second peak was not taken");
        assert!(
            (got.cx - at_b.0).abs() < 3.0 && (got.cy - at_b.1).abs() < 3.0,
            "took {got:?}, the target is at {at_b:?}"
        );
        assert_eq!((got.scale, got.aspect), (here.scale, here.aspect));
        // a peak as clear as usual is not second-guessed
        let r = two_peaks(&t, at_a, at_b, 1.1 * typical);
        assert!(t.rival(&r, &here).is_none());

        // the second peak must beat the result by the margin: no confidence beats the
        // background's by 1
        let margin = t.params.extensions.rival_margin;
        t.params.extensions.rival_margin = 1.0;
        let r = two_peaks(&t, at_a, at_b, 0.5 * typical);
        assert!(t.rival(&r, &here).is_none());
        t.params.extensions.rival_margin = margin;

        // the target is still at a: a second peak over background does not take it
        look(&mut t, &v);
        let r = two_peaks(&t, at_a, at_b, 0.5 * typical);
        assert!(t.rival(&r, &here).is_none());
    }

    #[test]
    fn the_result_moves_part_of_the_way_to_the_filters_peak() {
        let a = (100, 100);
        let (mut t, _) = standing(320, 240, a, 40, 1);
        let centre = (a.0 as f32 + 20.0, a.1 as f32 + 20.0);
        let off = Pose {
            cx: centre.0 + 3.0,
            cy: centre.1 - 2.0,
            scale: 1.1,
            ..t.pose
        };
        let r = two_peaks(&t, centre, centre, 0.5);
        t.params.extensions.cf_position = 0.5;
        let got = t.towards_filter_peak(&r, off, 0);
        assert_eq!((got.cx, got.cy), (centre.0 + 1.5, centre.1 - 1.0));
        assert_eq!((got.scale, got.aspect), (off.scale, off.aspect));
        // not where the result's patch has an occluded pixel: the peak may be the occluder's
        assert_eq!(t.towards_filter_peak(&r, off, 1), off);
        t.params.extensions.cf_position = 1.0;
        let got = t.towards_filter_peak(&r, off, 0);
        assert_eq!((got.cx, got.cy), centre);
        t.params.extensions.cf_position = 0.0;
        assert_eq!(t.towards_filter_peak(&r, off, 0), off);
    }
}
