// SPDX-License-Identifier: MIT OR Apache-2.0
//! Boxes and the affine target state the particle filter samples over (Section III.C.1).

/// Axis-aligned box in frame pixels: top-left corner `(x, y)`, width `w`, height `h`.
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub struct BBox {
    /// Left edge.
    pub x: f32,
    /// Top edge.
    pub y: f32,
    /// Width.
    pub w: f32,
    /// Height.
    pub h: f32,
}

impl BBox {
    /// The box with top-left `(x, y)` and size `w x h`.
    pub const fn new(x: f32, y: f32, w: f32, h: f32) -> Self {
        BBox { x, y, w, h }
    }

    /// Centre `(x + w/2, y + h/2)`.
    pub fn centre(&self) -> (f32, f32) {
        (self.x + 0.5 * self.w, self.y + 0.5 * self.h)
    }

    /// Area, 0 when the width or height is not positive.
    pub fn area(&self) -> f32 {
        self.w.max(0.0) * self.h.max(0.0)
    }

    /// True when all four numbers are finite.
    pub fn is_finite(&self) -> bool {
        self.x.is_finite() && self.y.is_finite() && self.w.is_finite() && self.h.is_finite()
    }

    /// Intersection over union; 0 when either box is empty.
    pub fn iou(&self, other: &BBox) -> f32 {
        let x0 = self.x.max(other.x);
        let y0 = self.y.max(other.y);
        let x1 = (self.x + self.w).min(other.x + other.w);
        let y1 = (self.y + self.h).min(other.y + other.h);
        let inter = (x1 - x0).max(0.0) * (y1 - y0).max(0.0);
        let union = self.area() + other.area() - inter;
        if union > 0.0 {
            inter / union
        } else {
            0.0
        }
    }

    /// Distance between the two centres in pixels.
    pub fn centre_distance(&self, other: &BBox) -> f32 {
        let (ax, ay) = self.centre();
        let (bx, by) = other.centre();
        ((ax - bx).powi(2) + (ay - by).powi(2)).sqrt()
    }

    /// The part of the box inside a `width` x `height` frame (may be empty).
    pub fn clamp_to(&self, width: f32, height: f32) -> BBox {
        let x0 = self.x.clamp(0.0, width);
        let y0 = self.y.clamp(0.0, height);
        let x1 = (self.x + self.w).clamp(0.0, width);
        let y1 = (self.y + self.h).clamp(0.0, height);
        BBox::new(x0, y0, x1 - x0, y1 - y0)
    }

    /// Scale coordinates by `(sx, sy)`, e.g. after a resolution change.
    pub fn scaled(&self, sx: f32, sy: f32) -> BBox {
        BBox::new(self.x * sx, self.y * sy, self.w * sx, self.h * sy)
    }
}

/// The pose of a target (a particle): the six-parameter affine state of the paper in the IVT
/// convention: centre, scale, aspect, rotation, skew.
///
/// The target's box is `width = scale * w0`, `height = scale * aspect * h0` around `(cx, cy)`,
/// rotated by `rotation` radians and sheared by `skew`, where `w0 x h0` is the initial box size.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Pose {
    /// Centre, frame pixels.
    pub cx: f32,
    /// Centre, frame pixels.
    pub cy: f32,
    /// Size relative to the initial box.
    pub scale: f32,
    /// Height/width ratio relative to the initial box's.
    pub aspect: f32,
    /// Rotation, radians.
    pub rotation: f32,
    /// Shear of the template's rows against its columns.
    pub skew: f32,
}

impl Pose {
    /// How far apart two centres are along the farther axis (the Chebyshev distance): two
    /// candidates are the same one when it is under a fraction of the search window.
    pub fn centre_gap(&self, other: &Pose) -> f32 {
        (self.cx - other.cx).abs().max((self.cy - other.cy).abs())
    }

    /// The state of an initial box: its centre, scale and aspect 1, no rotation or skew.
    pub fn from_box(b: &BBox) -> Self {
        let (cx, cy) = b.centre();
        Pose {
            cx,
            cy,
            scale: 1.0,
            aspect: 1.0,
            rotation: 0.0,
            skew: 0.0,
        }
    }

    /// Width in pixels for an initial width `w0`.
    pub fn width(&self, w0: f32) -> f32 {
        self.scale * w0
    }

    /// Height in pixels for an initial height `h0`.
    pub fn height(&self, h0: f32) -> f32 {
        self.scale * self.aspect * h0
    }

    /// The affine map from template coordinates `(u, v)` in `[-0.5, 0.5]^2` to frame pixels:
    /// returns `(a11, a12, a21, a22)` with `p = c + A (u, v)`.
    pub fn matrix(&self, w0: f32, h0: f32) -> [f32; 4] {
        let (s, c) = self.rotation.sin_cos();
        let w = self.width(w0);
        let h = self.height(h0);
        // A = R(rotation) * [[1, skew], [0, 1]] * diag(w, h)
        [
            c * w,
            (c * self.skew - s) * h,
            s * w,
            (s * self.skew + c) * h,
        ]
    }

    /// The axis-aligned box reported for this state: the unrotated `w x h` box around the centre.
    /// Rotation and skew stay small under the default spreads, and OTB truth is axis-aligned.
    pub fn to_box(&self, w0: f32, h0: f32) -> BBox {
        let w = self.width(w0);
        let h = self.height(h0);
        BBox::new(self.cx - 0.5 * w, self.cy - 0.5 * h, w, h)
    }

    /// True when every component is finite.
    pub fn is_finite(&self) -> bool {
        self.cx.is_finite()
            && self.cy.is_finite()
            && self.scale.is_finite()
            && self.aspect.is_finite()
            && self.rotation.is_finite()
            && self.skew.is_finite()
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn iou_of_identical_disjoint_and_half_overlapping_boxes() {
        let a = BBox::new(0.0, 0.0, 10.0, 10.0);
        assert_eq!(a.iou(&a), 1.0);
        assert_eq!(a.iou(&BBox::new(20.0, 0.0, 10.0, 10.0)), 0.0);
        // overlap 5x10 = 50, union 150
        let b = BBox::new(5.0, 0.0, 10.0, 10.0);
        assert!((a.iou(&b) - 50.0 / 150.0).abs() < 1e-6);
    }

    #[test]
    fn state_round_trips_its_box() {
        let b = BBox::new(10.0, 20.0, 30.0, 40.0);
        let s = Pose::from_box(&b);
        assert_eq!(s.to_box(30.0, 40.0), b);
        let m = s.matrix(30.0, 40.0);
        assert_eq!(m, [30.0, 0.0, 0.0, 40.0]);
    }

    #[test]
    fn clamp_keeps_the_inside_part() {
        let b = BBox::new(-5.0, 90.0, 20.0, 20.0).clamp_to(100.0, 100.0);
        assert_eq!(b, BBox::new(0.0, 90.0, 15.0, 10.0));
    }
}
