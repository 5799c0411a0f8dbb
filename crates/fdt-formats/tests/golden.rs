//! Golden files: the writers' output for the small synthetic scene, committed under
//! `tests/golden/`. Run with `UPDATE_GOLDEN=1` to rewrite them after an intended change, then
//! review the diff.

mod common;

use common::{golden_dir, small_model, small_scene, small_tables};
use fdt_formats::json;
use fdt_formats::mpeg4_vrml::{self, Flavour};

fn check(name: &str, text: &str) {
    let path = golden_dir().join(name);
    if std::env::var_os("UPDATE_GOLDEN").is_some() {
        std::fs::write(&path, text).unwrap();
        return;
    }
    let want = std::fs::read_to_string(&path).unwrap_or_else(|e| {
        panic!(
            "{}: {e} (run with UPDATE_GOLDEN=1 to create it)",
            path.display()
        )
    });
    if want != text {
        let line = want
            .lines()
            .zip(text.lines())
            .position(|(a, b)| a != b)
            .map_or(want.lines().count().min(text.lines().count()) + 1, |i| {
                i + 1
            });
        panic!(
            "{name} differs from the golden file at line {line}; if intended, rerun with UPDATE_GOLDEN=1 and review the diff"
        );
    }
}

#[test]
fn small_scene_wrl() {
    let (s, t) = (small_scene(), small_tables());
    check(
        "small-scene.wrl",
        &mpeg4_vrml::write(&small_model(&s, &t), Flavour::Wrl).unwrap(),
    );
}

#[test]
fn small_scene_bt() {
    let (s, t) = (small_scene(), small_tables());
    check(
        "small-scene.bt",
        &mpeg4_vrml::write(&small_model(&s, &t), Flavour::Bt).unwrap(),
    );
}

#[test]
fn small_scene_vrml97() {
    let (s, t) = (small_scene(), small_tables());
    check(
        "small-scene.vrml97.wrl",
        &mpeg4_vrml::write(&small_model(&s, &t), Flavour::Vrml97).unwrap(),
    );
}

#[test]
fn small_scene_json() {
    let (s, t) = (small_scene(), small_tables());
    check("small-scene.json", &json::write(&small_model(&s, &t)));
}
