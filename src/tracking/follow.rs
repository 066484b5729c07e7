// SPDX-License-Identifier: MIT OR Apache-2.0
//! Which motion predicts the target: the scene's or the picture's (extension `camera_follow`).
//!
//! Camera-motion compensation moves the last position with the scene, which is right for a
//! target on the ground seen by a drifting camera. But UAV operators (and gimbals) keep the
//! target in the picture: the scene then streams past while the target stays put, and a
//! whole-frame estimate of a zooming or pitching camera is not even the scene's motion at the
//! target. So two constant-velocity predictors run side by side on the same results: one in
//! scene coordinates (last position + camera shift + the target's own velocity in the scene)
//! and one in picture coordinates (last position + its velocity in the picture). Under a
//! steady shift the two agree once their velocities have settled; they differ on the shift's
//! changes (a shake, an estimate that flickers between the water and the wake), which the
//! target follows on the ground and ignores when the camera follows it. The one whose recent
//! predictions were closer to the results decides where the search goes, and the lead changes
//! only when the other is clearly closer ([`SWITCH_RATIO`], [`SWITCH_GAP`]); the scene's leads
//! at the start, as without this extension (the interacting-multiple-model idea with hard,
//! hysteretic switching: Blom and Bar-Shalom, "The
//! interacting multiple model algorithm for systems with Markovian switching coefficients",
//! IEEE TAC 33(8), 1988).

/// Smoothing gain of the prediction errors.
const ERROR_GAIN: f32 = 0.2;

/// The other predictor takes over only when its error is below this fraction of the leading
/// one's, so two predictors that differ by noise do not alternate.
const SWITCH_RATIO: f32 = 0.5;

/// ... and only when the two differ by more than this (a tenth of the target size, squared):
/// below it either prediction lies well inside the search.
const SWITCH_GAP: f32 = 0.01;

/// The two predictors and their recent errors.
#[derive(Debug, Clone, Copy, Default, PartialEq)]
pub struct MotionSelect {
    /// Velocity in the scene (the camera's shift removed), pixels per frame.
    scene: (f32, f32),
    /// Velocity in the picture, pixels per frame.
    picture: (f32, f32),
    /// Smoothed squared prediction errors, in target sizes squared.
    err_scene: f32,
    err_picture: f32,
    /// The picture's predictor leads.
    following: bool,
}

impl MotionSelect {
    /// Whether the picture's predictor leads: the camera follows the target, and the scene's
    /// shift must not move the search. The scene's leads at the start.
    pub fn follows(&self) -> bool {
        self.following
    }

    /// The leading predictor's velocity.
    pub fn velocity(&self) -> (f32, f32) {
        if self.follows() {
            self.picture
        } else {
            self.scene
        }
    }

    /// Learns from a confident result: `last` the previous position in this frame's picture
    /// before any shift, `shift` the measured camera shift, `result` the new position,
    /// `gain` the velocity gain and `size` the target's size (no velocity step beyond it).
    /// Without `switching` (extension `camera_follow` off) the scene's predictor always leads
    /// and only the velocities are learnt.
    pub fn observe(
        &mut self,
        last: (f32, f32),
        shift: (f32, f32),
        result: (f32, f32),
        gain: f32,
        size: f32,
        switching: bool,
    ) {
        let size = size.max(1.0);
        // squared miss in target sizes, capped at two sizes so that one wild frame does not
        // outweigh many good ones
        let sq = |a: (f32, f32), b: (f32, f32)| {
            let (dx, dy) = ((a.0 - b.0) / size, (a.1 - b.1) / size);
            let e = dx * dx + dy * dy;
            if e.is_nan() {
                e
            } else {
                e.min(4.0)
            }
        };
        let pred_scene = (
            last.0 + shift.0 + self.scene.0,
            last.1 + shift.1 + self.scene.1,
        );
        let pred_picture = (last.0 + self.picture.0, last.1 + self.picture.1);
        let e_s = sq(result, pred_scene);
        let e_p = sq(result, pred_picture);
        if !switching {
            self.following = false;
        } else if e_s.is_finite() && e_p.is_finite() {
            self.err_scene += ERROR_GAIN * (e_s - self.err_scene);
            self.err_picture += ERROR_GAIN * (e_p - self.err_picture);
            let (lead, other) = if self.following {
                (self.err_picture, self.err_scene)
            } else {
                (self.err_scene, self.err_picture)
            };
            if other < SWITCH_RATIO * lead && lead - other > SWITCH_GAP {
                self.following = !self.following;
            }
        }
        // the scene's velocity is the tracker's velocity without `camera_follow`: while the
        // scene leads, the predictions are bit for bit those without the extension
        let step = |v: f32| {
            if v.is_finite() {
                v.clamp(-size, size)
            } else {
                0.0
            }
        };
        let ema = |v: (f32, f32), d: (f32, f32)| {
            (
                (1.0 - gain) * v.0 + gain * step(d.0),
                (1.0 - gain) * v.1 + gain * step(d.1),
            )
        };
        let shifted = (last.0 + shift.0, last.1 + shift.1);
        self.scene = ema(self.scene, (result.0 - shifted.0, result.1 - shifted.1));
        self.picture = ema(self.picture, (result.0 - last.0, result.1 - last.1));
    }

