// SPDX-License-Identifier: MIT OR Apache-2.0
//! One-pass evaluation scores, following the OTB-2013/2015 toolkit (Wu, Lim, Yang).
//!
//! Per frame:
//! * **centre error**: Euclidean distance in pixels between the centres of the result box and
//!   the ground-truth box;
//! * **IoU** (overlap): `area(A ∩ B) / area(A ∪ B)`, 0 when either box is empty.
//!
//! Per sequence:
//! * **precision curve**: fraction of frames with centre error `<= t` for `t` = 0, 1, …, 50 px;
//!   **precision at 20 px** is its value at `t = 20` (inclusive `<=`, as the toolkit);
//! * **success curve**: fraction of frames with IoU `> t` (strict `>`, as the toolkit) for
//!   `t` = 0, 0.05, …, 1; **success at 0.5** is its value at `t = 0.5`;
//! * **AUC**: the mean of the success curve over those 21 thresholds (the number OTB papers
//!   print in the success-plot legend). With strict `>`, a perfect tracker scores 20/21.
//!
//! Deliberate differences from the toolkit's `calcSeqErrRobust.m`:
//! * a frame without a result (`None`, or a non-finite box) is a failure, IoU 0 and centre
//!   error +∞, instead of silently reusing the previous frame's box;
//! * frames whose ground truth is `None` (UAV123's `NaN` rows) are left out of every score,
//!   instead of being counted with error -1;
//! * frame 0 is scored with whatever the results hold (the toolkit overwrites it with the
//!   ground truth; a tracker that reports its initial box there gets the same score).

use crate::tracking::geometry::BBox;

/// Centre-error threshold for the headline precision score, in pixels.
pub const PRECISION_THRESHOLD_PX: f64 = 20.0;
/// IoU threshold for the headline success score (counted when IoU is strictly greater).
pub const SUCCESS_THRESHOLD: f64 = 0.5;

/// The box's edges and size in f64, as the OTB toolkit computes its metrics.
fn wide(b: &BBox) -> [f64; 4] {
    [b.x, b.y, b.w, b.h].map(f64::from)
}

/// Intersection over union of two boxes (computed in f64); 0 when either is empty or not
/// finite.
pub fn iou(a: &BBox, b: &BBox) -> f64 {
    if !(a.is_finite() && b.is_finite()) {
        return 0.0;
    }
    let ([ax, ay, aw, ah], [bx, by, bw, bh]) = (wide(a), wide(b));
    let (area_a, area_b) = (aw.max(0.0) * ah.max(0.0), bw.max(0.0) * bh.max(0.0));
    if area_a <= 0.0 || area_b <= 0.0 {
        return 0.0;
    }
    let iw = (ax + aw).min(bx + bw) - ax.max(bx);
    let ih = (ay + ah).min(by + bh) - ay.max(by);
    if iw <= 0.0 || ih <= 0.0 {
        return 0.0;
    }
    let inter = iw * ih;
    // Rounding in x + w - x can push identical boxes a hair above 1.
    (inter / (area_a + area_b - inter)).clamp(0.0, 1.0)
}

/// Euclidean distance between the box centres `(x + w/2, y + h/2)`, in pixels. OTB uses
/// `x + (w-1)/2`; the shift is the same for both boxes, so centre distances agree.
pub fn centre_error(a: &BBox, b: &BBox) -> f64 {
    let ([ax, ay, aw, ah], [bx, by, bw, bh]) = (wide(a), wide(b));
    (ax + 0.5 * aw - bx - 0.5 * bw).hypot(ay + 0.5 * ah - by - 0.5 * bh)
}

/// Per-frame scores over the scored frames only (those with a ground-truth box), in order.
#[derive(Debug, Clone, PartialEq, Default)]
pub struct FrameScores {
    /// Pixels; +∞ where the tracker reported nothing.
    pub centre_error: Vec<f64>,
    /// In `[0, 1]`; 0 where the tracker reported nothing.
    pub iou: Vec<f64>,
}

