//! From sampled vertex paths to FaceDefMesh tables.
//!
//! A modeler samples every moved vertex's world displacement at the interval borders; the
//! FaceDefMesh displacement of interval `[I_k, I_k+1]` is then the slope
//! `(P(I_k+1) − P(I_k)) / (I_k+1 − I_k)`, converted to the mesh's local frame. With these slopes
//! the MPEG-4 decode rule reproduces the samples exactly at every border, on both sides of 0.

use crate::context::MeshGeom;
use fdt_table::FaceDefMesh;
use glam::DVec3;

/// Checks borders: strictly increasing, exactly one 0, at least two.
pub fn valid_borders(borders: &[i32]) -> bool {
    borders.len() >= 2
        && borders.windows(2).all(|w| w[0] < w[1])
        && borders.iter().filter(|&&b| b == 0).count() == 1
}

/// Builds the table of one mesh. `paths[i]` holds vertex `vertices[i]`'s WORLD displacement at
/// each border (so `paths[i][z] = 0` at the border 0). Vertices whose displacement is zero at
/// every border are left out (they do not move). Returns `None` when no vertex moves or the
/// borders are invalid.
pub fn mesh_table(
    mesh: &MeshGeom,
    borders: &[i32],
    vertices: &[u32],
    paths: &[Vec<DVec3>],
) -> Option<FaceDefMesh> {
    if !valid_borders(borders) || vertices.len() != paths.len() {
        return None;
    }
    let n = borders.len();
    let mut order: Vec<usize> = (0..vertices.len()).collect();
    order.sort_by_key(|&i| vertices[i]);
    // Sized for every vertex and trimmed at the end: a table lives until it is written, and a
    // vector grown by doubling can hold twice its length.
    let mut indices = Vec::with_capacity(vertices.len());
    let mut displacements = Vec::with_capacity(vertices.len() * (n - 1));
    let mut last = None;
    for i in order {
        let path = &paths[i];
        if path.len() != n || last == Some(vertices[i]) {
            continue;
        }
        let local: Vec<DVec3> = path.iter().map(|d| mesh.to_local(*d)).collect();
        let slopes: Vec<[f32; 3]> = (0..n - 1)
            .map(|k| {
                let s = (local[k + 1] - local[k]) / f64::from(borders[k + 1] - borders[k]);
                [s.x as f32, s.y as f32, s.z as f32]
            })
            .collect();
        if slopes.iter().all(|s| s.iter().all(|c| *c == 0.0)) {
            continue;
        }
        last = Some(vertices[i]);
        indices.push(vertices[i]);
        displacements.extend(slopes);
    }
    if indices.is_empty() {
        return None;
    }
    indices.shrink_to_fit();
    displacements.shrink_to_fit();
    Some(FaceDefMesh {
        target: mesh.target.clone(),
        borders: borders.to_vec(),
        indices,
        displacements,
    })
}

/// The local displacement a FaceDefMesh gives vertex slot `slot` at amplitude `f` (the MPEG-4
/// decode rule, with linear extrapolation beyond the outer borders).
pub fn eval_slot(table: &FaceDefMesh, slot: usize, f: f64) -> DVec3 {
    let b = &table.borders;
    let n = b.len();
    if n < 2 {
        return DVec3::ZERO;
    }
    let Some(z) = b.iter().position(|&x| x == 0) else {
        return DVec3::ZERO;
    };
    let d = |k: usize| {
        let v = table
            .displacements
            .get(slot * (n - 1) + k)
            .copied()
            .unwrap_or([0.0; 3]);
        DVec3::new(f64::from(v[0]), f64::from(v[1]), f64::from(v[2]))
    };
    let mut out = DVec3::ZERO;
    if f >= 0.0 {
        if z + 1 == n {
            // No positive interval: nothing moves for F > 0.
            return DVec3::ZERO;
        }
        let mut k = z;
        while k + 1 < n {
            let lo = f64::from(b[k]);
            let hi = f64::from(b[k + 1]);
            if f <= hi || k + 2 == n {
                out += d(k) * (f - lo);
                break;
            }
            out += d(k) * (hi - lo);
            k += 1;
        }
    } else {
        if z == 0 {
            return DVec3::ZERO;
        }
        let mut k = z;
        while k > 0 {
            let lo = f64::from(b[k - 1]);
            let hi = f64::from(b[k]);
            if f >= lo || k == 1 {
                out += d(k - 1) * (f - hi);
                break;
            }
            out += d(k - 1) * (lo - hi);
            k -= 1;
        }
    }
    out
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn worked_example_of_the_standard() {
        let t = FaceDefMesh {
            target: "m".into(),
            borders: vec![-1000, 0, 500, 1000],
            indices: vec![50, 51],
            displacements: vec![
                [1.0, 0.0, 0.0],
                [0.9, 0.0, 0.0],
                [1.5, 0.0, 4.0],
                [0.8, 0.0, 0.0],
                [0.7, 0.0, 0.0],
                [2.0, 0.0, 0.0],
            ],
        };
        let p = eval_slot(&t, 0, 600.0);
        assert!((p - DVec3::new(600.0, 0.0, 400.0)).length() < 1e-3);
        // Negative side: F = -500 uses the first interval's displacement.
        assert!((eval_slot(&t, 0, -500.0) - DVec3::new(-500.0, 0.0, 0.0)).length() < 1e-3);
        // Extrapolation beyond the last border.
        let q = eval_slot(&t, 1, 1200.0);
        assert!((q - DVec3::new(0.7 * 500.0 + 2.0 * 700.0, 0.0, 0.0)).length() < 1e-3);
    }

    #[test]
    fn borders_are_checked() {
        assert!(valid_borders(&[-10, 0, 10]));
        assert!(valid_borders(&[0, 10]));
        assert!(!valid_borders(&[0]));
        assert!(!valid_borders(&[-10, 10]));
        assert!(!valid_borders(&[0, 0, 10]));
        assert!(!valid_borders(&[10, 0]));
    }
}
