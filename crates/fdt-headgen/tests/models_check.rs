//! The shipped models and the small test head through the project's own front end and
//! semantics resolver: every file loads, resolves without errors, and warns about nothing
//! except the feature points its semantics file itself declares absent.

use fdt_diag::SourceMap;
use std::path::{Path, PathBuf};

fn repo() -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR")).join("../..")
}

/// Loads `mesh` and `semantics`, resolves them, and returns the rendered warnings.
fn check(mesh: &str, semantics: &str) -> (fdt_semantics::FaceModel, Vec<String>) {
    let root = repo();
    let mut sources = SourceMap::new();
    let (scene, load_warnings) = match fdt_scene::load::load(&root.join(mesh), &mut sources) {
        Ok(ok) => ok,
        Err(fdt_scene::LoadError::Invalid(d)) => panic!("{mesh}:\n{}", sources.render_all(&d)),
        Err(e) => panic!("{mesh}: {e:?}"),
    };
    assert!(
        load_warnings.is_empty(),
        "{mesh} loads with warnings:\n{}",
        sources.render_all(&load_warnings)
    );
    let (sem, parse_warnings) =
        match fdt_semantics::load_semantics(&root.join(semantics), &mut sources) {
            Ok(ok) => ok,
            Err(fdt_semantics::SemanticsError::Invalid(d)) => {
                panic!("{semantics}:\n{}", sources.render_all(&d))
            }
            Err(e) => panic!("{semantics}: {e:?}"),
        };
    assert!(
        parse_warnings.is_empty(),
        "{semantics} parses with warnings:\n{}",
        sources.render_all(&parse_warnings)
    );
    let (model, warnings) = match fdt_semantics::resolve(scene, &sem, &sources) {
        Ok(ok) => ok,
        Err(d) => panic!("{semantics} does not resolve:\n{}", sources.render_all(&d)),
    };
    let rendered = warnings
        .iter()
        .map(|w| sources.render_all(&fdt_diag::Diagnostics(vec![w.clone()])))
        .collect();
    (model, rendered)
}

/// Warnings that are not about a feature point the file declares absent.
fn unexpected(model: &fdt_semantics::FaceModel, warnings: &[String]) -> Vec<String> {
    warnings
        .iter()
        .filter(|w| {
            !model
                .absent_feature_points
                .keys()
                .any(|fp| w.contains(&format!("{fp} ")) || w.contains(&format!("`{fp}`")))
        })
        .cloned()
        .collect()
}

/// What `cargo test -- --nocapture` shows: the resolution result, like `fdt-build check`.
fn report(model: &fdt_semantics::FaceModel, warnings: &[String]) {
    eprintln!(
        "{}: {} feature points, {} absent, {} roles, {} warnings\n  frame {:?}\n  fapu {:?}",
        model.name,
        model.feature_points.len(),
        model.absent_feature_points.len(),
        model.roles.len(),
        warnings.len(),
        model.frame,
        model.fapu
    );
    for w in warnings {
        eprintln!("{w}");
    }
}

#[test]
fn mediapipe_face_resolves_cleanly() {
    let (model, warnings) = check(
        "models/mediapipe-face/mediapipe-face.obj",
        "models/mediapipe-face/semantics.toml",
    );
    assert_eq!(
        model.feature_points.len() + model.absent_feature_points.len(),
        84
    );
    report(&model, &warnings);
    let bad = unexpected(&model, &warnings);
    assert!(bad.is_empty(), "{}", bad.join("\n"));
}

#[test]
fn reference_head_resolves_cleanly() {
    let (model, warnings) = check(
        "models/reference-head/reference-head.wrl",
        "models/reference-head/semantics.toml",
    );
    assert_eq!(
        model.feature_points.len() + model.absent_feature_points.len(),
        84
    );
    // Every built-in role but hair is played.
    assert_eq!(
        model.roles.len(),
        14,
        "{:?}",
        model.roles.keys().collect::<Vec<_>>()
    );
    report(&model, &warnings);
    let bad = unexpected(&model, &warnings);
    assert!(bad.is_empty(), "{}", bad.join("\n"));
}

#[test]
fn small_head_resolves_cleanly() {
    let (model, warnings) = check("tests/heads/small-head.wrl", "tests/heads/small-head.toml");
    assert_eq!(
        model.feature_points.len() + model.absent_feature_points.len(),
        84
    );
    report(&model, &warnings);
    let bad = unexpected(&model, &warnings);
    assert!(bad.is_empty(), "{}", bad.join("\n"));
}
