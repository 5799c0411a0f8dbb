//! Random well-formed FaceDefTables over the small scene's targets.
#![allow(dead_code)]

use fdt_table::{FaceDefMesh, FaceDefTables, FaceDefTransform, FapTable, TransformField};
use proptest::prelude::*;

/// Mesh targets of the small scene (with the vertex count of each).
pub const MESH_TARGETS: &[(&str, u32)] = &[("Skin", 5), ("LeftEyeMesh", 3), ("mesh#2", 3)];
/// Transform targets of the small scene (a Transform node and the added pivot).
pub const TRANSFORM_TARGETS: &[&str] = &["LeftEye", "RightEyePivot", "Head"];

/// Any finite f32, with a bias towards the small values tables have.
pub fn coord() -> impl Strategy<Value = f32> {
    prop_oneof![
        3 => -10.0f32..10.0,
        1 => any::<f32>().prop_filter("finite", |x| x.is_finite()),
        1 => Just(0.0f32),
    ]
}

fn borders() -> impl Strategy<Value = Vec<i32>> {
    (
        prop::collection::btree_set(1i32..100_000, 0..4),
        prop::collection::btree_set(1i32..100_000, 0..4),
    )
        .prop_map(|(neg, pos)| {
            let mut b: Vec<i32> = neg.into_iter().map(|v| -v).rev().collect();
            b.push(0);
            b.extend(pos);
            b
        })
}

fn mesh() -> impl Strategy<Value = FaceDefMesh> {
    (0..MESH_TARGETS.len(), borders()).prop_flat_map(|(t, borders)| {
        let (target, count) = MESH_TARGETS[t];
        let intervals = borders.len() - 1;
        prop::collection::vec(0..count, 0..5).prop_flat_map(move |indices| {
            let n = intervals * indices.len();
            let borders = borders.clone();
            prop::collection::vec([coord(), coord(), coord()], n).prop_map(move |displacements| {
                FaceDefMesh {
                    target: target.to_string(),
                    borders: borders.clone(),
                    indices: indices.clone(),
                    displacements,
                }
            })
        })
    })
}

fn transform() -> impl Strategy<Value = FaceDefTransform> {
    (
        0..TRANSFORM_TARGETS.len(),
        prop_oneof![
            Just(TransformField::Rotation),
            Just(TransformField::Scale),
            Just(TransformField::Translation)
        ],
        [coord(), coord(), coord(), coord()],
        [coord(), coord(), coord()],
        [coord(), coord(), coord()],
    )
        .prop_map(
            |(t, field, rotation, scale, translation)| FaceDefTransform {
                target: TRANSFORM_TARGETS[t].to_string(),
                field,
                rotation,
                scale,
                translation,
            },
        )
}

/// Random tables: up to 6, each with up to 3 meshes and 2 transforms, sorted by
/// (fapID, highLevelSelect) without duplicates, as the compiler emits them.
pub fn tables() -> impl Strategy<Value = FaceDefTables> {
    prop::collection::btree_map(
        (1u8..=68, 1u8..=64),
        (
            prop::collection::vec(mesh(), 0..3),
            prop::collection::vec(transform(), 0..2),
        ),
        0..6,
    )
    .prop_map(|m| FaceDefTables {
        tables: m
            .into_iter()
            .map(
                |((fap_id, high_level_select), (meshes, transforms))| FapTable {
                    fap_id,
                    high_level_select,
                    meshes,
                    transforms,
                },
            )
            .collect(),
    })
}
