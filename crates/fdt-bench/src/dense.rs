//! The baseline of the evaluation benchmark: a plain dense evaluation of the same deformation.
//!
//! A naive player without sparsity stores, for every FaceDefMesh, each interval's velocity
//! `D_k` for *every* vertex of the mesh (zero outside the table's vertices) and applies the
//! decode rule to every vertex for every FAP: the cumulative sum over the whole intervals
//! between 0 and `F`, plus the part inside `F`'s interval. [`fdt_table::Evaluator`] does the
//! same arithmetic on the listed vertices only, from precomputed cumulative offsets.

use fdt_table::{FaceDefTables, FapValues, interval_of};

/// One FaceDefMesh, densified.
#[derive(Debug, Clone)]
struct DenseMesh {
    fap_id: u8,
    high_level_select: u8,
    borders: Vec<i32>,
    zero: usize,
    /// Interval-major: `velocities[k * vertices + v]`.
    velocities: Vec<[f32; 3]>,
}

/// Dense tables of one target mesh.
#[derive(Debug, Clone)]
pub struct DenseEvaluator {
    vertices: usize,
    meshes: Vec<DenseMesh>,
}

impl DenseEvaluator {
    /// The bytes the dense tables of `target` take for a mesh of `vertices` vertices.
    pub fn bytes_needed(tables: &FaceDefTables, target: &str, vertices: usize) -> usize {
        tables
            .tables
            .iter()
            .flat_map(|t| &t.meshes)
            .filter(|m| m.target == target)
            .map(|m| m.interval_count() * vertices * 12)
            .sum()
    }

    /// Densifies every valid FaceDefMesh of `target` for a mesh of `vertices` vertices.
    /// Malformed meshes and indices beyond `vertices` are left out, as the evaluator does.
    pub fn new(tables: &FaceDefTables, target: &str, vertices: usize) -> DenseEvaluator {
        let mut meshes = Vec::new();
        for t in &tables.tables {
            for m in t.meshes.iter().filter(|m| m.target == target) {
                let (Ok(()), Some(zero)) = (m.validate(), m.zero_index()) else {
                    continue;
                };
                let n = m.interval_count();
                let mut velocities = vec![[0.0f32; 3]; n * vertices];
                for (row, &v) in m.indices.iter().enumerate() {
                    let v = v as usize;
                    if v >= vertices {
                        continue;
                    }
                    for k in 0..n {
                        velocities[k * vertices + v] = m.displacements[row * n + k];
                    }
                }
                meshes.push(DenseMesh {
                    fap_id: t.fap_id,
                    high_level_select: t.high_level_select,
                    borders: m.borders.clone(),
                    zero,
                    velocities,
                });
            }
        }
        DenseEvaluator { vertices, meshes }
    }

    /// Adds the offsets of every vertex for `faps` to `out` (`out.len()` must be the vertex
    /// count given to [`DenseEvaluator::new`]; a shorter `out` is filled as far as it goes).
    pub fn add_offsets(&self, faps: &FapValues, out: &mut [[f64; 3]]) {
        let n_out = out.len().min(self.vertices);
        let out = &mut out[..n_out];
        let mut weights: Vec<(usize, f64)> = Vec::new();
        for m in &self.meshes {
            let Some(f) = faps.amplitude(m.fap_id, m.high_level_select) else {
                continue;
            };
            let b = &m.borders;
            let k = interval_of(b, f);
            // Whole intervals from 0 towards f, then the part of f's interval.
            weights.clear();
            let anchor = if k >= m.zero {
                for j in m.zero..k {
                    weights.push((j, f64::from(b[j + 1]) - f64::from(b[j])));
                }
                k
            } else {
                for j in k + 1..m.zero {
                    weights.push((j, f64::from(b[j]) - f64::from(b[j + 1])));
                }
                k + 1
            };
            weights.push((k, f - f64::from(b[anchor])));
            let vel = &m.velocities;
            let base = |j: usize| j * self.vertices;
            for (v, o) in out.iter_mut().enumerate() {
                let mut acc = [0.0f64; 3];
                for &(j, w) in &weights {
                    let d = vel[base(j) + v];
                    for c in 0..3 {
                        acc[c] += w * f64::from(d[c]);
                    }
                }
                for c in 0..3 {
                    o[c] += acc[c];
                }
            }
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use fdt_table::{Evaluator, FaceDefMesh, FapTable};

    #[test]
    fn dense_matches_the_evaluator_on_the_worked_example() {
        let tables = FaceDefTables {
            tables: vec![FapTable {
                fap_id: 4,
                high_level_select: 1,
                transforms: vec![],
                meshes: vec![FaceDefMesh {
                    target: "face".into(),
                    borders: vec![-1000, 0, 500, 1000],
                    indices: vec![50, 51],
                    displacements: vec![
                        [1., 0., 0.],
                        [0.9, 0., 0.],
                        [1.5, 0., 4.],
                        [0.8, 0., 0.],
                        [0.7, 0., 0.],
                        [2., 0., 0.],
                    ],
                }],
            }],
        };
        let dense = DenseEvaluator::new(&tables, "face", 52);
        let ev = Evaluator::new(&tables);
        for f in [-1500.0, -1000.0, -300.0, 0.0, 250.0, 600.0, 1000.0, 1700.0] {
            let mut faps = FapValues::new();
            faps.set(4, f);
            let mut out = vec![[0.0; 3]; 52];
            dense.add_offsets(&faps, &mut out);
            let want = ev.mesh_offsets("face", 52, &faps);
            for (a, b) in out.iter().zip(&want) {
                for c in 0..3 {
                    assert!((a[c] - b[c]).abs() < 1e-3, "F = {f}: {a:?} vs {b:?}");
                }
            }
        }
        let mut faps = FapValues::new();
        faps.set(4, 600.0);
        let mut out = vec![[0.0; 3]; 52];
        dense.add_offsets(&faps, &mut out);
        assert!((out[50][0] - 600.0).abs() < 1e-3 && (out[50][2] - 400.0).abs() < 1e-3);
        assert_eq!(
            DenseEvaluator::bytes_needed(&tables, "face", 52),
            3 * 52 * 12
        );
    }
}
