// SPDX-License-Identifier: MIT OR Apache-2.0
//! Coasting through occlusion (extension `coast_below`).
//!
//! A UAV target passes behind static structure (a minaret, a bridge, a row of palm trees) or
//! leaves the picture. The best candidate then sticks to the occluder or slides onto the
//! background, where it still scores something, while the target moves on. On such a frame
//! the result is not trusted for position: the target coasts on its predicted motion (camera
//! shift plus its own velocity, the constant-velocity model a Kalman tracker coasts on), and
//! the particles move with it, so the search waits on the far side of the occluder. Nothing
//! is learnt from a coasted frame. Coasting stops when the confidence comes back, and after
//! at most `coast_frames` frames, so a target that really stopped or turned is followed again.
//!
//! Only a frame that counts towards loss coasts (both the sparse model and the correlation
//! filter doubt it): a confidence that dips but stays above the loss threshold is a target
//! that changes as it turns or walks among look-alikes, and holding the box on the prediction
//! there carried a wakeboarder past his turn and a pedestrian onto a neighbour
//! (docs/RESULTS.md, update 24). On such a frame, three guards keep it to occlusion and exit.
//! The confidence must have dropped: below `coast_below` of its recent level with the best
//! candidate *stuck* (it went less than [`STUCK_PROGRESS`] of the predicted move; a static
//! occluder does not follow the target), or below the recent level at all with the best
//! candidate *jumped* more than [`JUMP`] of the target size off the prediction (a palm tree
//! beside the truck, the background where a target left the picture). And the motion must be
//! *predictable*: the constant-velocity prediction's recent error is at most
//! [`MAX_RESIDUAL`] of the target size, so a target that swerves and accelerates (a gull) is
//! never coasted on a velocity that no longer holds.

/// Smoothing gain of the recent confidence and of the prediction error: a few frames, so a
/// slow decline (the target turning, the scale drifting) is followed and only a sudden drop
/// counts.
const RECENT_GAIN: f32 = 0.3;

/// A best candidate that went less than this fraction of the predicted move is stuck.
pub const STUCK_PROGRESS: f32 = 0.5;

/// A best candidate further than this fraction of the target size from the prediction has
/// jumped (measured with the filter at weight 8: docs/RESULTS.md).
pub const JUMP: f32 = 0.3;

/// Largest recent error of the constant-velocity prediction, over the target size sqrt(w h),
/// for which the motion counts as predictable (0.15 and 0.2 measured worse: docs/RESULTS.md).
pub const MAX_RESIDUAL: f32 = 0.1;

/// One frame's result as the coasting decision sees it.
#[derive(Debug, Clone, Copy)]
pub struct Observation {
    /// Confidence of the best candidate.
    pub confidence: f32,
    /// The track was lost before this frame.
    pub lost: bool,
    /// The predicted move (the target's own velocity), pixels per frame.
    pub velocity: (f32, f32),
    /// The best candidate's move from the (camera-compensated) last state.
    pub step: (f32, f32),
    /// Target size sqrt(w h), pixels.
    pub size: f32,
    /// The frame counts towards loss: only such a frame may coast.
    pub low: bool,
}

/// The recent confidence, the prediction error and the coasted frames of the current episode.
#[derive(Debug, Clone, Copy, Default)]
pub struct Coast {
    /// Smoothed confidence of the frames not coasted (0 before the first).
    recent: f32,
    /// Consecutive coasted frames.
    frames: u32,
    /// Smoothed squared error of the constant-velocity prediction on trusted frames.
    residual2: f32,
}

