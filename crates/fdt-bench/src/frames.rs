//! FAP vectors with every FAP active, for the evaluation benchmark.
//!
//! Frame `i` sets every low-level FAP that has a table to a value inside the table's borders
//! (both signs for bidirectional tables, every interval visited as `i` grows), and blends two
//! visemes and two expressions, so every FaceDefMesh of the model is evaluated in every frame.

use fdt_table::{ExpressionBlend, FaceDefTables, FapValues, HIGH_LEVEL_FULL, VisemeBlend};
use std::collections::BTreeMap;

/// The range of borders of each low-level FAP's tables: `fap → (lowest, highest)`.
pub fn fap_ranges(tables: &FaceDefTables) -> BTreeMap<u8, (i32, i32)> {
    let mut ranges: BTreeMap<u8, (i32, i32)> = BTreeMap::new();
    for t in tables.tables.iter().filter(|t| t.fap_id >= 3) {
        for m in &t.meshes {
            if let (Some(&lo), Some(&hi)) = (m.borders.first(), m.borders.last()) {
                let r = ranges.entry(t.fap_id).or_insert((lo, hi));
                *r = (r.0.min(lo), r.1.max(hi));
            }
        }
        if t.meshes.is_empty() {
            ranges.entry(t.fap_id).or_insert((-100, 100));
        }
    }
    ranges
}

/// Frame `i` of the benchmark stream (see the module docs).
///
/// ```
/// use fdt_table::{FaceDefMesh, FaceDefTables, FapTable};
/// let tables = FaceDefTables { tables: vec![FapTable {
///     fap_id: 3, high_level_select: 1, transforms: vec![],
///     meshes: vec![FaceDefMesh { target: "face".into(), borders: vec![0, 500, 1000],
///                                indices: vec![0], displacements: vec![[1.0, 0.0, 0.0]; 2] }],
/// }]};
/// let ranges = fdt_bench::frames::fap_ranges(&tables);
/// for i in 0..32 {
///     let f = fdt_bench::frames::frame(&ranges, i).get(3).unwrap();
///     assert!(f > 0.0 && f < 1000.0);
/// }
/// ```
pub fn frame(ranges: &BTreeMap<u8, (i32, i32)>, i: u64) -> FapValues {
    let mut faps = FapValues::new();
    for (&fap, &(lo, hi)) in ranges {
        // 16 phases over the range, offset per FAP so the FAPs are not in step.
        let phase = ((u64::from(fap) * 7 + i) % 16) as f64 + 0.5;
        let v = f64::from(lo) + (f64::from(hi) - f64::from(lo)) * phase / 16.0;
        // Never exactly 0 (an inactive FAP).
        faps.set(fap, if v == 0.0 { 1.0 } else { v });
    }
    let step = (i % 14) as u8;
    faps.viseme = Some(VisemeBlend {
        select1: 1 + step,
        select2: 1 + (step + 1) % 14,
        blend: HIGH_LEVEL_FULL * 0.25,
    });
    faps.expression = Some(ExpressionBlend {
        select1: 1 + (i % 6) as u8,
        intensity1: HIGH_LEVEL_FULL * 0.5,
        select2: 1 + ((i + 3) % 6) as u8,
        intensity2: HIGH_LEVEL_FULL * 0.25,
    });
    faps
}
