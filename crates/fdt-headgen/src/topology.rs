//! The MediaPipe face's contours (vertex numbers of its topology) and mesh-topology helpers.
//!
//! The lists are MediaPipe's landmark contours; [`check_contours`] verifies them on the mesh
//! (every consecutive pair is an edge, left and right contours mirror each other), so a face
//! with another topology is rejected with a clear message instead of producing a broken head.

use glam::DVec3;
use std::collections::{BTreeMap, BTreeSet};

/// Upper inner-lip contour, from the right corner (x < 0) to the left corner.
pub const INNER_LIP_UPPER: [u32; 11] = [78, 191, 80, 81, 82, 13, 312, 311, 310, 415, 308];
/// Lower inner-lip contour, from the right corner to the left corner (same corners).
pub const INNER_LIP_LOWER: [u32; 11] = [78, 95, 88, 178, 87, 14, 317, 402, 318, 324, 308];
/// Upper lid margin of the right eye (x < 0), outer corner to inner corner.
pub const RIGHT_EYE_UPPER: [u32; 9] = [33, 246, 161, 160, 159, 158, 157, 173, 133];
/// Lower lid margin of the right eye, outer corner to inner corner.
pub const RIGHT_EYE_LOWER: [u32; 9] = [33, 7, 163, 144, 145, 153, 154, 155, 133];
/// Upper lid margin of the left eye (x > 0), outer corner to inner corner.
pub const LEFT_EYE_UPPER: [u32; 9] = [263, 466, 388, 387, 386, 385, 384, 398, 362];
/// Lower lid margin of the left eye, outer corner to inner corner.
pub const LEFT_EYE_LOWER: [u32; 9] = [263, 249, 390, 373, 374, 380, 381, 382, 362];
/// Outer lip contour, upper half, right corner to left corner.
pub const OUTER_LIP_UPPER: [u32; 11] = [61, 185, 40, 39, 37, 0, 267, 269, 270, 409, 291];
/// Outer lip contour, lower half, right corner to left corner.
pub const OUTER_LIP_LOWER: [u32; 11] = [61, 146, 91, 181, 84, 17, 314, 405, 321, 375, 291];

/// Undirected edges of a triangle list, each as (min, max), with the triangles using it.
pub fn edge_map(triangles: &[[u32; 3]]) -> BTreeMap<(u32, u32), Vec<usize>> {
    let mut m: BTreeMap<(u32, u32), Vec<usize>> = BTreeMap::new();
    for (ti, t) in triangles.iter().enumerate() {
        for k in 0..3 {
            let (a, b) = (t[k], t[(k + 1) % 3]);
            m.entry((a.min(b), a.max(b))).or_default().push(ti);
        }
    }
    m
}

/// True when the triangle runs from `a` to `b` along one of its edges.
pub fn has_directed_edge(t: &[u32; 3], a: u32, b: u32) -> bool {
    (0..3).any(|k| t[k] == a && t[(k + 1) % 3] == b)
}

/// Checks that each contour is a chain of mesh edges and that the left contours mirror the
/// right ones (x → −x) within `tol`. Returns a message naming the first broken link.
pub fn check_contours(positions: &[DVec3], triangles: &[[u32; 3]], tol: f64) -> Result<(), String> {
    let edges = edge_map(triangles);
    let n = positions.len() as u32;
    let chains: [(&str, &[u32]); 8] = [
        ("upper inner lip", &INNER_LIP_UPPER),
        ("lower inner lip", &INNER_LIP_LOWER),
        ("right upper lid", &RIGHT_EYE_UPPER),
        ("right lower lid", &RIGHT_EYE_LOWER),
        ("left upper lid", &LEFT_EYE_UPPER),
        ("left lower lid", &LEFT_EYE_LOWER),
        ("upper outer lip", &OUTER_LIP_UPPER),
        ("lower outer lip", &OUTER_LIP_LOWER),
    ];
    for (name, chain) in chains {
        if let Some(v) = chain.iter().find(|&&v| v >= n) {
            return Err(format!(
                "the {name} contour uses vertex {v}, but the mesh has only {n} vertices: \
                 is this the MediaPipe canonical face (468 vertices)?"
            ));
        }
        for w in chain.windows(2) {
            if !edges.contains_key(&(w[0].min(w[1]), w[0].max(w[1]))) {
                return Err(format!(
                    "the {name} contour needs an edge {}–{} that the mesh lacks: \
                     the face does not have MediaPipe's topology",
                    w[0], w[1]
                ));
            }
        }
    }
    let mirror = |a: &[u32], b: &[u32], what: &str| -> Result<(), String> {
        for (&l, &r) in a.iter().zip(b) {
            let (p, q) = (positions[l as usize], positions[r as usize]);
            if (p - DVec3::new(-q.x, q.y, q.z)).length() > tol {
                return Err(format!(
                    "{what}: vertex {l} is not the mirror image of vertex {r} (x → −x)"
                ));
            }
        }
        Ok(())
    };
    mirror(&LEFT_EYE_UPPER, &RIGHT_EYE_UPPER, "upper lids")?;
    mirror(&LEFT_EYE_LOWER, &RIGHT_EYE_LOWER, "lower lids")?;
    let rev = |c: &[u32]| c.iter().rev().copied().collect::<Vec<u32>>();
    mirror(&rev(&INNER_LIP_UPPER), &INNER_LIP_UPPER, "upper inner lip")?;
    mirror(&rev(&INNER_LIP_LOWER), &INNER_LIP_LOWER, "lower inner lip")?;
    Ok(())
}

/// The triangles whose three corners all lie on the closed loop made of `upper` and `lower`
/// (two chains sharing their end points): the triangles that close that opening.
pub fn triangles_inside(triangles: &[[u32; 3]], upper: &[u32], lower: &[u32]) -> BTreeSet<usize> {
    let on: BTreeSet<u32> = upper.iter().chain(lower).copied().collect();
    triangles
        .iter()
        .enumerate()
        .filter(|(_, t)| t.iter().all(|v| on.contains(v)))
        .map(|(i, _)| i)
        .collect()
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn directed_edges() {
        let t = [4, 7, 9];
        assert!(has_directed_edge(&t, 7, 9));
        assert!(has_directed_edge(&t, 9, 4));
        assert!(!has_directed_edge(&t, 9, 7));
    }

    #[test]
    fn triangles_inside_a_loop() {
        // A quad 0-1-2-3 closed by two triangles, plus one triangle that leaves the loop.
        let tris = [[0, 1, 2], [0, 2, 3], [1, 4, 2]];
        let inside = triangles_inside(&tris, &[0, 1, 2], &[0, 3, 2]);
        assert_eq!(inside.into_iter().collect::<Vec<_>>(), vec![0, 1]);
    }

    #[test]
    fn wrong_topology_is_reported() {
        let pos = vec![DVec3::ZERO; 3];
        let e = check_contours(&pos, &[[0, 1, 2]], 1e-6).unwrap_err();
        assert!(e.contains("468"), "{e}");
    }
}
