//! `.fdt` round trips: write → read gives the same IR, output is deterministic, the layout is
//! the documented one, and a committed golden file still reads.

mod common;

use common::{sample_bytes, sample_meta, sample_tables};
use fdt_table::{
    FaceDefMesh, FaceDefTables, FaceDefTransform, FapTable, FdtMeta, FdtPivot, TransformField,
    read_fdt, read_fdt_header, write_fdt, write_fdt_to,
};
use fdt_testkit::fdt_layout::{assemble, split};
use proptest::prelude::*;

const NAMES: &[&str] = &[
    "face",
    "",
    "Gesicht",
    "顔",
    "😀 eye",
    "Left Eye\u{301}",
    "a\"b\\c",
];

fn arb_f32() -> impl Strategy<Value = f32> {
    prop_oneof![
        -1e6f32..1e6,
        Just(0.0f32),
        Just(-0.0f32),
        proptest::num::f32::NORMAL | proptest::num::f32::SUBNORMAL | proptest::num::f32::ZERO,
    ]
}

fn arb_mesh() -> impl Strategy<Value = FaceDefMesh> {
    (1usize..50, 0usize..12, 0..NAMES.len()).prop_flat_map(|(n_borders, n_idx, name)| {
        (
            proptest::collection::btree_set(-100_000i32..100_000, n_borders - 1),
            proptest::collection::vec(0u32..1000, n_idx),
            proptest::collection::vec(
                proptest::array::uniform3(arb_f32()),
                (n_borders - 1) * n_idx,
            ),
        )
            .prop_map(move |(others, indices, displacements)| {
                // n_borders - 1 distinct non-zero values plus 0, sorted.
                let mut borders: Vec<i32> = others.into_iter().filter(|&b| b != 0).collect();
                borders.truncate(n_borders - 1);
                while borders.len() < n_borders - 1 {
                    let next = borders.iter().max().copied().unwrap_or(0).max(0) + 1;
                    borders.push(next);
                }
                borders.push(0);
                borders.sort_unstable();
                let n = borders.len() - 1;
                FaceDefMesh {
                    target: NAMES[name].to_string(),
                    borders,
                    indices: indices.clone(),
                    displacements: displacements[..n * indices.len()].to_vec(),
                }
            })
    })
}

fn arb_transform() -> impl Strategy<Value = FaceDefTransform> {
    (
        0..NAMES.len(),
        prop_oneof![
            Just(TransformField::Rotation),
            Just(TransformField::Scale),
            Just(TransformField::Translation)
        ],
        proptest::array::uniform4(arb_f32()),
        proptest::array::uniform3(arb_f32()),
        proptest::array::uniform3(arb_f32()),
    )
        .prop_map(
            |(name, field, rotation, scale, translation)| FaceDefTransform {
                target: NAMES[name].to_string(),
                field,
                rotation,
                scale,
                translation,
            },
        )
}

fn arb_tables() -> impl Strategy<Value = FaceDefTables> {
    proptest::collection::vec(
        (
            1u8..=68,
            1u8..=64,
            proptest::collection::vec(arb_mesh(), 0..4),
            proptest::collection::vec(arb_transform(), 0..3),
        )
            .prop_map(|(fap_id, high_level_select, meshes, transforms)| FapTable {
                fap_id,
                high_level_select,
                meshes,
                transforms,
            }),
        0..6,
    )
    .prop_map(|tables| FaceDefTables { tables })
}

/// Pivot lists as the compiler writes them: distinct names, each wrapping distinct named nodes.
fn arb_pivots() -> impl Strategy<Value = Vec<FdtPivot>> {
    proptest::collection::vec(
        (
            "\\PC{1,8}",
            proptest::array::uniform3(-1e6f64..1e6),
            proptest::collection::btree_set("\\PC{1,8}", 1..4),
        ),
        0..4,
    )
    .prop_map(|list| {
        list.into_iter()
            .enumerate()
            .map(|(i, (name, center, wraps))| FdtPivot {
                name: format!("{i}{name}"),
                center,
                wraps: wraps.into_iter().collect(),
            })
            .collect()
    })
}