/// Scores `results[i]` against `truth[i]`.
///
/// Frames whose truth is `None` are skipped. A result that is `None` or not finite counts as
/// a failure: IoU 0 and centre error +∞, so it fails every threshold. The truth decides which
/// frames exist: missing trailing results count as failures, extra results are ignored.
pub fn score_frames(results: &[Option<BBox>], truth: &[Option<BBox>]) -> FrameScores {
    let mut scores = FrameScores::default();
    for (i, t) in truth.iter().enumerate() {
        let Some(t) = t.filter(BBox::is_finite) else {
            continue;
        };
        match results.get(i).copied().flatten().filter(BBox::is_finite) {
            Some(r) => {
                scores.centre_error.push(centre_error(&r, &t));
                scores.iou.push(iou(&r, &t));
            }
            None => {
                scores.centre_error.push(f64::INFINITY);
                scores.iou.push(0.0);
            }
        }
    }
    scores
}

/// Fraction of `values` satisfying `pass`; NaN when there is nothing to score, because a
/// sequence without scored frames has no score (0 would read as "always wrong").
fn fraction(values: &[f64], pass: impl Fn(f64) -> bool) -> f64 {
    values.iter().filter(|&&v| pass(v)).count() as f64 / values.len() as f64
}

fn mean(values: impl Iterator<Item = f64>) -> f64 {
    let (sum, n) = values.fold((0.0, 0usize), |(s, n), v| (s + v, n + 1));
    sum / n as f64
}

/// Precision curve: for each threshold `t`, the fraction of frames with centre error `<= t`.
pub fn precision_curve(scores: &FrameScores, thresholds: &[f64]) -> Vec<f64> {
    thresholds
        .iter()
        .map(|&t| fraction(&scores.centre_error, |e| e <= t))
        .collect()
}

/// Success curve: for each threshold `t`, the fraction of frames with IoU `> t` (strict).
pub fn success_curve(scores: &FrameScores, thresholds: &[f64]) -> Vec<f64> {
    thresholds
        .iter()
        .map(|&t| fraction(&scores.iou, |v| v > t))
        .collect()
}

/// The 21 OTB overlap thresholds 0, 0.05, …, 1.0, computed as `i as f64 * 0.05` (so index 10 is
/// exactly 0.5 and index 20 exactly 1.0).
pub fn success_thresholds() -> Vec<f64> {
    (0..=20).map(|i| f64::from(i) * 0.05).collect()
}

/// The 51 OTB centre-error thresholds 0, 1, …, 50 px.
pub fn precision_thresholds() -> Vec<f64> {
    (0..=50).map(f64::from).collect()
}

/// Area under the success curve, OTB definition: the plain mean of the success rates (pass
/// `success_curve(_, &success_thresholds())`, i.e. 21 values). NaN for an empty curve.
pub fn auc(success: &[f64]) -> f64 {
    mean(success.iter().copied())
}

/// Headline scores of one run on one sequence.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Summary {
    /// Scored frames (ground truth present).
    pub frames: usize,
    /// Mean centre error in pixels over frames with a result (finite error); NaN if none.
    pub mean_centre_error: f64,
    /// Fraction of scored frames with centre error `<= 20` px.
    pub precision_20: f64,
    /// Mean IoU over scored frames, failures counting 0.
    pub mean_iou: f64,
    /// Fraction of scored frames with IoU `> 0.5`.
    pub success_50: f64,
    /// Mean of the success curve over the 21 thresholds 0, 0.05, …, 1.
    pub auc: f64,
    /// Scored frames where the tracker reported no (finite) box.
    pub failures: usize,
}

/// All headline scores at once; rates are NaN when no frame has ground truth.
pub fn summarize(results: &[Option<BBox>], truth: &[Option<BBox>]) -> Summary {
    let scores = score_frames(results, truth);
    Summary {
        frames: scores.iou.len(),
        mean_centre_error: mean(
            scores
                .centre_error
                .iter()
                .copied()
                .filter(|e| e.is_finite()),
        ),
        precision_20: fraction(&scores.centre_error, |e| e <= PRECISION_THRESHOLD_PX),
        mean_iou: mean(scores.iou.iter().copied()),
        success_50: fraction(&scores.iou, |v| v > SUCCESS_THRESHOLD),
        auc: auc(&success_curve(&scores, &success_thresholds())),
        // score_frames encodes exactly the failures as +∞.
        failures: scores
            .centre_error
            .iter()
            .filter(|e| e.is_infinite())
            .count(),
    }
}

