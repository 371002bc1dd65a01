//! # tbn-inspector
//!
//! The interactive tangent-frame inspector of the `tbn` tool, as a library: embed
//! [`gui::Inspector`] in an eframe app, or run it with [`gui::run`]. The `tbn` binary adds
//! the command line (`tbn check`, `tbn tangents`, `tbn render`).

pub mod gui;
