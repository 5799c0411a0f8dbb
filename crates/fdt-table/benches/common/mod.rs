//! A synthetic table set the size of a dense scanned face: 500 000 vertices, 60 FAPs, each
//! moving 5 % of the vertices (one contiguous region, as FAP regions are) over 4 intervals.
#![allow(dead_code)] // each bench uses part of it

use fdt_table::{FaceDefMesh, FaceDefTables, FapTable, FapValues};

pub const VERTICES: u32 = 500_000;
pub const FAPS: u8 = 60;

pub fn tables() -> FaceDefTables {
    let per_fap = VERTICES / 20;
    let borders = vec![-1000, -400, 0, 300, 1000];
    let intervals = borders.len() - 1;
    let mut seed = 0x2545_f491_u32;
    let mut rnd = move || {
        // xorshift32: deterministic, no dependency.
        seed ^= seed << 13;
        seed ^= seed >> 17;
        seed ^= seed << 5;
        (seed as f32 / u32::MAX as f32) * 2e-3 - 1e-3
    };
    let tables = (0..FAPS)
        .map(|f| {
            let start = (u32::from(f) * 7919 * 13) % (VERTICES - per_fap);
            let indices: Vec<u32> = (start..start + per_fap).collect();
            let displacements = (0..indices.len() * intervals)
                .map(|_| [rnd(), rnd(), rnd()])
                .collect();
            FapTable {
                fap_id: f + 3,
                high_level_select: 1,
                meshes: vec![FaceDefMesh {
                    target: "skin".into(),
                    borders: borders.clone(),
                    indices,
                    displacements,
                }],
                transforms: vec![],
            }
        })
        .collect();
    FaceDefTables { tables }
}

/// All 60 FAPs set, at values spread over every interval (both signs, inside and beyond).
pub fn all_active() -> FapValues {
    let mut faps = FapValues::new();
    for f in 0..FAPS {
        faps.set(f + 3, f64::from(f) * 37.0 - 1100.0);
    }
    faps
}
