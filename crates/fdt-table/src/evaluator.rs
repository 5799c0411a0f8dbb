//! The evaluator: deformed meshes and transforms for any FAP vector, fast.
//!
//! [`Evaluator::new`] turns every FaceDefMesh into a form where one evaluation costs one
//! multiply-add per listed vertex: for each interval `k` it stores, interval-major and
//! contiguous, each vertex's offset at the interval's anchor border (the border nearer to 0,
//! from the decode rule's cumulative sum) together with its velocity `D_k`. Evaluating a table
//! then picks the interval of `F` once and streams through one array.

use std::collections::BTreeMap;

use crate::decode::{anchor_border, interval_of};
use crate::faps::FapValues;
use crate::ir::{FaceDefMesh, FaceDefTables, FaceDefTransform};
use crate::transform::{TransformState, apply_transform};
use crate::validate::{TableError, table_location};

/// One FaceDefMesh, prepared for evaluation.
#[derive(Debug, Clone)]
struct PreparedMesh {
    fap_id: u8,
    high_level_select: u8,
    borders: Vec<i32>,
    /// Per interval: the anchor border value (`I_k` for `k ≥ z`, `I_{k+1}` below).
    anchors: Vec<f64>,
    indices: Vec<u32>,
    /// Largest index, to skip the per-vertex bounds check when the output is large enough.
    max_index: Option<u32>,
    /// Interval-major: `segments[k * indices.len() + m]` = offset at the anchor (xyz) and
    /// velocity (xyz) of vertex `m` in interval `k`.
    segments: Vec<[f32; 6]>,
}

impl PreparedMesh {
    fn new(fap_id: u8, high_level_select: u8, mesh: &FaceDefMesh) -> Option<PreparedMesh> {
        let n = mesh.interval_count();
        let z = mesh.zero_index()?;
        let count = mesh.indices.len();
        let anchors = (0..n)
            .map(|k| f64::from(mesh.borders[anchor_border(k, z)]))
            .collect();
        // Interval by interval outwards from the zero border, carrying each vertex's offset at
        // the current border (in f64) so every block of `segments` is written sequentially.
        let mut segments = vec![[0.0f32; 6]; n * count];
        let mut acc = vec![[0.0f64; 3]; count];
        let mut fill = |k: usize, w: f64, acc: &mut [[f64; 3]]| {
            let block = &mut segments[k * count..(k + 1) * count];
            for (m, (seg, base)) in block.iter_mut().zip(acc.iter_mut()).enumerate() {
                let d = mesh.displacements[m * n + k];
                // The block stores the offset at the anchor, the border nearer to 0.
                *seg = [
                    base[0] as f32,
                    base[1] as f32,
                    base[2] as f32,
                    d[0],
                    d[1],
                    d[2],
                ];
                for c in 0..3 {
                    base[c] += w * f64::from(d[c]);
                }
            }
        };
        for k in z..n {
            fill(
                k,
                f64::from(mesh.borders[k + 1]) - f64::from(mesh.borders[k]),
                &mut acc,
            );
        }
        acc.fill([0.0; 3]);
        for k in (0..z).rev() {
            fill(
                k,
                f64::from(mesh.borders[k]) - f64::from(mesh.borders[k + 1]),
                &mut acc,
            );
        }
        Some(PreparedMesh {
            fap_id,
            high_level_select,
            borders: mesh.borders.clone(),
            anchors,
            max_index: mesh.indices.iter().copied().max(),
            indices: mesh.indices.clone(),
            segments,
        })
    }

    /// Adds the offsets at `f`; returns the number of indices outside `out`.
    fn accumulate(&self, f: f64, out: &mut [[f64; 3]]) -> usize {
        let count = self.indices.len();
        if count == 0 || self.anchors.is_empty() {
            return 0;
        }
        let k = interval_of(&self.borders, f);
        let t = f - self.anchors[k];
        let segs = &self.segments[k * count..(k + 1) * count];
        let fits = self.max_index.is_some_and(|m| (m as usize) < out.len());
        if fits {
            for (&idx, s) in self.indices.iter().zip(segs) {
                let o = &mut out[idx as usize];
                o[0] += f64::from(s[0]) + t * f64::from(s[3]);
                o[1] += f64::from(s[1]) + t * f64::from(s[4]);
                o[2] += f64::from(s[2]) + t * f64::from(s[5]);
            }
            0
        } else {
            let mut skipped = 0;
            for (&idx, s) in self.indices.iter().zip(segs) {
                match out.get_mut(idx as usize) {
                    Some(o) => {
                        o[0] += f64::from(s[0]) + t * f64::from(s[3]);
                        o[1] += f64::from(s[1]) + t * f64::from(s[4]);
                        o[2] += f64::from(s[2]) + t * f64::from(s[5]);
                    }
                    None => skipped += 1,
                }
            }
            skipped
        }
    }
}

/// One FaceDefTransform with the table it belongs to.
#[derive(Debug, Clone)]
struct PreparedTransform {
    fap_id: u8,
    high_level_select: u8,
    transform: FaceDefTransform,
}

