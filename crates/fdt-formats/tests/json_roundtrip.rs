//! JSON: write → read gives the same tables, the document is deterministic, bad input gets a
//! located error.

mod common;

use common::strategy;
use common::{small_model, small_scene, small_tables};
use fdt_formats::json::{self, JsonError, JsonObject};
use proptest::prelude::*;

#[test]
fn small_scene_reads_back() {
    let (s, t) = (small_scene(), small_tables());
    let model = small_model(&s, &t);
    let doc = json::read(&json::write(&model)).unwrap();
    assert_eq!(doc.tables, t);
    assert_eq!(doc.model, "small-scene");
    assert_eq!(doc.version, json::SCHEMA_VERSION);
    let labels: Vec<&str> = doc
        .feature_points
        .iter()
        .map(|f| f.label.as_str())
        .collect();
    assert_eq!(labels, ["2.1", "2.10", "3.5"]);
    assert_eq!(doc.pivots.len(), 1);
    assert_eq!(doc.pivots[0].center, [-0.3, 0.35, 0.12]);
    assert!(doc.objects.contains(&JsonObject::Mesh {
        name: "mesh#2".into(),
        vertices: 3,
        polygons: 1
    }));
}

#[test]
fn writing_is_deterministic_across_threads() {
    let (s, t) = (small_scene(), small_tables());
    let model = small_model(&s, &t);
    let first = json::write(&model);
    std::thread::scope(|sc| {
        let handles: Vec<_> = (0..4).map(|_| sc.spawn(|| json::write(&model))).collect();
        for h in handles {
            assert_eq!(h.join().unwrap(), first);
        }
    });
}

#[test]
fn syntax_error_has_line_and_column() {
    let text = "{\n  \"schema\": \"fdt-build/faceDefTables\",\n  \"version\": 1,,\n}";
    let e = json::read(text).unwrap_err();
    assert_eq!(e.line_col().map(|l| l.0), Some(3));
    let mut map = fdt_diag::SourceMap::new();
    let f = map.add("t.json", text);
    let rendered = map.render(&e.to_diagnostic(f, text));
    assert!(rendered.contains("t.json:3:"), "{rendered}");
    assert!(rendered.contains("help:"), "{rendered}");
}

#[test]
fn other_schemas_and_versions_are_refused() {
    let e = json::read(r#"{"schema": "something/else", "version": 1}"#).unwrap_err();
    assert!(matches!(e, JsonError::WrongSchema { .. }), "{e}");
    let e = json::read(r#"{"version": 1}"#).unwrap_err();
    assert!(matches!(e, JsonError::WrongSchema { .. }), "{e}");
    let e = json::read(r#"{"schema": "fdt-build/faceDefTables", "version": 2}"#).unwrap_err();
    assert_eq!(e, JsonError::Version { found: 2 });
}

#[test]
fn broken_tables_are_refused() {
    let text = r#"{"schema": "fdt-build/faceDefTables", "version": 1, "tables": [
        {"fapID": 3, "faceDefMesh": [{"target": "Skin", "intervalBorders": [0, 10],
          "coordIndex": [1, 2], "displacements": [[0, 0, 0]]}]}]}"#;
    let e = json::read(text).unwrap_err();
    assert!(
        matches!(e, JsonError::Table(ref m) if m.contains("displacements")),
        "{e}"
    );
    let text = r#"{"schema": "fdt-build/faceDefTables", "version": 1, "tables": [
        {"fapID": 23, "faceDefTransform": [{"target": "E", "fieldId": 7}]}]}"#;
    let e = json::read(text).unwrap_err();
    assert!(
        matches!(e, JsonError::Table(ref m) if m.contains("fieldId 7")),
        "{e}"
    );
    let text = r#"{"schema": "fdt-build/faceDefTables", "version": 1, "tables": [{"fapID": 99}]}"#;
    assert!(matches!(json::read(text), Err(JsonError::Table(_))));
}

#[test]
fn unknown_keys_are_ignored_and_defaults_apply() {
    let text = r#"{"schema": "fdt-build/faceDefTables", "version": 1, "future": [1, 2],
        "tables": [{"fapID": 48, "faceDefTransform": [{"target": "Head", "fieldId": 1}]}]}"#;
    let doc = json::read(text).unwrap();
    let t = &doc.tables.tables[0];
    assert_eq!(t.high_level_select, 1);
    assert_eq!(t.transforms[0].rotation, [0.0, 0.0, 1.0, 0.0]);
    assert_eq!(t.transforms[0].scale, [1.0, 1.0, 1.0]);
}

proptest! {
    #![proptest_config(ProptestConfig::with_cases(256))]

    #[test]
    fn random_tables_round_trip(tables in strategy::tables()) {
        let scene = small_scene();
        let model = small_model(&scene, &tables);
        let text = json::write(&model);
        let doc = json::read(&text).map_err(|e| TestCaseError::fail(format!("{e}\n{text}")))?;
        prop_assert_eq!(json::write(&model), text);
        prop_assert_eq!(&doc.tables, model.tables);
    }

    #[test]
    fn arbitrary_text_never_panics(text in ".{0,200}") {
        let _ = json::read(&text);
    }
}
