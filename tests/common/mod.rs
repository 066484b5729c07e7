// SPDX-License-Identifier: MIT OR Apache-2.0
pub mod frames;
pub mod scenes;
