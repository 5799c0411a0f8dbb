//! Test support shared by the integration tests of the fdt-build crates.
//!
//! This crate is a dev-dependency only (`publish = false`); nothing in a shipped binary uses it.
//! It holds the pieces that several test suites need in exactly the same form, so that a rule
//! is written once:
//!
//! - [`tool`]: the project's rule for tests that need an external program. When the program
//!   is missing on a developer's machine the test prints `SKIPPED: <why>` and passes; when the
//!   environment variable `CI` is `true` a missing program is a failure, because CI must run
//!   every check. [`tool::require`] applies the rule; [`tool::decide`] is the rule itself.
//! - [`validators`]: the independent checkers our outputs must satisfy: the Khronos glTF
//!   validator (`node tests/gltf-validate/validate.mjs`, parsed into a
//!   [`validators::GltfReport`]) and `tovrmlx3d`, a VRML97 parser that exits 0 even on errors
//!   (so its stderr is the verdict: [`validators::VrmlRun`]).
//! - [`chromium`]: opening an HTML page in headless Chromium and taking a screenshot.
//! - [`fdt_layout`]: a minimal implementation of the `.fdt` container layout written apart from
//!   the real writer, for building files the writer would never produce (corrupt checksums,
//!   odd section orders, future minor versions).
//! - [`tables`]: the worked example of the MPEG-4 decode rule and other table pieces that
//!   several suites build.
//!
//! # Example
//!
//! ```no_run
//! use fdt_testkit::{tool, validators};
//!
//! # let path = std::path::Path::new("out.wrl");
//! // In a test: skip (or fail under CI=true) when tovrmlx3d is missing.
//! if tool::require(&tool::TOVRMLX3D, "VRML97 check") {
//!     validators::tovrmlx3d(path).assert_silent("out.wrl");
//! }
//! ```
//!
//! Library code never prints; this crate is the exception by purpose: a skip must be visible
//! in the test log.

pub mod chromium;
pub mod fdt_layout;
pub mod tables;
pub mod tool;
pub mod validators;

use std::path::PathBuf;

/// The root of the repository (where `tests/`, `models/` and `docs/` are).
///
/// Found from this crate's own manifest directory, so it is right whichever crate's test calls
/// it.
pub fn repo_root() -> PathBuf {
    PathBuf::from(env!("CARGO_MANIFEST_DIR")).join("../..")
}
