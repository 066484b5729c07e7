// SPDX-License-Identifier: MIT OR Apache-2.0
#![allow(clippy::non_send_fields_in_send_ty, unused_doc_comments)]

//! sparsetrack: a GStreamer element that follows one target through UAV video with the
//! sparse-representation tracker of Wan et al.
//!
//! - [`tracking`]: the pure tracker core (no GStreamer types).
//! - [`eval`]: OTB sequence reading and metrics.
//! - the `sparsetracker` element, registered by [`plugin_register_static`].

/**
 * plugin-sparsetrack:
 *
 * Since: plugins-rs-0.1.0
 */
pub mod eval;
pub mod tracking;
