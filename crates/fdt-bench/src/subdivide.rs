//! Regular subdivision of a triangle mesh: every triangle into `k²` by a `k`-segment edge split.
//!
//! Each edge is cut into `k` equal segments and each triangle is filled with the regular grid
//! of its barycentric points `(i, j)`, `i + j ≤ k`. The new points lie on the flat triangles, so
//! the surface is the same; only its resolution grows. Vertex numbers are laid out so that a
//! table written for the coarse mesh still applies:
//!
//! 1. the original vertices, unchanged and in their order (`0..V`);
//! 2. the `k − 1` inner points of every edge, edges in sorted `(low, high)` order, points from
//!    the lower-numbered end (shared by both triangles of the edge, so the mesh stays closed
//!    where it was);
//! 3. the `(k − 1)(k − 2)/2` inner points of every triangle, triangles in order.
//!
//! With `E` edges and `F` triangles the result has `V + E(k−1) + F(k−1)(k−2)/2` vertices and
//! `F·k²` triangles ([`vertex_count`]). Triangles keep the winding of the triangle they come
//! from.
//!
//! The new points are computed in an order that mirroring in x does not change (each edge from
//! the end with the smaller `(y, z, |x|)`, each interior point's three terms summed in that
//! order), and IEEE arithmetic is exact under a change of sign, so a mesh that is its own
//! mirror image in x gives a subdivision that is too, bit for bit. The mirror checks of the
//! report then see the modelers' own asymmetry, not the rounding of the subdivision (computed
//! from the lower-numbered end instead, the 30k face's mirrored points differed in their last
//! bits).

use glam::DVec3;
use std::collections::BTreeMap;

/// A subdivided mesh: positions and triangles.
#[derive(Debug, Clone, PartialEq)]
pub struct Subdivided {
    /// The original positions first, then edge points, then triangle-interior points.
    pub positions: Vec<DVec3>,
    /// `F·k²` triangles, those of input triangle `t` at `t·k²..(t+1)·k²`.
    pub triangles: Vec<[u32; 3]>,
}

/// Why a mesh cannot be subdivided.
#[derive(Debug, Clone, PartialEq, Eq, thiserror::Error)]
pub enum SubdivideError {
    /// `k` was 0.
    #[error("the number of segments per edge must be at least 1")]
    NoSegments,
    /// A triangle names a vertex the mesh does not have.
    #[error("triangle {triangle} uses vertex {vertex}, but the mesh has {count} vertices")]
    VertexOutOfRange {
        /// The triangle.
        triangle: usize,
        /// The vertex it names.
        vertex: u32,
        /// How many positions there are.
        count: usize,
    },
    /// The result would not fit `u32` vertex numbers.
    #[error("{0} vertices do not fit 32-bit vertex numbers")]
    TooLarge(u64),
}

/// The undirected edges of `triangles`, sorted, each as `(low, high)`.
pub fn edges(triangles: &[[u32; 3]]) -> Vec<(u32, u32)> {
    let mut e: Vec<(u32, u32)> = triangles
        .iter()
        .flat_map(|t| (0..3).map(move |c| (t[c], t[(c + 1) % 3])))
        .map(|(a, b)| (a.min(b), a.max(b)))
        .collect();
    e.sort_unstable();
    e.dedup();
    e
}

/// How many vertices the subdivision of a mesh with `v` vertices, `e` edges and `f` triangles
/// into `k` segments per edge has.
///
/// ```
/// // The MediaPipe face: 468 vertices, 1365 edges, 898 triangles.
/// assert_eq!(fdt_bench::subdivide::vertex_count(468, 1365, 898, 1), 468);
/// assert_eq!(fdt_bench::subdivide::vertex_count(468, 1365, 898, 2), 468 + 1365);
/// ```
pub fn vertex_count(v: u64, e: u64, f: u64, k: u32) -> u64 {
    let k = u64::from(k.max(1));
    v + e * (k - 1) + f * ((k - 1) * k.saturating_sub(2) / 2)
}

