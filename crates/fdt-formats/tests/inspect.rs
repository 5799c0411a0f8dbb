//! `inspect` reads every format and reports the same tables for the same model.

mod common;

use common::{golden_dir, small_model, small_scene, small_tables};
use fdt_formats::inspect::{self, InspectError};
use fdt_formats::mpeg4_vrml::{self, Flavour};
use fdt_formats::{Format, json};
use std::path::Path;

fn fdt_bytes() -> Vec<u8> {
    let meta = fdt_table::FdtMeta {
        input_hash: [0; 32],
        tool_version: "fdt-build test",
        model_name: "small-scene",
        vertex_counts: &[("Skin", 5), ("mesh#2", 3)],
        ..fdt_table::FdtMeta::default()
    };
    fdt_table::write_fdt(&small_tables(), &meta).unwrap()
}

#[test]
fn every_table_format_gives_the_same_table_summary() {
    let (s, t) = (small_scene(), small_tables());
    let m = small_model(&s, &t);
    let files: Vec<(&str, Vec<u8>)> = vec![
        (
            "a.wrl",
            mpeg4_vrml::write(&m, Flavour::Wrl).unwrap().into_bytes(),
        ),
        (
            "a.bt",
            mpeg4_vrml::write(&m, Flavour::Bt).unwrap().into_bytes(),
        ),
        (
            "b.wrl",
            mpeg4_vrml::write(&m, Flavour::Vrml97).unwrap().into_bytes(),
        ),
        ("a.json", json::write(&m).into_bytes()),
        ("a.fdt", fdt_bytes()),
        ("a.glb", fdt_formats::gltf_out::write_glb_model(&m).unwrap()),
        (
            "a.gltf",
            fdt_formats::gltf_out::write_gltf_json_model(&m)
                .unwrap()
                .into_bytes(),
        ),
    ];
    let want = inspect::TableSummary::of(&t);
    assert_eq!(want.low_level_faps, [3, 23, 24, 27]);
    assert_eq!(want.visemes, [3]);
    for (name, bytes) in &files {
        let p = Path::new(name);
        let format = inspect::sniff(p, bytes).unwrap();
        let sum = inspect::inspect_bytes(p, format, bytes).unwrap();
        assert_eq!(sum.tables.as_ref(), Some(&want), "{name}");
        assert_eq!(sum.model.as_deref(), Some("small-scene"), "{name}");
    }
    assert_eq!(
        inspect::sniff(Path::new("b.wrl"), &files[2].1),
        Some(Format::Vrml97)
    );
}

#[test]
fn text_summary_golden() {
    let (s, t) = (small_scene(), small_tables());
    let m = small_model(&s, &t);
    let text = mpeg4_vrml::write(&m, Flavour::Wrl).unwrap();
    let p = Path::new("small-scene.wrl");
    let sum = inspect::inspect_bytes(p, Format::Wrl, text.as_bytes()).unwrap();
    let mut out = sum.to_string();
    let fdt = fdt_bytes();
    out.push_str(
        &inspect::inspect_bytes(Path::new("small-scene.fdt"), Format::Fdt, &fdt)
            .unwrap()
            .to_string(),
    );
    let path = golden_dir().join("small-scene.inspect.txt");
    if std::env::var_os("UPDATE_GOLDEN").is_some() {
        std::fs::write(&path, &out).unwrap();
    }
    let want = std::fs::read_to_string(&path).unwrap();
    assert_eq!(
        out, want,
        "rerun with UPDATE_GOLDEN=1 and review the diff if intended"
    );
}

#[test]
fn gltf_meshes_and_morph_targets_are_listed() {
    // A minimal glTF: one mesh, one primitive with 3 vertices, 2 morph targets and their names.
    let gltf = r#"{
      "asset": {"version": "2.0", "generator": "hand"},
      "buffers": [{"byteLength": 36}],
      "bufferViews": [{"buffer": 0, "byteLength": 36}],
      "accessors": [
        {"bufferView": 0, "componentType": 5126, "count": 3, "type": "VEC3", "min": [0,0,0], "max": [1,1,0]},
        {"bufferView": 0, "componentType": 5126, "count": 3, "type": "VEC3"},
        {"bufferView": 0, "componentType": 5126, "count": 3, "type": "VEC3"}
      ],
      "meshes": [{"name": "Skin", "extras": {"targetNames": ["fap3_0", "fap3_1"]},
        "primitives": [{"attributes": {"POSITION": 0}, "targets": [{"POSITION": 1}, {"POSITION": 2}]}]}]
    }"#;
    let p = Path::new("x.gltf");
    assert_eq!(inspect::sniff(p, gltf.as_bytes()), Some(Format::Gltf));
    let s = inspect::inspect_bytes(p, Format::Gltf, gltf.as_bytes()).unwrap();
    assert_eq!(s.objects.len(), 1);
    assert_eq!(s.objects[0].name, "Skin");
    assert_eq!(s.objects[0].vertices, Some(3));
    assert_eq!(s.objects[0].morph_targets, Some(2));
    assert_eq!(s.objects[0].morph_target_names, ["fap3_0", "fap3_1"]);
    assert!(s.tables.is_none());
    assert!(s.to_string().contains("2 morph targets"));
}

#[test]
fn bad_files_are_errors_not_panics() {
    let dir = tempfile::tempdir().unwrap();
    let missing = dir.path().join("nope.fdt");
    let e = inspect::inspect(&missing).unwrap_err();
    assert!(matches!(e, InspectError::Io { .. }));
    assert_eq!(e.exit_code(), 2);
    let odd = dir.path().join("a.txt");
    std::fs::write(&odd, "hello").unwrap();
    assert!(matches!(
        inspect::inspect(&odd),
        Err(InspectError::UnknownFormat { .. })
    ));
    let mut fdt = fdt_bytes();
    let n = fdt.len();
    fdt[n - 3] ^= 0xff;
    let e = inspect::inspect_bytes(Path::new("c.fdt"), Format::Fdt, &fdt).unwrap_err();
    assert_eq!(e.exit_code(), 1);
    let bad_json = "{\"schema\": \"fdt-build/faceDefTables\", \"version\": 1, \"tables\": [}";
    let e =
        inspect::inspect_bytes(Path::new("c.json"), Format::Json, bad_json.as_bytes()).unwrap_err();
    assert!(e.to_string().contains("c.json:1:"), "{e}");
    let e = inspect::inspect_bytes(Path::new("c.wrl"), Format::Wrl, b"#VRML V2.0 utf8\nGroup {")
        .unwrap_err();
    assert!(e.to_string().contains("c.wrl:2:"), "{e}");
    for garbage in [
        &b"glTF\x02\0\0\0\xff"[..],
        b"\x89FDT\r\n\x1a\n\0",
        b"{\"asset\": 3}",
    ] {
        let p = Path::new("g");
        if let Some(f) = inspect::sniff(p, garbage) {
            assert!(inspect::inspect_bytes(p, f, garbage).is_err());
        }
    }
}
