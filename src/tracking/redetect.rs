// SPDX-License-Identifier: MIT OR Apache-2.0
//! Re-detection while lost (extension `redetect`): where to search, one wide window a frame.
//! The same search also runs while still tracking once the filter has doubted its peak for
//! `redetect_unsure` frames in a row; a candidate must then also beat the sparse confidence at
//! the current position (`Tracker::redetect`).
//!
//! A lost target is searched with the correlation filter over a window [`FACTOR`] times wider
//! than the tracking window ([`CorrelationFilter::detect_wide`](super::correlation::CorrelationFilter::detect_wide)).
//! Most targets come back near where they were lost (an occluder, a blur), so every other lost
//! frame searches around the last position; the frames in between walk, nearest first, over
//! tiles of the same size covering the whole frame, so a target that reappears anywhere is
//! found within a number of frames twice the tile count. The best peaks are then verified by
//! the tracker with both models before it moves there.

use super::geometry::Pose;

/// Wide window side over the tracking window side.
pub const FACTOR: usize = 3;
/// Peaks of a wide response that are verified.
pub const CANDIDATES: usize = 3;

/// The search cursor of one lost episode, and the candidate of a search while tracking that
/// waits for the next frame (extension `redetect_confirm`).
#[derive(Debug, Clone, Default)]
pub struct Redetector {
    cursor: usize,
    pending: Option<(f32, f32)>,
}

/// What a search while tracking does on this frame (see [`Redetector::confirm`]).
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum Hold {
    /// Move to this verified candidate.
    Jump(Pose),
    /// Stay; this candidate is checked again on the next frame.
    Wait(Pose),
    /// Stay; nothing waits.
    Nothing,
}

impl Redetector {
    /// A new lost episode starts with the last position; nothing waits.
    pub fn reset(&mut self) {
        self.cursor = 0;
        self.pending = None;
    }

    /// The centre of the candidate that waits from the previous frame, taken: it waits one
    /// frame only.
    pub fn take_pending(&mut self) -> Option<(f32, f32)> {
        self.pending.take()
    }

    /// A jump while still tracking waits a frame: a look-alike the search finds as the target
    /// comes out from behind an occluder (S0601's queued cars after the gantry sign) is
    /// often the best candidate for a frame, then no longer. `held` is the candidate that
    /// waited, checked again on this frame (its confidence and place; `None` if it no longer
    /// passes), `found` this frame's best candidate, `apart` how far (along x or y) `found`
    /// must be from `held` to be another one. The held candidate is taken unless this frame
    /// found a better one elsewhere, which then waits in its turn.
    pub fn confirm(
        &mut self,
        held: Option<(f32, Pose)>,
        found: Option<(f32, Pose)>,
        apart: f32,
    ) -> Hold {
        let hold = match (held, found) {
            (Some((ch, h)), Some((cf, f))) if cf > ch && f.centre_gap(&h) > apart => Hold::Wait(f),
            (Some((_, h)), _) => Hold::Jump(h),
            (None, Some((_, f))) => Hold::Wait(f),
            (None, None) => Hold::Nothing,
        };
        self.pending = match hold {
            Hold::Wait(p) => Some((p.cx, p.cy)),
            _ => None,
        };
        hold
    }

    /// The centre of this lost frame's wide window of `tile` frame pixels, around `last` or
    /// on a tile of a `frame_w x frame_h` frame.
    pub fn next_centre(
        &mut self,
        last: (f32, f32),
        tile: f32,
        frame_w: usize,
        frame_h: usize,
    ) -> (f32, f32) {
        let k = self.cursor;
        self.cursor = self.cursor.wrapping_add(1);
        if k.is_multiple_of(2) {
            return last;
        }
        let tiles = tiles(last, tile, frame_w, frame_h);
        if tiles.is_empty() {
            return last;
        }
        tiles[(k / 2) % tiles.len()]
    }
}

