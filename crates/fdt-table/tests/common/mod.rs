//! Shared by the `.fdt` tests: the sample tables and file. The independent implementation of
//! the container layout (to build files the writer would never produce) is
//! `fdt_testkit::fdt_layout`.
#![allow(dead_code)]

use fdt_table::{FaceDefMesh, FaceDefTables, FdtMeta};
use fdt_testkit::fdt_layout::{assemble, split};
use fdt_testkit::tables::{mesh_table, rotation_table, worked_example};

/// The worked example, a transform, a viseme table and a non-ASCII target name.
pub fn sample_tables() -> FaceDefTables {
    FaceDefTables {
        tables: vec![
            mesh_table(
                1,
                3,
                vec![FaceDefMesh {
                    target: "face".into(),
                    borders: vec![0, 63],
                    indices: vec![1, 2],
                    displacements: vec![[0.1, 0.0, 0.0], [0.0, -0.2, 0.0]],
                }],
            ),
            mesh_table(
                4,
                1,
                vec![
                    worked_example("face", [50, 51]),
                    FaceDefMesh {
                        target: "Zähne".into(),
                        borders: vec![-10, 0],
                        indices: vec![0],
                        displacements: vec![[0.0, 0.5, 0.0]],
                    },
                ],
            ),
            rotation_table(23, "LeftEye"),
        ],
    }
}

pub const SAMPLE_COUNTS: &[(&str, u32)] = &[("face", 468), ("Zähne", 12)];

/// Pivots the compiler would insert: one about the neck around the face and the eye (PIVT
/// records 0 and 1), one about the eyeball around the eye (record 2).
pub static SAMPLE_PIVOTS: std::sync::LazyLock<Vec<fdt_table::FdtPivot>> =
    std::sync::LazyLock::new(|| {
        vec![
            fdt_table::FdtPivot {
                name: "Head_yaw".into(),
                center: [0.0, -2.0, -4.0],
                wraps: vec!["face".into(), "LeftEye".into()],
            },
            fdt_table::FdtPivot {
                name: "LeftEye_yaw".into(),
                center: [3.0, 2.5, 3.425],
                wraps: vec!["LeftEye".into()],
            },
        ]
    });

pub fn sample_meta() -> FdtMeta<'static> {
    FdtMeta {
        input_hash: core::array::from_fn(|i| i as u8),
        tool_version: "fdt-build 0.1.0",
        model_name: "sample-head",
        vertex_counts: SAMPLE_COUNTS,
        pivots: &SAMPLE_PIVOTS,
    }
}

pub fn sample_bytes() -> Vec<u8> {
    fdt_table::write_fdt(&sample_tables(), &sample_meta()).expect("sample tables are valid")
}

/// Rebuilds the sample with one section's bytes edited by `edit`.
pub fn with_section(kind: &[u8; 4], edit: impl FnOnce(&mut Vec<u8>)) -> Vec<u8> {
    let (minor, hash, mut secs) = split(&sample_bytes());
    let s = secs
        .iter_mut()
        .find(|s| &s.kind == kind)
        .expect("section present");
    edit(&mut s.data);
    assemble(minor, &hash, &secs)
}