/// The `k` (1..=4096) whose subdivision comes nearest to `target` vertices, by ratio.
///
/// ```
/// assert_eq!(fdt_bench::subdivide::segments_for(468, 1365, 898, 50_000), 11);
/// ```
pub fn segments_for(v: u64, e: u64, f: u64, target: u64) -> u32 {
    let target = target.max(1) as f64;
    let miss = |k: u32| (vertex_count(v, e, f, k) as f64 / target).ln().abs();
    (1..=4096u32)
        .min_by(|&a, &b| miss(a).total_cmp(&miss(b)))
        .unwrap_or(1)
}

/// The order in which points enter a sum: by `(y, z, |x|)`, which mirroring in x keeps.
fn mirror_order(a: DVec3, b: DVec3) -> std::cmp::Ordering {
    a.y.total_cmp(&b.y)
        .then(a.z.total_cmp(&b.z))
        .then(a.x.abs().total_cmp(&b.x.abs()))
}

/// Point `s` of `k` on the segment from `p` to `q`, computed from the end that comes first in
/// [`mirror_order`] (from the nearer end when the two are mirror images), so the mirrored
/// segment gives the mirrored point exactly.
fn edge_position(p: DVec3, q: DVec3, s: u32, k: u32) -> DVec3 {
    let from_p = match mirror_order(p, q) {
        std::cmp::Ordering::Less => true,
        std::cmp::Ordering::Greater => false,
        std::cmp::Ordering::Equal => 2 * s <= k,
    };
    if from_p {
        p + (q - p) * (f64::from(s) / f64::from(k))
    } else {
        q + (p - q) * (f64::from(k - s) / f64::from(k))
    }
}

/// `Σ wᵢ·pᵢ` summed in [`mirror_order`] of the points (ties by weight, then by the sign of x),
/// so the mirrored triangle gives the mirrored point exactly.
fn interior_position(mut terms: [(f64, DVec3); 3]) -> DVec3 {
    terms.sort_by(|(wa, a), (wb, b)| {
        mirror_order(*a, *b)
            .then(wa.total_cmp(wb))
            .then(a.x.total_cmp(&b.x))
    });
    let [(w0, p0), (w1, p1), (w2, p2)] = terms;
    p0 * w0 + p1 * w1 + p2 * w2
}

