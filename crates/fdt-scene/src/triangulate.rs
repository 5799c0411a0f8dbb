//! Triangulation of polygons as written, for modelling.
//!
//! Each polygon is projected into its best-fit plane (the Newell normal) and split by ear
//! clipping, so non-convex planar polygons (an L-shaped face, a mouth outline written as one
//! polygon) get triangles that stay inside the outline. A polygon whose outline has no area
//! (all vertices on a line, repeated vertices only) or that references a vertex the position
//! list lacks falls back to a fan, so every polygon of n ≥ 3 corners still gives n − 2 triangles
//! and the triangle ↔ polygon map stays complete.
//!
//! The triangles keep the polygon's winding: a triangle's corners appear in the same cyclic
//! order as in the polygon. For a convex polygon the result is the fan from its first corner.

use crate::ir::Polygons;
use glam::{DVec2, DVec3};

/// Triangulates every polygon; returns the triangles and, for each, its polygon's index.
///
/// Polygons with fewer than three vertices give no triangles; every other polygon of `n`
/// corners gives exactly `n − 2` triangles, in polygon order.
///
/// ```
/// use fdt_scene::{Polygons, triangulate::triangulate};
/// use glam::DVec3;
/// // An L-shaped hexagon: a fan from corner 0 would leave the outline.
/// let p = [(0.0, 0.0), (2.0, 0.0), (2.0, 1.0), (1.0, 1.0), (1.0, 2.0), (0.0, 2.0)];
/// let positions: Vec<DVec3> = p.iter().map(|&(x, y)| DVec3::new(x, y, 0.0)).collect();
/// let mut polys = Polygons::default();
/// polys.push(&[0, 1, 2, 3, 4, 5]);
/// let (tris, owner) = triangulate(&positions, &polys);
/// assert_eq!(tris.len(), 4);
/// assert_eq!(owner, vec![0, 0, 0, 0]);
/// ```
pub fn triangulate(positions: &[DVec3], polygons: &Polygons) -> (Vec<[u32; 3]>, Vec<u32>) {
    let mut tris = Vec::new();
    let mut owner = Vec::new();
    for (pi, poly) in polygons.iter().enumerate() {
        let before = tris.len();
        triangulate_polygon(positions, poly, &mut tris);
        owner.resize(tris.len(), pi as u32);
        debug_assert_eq!(tris.len() - before, poly.len().saturating_sub(2));
    }
    (tris, owner)
}

/// Appends the triangles of one polygon.
fn triangulate_polygon(positions: &[DVec3], poly: &[u32], out: &mut Vec<[u32; 3]>) {
    match poly.len() {
        0..=2 => {}
        3 => out.push([poly[0], poly[1], poly[2]]),
        _ => match project(positions, poly) {
            Some(pts) => ear_clip(poly, &pts, out),
            None => fan(poly, out),
        },
    }
}

/// The fan from the first corner: the fallback for outlines without area.
fn fan(poly: &[u32], out: &mut Vec<[u32; 3]>) {
    for k in 1..poly.len().saturating_sub(1) {
        out.push([poly[0], poly[k], poly[k + 1]]);
    }
}

/// The polygon's corners in 2D coordinates of its best-fit plane, oriented so that the
/// outline runs counter-clockwise; `None` when a corner is missing or the outline has no area.
fn project(positions: &[DVec3], poly: &[u32]) -> Option<Vec<DVec2>> {
    let pts: Vec<DVec3> = poly
        .iter()
        .map(|&i| positions.get(i as usize).copied())
        .collect::<Option<_>>()?;
    if pts.iter().any(|p| !p.is_finite()) {
        return None;
    }
    // Newell's method: robust for non-convex and slightly non-planar outlines; its length is
    // twice the projected area, so a near-zero normal means a degenerate outline.
    let mut normal = DVec3::ZERO;
    for (k, a) in pts.iter().enumerate() {
        let b = pts[(k + 1) % pts.len()];
        normal.x += (a.y - b.y) * (a.z + b.z);
        normal.y += (a.z - b.z) * (a.x + b.x);
        normal.z += (a.x - b.x) * (a.y + b.y);
    }
    let (lo, hi) = pts
        .iter()
        .fold((pts[0], pts[0]), |(lo, hi), p| (lo.min(*p), hi.max(*p)));
    let extent = (hi - lo).length();
    let len = normal.length();
    if len.is_nan() || len <= 1e-12 * extent * extent || !len.is_finite() {
        return None;
    }
    let n = normal / len;
    let u = n.any_orthonormal_vector();
    let v = n.cross(u);
    // (u, v, n) is right-handed, so the Newell orientation makes the outline counter-clockwise.
    Some(
        pts.iter()
            .map(|p| DVec2::new((*p - lo).dot(u), (*p - lo).dot(v)))
            .collect(),
    )
}

/// Twice the signed area of triangle `a b c` (positive when counter-clockwise).
fn cross(a: DVec2, b: DVec2, c: DVec2) -> f64 {
    (b - a).perp_dot(c - a)
}

/// True when `p` lies inside or on the boundary of the counter-clockwise triangle `a b c`.
fn in_triangle(p: DVec2, a: DVec2, b: DVec2, c: DVec2, eps: f64) -> bool {
    cross(a, b, p) >= -eps && cross(b, c, p) >= -eps && cross(c, a, p) >= -eps
}