/// Evaluates a [`FaceDefTables`] for FAP vectors: per-vertex offsets of each target mesh and
/// the animated fields of each target Transform.
///
/// ```
/// use fdt_table::{Evaluator, FaceDefMesh, FaceDefTables, FapTable, FapValues};
/// let tables = FaceDefTables { tables: vec![FapTable {
///     fap_id: 4, high_level_select: 1, transforms: vec![],
///     meshes: vec![FaceDefMesh {
///         target: "face".into(), borders: vec![-1000, 0, 500, 1000], indices: vec![50, 51],
///         displacements: vec![[1., 0., 0.], [0.9, 0., 0.], [1.5, 0., 4.],
///                             [0.8, 0., 0.], [0.7, 0., 0.], [2., 0., 0.]],
///     }],
/// }]};
/// let eval = Evaluator::new(&tables);
/// let mut faps = FapValues::new();
/// faps.set(4, 600.0);
/// let off = eval.mesh_offsets("face", 52, &faps);
/// assert!((off[50][0] - 600.0).abs() < 1e-3 && (off[50][2] - 400.0).abs() < 1e-3);
/// ```
#[derive(Debug, Clone, Default)]
pub struct Evaluator {
    meshes: BTreeMap<String, Vec<PreparedMesh>>,
    transforms: BTreeMap<String, Vec<PreparedTransform>>,
    rejected: Vec<TableError>,
}

impl Evaluator {
    /// Prepares all tables. Malformed tables, meshes or transforms (see
    /// [`FaceDefTables::validate`]) are left out and listed by [`Evaluator::rejected`]; use
    /// [`Evaluator::try_new`] to refuse them instead.
    pub fn new(tables: &FaceDefTables) -> Evaluator {
        let mut ev = Evaluator::default();
        for (t, table) in tables.tables.iter().enumerate() {
            let loc = table_location(t, table);
            if let Err(e) = table.validate_ids(&loc) {
                ev.rejected.push(e);
                continue;
            }
            for (m, mesh) in table.meshes.iter().enumerate() {
                let prepared = mesh
                    .validate()
                    .map(|()| PreparedMesh::new(table.fap_id, table.high_level_select, mesh));
                match prepared {
                    Ok(Some(p)) => ev.meshes.entry(mesh.target.clone()).or_default().push(p),
                    Ok(None) => {}
                    Err(e) => ev.rejected.push(TableError::new(
                        format!("{loc}, mesh {m} ({})", e.location),
                        e.message,
                    )),
                }
            }
            for (x, tr) in table.transforms.iter().enumerate() {
                match tr.validate() {
                    Ok(()) => ev.transforms.entry(tr.target.clone()).or_default().push(
                        PreparedTransform {
                            fap_id: table.fap_id,
                            high_level_select: table.high_level_select,
                            transform: tr.clone(),
                        },
                    ),
                    Err(e) => ev.rejected.push(TableError::new(
                        format!("{loc}, transform {x} ({})", e.location),
                        e.message,
                    )),
                }
            }
        }
        ev
    }

    /// Prepares all tables, or reports the first malformed one.
    pub fn try_new(tables: &FaceDefTables) -> Result<Evaluator, TableError> {
        tables.validate()?;
        Ok(Evaluator::new(tables))
    }

    /// The parts of the tables that [`Evaluator::new`] left out because they are malformed.
    pub fn rejected(&self) -> &[TableError] {
        &self.rejected
    }

    /// Names of the meshes some table deforms, sorted.
    pub fn mesh_targets(&self) -> impl Iterator<Item = &str> {
        self.meshes.keys().map(String::as_str)
    }

    /// Names of the Transform nodes some table drives, sorted.
    pub fn transform_targets(&self) -> impl Iterator<Item = &str> {
        self.transforms.keys().map(String::as_str)
    }

    /// Offsets from the neutral position of each of the `vertex_count` vertices of mesh
    /// `target` for the FAP values `faps`, summed over all FAPs. An unknown target gives zeros;
    /// table indices at or beyond `vertex_count` are ignored.
    pub fn mesh_offsets(
        &self,
        target: &str,
        vertex_count: usize,
        faps: &FapValues,
    ) -> Vec<[f64; 3]> {
        let mut out = vec![[0.0; 3]; vertex_count];
        self.add_mesh_offsets(target, faps, &mut out);
        out
    }

    /// Adds the offsets of mesh `target` to `out` (one entry per vertex) without allocating.
    /// Returns how many table entries pointed beyond `out` and were skipped.
    pub fn add_mesh_offsets(&self, target: &str, faps: &FapValues, out: &mut [[f64; 3]]) -> usize {
        let Some(list) = self.meshes.get(target) else {
            return 0;
        };
        let mut skipped = 0;
        for p in list {
            if let Some(f) = faps.amplitude(p.fap_id, p.high_level_select) {
                skipped += p.accumulate(f, out);
            }
        }
        skipped
    }

    /// The deformed positions of mesh `target`: `neutral` plus [`Evaluator::mesh_offsets`].
    pub fn deform(&self, target: &str, neutral: &[[f64; 3]], faps: &FapValues) -> Vec<[f64; 3]> {
        let mut out = neutral.to_vec();
        let mut offsets = vec![[0.0; 3]; neutral.len()];
        self.add_mesh_offsets(target, faps, &mut offsets);
        for (p, o) in out.iter_mut().zip(&offsets) {
            for c in 0..3 {
                p[c] += o[c];
            }
        }
        out
    }

    /// The fields of Transform node `target` for `faps`, starting from its `neutral` fields
    /// (rules in [`crate::transform`]). An unknown target returns `neutral` unchanged.
    pub fn transform_state(
        &self,
        target: &str,
        neutral: TransformState,
        faps: &FapValues,
    ) -> TransformState {
        let Some(list) = self.transforms.get(target) else {
            return neutral;
        };
        list.iter().fold(neutral, |state, p| {
            match faps.amplitude(p.fap_id, p.high_level_select) {
                Some(f) => apply_transform(&p.transform, f, state),
                None => state,
            }
        })
    }
}
