// SPDX-License-Identifier: MIT OR Apache-2.0
//! OTB-style evaluation of `sparsetracker` and GStreamer's `cvtracker` through real
//! pipelines. Run `cargo run --release --example evaluate -- --help`.

mod app;

fn main() {
    std::process::exit(app::main_with_args(std::env::args().skip(1).collect()));
}
