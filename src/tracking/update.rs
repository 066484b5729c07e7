// SPDX-License-Identifier: MIT OR Apache-2.0
//! Template update, Algorithm 2 (§III.C.2).

use super::dictionary::Dictionary;

/// What Algorithm 2 did this frame.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct UpdateOutcome {
    /// Average angle between the result and the positive templates, degrees (eq. 28).
    pub mean_angle_deg: f32,
    /// The positive template replaced, if any.
    pub replaced: Option<usize>,
}

/// Mean of `arccos⟨y, d_i⟩` over the positive templates, in degrees (eq. 28).
pub fn mean_angle_deg(dict: &Dictionary, y: &[f32]) -> f32 {
    let mut sum = 0.0;
    for k in 0..dict.np {
        let c = super::apg::dot(dict.atom(k), y).clamp(-1.0, 1.0);
        sum += c.acos();
    }
    (sum / dict.np as f32).to_degrees()
}

/// The thresholds of Algorithm 2.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct UpdateRule {
    /// τ, degrees.
    pub tau_deg: f32,
    /// ξ: at most round(ξ q) occluded pixels.
    pub xi: f32,
    /// ω: maximum weight.
    pub omega: f32,
}

/// Runs Algorithm 2 for the chosen result `y` (unit norm) with positive coefficients `alpha_p`
/// and `occluded` masked pixels.
///
/// Decisions where the paper is ambiguous:
/// - line 4 picks `argmin α_p`, while the text introduces the weights ζ to make exactly this
///   choice robust to the sparsity of α_p; we replace the template of smallest ζ (as in Mei and
///   Ling's L1 tracker, which this scheme follows).
/// - line 9, "adjust ζ to guarantee max(ζ) = ω", is read as a cap: weights above ω are set to ω
///   and the excess is shared among the others in proportion, repeated until none exceeds ω.
pub fn update_templates(
    dict: &mut Dictionary,
    y: &[f32],
    alpha_p: &[f32],
    occluded: usize,
    rule: UpdateRule,
    allow: bool,
) -> UpdateOutcome {
    let UpdateRule { tau_deg, xi, omega } = rule;
    let np = dict.np;
    // line 1
    for (z, a) in dict.weights.iter_mut().zip(alpha_p) {
        *z *= a.exp();
    }
    // line 2
    let angle = mean_angle_deg(dict, y);
    let delta = (xi * dict.q as f32).round() as usize;
    let mut replaced = None;
    // line 3
    if allow && angle >= tau_deg && occluded <= delta {
        let i0 = (0..np)
            .min_by(|&a, &b| dict.weights[a].total_cmp(&dict.weights[b]))
            .unwrap_or(0);
        dict.set_positive(i0, y); // lines 5 and 10: y is already unit norm
        dict.weights[i0] = median(&dict.weights);
        replaced = Some(i0);
    }
    // line 8
    normalise_sum(&mut dict.weights);
    // line 9
    cap_weights(&mut dict.weights, omega);
    UpdateOutcome {
        mean_angle_deg: angle,
        replaced,
    }
}

fn median(v: &[f32]) -> f32 {
    let mut s = v.to_vec();
    s.sort_by(|a, b| a.total_cmp(b));
    let n = s.len();
    if n == 0 {
        0.0
    } else if n % 2 == 1 {
        s[n / 2]
    } else {
        0.5 * (s[n / 2 - 1] + s[n / 2])
    }
}

fn normalise_sum(w: &mut [f32]) {
    let t: f32 = w.iter().sum();
    if t > 0.0 && t.is_finite() {
        w.iter_mut().for_each(|x| *x /= t);
    } else {
        let u = 1.0 / w.len() as f32;
        w.iter_mut().for_each(|x| *x = u);
    }
}