/// Ear clipping over a counter-clockwise outline; `pts[k]` is corner `poly[k]`.
fn ear_clip(poly: &[u32], pts: &[DVec2], out: &mut Vec<[u32; 3]>) {
    let (lo, hi) = pts
        .iter()
        .fold((pts[0], pts[0]), |(lo, hi), p| (lo.min(*p), hi.max(*p)));
    let scale = (hi - lo).length_squared();
    // Areas below this count as zero: collinear corners are neither convex nor reflex.
    let eps = 1e-12 * scale;
    let mut ring: Vec<usize> = (0..poly.len()).collect();
    while ring.len() > 3 {
        let m = ring.len();
        let ear = find_ear(&ring, pts, eps, true).or_else(|| find_ear(&ring, pts, eps, false));
        let Some(k) = ear else {
            // Self-intersecting or numerically hopeless remainder: finish it as a fan so the
            // polygon still gets its n − 2 triangles.
            let rest: Vec<u32> = ring.iter().map(|&r| poly[r]).collect();
            fan(&rest, out);
            return;
        };
        let (a, b, c) = (ring[(k + m - 1) % m], ring[k], ring[(k + 1) % m]);
        out.push([poly[a], poly[b], poly[c]]);
        ring.remove(k);
    }
    out.push([poly[ring[0]], poly[ring[1]], poly[ring[2]]]);
}

/// The position in `ring` of an ear, searching from the second corner so that a convex
/// outline gives the fan from its first corner. With `strict`, only ears of positive area
/// that contain no other corner qualify; otherwise a zero-area ear (collinear corners) whose
/// removal cannot cut the outline is accepted.
fn find_ear(ring: &[usize], pts: &[DVec2], eps: f64, strict: bool) -> Option<usize> {
    let m = ring.len();
    (0..m).map(|s| (s + 1) % m).find(|&k| {
        let (ia, ib, ic) = (ring[(k + m - 1) % m], ring[k], ring[(k + 1) % m]);
        let (a, b, c) = (pts[ia], pts[ib], pts[ic]);
        let area = cross(a, b, c);
        if strict {
            if area <= eps {
                return false;
            }
            ring.iter().all(|&r| {
                r == ia
                    || r == ib
                    || r == ic
                    // A corner repeated at an ear's corner (a hole's bridge) does not block it.
                    || pts[r] == a
                    || pts[r] == b
                    || pts[r] == c
                    || !in_triangle(pts[r], a, b, c, eps)
            })
        } else {
            // Collinear: `b` lies on the segment a–c, so removing it keeps the outline.
            area.abs() <= eps && (b - a).dot(c - b) >= 0.0
        }
    })
}

#[cfg(test)]
mod tests {
    use super::*;

    fn poly2d(p: &[(f64, f64)]) -> (Vec<DVec3>, Polygons) {
        let positions = p.iter().map(|&(x, y)| DVec3::new(x, y, 0.0)).collect();
        let mut polys = Polygons::default();
        polys.push(&(0..p.len() as u32).collect::<Vec<_>>());
        (positions, polys)
    }

    #[test]
    fn convex_quad_is_the_fan() {
        let (pos, polys) = poly2d(&[(0.0, 0.0), (1.0, 0.0), (1.0, 1.0), (0.0, 1.0)]);
        let (t, o) = triangulate(&pos, &polys);
        assert_eq!(t, vec![[0, 1, 2], [0, 2, 3]]);
        assert_eq!(o, vec![0, 0]);
    }

    #[test]
    fn corner_that_cannot_see_the_outline_is_not_fanned() {
        // An L written from (0, 2): the fan's triangle (0, 2, 3) would cover the missing square.
        let l = [
            (0.0, 2.0),
            (0.0, 0.0),
            (2.0, 0.0),
            (2.0, 1.0),
            (1.0, 1.0),
            (1.0, 2.0),
        ];
        let (pos, polys) = poly2d(&l);
        let (t, _) = triangulate(&pos, &polys);
        assert_eq!(t.len(), 4);
        assert!(!t.contains(&[0, 2, 3]));
        let area: f64 = t
            .iter()
            .map(|t| {
                let [a, b, c] = t.map(|i| pos[i as usize]);
                (b - a).cross(c - a).z / 2.0
            })
            .sum();
        assert!((area - 3.0).abs() < 1e-12);
    }

    #[test]
    fn collinear_outline_falls_back_to_fan() {
        let (pos, polys) = poly2d(&[(0.0, 0.0), (1.0, 0.0), (2.0, 0.0), (3.0, 0.0)]);
        let (t, _) = triangulate(&pos, &polys);
        assert_eq!(t, vec![[0, 1, 2], [0, 2, 3]]);
    }

    #[test]
    fn missing_position_falls_back_to_fan() {
        let mut polys = Polygons::default();
        polys.push(&[0, 1, 2, 9]);
        let (t, _) = triangulate(&[DVec3::ZERO; 3], &polys);
        assert_eq!(t, vec![[0, 1, 2], [0, 2, 9]]);
    }
}