/// Splits every triangle of (`positions`, `triangles`) into `k²` (see the module docs).
///
/// ```
/// use glam::DVec3;
/// let p = vec![DVec3::ZERO, DVec3::X, DVec3::Y];
/// let s = fdt_bench::subdivide::subdivide(&p, &[[0, 1, 2]], 3)?;
/// assert_eq!((s.positions.len(), s.triangles.len()), (10, 9));
/// assert_eq!(&s.positions[..3], &p[..]);
/// # Ok::<(), fdt_bench::subdivide::SubdivideError>(())
/// ```
pub fn subdivide(
    positions: &[DVec3],
    triangles: &[[u32; 3]],
    k: u32,
) -> Result<Subdivided, SubdivideError> {
    if k == 0 {
        return Err(SubdivideError::NoSegments);
    }
    for (t, tri) in triangles.iter().enumerate() {
        if let Some(&vertex) = tri.iter().find(|&&i| i as usize >= positions.len()) {
            return Err(SubdivideError::VertexOutOfRange {
                triangle: t,
                vertex,
                count: positions.len(),
            });
        }
    }
    let edge_list = edges(triangles);
    let total = vertex_count(
        positions.len() as u64,
        edge_list.len() as u64,
        triangles.len() as u64,
        k,
    );
    if total > u64::from(u32::MAX) {
        return Err(SubdivideError::TooLarge(total));
    }
    let inner = k - 1;
    let mut out = Vec::with_capacity(total as usize);
    out.extend_from_slice(positions);
    // First inner point of each edge; the others follow it.
    let mut edge_base: BTreeMap<(u32, u32), u32> = BTreeMap::new();
    for &(a, b) in &edge_list {
        edge_base.insert((a, b), out.len() as u32);
        let (pa, pb) = (positions[a as usize], positions[b as usize]);
        for s in 1..k {
            out.push(edge_position(pa, pb, s, k));
        }
    }
    // Point `s` (0..=k) of the edge walked from `u` to `v`.
    let edge_point = |u: u32, v: u32, s: u32| -> u32 {
        if s == 0 {
            return u;
        }
        if s == k {
            return v;
        }
        let (lo, hi, from_lo) = if u <= v { (u, v, s) } else { (v, u, k - s) };
        // Every edge of a triangle is in the map; 0 is never reached.
        edge_base.get(&(lo, hi)).map_or(0, |b| b + from_lo - 1)
    };
    let interior = (inner as usize * inner.saturating_sub(1) as usize) / 2;
    let mut tris = Vec::with_capacity(triangles.len() * (k * k) as usize);
    let mut ids = vec![0u32; ((k + 1) * (k + 2) / 2) as usize];
    let row = |j: u32| -> usize { (j * (k + 1) - j * j.saturating_sub(1) / 2) as usize };
    let slot = |i: u32, j: u32| row(j) + i as usize;
    for &[a, b, c] in triangles {
        let (pa, pb, pc) = (
            positions[a as usize],
            positions[b as usize],
            positions[c as usize],
        );
        let first_interior = out.len() as u32;
        let mut next_interior = first_interior;
        for j in 0..=k {
            for i in 0..=k - j {
                let id = if j == 0 {
                    edge_point(a, b, i)
                } else if i == 0 {
                    edge_point(a, c, j)
                } else if i + j == k {
                    edge_point(b, c, j)
                } else {
                    let (fi, fj, fk) = (f64::from(i), f64::from(j), f64::from(k));
                    out.push(interior_position([
                        ((fk - fi - fj) / fk, pa),
                        (fi / fk, pb),
                        (fj / fk, pc),
                    ]));
                    next_interior += 1;
                    next_interior - 1
                };
                ids[slot(i, j)] = id;
            }
        }
        debug_assert_eq!((next_interior - first_interior) as usize, interior);
        for j in 0..k {
            for i in 0..k - j {
                tris.push([ids[slot(i, j)], ids[slot(i + 1, j)], ids[slot(i, j + 1)]]);
                if i + j + 1 < k {
                    tris.push([
                        ids[slot(i + 1, j)],
                        ids[slot(i + 1, j + 1)],
                        ids[slot(i, j + 1)],
                    ]);
                }
            }
        }
    }
    Ok(Subdivided {
        positions: out,
        triangles: tris,
    })
}

#[cfg(test)]
mod tests {
    use super::*;
    use proptest::prelude::*;

    fn square() -> (Vec<DVec3>, Vec<[u32; 3]>) {
        let p = vec![
            DVec3::new(0.0, 0.0, 0.0),
            DVec3::new(1.0, 0.0, 0.0),
            DVec3::new(1.0, 1.0, 0.0),
            DVec3::new(0.0, 1.0, 0.0),
        ];
        (p, vec![[0, 1, 2], [0, 2, 3]])
    }

    fn area_normal(p: &[DVec3], t: [u32; 3]) -> DVec3 {
        let [a, b, c] = t.map(|i| p[i as usize]);
        (b - a).cross(c - a)
    }

    #[test]
    fn counts_match_the_formula() {
        let (p, t) = square();
        for k in 1..6 {
            let s = subdivide(&p, &t, k).unwrap();
            assert_eq!(
                s.positions.len() as u64,
                vertex_count(4, 5, 2, k),
                "k = {k}"
            );
            assert_eq!(s.triangles.len(), 2 * (k * k) as usize);
        }
    }

    /// Bit patterns of a point and of its mirror image in x (signed zeros taken as one).
    fn bits(p: DVec3) -> [u64; 3] {
        let z = |v: f64| if v == 0.0 { 0 } else { v.to_bits() };
        [z(p.x), z(p.y), z(p.z)]
    }