impl Coast {
    /// Whether this frame coasts: tracking (not lost), a frame that counts towards loss, a
    /// confidence below `below` times the recent one (a sudden drop) with the best candidate
    /// stuck, or below the recent one with the candidate jumped, a predictable motion to coast
    /// on, and fewer than `max_frames` coasted frames in a row so far. `below` = 0 never coasts.
    pub fn decide(&mut self, below: f32, max_frames: u32, o: Observation) -> bool {
        let speed = o.velocity.0.hypot(o.velocity.1);
        let moving = speed.is_finite() && speed > 0.0;
        let predictable = self.residual2.sqrt() <= MAX_RESIDUAL * o.size;
        let progress =
            (o.step.0 * o.velocity.0 + o.step.1 * o.velocity.1) / (speed * speed).max(1e-12);
        // NaN-safe: a progress that is not a number is stuck
        let stuck = progress.is_nan() || progress < STUCK_PROGRESS;
        // a jump sideways (or ahead) off the prediction onto something that scores a little
        // below the target did: a palm tree beside the truck, background where a target left
        let off = (o.step.0 - o.velocity.0).hypot(o.step.1 - o.velocity.1);
        let jump = off > JUMP * o.size;
        let suspect = o.low
            && ((o.confidence < below * self.recent && stuck)
                || (jump && o.confidence < self.recent));
        let coast =
            below > 0.0 && !o.lost && moving && predictable && suspect && self.frames < max_frames;
        if coast {
            self.frames += 1;
        } else {
            if !suspect || o.lost {
                // a trusted frame (or a new loss) ends the episode; a suspect frame past the
                // cap keeps the count, so coasting does not restart until the target is seen
                self.frames = 0;
            }
            // the reference learns from every frame that is not coasted, so after the cap it
            // settles on the new level
            self.recent = if !o.confidence.is_finite() {
                self.recent
            } else if self.recent > 0.0 && !o.lost {
                (1.0 - RECENT_GAIN) * self.recent + RECENT_GAIN * o.confidence
            } else {
                o.confidence
            };
        }
        coast
    }