impl Summary {
    /// Field-wise mean, e.g. over runs with different seeds. Counts are rounded to the
    /// nearest integer; a NaN field in any run makes that mean NaN. An empty list gives zero
    /// counts and NaN scores.
    pub fn mean(list: &[Summary]) -> Summary {
        let avg = |f: fn(&Summary) -> f64| mean(list.iter().map(f));
        let count = |f: fn(&Summary) -> usize| {
            if list.is_empty() {
                0
            } else {
                (list.iter().map(f).sum::<usize>() as f64 / list.len() as f64).round() as usize
            }
        };
        Summary {
            frames: count(|s| s.frames),
            mean_centre_error: avg(|s| s.mean_centre_error),
            precision_20: avg(|s| s.precision_20),
            mean_iou: avg(|s| s.mean_iou),
            success_50: avg(|s| s.success_50),
            auc: avg(|s| s.auc),
            failures: count(|s| s.failures),
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    const EPS: f64 = 1e-12;

    fn rect(x: f64, y: f64, w: f64, h: f64) -> BBox {
        BBox::new(x as f32, y as f32, w as f32, h as f32)
    }

    fn close(a: f64, b: f64) -> bool {
        (a - b).abs() < EPS
    }

    fn scores(centre_error: Vec<f64>, iou: Vec<f64>) -> FrameScores {
        FrameScores { centre_error, iou }
    }

    #[test]
    fn iou_identical() {
        let a = rect(10.0, 20.0, 30.0, 40.0);
        assert_eq!(iou(&a, &a), 1.0);
        // Values whose x + w - x is inexact must still not exceed 1.
        let b = rect(0.1, 0.7, 0.2, 0.3);
        assert!(close(iou(&b, &b), 1.0) && iou(&b, &b) <= 1.0);
    }

    #[test]
    fn iou_disjoint_and_touching() {
        let a = rect(0.0, 0.0, 10.0, 10.0);
        assert_eq!(iou(&a, &rect(20.0, 20.0, 5.0, 5.0)), 0.0);
        assert_eq!(iou(&a, &rect(10.0, 0.0, 10.0, 10.0)), 0.0); // shares an edge only
        assert_eq!(iou(&a, &rect(0.0, 10.0, 10.0, 10.0)), 0.0);
    }

    #[test]
    fn iou_partial() {
        // Half-width shift: inter 50, union 150.
        let a = rect(0.0, 0.0, 10.0, 10.0);
        assert!(close(iou(&a, &rect(5.0, 0.0, 10.0, 10.0)), 1.0 / 3.0));
        // Diagonal: inter 2x2 = 4, union 16 + 16 - 4 = 28.
        let c = rect(0.0, 0.0, 4.0, 4.0);
        assert!(close(iou(&c, &rect(2.0, 2.0, 4.0, 4.0)), 4.0 / 28.0));
        assert_eq!(
            iou(&c, &rect(2.0, 2.0, 4.0, 4.0)),
            iou(&rect(2.0, 2.0, 4.0, 4.0), &c)
        );
    }

    #[test]
    fn iou_contained() {
        // Inner box 10x5 inside 10x10: inter 50, union 100, exactly 0.5.
        let a = rect(0.0, 0.0, 10.0, 10.0);
        assert_eq!(iou(&a, &rect(0.0, 0.0, 10.0, 5.0)), 0.5);
        // 2x2 in the middle of 10x10: 4 / 100.
        assert!(close(iou(&a, &rect(4.0, 4.0, 2.0, 2.0)), 0.04));
    }

    #[test]
    fn iou_empty_or_nan_is_zero() {
        let a = rect(0.0, 0.0, 10.0, 10.0);
        assert_eq!(iou(&a, &rect(1.0, 1.0, 0.0, 5.0)), 0.0);
        assert_eq!(iou(&a, &rect(1.0, 1.0, 5.0, -3.0)), 0.0);
        assert_eq!(
            iou(&rect(0.0, 0.0, 0.0, 0.0), &rect(0.0, 0.0, 0.0, 0.0)),
            0.0
        );
        assert_eq!(iou(&a, &rect(f64::NAN, 0.0, 10.0, 10.0)), 0.0);
    }

    #[test]
    fn centre_error_values() {
        let a = rect(0.0, 0.0, 10.0, 10.0); // centre (5, 5)
        assert_eq!(centre_error(&a, &a), 0.0);
        assert_eq!(centre_error(&a, &rect(3.0, 4.0, 10.0, 10.0)), 5.0); // 3-4-5
                                                                        // Different sizes: centre (3, 2), offset (2, 3).
        assert!(close(
            centre_error(&a, &rect(1.0, 1.0, 4.0, 2.0)),
            13f64.sqrt()
        ));
    }

    #[test]
    fn thresholds() {
        let s = success_thresholds();
        assert_eq!(s.len(), 21);
        assert_eq!((s[0], s[10], s[20]), (0.0, 0.5, 1.0));
        let p = precision_thresholds();
        assert_eq!(p.len(), 51);
        assert_eq!((p[0], p[20], p[50]), (0.0, 20.0, 50.0));
    }

    #[test]
    fn precision_at_20_is_inclusive() {
        let truth = [Some(rect(0.0, 0.0, 10.0, 10.0)); 2];
        // Offsets (12, 16): exactly 20 px, counted. (20.0001, 0): just over, not counted.
        let results = [
            Some(rect(12.0, 16.0, 10.0, 10.0)),
            Some(rect(20.0001, 0.0, 10.0, 10.0)),
        ];
        let s = score_frames(&results, &truth);
        assert_eq!(s.centre_error[0], 20.0);
        assert!(s.centre_error[1] > 20.0);
        assert_eq!(summarize(&results, &truth).precision_20, 0.5);
        let curve = precision_curve(
            &scores(vec![20.0, 20.0001], vec![0.0; 2]),
            &[19.0, 20.0, 21.0],
        );
        assert_eq!(curve, vec![0.0, 0.5, 1.0]);
    }

    #[test]
    fn success_is_strict() {
        let truth = [Some(rect(0.0, 0.0, 10.0, 10.0))];
        let results = [Some(rect(0.0, 0.0, 10.0, 5.0))]; // IoU exactly 0.5
        let sum = summarize(&results, &truth);
        assert_eq!(sum.mean_iou, 0.5);
        assert_eq!(sum.success_50, 0.0);
        let curve = success_curve(&scores(vec![0.0; 2], vec![0.5, 0.6]), &[0.45, 0.5, 0.6]);
        assert_eq!(curve, vec![1.0, 0.5, 0.0]);
    }

    #[test]
    fn auc_by_hand() {
        // IoU v passes the thresholds 0.05 i < v: 1.0 -> 20 of 21 (not 1.0 itself), 0.5 -> 10,
        // 0.32 -> 7 (0 .. 0.30), 0.0 -> none. AUC = (20 + 10 + 7 + 0) / (21 * 4) = 37/84.
        let s = scores(vec![0.0; 4], vec![1.0, 0.5, 0.32, 0.0]);
        let curve = success_curve(&s, &success_thresholds());
        assert_eq!(curve[0], 0.75); // 0.0 is not > 0
        assert_eq!(curve[6], 0.75); // t = 0.30: 1.0, 0.5, 0.32 pass
        assert_eq!(curve[7], 0.5); // t = 0.35: 1.0, 0.5 pass
        assert_eq!(curve[10], 0.25); // t = 0.5: only 1.0 (0.5 is not > 0.5)
        assert_eq!(curve[20], 0.0);
        assert!(close(auc(&curve), 37.0 / 84.0));
        // Plain mean of the given curve.
        assert!(close(auc(&[1.0, 0.5, 0.0]), 0.5));
        assert_eq!(auc(&[1.0; 21]), 1.0);
        // A perfect tracker: IoU 1 everywhere fails only the threshold 1.0.
        let perfect = scores(vec![0.0; 3], vec![1.0; 3]);
        assert!(close(
            auc(&success_curve(&perfect, &success_thresholds())),
            20.0 / 21.0
        ));
    }

    #[test]
    fn none_results_are_failures() {
        let t = Some(rect(0.0, 0.0, 10.0, 10.0));
        let truth = [t, t, t, t];
        // Frame 3 has no result at all (results too short): also a failure.
        let results = [t, None, Some(rect(f64::NAN, 0.0, 1.0, 1.0))];
        let s = score_frames(&results, &truth);
        assert_eq!(s.iou, vec![1.0, 0.0, 0.0, 0.0]);
        assert_eq!(s.centre_error[0], 0.0);
        assert!(s.centre_error[1..].iter().all(|e| *e == f64::INFINITY));
        let sum = summarize(&results, &truth);
        assert_eq!(sum.frames, 4);
        assert_eq!(sum.failures, 3);
        assert_eq!(sum.mean_centre_error, 0.0); // over the one finite error
        assert_eq!(sum.precision_20, 0.25);
        assert_eq!(sum.mean_iou, 0.25);
        assert_eq!(sum.success_50, 0.25);
        // Failures fail even the loosest threshold.
        let p = precision_curve(&s, &precision_thresholds());
        assert_eq!(p[50], 0.25);
    }

    #[test]
    fn nan_truth_frames_skipped() {
        let t = Some(rect(0.0, 0.0, 10.0, 10.0));
        let truth = [t, None, t, None];
        let far = Some(rect(500.0, 500.0, 10.0, 10.0));
        // The result in the truth-less frames does not matter, present or not.
        let results = [t, far, t, None];
        let sum = summarize(&results, &truth);
        assert_eq!(sum.frames, 2);
        assert_eq!(sum.failures, 0);
        assert_eq!(sum.precision_20, 1.0);
        assert_eq!(sum.mean_iou, 1.0);
        assert_eq!(sum.success_50, 1.0);
        assert!(close(sum.auc, 20.0 / 21.0));
    }

    #[test]
    fn summary_by_hand() {
        let t = rect(0.0, 0.0, 10.0, 10.0);
        let truth = [Some(t); 3];
        let results = [
            Some(t),                            // err 0,  IoU 1
            Some(rect(3.0, 4.0, 10.0, 10.0)),   // err 5,  IoU 6*7/(200-42) = 42/158
            Some(rect(30.0, 40.0, 10.0, 10.0)), // err 50, IoU 0
        ];
        let s = summarize(&results, &truth);
        assert_eq!(s.frames, 3);
        assert!(close(s.mean_centre_error, 55.0 / 3.0));
        assert!(close(s.precision_20, 2.0 / 3.0));
        assert!(close(s.mean_iou, (1.0 + 42.0 / 158.0) / 3.0));
        assert!(close(s.success_50, 1.0 / 3.0));
        // IoU 1 passes 20 thresholds, 42/158 = 0.2658 passes 0 .. 0.25 (6), 0 passes none.
        assert!(close(s.auc, 26.0 / 63.0));
        assert_eq!(s.failures, 0);
    }

    #[test]
    fn empty_scores_are_nan() {
        let s = summarize(&[], &[None, None]);
        assert_eq!(s.frames, 0);
        assert!(s.precision_20.is_nan() && s.auc.is_nan() && s.mean_centre_error.is_nan());
    }

    #[test]
    fn summary_mean() {
        let a = Summary {
            frames: 10,
            mean_centre_error: 2.0,
            precision_20: 1.0,
            mean_iou: 0.8,
            success_50: 0.9,
            auc: 0.7,
            failures: 1,
        };
        let b = Summary {
            frames: 10,
            mean_centre_error: 4.0,
            precision_20: 0.5,
            mean_iou: 0.4,
            success_50: 0.3,
            auc: 0.1,
            failures: 2,
        };
        let m = Summary::mean(&[a, b]);
        assert_eq!(m.frames, 10);
        assert_eq!(m.failures, 2); // 1.5 rounds up
        assert!(close(m.mean_centre_error, 3.0));
        assert!(close(m.precision_20, 0.75));
        assert!(close(m.mean_iou, 0.6));
        assert!(close(m.success_50, 0.6));
        assert!(close(m.auc, 0.4));
        assert_eq!(Summary::mean(&[a]), a);
        let e = Summary::mean(&[]);
        assert_eq!((e.frames, e.failures), (0, 0));
        assert!(e.auc.is_nan());
    }
}