/// Caps weights at `omega` keeping the sum at 1 (requires `omega * len >= 1`).
pub fn cap_weights(w: &mut [f32], omega: f32) {
    for _ in 0..w.len() {
        let excess: f32 = w.iter().map(|x| (x - omega).max(0.0)).sum();
        if excess <= 1e-7 {
            break;
        }
        let free: f32 = w.iter().filter(|&&x| x < omega).sum();
        for x in w.iter_mut() {
            if *x >= omega {
                *x = omega;
            } else if free > 0.0 {
                *x += excess * *x / free;
            }
        }
        if free <= 0.0 {
            // every weight is capped: the uniform vector is the only feasible one left
            let u = 1.0 / w.len() as f32;
            w.iter_mut().for_each(|x| *x = u);
            break;
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn capping_keeps_the_sum_and_the_cap() {
        let mut w = vec![0.6, 0.1, 0.1, 0.1, 0.05, 0.05];
        cap_weights(&mut w, 0.3);
        let s: f32 = w.iter().sum();
        assert!((s - 1.0).abs() < 1e-5);
        assert!(w.iter().all(|&x| x <= 0.3 + 1e-6));
        assert!((w[0] - 0.3).abs() < 1e-6);
        // proportions among the uncapped weights are kept
        assert!((w[1] / w[4] - 2.0).abs() < 1e-4);
    }

    fn dictionary() -> Dictionary {
        use crate::tracking::geometry::{BBox, Pose};
        use crate::tracking::image::{LumaView, Plane};
        let (w, h) = (100, 80);
        let data: Vec<u8> = (0..w * h).map(|i| ((i % w) * 2 + (i / w)) as u8).collect();
        let v = LumaView::from_u8(&data, w, h, w).unwrap();
        let mut p = Plane::default();
        Plane::decimate(&v, 1, &mut p);
        let s = Pose::from_box(&BBox::new(30.0, 30.0, 20.0, 20.0));
        let mut rng = crate::tracking::rng::TrackerRng::new(1);
        Dictionary::new(&p, &s, 20.0, 20.0, 8, 5, 3, 2.0, 8.0, 20.0, &mut rng)
    }

    fn rule() -> UpdateRule {
        UpdateRule {
            tau_deg: 35.0,
            xi: 0.1,
            omega: 0.3,
        }
    }

    #[test]
    fn a_changed_appearance_replaces_the_lightest_template_with_the_median_weight() {
        let mut d = dictionary();
        d.weights = vec![0.3, 0.1, 0.25, 0.05, 0.3];
        // a patch far from every template: a checkerboard, unit norm
        let mut y: Vec<f32> = (0..64).map(|i| ((i + i / 8) % 2) as f32).collect();
        crate::tracking::image::normalise(&mut y);
        let alpha = [0.0; 5];
        let out = update_templates(&mut d, &y, &alpha, 0, rule(), true);
        assert!(out.mean_angle_deg >= 35.0, "{out:?}");
        assert_eq!(out.replaced, Some(3));
        assert_eq!(d.atom(3), &y[..]);
        // the new weight is the median before renormalisation (0.25), then sum 1 and cap ω
        let sum: f32 = d.weights.iter().sum();
        assert!((sum - 1.0).abs() < 1e-5);
        assert!(d.weights.iter().all(|&z| z <= 0.3 + 1e-6));
        assert!(
            (d.weights[3] - d.weights[2]).abs() < 1e-6,
            "{:?}",
            d.weights
        );
        // the Gram matrix follows the new template
        assert!((d.gram[3 * 8 + 3] - 1.0).abs() < 1e-5);
    }

    #[test]
    fn no_update_when_too_occluded_or_similar_or_not_allowed() {
        let mut y: Vec<f32> = (0..64).map(|i| ((i + i / 8) % 2) as f32).collect();
        crate::tracking::image::normalise(&mut y);
        let delta = (0.1f32 * 64.0).round() as usize;
        let mut d = dictionary();
        assert_eq!(
            update_templates(&mut d, &y, &[0.0; 5], delta + 1, rule(), true).replaced,
            None
        );
        assert_eq!(
            update_templates(&mut d, &y, &[0.0; 5], 0, rule(), false).replaced,
            None
        );
        assert!(update_templates(&mut d, &y, &[0.0; 5], delta, rule(), true)
            .replaced
            .is_some());
        // the target itself is close to the templates: no update
        let mut d = dictionary();
        let t = d.atom(0).to_vec();
        let out = update_templates(&mut d, &t, &[1.0, 0.0, 0.0, 0.0, 0.0], 0, rule(), true);
        assert!(
            out.mean_angle_deg < 35.0 && out.replaced.is_none(),
            "{out:?}"
        );
        // ζ ← ζ·exp(α): the used template gains weight
        assert!(d.weights[0] > d.weights[1]);
    }

    #[test]
    fn median_of_odd_and_even() {
        assert_eq!(median(&[3.0, 1.0, 2.0]), 2.0);
        assert_eq!(median(&[4.0, 1.0, 2.0, 3.0]), 2.5);
    }
}