proptest! {
    #![proptest_config(ProptestConfig::with_cases(200))]

    #[test]
    fn write_then_read_gives_the_same_tables(tables in arb_tables(), hash in any::<[u8; 32]>(),
                                             name in "\\PC{0,20}", with_counts in any::<bool>(),
                                             pivots in arb_pivots()) {
        // Vertex counts for every target, large enough for its indices.
        let mut counts: Vec<(&str, u32)> = Vec::new();
        if with_counts {
            for m in tables.tables.iter().flat_map(|t| &t.meshes) {
                let need = m.indices.iter().max().map_or(0, |&i| i + 1);
                match counts.iter_mut().find(|(n, _)| *n == m.target) {
                    Some(c) => c.1 = c.1.max(need),
                    None => counts.push((&m.target, need)),
                }
            }
        }
        let meta = FdtMeta { input_hash: hash, tool_version: "t 1", model_name: &name, vertex_counts: &counts,
                             pivots: &pivots };
        let bytes = write_fdt(&tables, &meta).unwrap();
        prop_assert_eq!(bytes.len() % 16, 0);
        let file = read_fdt(&bytes).unwrap();
        prop_assert_eq!(&file.tables, &tables);
        prop_assert_eq!(&file.model_name, &name);
        prop_assert_eq!(file.tool_version.as_str(), "t 1");
        prop_assert_eq!(file.header.input_hash, hash);
        let back: Vec<(&str, u32)> = file.vertex_counts.iter().map(|(n, c)| (n.as_str(), *c)).collect();
        prop_assert_eq!(back, counts.clone());
        prop_assert_eq!(&file.pivots, &pivots);
        // Deterministic, and canonical: writing what was read gives the same bytes.
        prop_assert_eq!(&write_fdt(&tables, &meta).unwrap(), &bytes);
        prop_assert_eq!(&file.write_back().unwrap(), &bytes);
        // The independent layout code of the tests reproduces the writer's bytes.
        let (minor, h, secs) = split(&bytes);
        prop_assert_eq!(&assemble(minor, &h, &secs), &bytes);
        // The streaming writer gives the same bytes after whatever the stream already holds,
        // and leaves the stream at their end.
        let mut stream = std::io::Cursor::new(name.as_bytes().to_vec());
        stream.set_position(name.len() as u64);
        let size = write_fdt_to(&tables, &meta, &mut stream).unwrap();
        prop_assert_eq!(size, bytes.len() as u64);
        prop_assert_eq!(stream.position(), (name.len() + bytes.len()) as u64);
        let streamed = stream.into_inner();
        prop_assert_eq!(&streamed[..name.len()], name.as_bytes());
        prop_assert_eq!(&streamed[name.len()..], &bytes[..]);
    }
}

#[test]
fn empty_tables_round_trip() {
    let bytes = write_fdt(&FaceDefTables::default(), &FdtMeta::default()).unwrap();
    let file = read_fdt(&bytes).unwrap();
    assert_eq!(file.tables, FaceDefTables::default());
    assert_eq!(file.model_name, "");
    assert!(file.vertex_counts.is_empty());
    // A table with no meshes or transforms, and a mesh with no vertices.
    let tables = FaceDefTables {
        tables: vec![FapTable {
            fap_id: 68,
            high_level_select: 64,
            meshes: vec![FaceDefMesh {
                target: "x".into(),
                borders: vec![0],
                indices: vec![],
                displacements: vec![],
            }],
            transforms: vec![],
        }],
    };
    assert_eq!(
        read_fdt(&write_fdt(&tables, &FdtMeta::default()).unwrap())
            .unwrap()
            .tables,
        tables
    );
}

#[test]
fn many_intervals_round_trip() {
    let borders: Vec<i32> = (-2000..=2000).map(|i| i * 3).collect();
    let n = borders.len() - 1;
    let mesh = FaceDefMesh {
        target: "jaw".into(),
        borders,
        indices: (0..40).collect(),
        displacements: (0..n * 40)
            .map(|i| [i as f32, -(i as f32) * 0.5, 1.0 / (i as f32 + 1.0)])
            .collect(),
    };
    let tables = FaceDefTables {
        tables: vec![FapTable {
            fap_id: 3,
            high_level_select: 1,
            meshes: vec![mesh],
            transforms: vec![],
        }],
    };
    assert_eq!(
        read_fdt(&write_fdt(&tables, &FdtMeta::default()).unwrap())
            .unwrap()
            .tables,
        tables
    );
}