    /// Forgets the velocities (a re-detection moved the target), keeping which model leads.
    pub fn stop(&mut self) {
        self.scene = (0.0, 0.0);
        self.picture = (0.0, 0.0);
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// Feeds `frames` results made by `motion(k) -> (shift, target's step in the picture)`.
    fn feed(
        m: &mut MotionSelect,
        frames: usize,
        motion: impl Fn(usize) -> ((f32, f32), (f32, f32)),
    ) -> Vec<bool> {
        let mut at = (100.0f32, 100.0f32);
        let mut leads = Vec::new();
        for k in 0..frames {
            let (shift, step) = motion(k);
            let next = (at.0 + step.0, at.1 + step.1);
            m.observe(at, shift, next, 0.3, 40.0, true);
            leads.push(m.follows());
            at = next;
        }
        leads
    }

    /// The scene's shift flickers between 10 and 30 px a frame.
    fn flicker(k: usize) -> (f32, f32) {
        (0.0, if k.is_multiple_of(2) { 10.0 } else { 30.0 })
    }

    #[test]
    fn a_camera_that_follows_its_target_hands_the_prediction_to_the_picture() {
        let mut m = MotionSelect::default();
        assert!(!m.follows(), "the scene leads at the start");
        let leads = feed(&mut m, 10, |k| (flicker(k), (0.0, 0.0)));
        assert!(m.follows(), "{leads:?} {m:?}");
        let v = m.velocity();
        assert!(v.0.abs() < 1e-6 && v.1.abs() < 1e-6, "{v:?}");
    }

    #[test]
    fn a_target_on_the_ground_keeps_the_scene_prediction_and_its_own_velocity() {
        // the camera shakes by 20 px, the target drives 3 px a frame through the scene
        let mut m = MotionSelect::default();
        let shake = |k: usize| if k.is_multiple_of(2) { -20.0 } else { 20.0 };
        let leads = feed(&mut m, 20, |k| ((shake(k), 0.0), (shake(k) + 3.0, 0.0)));
        assert!(leads.iter().all(|&f| !f), "{leads:?}");
        let v = m.velocity();
        assert!((v.0 - 3.0).abs() < 0.01 && v.1.abs() < 1e-6, "{v:?}");
    }

    #[test]
    fn predictors_that_differ_by_less_than_the_gap_do_not_switch() {
        // a still camera whose estimate jitters by a pixel (1/40 of the target): the picture
        // predicts better, but not by enough to matter
        let mut m = MotionSelect::default();
        let jitter = |k: usize| if k.is_multiple_of(3) { 1.0 } else { -0.5 };
        let leads = feed(&mut m, 200, |k| ((jitter(k), -jitter(k)), (2.0, 0.0)));
        assert!(leads.iter().all(|&f| !f), "{m:?}");
    }

    #[test]
    fn the_lead_changes_back_when_the_target_rides_with_the_scene_again() {
        let mut m = MotionSelect::default();
        feed(&mut m, 10, |k| (flicker(k), (0.0, 0.0)));
        assert!(m.follows());
        let leads = feed(&mut m, 20, |k| (flicker(k), flicker(k)));
        let back = leads.iter().position(|&f| !f);
        // the errors are smoothed with a gain of 0.2 and must halve: a few frames
        assert!(back.is_some_and(|k| k <= 8), "{leads:?}");
        assert!(leads[back.unwrap()..].iter().all(|&f| !f), "{leads:?}");
    }

    #[test]
    fn bad_numbers_neither_poison_the_errors_nor_the_velocities() {
        let mut m = MotionSelect::default();
        feed(&mut m, 10, |k| (flicker(k), (0.0, 0.0)));
        m.observe(
            (100.0, 100.0),
            (f32::NAN, 0.0),
            (100.0, 100.0),
            0.3,
            40.0,
            true,
        );
        m.observe(
            (100.0, 100.0),
            (0.0, f32::INFINITY),
            (100.0, 100.0),
            0.3,
            0.0,
            true,
        );
        m.observe(
            (f32::NAN, 100.0),
            (0.0, 0.0),
            (100.0, 100.0),
            0.3,
            40.0,
            true,
        );
        assert!(
            m.err_scene.is_finite() && m.err_picture.is_finite(),
            "{m:?}"
        );
        let v = m.velocity();
        assert!(v.0.is_finite() && v.1.is_finite(), "{v:?}");
        assert!(m.follows(), "{m:?}");
    }

    #[test]
    fn without_switching_the_scene_leads_and_its_velocity_is_learnt() {
        // the case that hands the lead to the picture when switching, with it off
        let mut m = MotionSelect::default();
        let mut at = (100.0f32, 100.0f32);
        for k in 0..10 {
            let next = (at.0 + 1.0, at.1);
            m.observe(at, flicker(k), next, 0.3, 40.0, false);
            assert!(!m.follows());
            at = next;
        }
        assert_eq!(m.velocity(), m.scene);
    }

    #[test]
    fn stopping_forgets_the_velocities_but_not_the_lead() {
        let mut m = MotionSelect::default();
        feed(&mut m, 10, |k| (flicker(k), (1.0, 0.0)));
        assert!(m.follows());
        m.stop();
        assert_eq!(m.velocity(), (0.0, 0.0));
        assert!(m.follows());
    }
}