    #[test]
    fn a_mirror_symmetric_mesh_subdivides_into_a_mirror_symmetric_one() {
        // Two midline vertices and two mirrored pairs, numbered so that mirrored edges run the
        // other way and mirrored triangles list their corners in another order; the triangle
        // 0–2–5 and the edge 2–5 are their own mirror images.
        let p = vec![
            DVec3::new(0.0, 0.13, 1.7),
            DVec3::new(0.0, 1.9, 0.37),
            DVec3::new(0.71, 0.29, 0.53),
            DVec3::new(-1.3, 1.1, 0.23),
            DVec3::new(1.3, 1.1, 0.23),
            DVec3::new(-0.71, 0.29, 0.53),
        ];
        let t = vec![[0, 2, 1], [2, 4, 1], [1, 5, 0], [1, 3, 5], [5, 2, 0]];
        for k in [2, 3, 7, 8] {
            let s = subdivide(&p, &t, k).unwrap();
            let all: std::collections::BTreeSet<[u64; 3]> =
                s.positions.iter().map(|q| bits(*q)).collect();
            for q in &s.positions {
                let m = DVec3::new(-q.x, q.y, q.z);
                assert!(
                    all.contains(&bits(m)),
                    "k = {k}: {q} has no exact mirror image"
                );
            }
        }
    }

    #[test]
    fn shared_edges_share_their_points() {
        // The diagonal 0–2 is walked 0→2 by the first triangle and 2→0 by the second: both
        // must use the same k−1 vertices, so the subdivided square has no crack.
        let (p, t) = square();
        let s = subdivide(&p, &t, 4).unwrap();
        // Count triangles per edge: boundary edges have 1, inner edges 2, none more.
        let mut per_edge: BTreeMap<(u32, u32), u32> = BTreeMap::new();
        for tri in &s.triangles {
            for c in 0..3 {
                let (a, b) = (tri[c], tri[(c + 1) % 3]);
                *per_edge.entry((a.min(b), a.max(b))).or_insert(0) += 1;
            }
        }
        let boundary = per_edge.values().filter(|&&n| n == 1).count();
        assert!(per_edge.values().all(|&n| n <= 2));
        assert_eq!(
            boundary,
            4 * 4,
            "only the square's outline, cut into 4 each"
        );
    }

    #[test]
    fn originals_keep_numbers_and_winding() {
        let (p, t) = square();
        let s = subdivide(&p, &t, 5).unwrap();
        assert_eq!(&s.positions[..4], &p[..]);
        for tri in &s.triangles {
            assert!(area_normal(&s.positions, *tri).z > 0.0, "{tri:?} flipped");
        }
        let total: f64 = s
            .triangles
            .iter()
            .map(|&t| area_normal(&s.positions, t).length() / 2.0)
            .sum();
        assert!((total - 1.0).abs() < 1e-12, "area {total}");
    }

    #[test]
    fn bad_input_is_an_error() {
        let (p, _) = square();
        assert_eq!(subdivide(&p, &[], 0), Err(SubdivideError::NoSegments));
        assert_eq!(
            subdivide(&p, &[[0, 1, 9]], 2),
            Err(SubdivideError::VertexOutOfRange {
                triangle: 0,
                vertex: 9,
                count: 4
            })
        );
    }

    #[test]
    fn segments_pick_the_nearest_size() {
        assert_eq!(segments_for(468, 1365, 898, 468), 1);
        assert_eq!(segments_for(468, 1365, 898, 500_000), 33);
        assert_eq!(segments_for(468, 1365, 898, 2_000_000), 67);
    }

    proptest! {
        #[test]
        fn every_vertex_is_used_and_on_its_triangle(k in 1u32..7, z in -3.0f64..3.0) {
            let p = vec![DVec3::ZERO, DVec3::new(2.0, 0.0, z), DVec3::new(0.0, 3.0, 1.0)];
            let s = subdivide(&p, &[[0, 1, 2]], k).unwrap();
            let n = area_normal(&p, [0, 1, 2]).normalize();
            let mut used = vec![false; s.positions.len()];
            for tri in &s.triangles {
                for &i in tri {
                    used[i as usize] = true;
                }
                prop_assert!(area_normal(&s.positions, *tri).dot(n) > 0.0);
            }
            prop_assert!(used.iter().all(|&u| u));
            for q in &s.positions {
                prop_assert!((*q - p[0]).dot(n).abs() < 1e-9);
            }
        }
    }
}
