// SPDX-License-Identifier: MIT OR Apache-2.0
//! Offline evaluation on OTB-layout sequences.
//!
//! [`otb`] reads a sequence folder (`img/*.jpg` + `groundtruth_rect.txt`) and reads/writes
//! result files in the same `x,y,w,h` format; [`metrics`] computes the OTB-2013/2015 scores
//! (centre error, precision at 20 px, IoU, success at IoU > 0.5, success AUC). Both are plain
//! Rust. [`frames`] decodes a sequence's frames with GStreamer's own decoder, to the luma
//! plane the element tracks on.
//!
//! Scoring needs boxes only: it takes them from [`geometry`](crate::tracking::geometry), never
//! the tracker.
//!
//! ```ignore
//! // `ignore`: the crate path depends on where the module is mounted.
//! let seq = Sequence::open("sequences/Car4".as_ref())?;
//! let results: Vec<Option<BBox>> = run_tracker(&seq); // one entry per frame, None = lost
//! let s = summarize(&results, &seq.groundtruth);
//! println!("{}: precision@20 {:.3}, AUC {:.3}", seq.name, s.precision_20, s.auc);
//! ```

pub mod frames;
pub mod metrics;
pub mod otb;

/// The box type of [`geometry`](crate::tracking::geometry), the one the tracker uses too.
pub use crate::tracking::geometry::BBox;
pub use frames::{load_grey, try_load_grey, FrameChroma, GreyFrame};
pub use metrics::{
    auc, centre_error, iou, precision_curve, precision_thresholds, score_frames, success_curve,
    success_thresholds, summarize, FrameScores, Summary, PRECISION_THRESHOLD_PX, SUCCESS_THRESHOLD,
};
pub use otb::{
    parse_groundtruth, read_boxes, read_results_csv, sequences_dir, write_boxes, OtbError, Sequence,
};