#[test]
fn the_sample_round_trips_and_is_deterministic() {
    let a = sample_bytes();
    assert_eq!(a, sample_bytes());
    let file = read_fdt(&a).unwrap();
    assert_eq!(file.tables, sample_tables());
    assert_eq!(file.model_name, "sample-head");
    assert_eq!(file.tool_version, "fdt-build 0.1.0");
    assert_eq!(
        file.vertex_counts,
        vec![("face".to_string(), 468), ("Zähne".to_string(), 12)]
    );
    let kinds: Vec<String> = file
        .sections
        .iter()
        .map(|s| s.kind.escape_ascii().to_string())
        .collect();
    assert_eq!(
        kinds,
        [
            "STRS", "META", "TABL", "MESH", "XFRM", "BRDR", "INDX", "DISP", "NVTX", "PIVT"
        ]
    );
    assert_eq!(file.pivots, *common::SAMPLE_PIVOTS);
    assert!(file.sections.iter().all(|s| s.offset % 16 == 0));
}

#[test]
fn the_header_alone_gives_the_input_hash() {
    let bytes = sample_bytes();
    let h = read_fdt_header(&bytes[..96]).unwrap();
    assert_eq!(h.input_hash, sample_meta().input_hash);
    assert_eq!(h.file_size, bytes.len() as u64);
    assert_eq!((h.version_major, h.version_minor), (1, 1));
    assert_eq!(h.section_count, 10);
    assert!(read_fdt_header(&bytes[..95]).is_err());
}

/// The committed golden file pins the byte layout: a change to the writer that alters it must
/// be deliberate (and documented in docs/fdt-format.md). Regenerate with
/// `FDT_UPDATE_GOLDEN=1 cargo test -p fdt-table --test roundtrip`.
#[test]
fn golden_file_matches_the_writer() {
    let path = std::path::Path::new(env!("CARGO_MANIFEST_DIR")).join("../../tests/fdt/sample.fdt");
    let bytes = sample_bytes();
    if std::env::var_os("FDT_UPDATE_GOLDEN").is_some() {
        std::fs::write(&path, &bytes).unwrap();
    }
    let golden = std::fs::read(&path).expect("tests/fdt/sample.fdt is committed");
    assert_eq!(
        golden, bytes,
        "the writer's output changed; see the doc comment of this test"
    );
    assert_eq!(read_fdt(&golden).unwrap().tables, sample_tables());
}

#[test]
fn writer_refuses_invalid_tables_and_meta() {
    let mut t = sample_tables();
    t.tables[1].meshes[0].borders = vec![1, 2, 3, 4];
    let e = write_fdt(&t, &FdtMeta::default()).unwrap_err().to_string();
    assert!(
        e.contains("table 1 (FAP 4") && e.contains("do not contain 0"),
        "{e}"
    );

    let counts = [("face", 51u32)];
    let meta = FdtMeta {
        vertex_counts: &counts,
        ..FdtMeta::default()
    };
    let e = write_fdt(&sample_tables(), &meta).unwrap_err().to_string();
    assert!(e.contains("vertex 51") && e.contains("51 vertices"), "{e}");

    let counts = [("face", 500u32), ("face", 500)];
    let meta = FdtMeta {
        vertex_counts: &counts,
        ..FdtMeta::default()
    };
    assert!(
        write_fdt(&sample_tables(), &meta)
            .unwrap_err()
            .to_string()
            .contains("twice")
    );

    let pivot = |name: &str, center: [f64; 3], wraps: &[&str]| FdtPivot {
        name: name.into(),
        center,
        wraps: wraps.iter().map(|w| w.to_string()).collect(),
    };
    for (pivots, words) in [
        (vec![pivot("", [0.0; 3], &["face"])], "empty name"),
        (
            vec![
                pivot("P", [0.0; 3], &["face"]),
                pivot("P", [1.0; 3], &["x"]),
            ],
            "listed twice",
        ),
        (vec![pivot("P", [0.0; 3], &[])], "at least one node"),
        (vec![pivot("P", [0.0; 3], &[""])], "each with a name"),
        (
            vec![pivot("P", [f64::NAN, 0.0, 0.0], &["face"])],
            "not finite",
        ),
    ] {
        let meta = FdtMeta {
            pivots: &pivots,
            ..FdtMeta::default()
        };
        let e = write_fdt(&sample_tables(), &meta).unwrap_err().to_string();
        assert!(e.contains(words), "{e}");
    }
}
