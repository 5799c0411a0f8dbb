//! The MPEG-4 FaceDefMesh decode rule, evaluated straight from the IR.
//!
//! Borders `I_0 < … < I_{N-1}` with `I_z = 0` cut the FAP axis into `N-1` intervals; vertex `m`
//! moves with the constant velocity `D_{m,k}` (model units per FAP unit) while `F` crosses
//! interval `k`. The offset at `F` is therefore the integral of that piecewise-constant velocity
//! from 0 to `F`:
//!
//! * `F ≥ 0`, `F ∈ [I_k, I_{k+1}]`: `(F − I_k)·D_k + Σ_{i=z}^{k−1} (I_{i+1} − I_i)·D_i`
//! * `F < 0`, `F ∈ [I_k, I_{k+1}]`: `(F − I_{k+1})·D_k + Σ_{i=k+1}^{z−1} (I_i − I_{i+1})·D_i`
//! * below `I_0` or above `I_{N−1}` the first or last interval is extrapolated linearly.
//!
//! [`Evaluator`](crate::Evaluator) precomputes the sums; the functions here are the plain
//! definition, used for single tables and as the reference the evaluator is tested against.

use crate::ir::FaceDefMesh;
use crate::validate::TableError;

/// The interval that the decode rule uses for FAP value `f`: the `k` with
/// `I_k ≤ f < I_{k+1}`, clamped to the first and last interval (extrapolation). At an inner
/// border both neighbouring intervals give the same offset, so the choice there is free.
///
/// `borders` must hold at least two values.
pub fn interval_of(borders: &[i32], f: f64) -> usize {
    let last = borders.len().saturating_sub(2);
    // Number of inner borders (I_1..I_{N-2}) that are ≤ f: a binary search, since tables with
    // many intervals exist (jaw arcs, sliding paths).
    let inner = borders
        .get(1..borders.len().saturating_sub(1))
        .unwrap_or(&[]);
    inner.partition_point(|&b| f64::from(b) <= f).min(last)
}

/// The border of interval `k` nearer to 0 (`I_k` on the positive side, `I_{k+1}` on the
/// negative side): the point from which the standard's formula measures `F`.
pub(crate) fn anchor_border(k: usize, z: usize) -> usize {
    if k >= z { k } else { k + 1 }
}

/// Offset of one vertex at FAP value `f`, given its displacements (one per interval) and the
/// table's borders with `borders[z] == 0`. Returns zero for a table with no interval.
///
/// ```
/// use fdt_table::decode::vertex_offset;
/// let d = [[1.0, 0.0, 0.0], [0.9, 0.0, 0.0], [1.5, 0.0, 4.0]];
/// let o = vertex_offset(&[-1000, 0, 500, 1000], 1, &d, 600.0);
/// assert!((o[0] - 600.0).abs() < 1e-3 && (o[2] - 400.0).abs() < 1e-3);
/// ```
pub fn vertex_offset(borders: &[i32], z: usize, displacements: &[[f32; 3]], f: f64) -> [f64; 3] {
    let mut out = [0.0; 3];
    if borders.len() < 2 || displacements.len() + 1 < borders.len() || z >= borders.len() {
        return out;
    }
    let k = interval_of(borders, f);
    let a = anchor_border(k, z);
    let add = |out: &mut [f64; 3], d: &[f32; 3], w: f64| {
        for c in 0..3 {
            out[c] += w * f64::from(d[c]);
        }
    };
    add(&mut out, &displacements[k], f - f64::from(borders[a]));
    // Whole intervals between 0 and the anchor.
    if a > z {
        for i in z..a {
            let w = f64::from(borders[i + 1]) - f64::from(borders[i]);
            add(&mut out, &displacements[i], w);
        }
    } else {
        for i in a..z {
            let w = f64::from(borders[i]) - f64::from(borders[i + 1]);
            add(&mut out, &displacements[i], w);
        }
    }
    out
}

/// Adds the offsets that one FaceDefMesh gives at FAP value `f` to `out`, which holds one
/// entry per vertex of the target mesh (indexed by `coordIndex`).
///
/// The table is checked first ([`FaceDefMesh::validate`]); a malformed table is an error and
/// changes nothing. Indices at or beyond `out.len()` are skipped and counted: the return value
/// is the number of skipped indices (0 when the table fits the mesh).
///
/// ```
/// use fdt_table::{FaceDefMesh, eval_mesh_table};
/// let mesh = FaceDefMesh {
///     target: "face".into(),
///     borders: vec![-1000, 0, 500, 1000],
///     indices: vec![50, 51],
///     displacements: vec![[1., 0., 0.], [0.9, 0., 0.], [1.5, 0., 4.],
///                         [0.8, 0., 0.], [0.7, 0., 0.], [2., 0., 0.]],
/// };
/// let mut out = vec![[0.0; 3]; 52];
/// assert_eq!(eval_mesh_table(&mesh, 600.0, &mut out), Ok(0));
/// assert!((out[50][0] - 600.0).abs() < 1e-3 && (out[50][2] - 400.0).abs() < 1e-3);
/// ```
pub fn eval_mesh_table(
    mesh: &FaceDefMesh,
    f: f64,
    out: &mut [[f64; 3]],
) -> Result<usize, TableError> {
    mesh.validate()?;
    let n = mesh.interval_count();
    let Some(z) = mesh.zero_index() else {
        return Ok(0);
    };
    let mut skipped = 0;
    if n == 0 {
        return Ok(0);
    }
    for (m, &idx) in mesh.indices.iter().enumerate() {
        let Some(slot) = out.get_mut(idx as usize) else {
            skipped += 1;
            continue;
        };
        let d = &mesh.displacements[m * n..(m + 1) * n];
        let o = vertex_offset(&mesh.borders, z, d, f);
        for c in 0..3 {
            slot[c] += o[c];
        }
    }
    Ok(skipped)
}
