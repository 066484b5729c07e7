// SPDX-License-Identifier: MIT OR Apache-2.0
#![allow(unused_doc_comments)]
#![warn(missing_docs)]

//! sparsetrack: a GStreamer element that follows targets (one, or many seeded and corrected
//! by a detector) through UAV video with the sparse-representation tracker of Wan et al.
//!
//! - [`tracking`]: the pure tracker core (no GStreamer types).
//! - [`eval`]: OTB sequence reading, frame decoding and metrics.
//! - [`core_run`]: the core over decoded frames, reported as the element reports it (the
//!   tools' and tests' quick loop).
//! - the `sparsetracker` element, registered by [`plugin_register_static`]; its public types
//!   (enums, typed bus messages) are in [`sparsetracker`].

/**
 * plugin-sparsetrack:
 *
 * Since: plugins-rs-0.1.0
 */
use gst::glib;

pub mod core_run;
pub mod eval;
pub mod sparsetracker;
pub mod tracking;

fn plugin_init(plugin: &gst::Plugin) -> Result<(), glib::BoolError> {
    sparsetracker::register(plugin)?;
    Ok(())
}

/// The plugin descriptor and registration functions `gst::plugin_define!` generates (their
/// `#[no_mangle]` symbols are exported from the cdylib wherever the module sits).
mod plugin_desc {
    #![allow(missing_docs)] // the macro's items carry no doc comments
    use super::plugin_init;

    gst::plugin_define!(
        sparsetrack,
        env!("CARGO_PKG_DESCRIPTION"),
        plugin_init,
        concat!(env!("CARGO_PKG_VERSION"), "-", env!("COMMIT_ID")),
        // the crate is MIT OR Apache-2.0 (LICENSE-MIT, LICENSE-APACHE); GStreamer's licence list
        // has no way to say "or", so the plugin names the first choice, as gst-plugins-rs does
        "MIT/X11",
        env!("CARGO_PKG_NAME"),
        env!("CARGO_PKG_NAME"),
        // there is no published home yet: GStreamer's own default origin for such builds
        "Unknown package origin",
        env!("BUILD_REL_DATE")
    );
}

pub use plugin_desc::plugin_register_static;
