//! glTF → tables: what `gltf_out` writes, `gltf_tables` reads back as the same tables, up to
//! what glTF cannot hold (see the reader's module docs), and exactly so after that
//! normalisation; malformed files are errors, not panics.

mod common;

use common::gltf_form::normalised;
use common::{small_model, small_scene, small_tables, strategy};
use fdt_formats::gltf_out;
use fdt_formats::gltf_tables::{GltfTablesError, read_tables};
use fdt_table::{FaceDefMesh, FaceDefTables, FapTable};
use proptest::prelude::*;

/// What the glTF writer accepts: at least one interval per FaceDefMesh (a table without
/// intervals has no morph target), and every displacement's product with its interval width
/// finite in f32, as real tables are.
fn gltf_writable(mut t: FaceDefTables) -> FaceDefTables {
    for t in &mut t.tables {
        t.meshes.retain(|m| m.borders.len() >= 2);
    }
    for fm in t.tables.iter_mut().flat_map(|t| t.meshes.iter_mut()) {
        for d in &mut fm.displacements {
            for c in d.iter_mut() {
                *c = c.clamp(-1e30, 1e30);
            }
        }
    }
    t
}

#[test]
fn the_small_scene_reads_back() {
    let (s, t) = (small_scene(), small_tables());
    let m = small_model(&s, &t);
    let glb = gltf_out::write_glb_model(&m).unwrap();
    let read = read_tables(&glb).unwrap();
    assert_eq!(read, normalised(&t, &s));
    // The FAPs, transforms and borders are exactly the written ones.
    let keys = |t: &FaceDefTables| -> Vec<(u8, u8)> {
        t.tables
            .iter()
            .map(|t| (t.fap_id, t.high_level_select))
            .collect()
    };
    assert_eq!(keys(&read), keys(&t));
    for (a, b) in read.tables.iter().zip(&t.tables) {
        assert_eq!(a.transforms, b.transforms);
        let borders = |t: &FapTable| {
            t.meshes
                .iter()
                .map(|m| m.borders.clone())
                .collect::<Vec<_>>()
        };
        assert_eq!(borders(a), borders(b), "FAP {}", a.fap_id);
    }
    let text = gltf_out::write_gltf_json_model(&m).unwrap();
    assert_eq!(read_tables(text.as_bytes()).unwrap(), read);
}

#[test]
fn displacements_read_back_within_one_unit_in_the_last_place() {
    let (s, t) = (small_scene(), small_tables());
    let read = read_tables(&gltf_out::write_glb(&s, &t).unwrap()).unwrap();
    let mut compared = 0;
    for (a, b) in read.tables.iter().zip(&t.tables) {
        for (ma, mb) in a.meshes.iter().zip(&b.meshes) {
            let n = mb.borders.len() - 1;
            for (ja, v) in ma.indices.iter().enumerate() {
                let jb = mb.indices.iter().position(|x| x == v).unwrap();
                for k in 0..n {
                    for c in 0..3 {
                        let (x, y) = (
                            ma.displacements[ja * n + k][c],
                            mb.displacements[jb * n + k][c],
                        );
                        let ulp = f32::from_bits(y.abs().to_bits() + 1) - y.abs();
                        assert!((x - y).abs() <= ulp, "FAP {}: {x} vs {y}", a.fap_id);
                        compared += 1;
                    }
                }
            }
        }
    }
    assert!(compared >= 20, "{compared}");
}

#[test]
fn duplicate_entries_add_up() {
    let s = small_scene();
    let t = FaceDefTables {
        tables: vec![FapTable {
            fap_id: 5,
            high_level_select: 1,
            meshes: vec![FaceDefMesh {
                target: "Skin".into(),
                borders: vec![0, 100],
                indices: vec![1, 1],
                displacements: vec![[0.25, 0.0, 0.0], [0.5, 0.0, 0.0]],
            }],
            transforms: vec![],
        }],
    };
    let read = read_tables(&gltf_out::write_glb(&s, &t).unwrap()).unwrap();
    assert_eq!(read.tables[0].meshes[0].indices, [1]);
    assert_eq!(read.tables[0].meshes[0].displacements, [[0.75, 0.0, 0.0]]);
}

