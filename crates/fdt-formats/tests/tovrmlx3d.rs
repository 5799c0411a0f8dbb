//! The VRML97 flavour must parse in a plain VRML97 tool without a single warning.
//!
//! Runs `tovrmlx3d FILE --encoding=classic` (Debian package `view3dscene`) on the VRML97
//! flavour of the small scene and on every `*.vrml97.wrl` golden file, and fails on any output
//! to stderr (tovrmlx3d exits 0 even on errors). When the program is missing the test prints
//! `SKIPPED: tovrmlx3d not installed (…)` and passes, unless `CI=true`.

mod common;

use common::{golden_dir, small_model, small_scene, small_tables};
use fdt_formats::mpeg4_vrml::{self, Flavour};
use fdt_testkit::tool::{self, TOVRMLX3D};
use fdt_testkit::validators::tovrmlx3d;
use std::path::PathBuf;

/// The small scene written in `flavour` to a file in a fresh temporary folder.
fn small_scene_file(flavour: Flavour) -> (tempfile::TempDir, PathBuf) {
    let dir = tempfile::tempdir().unwrap();
    let (s, t) = (small_scene(), small_tables());
    let text = mpeg4_vrml::write(&small_model(&s, &t), flavour).unwrap();
    let path = dir.path().join("small.wrl");
    std::fs::write(&path, text).unwrap();
    (dir, path)
}

/// Skips (or fails under CI=true) when tovrmlx3d is missing.
fn tovrmlx3d_available() -> bool {
    tool::require(&TOVRMLX3D, "the VRML97 cross-check")
}

#[test]
fn vrml97_flavour_parses_without_warnings() {
    if !tovrmlx3d_available() {
        return;
    }
    let (_dir, path) = small_scene_file(Flavour::Vrml97);
    tovrmlx3d(&path).assert_silent("the small scene as VRML97");

    let mut checked = 0;
    for entry in std::fs::read_dir(golden_dir()).unwrap() {
        let p = entry.unwrap().path();
        if p.to_string_lossy().ends_with(".vrml97.wrl") {
            tovrmlx3d(&p).assert_silent(&p.display().to_string());
            checked += 1;
        }
    }
    assert!(checked >= 1, "no *.vrml97.wrl golden file found");
}

#[test]
fn plain_wrl_flavour_is_what_vrml97_tools_warn_about() {
    // The check above is only meaningful if tovrmlx3d does complain about undeclared MPEG-4
    // nodes: the .wrl flavour (no PROTOs) must draw a warning.
    if !tovrmlx3d_available() {
        return;
    }
    let (_dir, path) = small_scene_file(Flavour::Wrl);
    assert!(tovrmlx3d(&path).stderr.contains("Face"));
}
