// SPDX-License-Identifier: MIT OR Apache-2.0
//! Detections given to the manager, and what it does with bad ones.

use crate::tracking::BBox;

/// One detected object in a frame, e.g. from an upstream detector's ROI or object-detection
/// meta.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Detection {
    /// Frame pixels, top-left origin.
    pub bbox: BBox,
    /// In [0, 1]; values outside are clamped, NaN ignores the detection.
    pub confidence: f32,
    /// An opaque class id (the element uses the GQuark of the class name). A detection with a
    /// class only matches tracks of the same class or of none.
    pub class: Option<u32>,
    /// The upstream object's own id (an ROI's id), reported back as the track's parent.
    pub upstream_id: Option<u64>,
}

impl Detection {
    /// A detection of `bbox` with `confidence`, no class, no upstream id.
    pub fn new(bbox: BBox, confidence: f32) -> Self {
        Detection {
            bbox,
            confidence,
            class: None,
            upstream_id: None,
        }
    }

    /// The same with class `class`.
    pub fn with_class(self, class: u32) -> Self {
        Detection {
            class: Some(class),
            ..self
        }
    }

    /// The same with the upstream object's id `id`.
    pub fn with_upstream_id(self, id: u64) -> Self {
        Detection {
            upstream_id: Some(id),
            ..self
        }
    }
}

/// What happened to a frame's detections before association.
#[derive(Debug, Clone, Copy, Default, PartialEq, Eq)]
pub struct DetectionCounts {
    /// Detections given.
    pub given: usize,
    /// Kept for association (after clamping).
    pub used: usize,
    /// Ignored: a NaN or infinite field, no overlap with the frame, smaller than the minimum
    /// size once clamped, or below the minimum confidence.
    pub ignored: usize,
    /// Valid but beyond the per-frame cap (the least confident are dropped).
    pub capped: usize,
}

/// A detection kept for association: clamped to the frame, with its index in the caller's
/// slice.
#[derive(Debug, Clone, Copy)]
pub(super) struct Kept {
    pub index: usize,
    pub det: Detection,
}

/// Applies the documented rules: a detection with a non-finite box or confidence, no overlap
/// with the frame, a clamped side below `min_size`, or a confidence below `min_confidence` is
/// ignored; a box partly outside is clamped to the frame; confidence is clamped to [0, 1]; of
/// the rest, only the `cap` most confident are kept (ties by order given).
pub(super) fn sanitise(
    dets: &[Detection],
    frame_w: usize,
    frame_h: usize,
    min_size: f32,
    min_confidence: f32,
    cap: usize,
) -> (Vec<Kept>, DetectionCounts) {
    let (fw, fh) = (frame_w as f32, frame_h as f32);
    let mut kept: Vec<Kept> = dets
        .iter()
        .enumerate()
        .filter_map(|(index, d)| {
            if !d.bbox.is_finite() || !d.confidence.is_finite() {
                return None;
            }
            let confidence = d.confidence.clamp(0.0, 1.0);
            if confidence < min_confidence {
                return None;
            }
            let bbox = d.bbox.clamp_to(fw, fh);
            if bbox.w < min_size || bbox.h < min_size || d.bbox.w <= 0.0 || d.bbox.h <= 0.0 {
                return None;
            }
            Some(Kept {
                index,
                det: Detection {
                    bbox,
                    confidence,
                    ..*d
                },
            })
        })
        .collect();
    let valid = kept.len();
    if kept.len() > cap {
        // stable: equal confidences keep the order given
        kept.sort_by(|a, b| b.det.confidence.total_cmp(&a.det.confidence));
        kept.truncate(cap);
        kept.sort_by_key(|k| k.index);
    }
    let counts = DetectionCounts {
        given: dets.len(),
        used: kept.len(),
        ignored: dets.len() - valid,
        capped: valid - kept.len(),
    };
    (kept, counts)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn bad_detections_are_ignored_clamped_or_capped() {
        let d = |x, y, w, h, c| Detection::new(BBox::new(x, y, w, h), c);
        let dets = [
            d(10.0, 10.0, 20.0, 20.0, 0.9),        // kept
            d(f32::NAN, 10.0, 20.0, 20.0, 0.9),    // NaN box
            d(10.0, 10.0, 20.0, 20.0, f32::NAN),   // NaN confidence
            d(500.0, 500.0, 20.0, 20.0, 0.9),      // outside
            d(10.0, 10.0, 0.0, 20.0, 0.9),         // zero width
            d(30.0, 30.0, -20.0, 20.0, 0.9),       // negative width
            d(-10.0, 90.0, 30.0, 30.0, 7.0),       // clamped to 0,90,20,10; confidence 1
            d(98.0, 10.0, 20.0, 20.0, 0.9),        // 2 px inside: below min size
            d(0.0, 0.0, f32::INFINITY, 20.0, 0.9), // infinite
            d(40.0, 40.0, 20.0, 20.0, 0.1),        // below min confidence
        ];
        let (kept, counts) = sanitise(&dets, 100, 100, 4.0, 0.2, 100);
        assert_eq!(kept.iter().map(|k| k.index).collect::<Vec<_>>(), [0, 6]);
        assert_eq!(kept[1].det.bbox, BBox::new(0.0, 90.0, 20.0, 10.0));
        assert_eq!(kept[1].det.confidence, 1.0);
        assert_eq!(
            counts,
            DetectionCounts {
                given: 10,
                used: 2,
                ignored: 8,
                capped: 0
            }
        );
    }

    #[test]
    fn the_cap_keeps_the_most_confident_in_order_given() {
        let dets: Vec<Detection> = (0..5000)
            .map(|i| Detection::new(BBox::new(1.0, 1.0, 10.0, 10.0), (i % 10) as f32 / 10.0))
            .collect();
        let (kept, counts) = sanitise(&dets, 100, 100, 4.0, 0.0, 256);
        assert_eq!(kept.len(), 256);
        assert_eq!(counts.capped, 5000 - 256);
        assert!(kept.iter().all(|k| k.det.confidence == 0.9));
        assert!(kept.windows(2).all(|w| w[0].index < w[1].index));
        assert_eq!(kept[0].index, 9);
    }
}
