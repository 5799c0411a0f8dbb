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
    Ok(eval_checked_mesh_table(mesh, f, out))
}

/// [`eval_mesh_table`] without the check, for a table that has passed
/// [`FaceDefMesh::validate`] already: a caller that evaluates one table at many FAP values
/// checks it once instead of scanning every displacement at every value. Returns the number
/// of skipped indices. On a table that breaks the rules the offsets are meaningless, but it
/// never panics and never writes outside `out`.
///
/// ```
/// use fdt_table::{FaceDefMesh, decode::eval_checked_mesh_table};
/// let mesh = FaceDefMesh {
///     target: "face".into(),
///     borders: vec![-1000, 0, 500, 1000],
///     indices: vec![50, 51],
///     displacements: vec![[1., 0., 0.], [0.9, 0., 0.], [1.5, 0., 4.],
///                         [0.8, 0., 0.], [0.7, 0., 0.], [2., 0., 0.]],
/// };
/// assert!(mesh.validate().is_ok());
/// let mut out = vec![[0.0; 3]; 52];
/// for f in [200.0, 400.0] {
///     assert_eq!(eval_checked_mesh_table(&mesh, f, &mut out), 0);
/// }
/// assert!((out[50][0] - 540.0).abs() < 1e-3);
/// ```
pub fn eval_checked_mesh_table(mesh: &FaceDefMesh, f: f64, out: &mut [[f64; 3]]) -> usize {
    let n = mesh.interval_count();
    let Some(z) = mesh.zero_index() else {
        return 0;
    };
    if n == 0 {
        return 0;
    }
    // The interval and the weights of the decode rule depend on `f` only: work them out once,
    // in the order `vertex_offset` adds them, so every vertex gets the same bits as there.
    let weights = offset_weights(&mesh.borders, z, f);
    let mut skipped = 0;
    for (d, &idx) in mesh.displacements.chunks_exact(n).zip(&mesh.indices) {
        let Some(slot) = out.get_mut(idx as usize) else {
            skipped += 1;
            continue;
        };
        let mut o = [0.0f64; 3];
        for &(i, w) in &weights {
            let Some(di) = d.get(i) else { continue };
            for c in 0..3 {
                o[c] += w * f64::from(di[c]);
            }
        }
        for c in 0..3 {
            slot[c] += o[c];
        }
    }
    skipped
}

/// The `(interval, weight)` pairs whose weighted displacements sum to a vertex's offset at
/// `f`, in the order [`vertex_offset`] adds them: `f`'s own interval first, then the whole
/// intervals between 0 and its anchor border. A whole interval `i` always has the weight
/// `I_{i+1} − I_i` (`i ≥ z`) or `I_i − I_{i+1}` (`i < z`), whatever `f`.
///
/// For a caller that evaluates many vertices at one `f`: `Σ w·D_i` over the pairs, added in
/// their order to a zero offset, is [`vertex_offset`] bit for bit. Needs `z < borders.len()`
/// and at least two borders (else the weights are meaningless, but it never panics).
///
/// ```
/// use fdt_table::decode::offset_weights;
/// assert_eq!(offset_weights(&[-1000, 0, 500, 1000], 1, 600.0), vec![(2, 100.0), (1, 500.0)]);
/// assert_eq!(offset_weights(&[-1000, 0, 500, 1000], 1, -250.0), vec![(0, -250.0)]);
/// ```
pub fn offset_weights(borders: &[i32], z: usize, f: f64) -> Vec<(usize, f64)> {
    // With `z < borders.len()` and `borders.len() >= 2` every index below is in range:
    // `k ≤ len − 2`, `a ≤ k + 1 ≤ len − 1`.
    let b = |i: usize| f64::from(borders.get(i).copied().unwrap_or(0));
    let k = interval_of(borders, f);
    let a = anchor_border(k, z);
    let mut w = Vec::with_capacity(borders.len());
    w.push((k, f - b(a)));
    if a > z {
        for i in z..a {
            w.push((i, b(i + 1) - b(i)));
        }
    } else {
        for i in a..z {
            w.push((i, b(i) - b(i + 1)));
        }
    }
    w
}

#[cfg(test)]
mod tests {
    use super::*;
    use proptest::prelude::*;

    proptest! {
        /// The batched evaluation gives exactly the bits of the per-vertex definition.
        #[test]
        fn eval_mesh_table_is_vertex_offset_bit_for_bit(
            steps in proptest::collection::vec(1i32..400, 1..8),
            zero in 0usize..8,
            vertices in 1usize..6,
            seed in any::<u32>(),
            f in -4000.0f64..4000.0,
        ) {
            let zero = zero.min(steps.len());
            let mut borders = vec![0i32];
            for s in &steps[..zero] {
                borders.insert(0, borders[0] - s);
            }
            for s in &steps[zero..] {
                borders.push(borders[borders.len() - 1] + s);
            }
            let n = borders.len() - 1;
            let mut x = seed | 1;
            let mut rnd = move || {
                x ^= x << 13;
                x ^= x >> 17;
                x ^= x << 5;
                (x as f32 / u32::MAX as f32) - 0.5
            };
            let displacements: Vec<[f32; 3]> =
                (0..n * vertices).map(|_| [rnd(), rnd(), rnd()]).collect();
            let mesh = FaceDefMesh {
                target: "m".into(),
                borders: borders.clone(),
                indices: (0..vertices as u32).map(|i| i * 2).collect(),
                displacements,
            };
            let mut out = vec![[0.0; 3]; 2 * vertices];
            prop_assert_eq!(eval_mesh_table(&mesh, f, &mut out), Ok(0));
            let z = mesh.zero_index().unwrap();
            for m in 0..vertices {
                let want = vertex_offset(&borders, z, mesh.vertex_displacements(m).unwrap(), f);
                prop_assert_eq!(out[2 * m].map(f64::to_bits), want.map(f64::to_bits));
            }
        }
    }

    proptest! {
        /// Unchecked evaluation of any table, malformed ones included, never panics.
        #[test]
        fn eval_checked_mesh_table_never_panics(
            borders in proptest::collection::vec(-3000i32..3000, 0..6),
            indices in proptest::collection::vec(0u32..12, 0..6),
            count in 0usize..20,
            f in -5000.0f64..5000.0,
            out_len in 0usize..10,
        ) {
            let mesh = FaceDefMesh {
                target: "m".into(),
                borders,
                indices,
                displacements: vec![[0.25, -1.0, 2.0]; count],
            };
            let mut out = vec![[0.0; 3]; out_len];
            let skipped = eval_checked_mesh_table(&mesh, f, &mut out);
            prop_assert!(skipped <= mesh.indices.len());
        }
    }
}