#[test]
fn foreign_morph_targets_are_not_tables() {
    // Morph targets without extras.fdtIntervals: some other tool's blend shapes.
    let gltf = r#"{
      "asset": {"version": "2.0"},
      "buffers": [{"byteLength": 36, "uri": "data:application/octet-stream;base64,AAAAAAAAAAAAAAAAAACAPwAAAAAAAAAAAAAAAAAAgD8AAAAA"}],
      "bufferViews": [{"buffer": 0, "byteLength": 36}],
      "accessors": [
        {"bufferView": 0, "componentType": 5126, "count": 3, "type": "VEC3", "min": [0,0,0], "max": [1,1,0]},
        {"bufferView": 0, "componentType": 5126, "count": 3, "type": "VEC3"}
      ],
      "meshes": [{"name": "Skin", "primitives": [{"attributes": {"POSITION": 0}, "targets": [{"POSITION": 1}]}]}]
    }"#;
    assert_eq!(
        read_tables(gltf.as_bytes()),
        Err(GltfTablesError::NotFdt("Skin".into()))
    );
    assert!(matches!(
        read_tables(b"glTF\x02\0\0\0"),
        Err(GltfTablesError::Gltf(_))
    ));
}

#[test]
fn a_table_whose_source_numbers_are_damaged_is_an_error() {
    let (s, t) = (small_scene(), small_tables());
    let text = gltf_out::write_gltf_json(&s, &t).unwrap();
    let broken = text.replacen("\"fdtIntervals\"", "\"fdtIntervalsX\"", 1);
    assert!(matches!(
        read_tables(broken.as_bytes()),
        Err(GltfTablesError::NotFdt(_))
    ));
    let wrong = text.replacen("\"_FDT_VERTEX\"", "\"_OTHER\"", 1);
    let e = read_tables(wrong.as_bytes()).unwrap_err();
    assert!(e.to_string().contains("_FDT_VERTEX"), "{e}");
}

proptest! {
    #![proptest_config(ProptestConfig::with_cases(128))]

    /// Any tables over the small scene: the glTF reads back as their normalised form, in both
    /// containers.
    #[test]
    fn random_tables_read_back(tables in strategy::tables().prop_map(gltf_writable)) {
        let scene = small_scene();
        let model = small_model(&scene, &tables);
        let want = normalised(&tables, &scene);
        let glb = gltf_out::write_glb_model(&model).unwrap();
        prop_assert_eq!(&read_tables(&glb).unwrap(), &want);
        let text = gltf_out::write_gltf_json_model(&model).unwrap();
        prop_assert_eq!(&read_tables(text.as_bytes()).unwrap(), &want);
    }

    /// Damaged files never panic the reader.
    #[test]
    fn damaged_glb_never_panics(at in 0usize..4000, byte in any::<u8>(), cut in 0usize..4000) {
        let (s, t) = (small_scene(), small_tables());
        let mut glb = gltf_out::write_glb(&s, &t).unwrap();
        let n = glb.len();
        glb[at % n] = byte;
        glb.truncate(n - cut % n);
        let _ = read_tables(&glb);
    }
}

/// Found by the `gltf_read` fuzz target: the `gltf` crate subtracts its header size from the
/// header's length without a check, and a POSITION naming a missing accessor makes its
/// validation index out of bounds; both are refused before it sees them.
#[test]
fn inputs_the_gltf_crate_would_panic_on_are_errors() {
    let short_length = *b"glTF\x02\x00\x00\x00\x00\x00\x00\x00";
    let e = read_tables(&short_length).unwrap_err().to_string();
    assert!(e.contains("not a valid GLB file"), "{e}");
    let missing =
        br#"{"asset":{"version":"2.0"},"meshes":[{"primitives":[{"attributes":{"POSITION":7}}]}]}"#;
    let e = read_tables(missing).unwrap_err().to_string();
    assert!(e.contains("POSITION names accessor 7"), "{e}");
    // The fuzzer's own inputs, kept as found: the second has bytes that are not UTF-8 inside a
    // string, which the gltf crate reads anyway.
    let dir = std::path::Path::new(env!("CARGO_MANIFEST_DIR")).join("tests/fuzz-regressions");
    for (name, want) in [
        ("glb-length-below-header.glb", "not a valid GLB file"),
        (
            "position-accessor-missing-non-utf8.gltf",
            "POSITION names accessor",
        ),
    ] {
        let bytes = std::fs::read(dir.join(name)).unwrap();
        let e = read_tables(&bytes).unwrap_err().to_string();
        assert!(e.contains(want), "{name}: {e}");
    }
}