/// Centres of tiles of side `tile`, overlapping by a quarter, covering the frame; nearest to
/// `last` first (ties in grid order).
pub fn tiles(last: (f32, f32), tile: f32, frame_w: usize, frame_h: usize) -> Vec<(f32, f32)> {
    let (w, h) = (frame_w as f32, frame_h as f32);
    if !(tile.is_finite() && tile > 1.0) || frame_w == 0 || frame_h == 0 {
        return Vec::new();
    }
    let step = 0.75 * tile;
    let axis = |len: f32| -> Vec<f32> {
        if len <= tile {
            return vec![0.5 * len];
        }
        let n = ((len - tile) / step).ceil() as usize + 1;
        // spread evenly from the first to the last tile that touches the edge
        let span = len - tile;
        (0..n)
            .map(|i| 0.5 * tile + span * i as f32 / (n - 1).max(1) as f32)
            .collect()
    };
    let (xs, ys) = (axis(w), axis(h));
    let mut out: Vec<(f32, f32)> = ys
        .iter()
        .flat_map(|&y| xs.iter().map(move |&x| (x, y)))
        .collect();
    let d = |p: &(f32, f32)| (p.0 - last.0).powi(2) + (p.1 - last.1).powi(2);
    out.sort_by(|a, b| d(a).total_cmp(&d(b)));
    out
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::tracking::geometry::BBox;

    #[test]
    fn tiles_cover_the_frame_and_the_search_alternates_with_the_last_position() {
        let t = tiles((100.0, 100.0), 300.0, 1280, 720);
        // every frame point is within half a tile of some centre
        for y in (0..720).step_by(20) {
            for x in (0..1280).step_by(20) {
                let (x, y) = (x as f32, y as f32);
                assert!(
                    t.iter()
                        .any(|c| (c.0 - x).abs() <= 150.0 && (c.1 - y).abs() <= 150.0),
                    "({x}, {y}) uncovered"
                );
            }
        }
        let mut r = Redetector::default();
        let first = r.next_centre((100.0, 100.0), 300.0, 1280, 720);
        assert_eq!(first, (100.0, 100.0));
        let second = r.next_centre((100.0, 100.0), 300.0, 1280, 720);
        assert_eq!(second, t[0]);
        assert_eq!(
            r.next_centre((100.0, 100.0), 300.0, 1280, 720),
            (100.0, 100.0)
        );
        assert_eq!(r.next_centre((100.0, 100.0), 300.0, 1280, 720), t[1]);
        // degenerate sizes give no tiles and fall back to the last position
        assert!(tiles((0.0, 0.0), f32::NAN, 100, 100).is_empty());
        assert_eq!(tiles((0.0, 0.0), 500.0, 100, 80), vec![(50.0, 40.0)]);
    }

    #[test]
    fn a_jump_while_tracking_waits_a_frame_and_a_better_candidate_elsewhere_waits_in_its_turn() {
        let at = |cx: f32, cy: f32| Pose::from_box(&BBox::new(cx - 10.0, cy - 10.0, 20.0, 20.0));
        let (a, b) = (at(100.0, 100.0), at(140.0, 100.0));
        let mut r = Redetector::default();
        // found once: it waits, and is what the next frame checks
        assert_eq!(r.confirm(None, Some((0.8, a)), 10.0), Hold::Wait(a));
        assert_eq!(r.take_pending(), Some((100.0, 100.0)));
        assert_eq!(r.take_pending(), None, "it waits one frame only");
        // held again, and nothing better elsewhere: the jump
        assert_eq!(r.confirm(Some((0.7, a)), None, 10.0), Hold::Jump(a));
        assert_eq!(r.take_pending(), None);
        // held again, and this frame's best is the same target (within `apart`): the jump
        let a2 = at(104.0, 98.0);
        assert_eq!(
            r.confirm(Some((0.7, a)), Some((0.9, a2)), 10.0),
            Hold::Jump(a)
        );
        // held, but a better candidate elsewhere: that one waits, nothing moves
        assert_eq!(
            r.confirm(Some((0.7, a)), Some((0.9, b)), 10.0),
            Hold::Wait(b)
        );
        assert_eq!(r.take_pending(), Some((140.0, 100.0)));
        // a worse candidate elsewhere does not stop the held one
        assert_eq!(
            r.confirm(Some((0.9, a)), Some((0.7, b)), 10.0),
            Hold::Jump(a)
        );
        // the held one no longer passes: the new one waits
        assert_eq!(r.confirm(None, Some((0.7, b)), 10.0), Hold::Wait(b));
        assert_eq!(r.confirm(None, None, 10.0), Hold::Nothing);
        assert_eq!(r.take_pending(), None);
        // a new lost episode forgets what waited
        r.confirm(None, Some((0.8, a)), 10.0);
        r.reset();
        assert_eq!(r.take_pending(), None);
    }
}