    /// Learns how well the constant-velocity model predicts: `step` is a trusted result's
    /// move this frame, `velocity` the prediction it was made with.
    pub fn observe(&mut self, step: (f32, f32), velocity: (f32, f32)) {
        let e = (step.0 - velocity.0).powi(2) + (step.1 - velocity.1).powi(2);
        if e.is_finite() {
            self.residual2 = (1.0 - RECENT_GAIN) * self.residual2 + RECENT_GAIN * e;
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// A frame of a 30 px target predicted to move by `v` whose best candidate moved by `step`;
    /// a confidence under 0.9 counts towards loss.
    fn obs(confidence: f32, v: (f32, f32), step: (f32, f32)) -> Observation {
        Observation {
            confidence,
            lost: false,
            velocity: v,
            step,
            size: 30.0,
            low: confidence < 0.9,
        }
    }

    #[test]
    fn coasts_on_a_sudden_drop_onto_a_still_candidate_for_at_most_the_cap() {
        let mut c = Coast::default();
        let v = (-4.0, 0.0);
        for _ in 0..5 {
            c.observe(v, v);
            assert!(!c.decide(0.9, 3, obs(0.95, v, v)));
        }
        // 0.80 < 0.9 x 0.95 and the candidate stayed put: coasted, the reference stays 0.95
        assert!(c.decide(0.9, 3, obs(0.80, v, (0.0, 0.0))));
        assert!(c.decide(0.9, 3, obs(0.78, v, (-1.0, 0.5))));
        assert!(c.decide(0.9, 3, obs(0.79, v, (0.0, 0.0))));
        // the cap: the fourth suspect frame follows the measurement
        assert!(!c.decide(0.9, 3, obs(0.79, v, (0.0, 0.0))));
        // the target seen again ends the episode; the next drop coasts again
        for _ in 0..10 {
            c.decide(0.9, 3, obs(0.95, v, v));
        }
        assert!(c.decide(0.9, 3, obs(0.70, v, (0.0, 0.0))));
    }

    #[test]
    fn a_candidate_that_keeps_up_or_a_slow_decline_is_followed() {
        let mut c = Coast::default();
        let v = (2.0, 1.0);
        c.decide(0.9, 10, obs(0.95, v, v));
        // a drop, but the candidate made 80 % of the predicted move
        assert!(!c.decide(0.9, 10, obs(0.70, v, (1.6, 0.8))));
        // 0.97 down to 0.57 by 0.01 a frame: never 10 % under the recent level
        let mut c = Coast::default();
        for k in 0..40 {
            let conf = 0.97 - 0.01 * k as f32;
            assert!(
                !c.decide(0.9, 10, obs(conf, v, (0.0, 0.0))),
                "frame {k} ({conf})"
            );
        }
    }

    #[test]
    fn a_jump_off_the_prediction_is_coasted_unless_it_scores_above_the_recent_level() {
        let v = (1.0, 0.5);
        let fresh = || {
            let mut c = Coast::default();
            for _ in 0..5 {
                c.observe(v, v);
                c.decide(0.9, 10, obs(0.95, v, v));
            }
            c
        };
        // 10 px sideways (a third of the 30 px target) at 0.89: not a 10 % drop, but a jump
        assert!(fresh().decide(0.9, 10, obs(0.89, v, (-9.0, 0.5))));
        // the same jump scoring above the recent level is followed
        let above = Observation {
            low: true,
            ..obs(0.96, v, (-9.0, 0.5))
        };
        assert!(!fresh().decide(0.9, 10, above));
        // a 5 px step off the prediction is no jump
        assert!(!fresh().decide(0.9, 10, obs(0.89, v, (-4.0, 0.5))));
    }

    #[test]
    fn a_drop_that_does_not_count_towards_loss_is_followed() {
        let v = (-4.0, 0.0);
        let mut c = Coast::default();
        for _ in 0..5 {
            c.observe(v, v);
            c.decide(0.9, 10, obs(0.95, v, v));
        }
        // the same stuck drop and the same jump as above, on frames above the loss threshold
        let stuck = Observation {
            low: false,
            ..obs(0.70, v, (0.0, 0.0))
        };
        let jumped = Observation {
            low: false,
            ..obs(0.85, v, (6.0, 9.0))
        };
        assert!(!c.decide(0.9, 10, stuck));
        assert!(!c.decide(0.9, 10, jumped));
        // below the threshold, the stuck drop coasts
        assert!(c.decide(0.9, 10, Observation { low: true, ..stuck }));
    }

    #[test]
    fn an_unpredictable_motion_is_never_coasted() {
        let mut c = Coast::default();
        // the target swerves: prediction errors of 6 px on a 30 px target (0.2 of its size)
        for k in 0..10 {
            let v = (5.0, 0.0);
            let turn = if k % 2 == 0 { (5.0, 6.0) } else { (5.0, -6.0) };
            c.observe(turn, v);
            c.decide(0.9, 10, obs(0.95, v, turn));
        }
        assert!(!c.decide(0.9, 10, obs(0.5, (5.0, 0.0), (0.0, 0.0))));
    }

    #[test]
    fn never_coasts_when_off_lost_or_still() {
        let fresh = || {
            let mut c = Coast::default();
            c.decide(0.9, 10, obs(0.95, (3.0, 0.0), (3.0, 0.0)));
            c
        };
        let still = (0.0, 0.0);
        assert!(!fresh().decide(0.0, 10, obs(0.1, (3.0, 0.0), still)));
        let lost = Observation {
            lost: true,
            ..obs(0.1, (3.0, 0.0), still)
        };
        assert!(!fresh().decide(0.9, 10, lost));
        assert!(!fresh().decide(0.9, 10, obs(0.1, still, still)));
        assert!(!fresh().decide(0.9, 10, obs(0.1, (f32::NAN, 0.0), still)));
        assert!(!fresh().decide(0.9, 0, obs(0.1, (3.0, 0.0), still)));
        // NaN confidence: not below the reference, so not coasted
        assert!(!fresh().decide(0.9, 10, obs(f32::NAN, (3.0, 0.0), still)));
    }
}
