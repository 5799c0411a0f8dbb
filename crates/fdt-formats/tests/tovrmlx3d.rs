//! The VRML97 flavour must parse in a plain VRML97 tool without a single warning.
//!
//! Runs `tovrmlx3d FILE --encoding=classic` (Debian package `view3dscene`) on the VRML97
//! flavour of the small scene and on every `*.vrml97.wrl` golden file, and fails on any output
//! to stderr (tovrmlx3d exits 0 even on errors). When the program is missing the test prints
//! `SKIPPED: tovrmlx3d not installed` and passes, unless `CI=true`.

mod common;

use common::{golden_dir, small_model, small_scene, small_tables};
use fdt_formats::mpeg4_vrml::{self, Flavour};
use std::path::Path;
use std::process::Command;

fn tovrmlx3d_available() -> bool {
    let found = Command::new("tovrmlx3d").arg("--version").output().is_ok();
    if !found {
        if std::env::var("CI").as_deref() == Ok("true") {
            panic!("tovrmlx3d is required in CI (apt-get install view3dscene)");
        }
        println!("SKIPPED: tovrmlx3d not installed");
    }
    found
}

fn stderr_of(path: &Path) -> String {
    let out = Command::new("tovrmlx3d")
        .arg(path)
        .arg("--encoding=classic")
        .output()
        .expect("run tovrmlx3d");
    String::from_utf8_lossy(&out.stderr).into_owned()
}

#[test]
fn vrml97_flavour_parses_without_warnings() {
    if !tovrmlx3d_available() {
        return;
    }
    let dir = tempfile::tempdir().unwrap();
    let (s, t) = (small_scene(), small_tables());
    let text = mpeg4_vrml::write(&small_model(&s, &t), Flavour::Vrml97).unwrap();
    let path = dir.path().join("small.wrl");
    std::fs::write(&path, text).unwrap();
    let err = stderr_of(&path);
    assert!(err.is_empty(), "tovrmlx3d reported:\n{err}");

    let mut checked = 0;
    for entry in std::fs::read_dir(golden_dir()).unwrap() {
        let p = entry.unwrap().path();
        if p.to_string_lossy().ends_with(".vrml97.wrl") {
            let err = stderr_of(&p);
            assert!(
                err.is_empty(),
                "{}: tovrmlx3d reported:\n{err}",
                p.display()
            );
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
    let dir = tempfile::tempdir().unwrap();
    let (s, t) = (small_scene(), small_tables());
    let text = mpeg4_vrml::write(&small_model(&s, &t), Flavour::Wrl).unwrap();
    let path = dir.path().join("small.wrl");
    std::fs::write(&path, text).unwrap();
    assert!(stderr_of(&path).contains("Face"));
}
