//! The neutral surface of a mesh in face coordinates, with the search structures the modelers
//! query it through.
//!
//! Sliding keeps a point on the skin by moving it in the face's frontal plane (x, y) and finding
//! the free coordinate z on the surface: the vertical line (along the face's z) through (x, y)
//! meets some triangles; the one nearest to where the point was is where it goes. Vertical
//! lines, the query every slide makes at every border for every vertex, go to a uniform grid
//! over the frontal plane (one cell lookup, in f64). Nearest points (a vertex put back on the
//! skin, its distance from it) go to a tree of nodes bounded by a box, a sphere and a slab along
//! their mean normal (`NearTree`): a query visits about the same number of nodes at any mesh
//! density. Every test is exact, in f64; the structures only prune, so the answers are those of
//! a test of every triangle.

use glam::{DVec2, DVec3};

/// Where a vertical line meets the surface.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Hit {
    /// The triangle (index into the mesh's triangles).
    pub triangle: u32,
    /// The face z of the surface there.
    pub z: f64,
}

/// A triangulated surface in face coordinates with its search structures.
pub struct Surface {
    /// Vertex positions (face coordinates).
    pub positions: Vec<DVec3>,
    /// Triangles.
    pub triangles: Vec<[u32; 3]>,
    /// |n·z| of each triangle's unit normal: 1 facing the viewer, 0 seen edge-on.
    pub facing: Vec<f64>,
    /// Each triangle's corners side by side: the queries read them for every triangle they
    /// test, and gathering three positions by index costs more than the test.
    corners: Vec<[DVec3; 3]>,
    grid: Grid,
    near: NearTree,
    /// 10⁻⁵ of the extent: the margin of the grid's and [`Surface::triangles_in_box`]'s boxes.
    pad: f64,
}

/// Triangles by the cells of a uniform grid over the frontal plane (x, y) that their padded
/// frontal boxes meet, in compressed rows, each row in triangle order.
#[derive(Debug, Default)]
struct Grid {
    lo: DVec2,
    inv: DVec2,
    nx: usize,
    ny: usize,
    start: Vec<u32>,
    items: Vec<u32>,
}

impl Grid {
    /// About one cell per triangle over the padded frontal box of the surface.
    fn new(positions: &[DVec3], triangles: &[[u32; 3]], pad: f64) -> Grid {
        let boxes: Vec<Option<(DVec2, DVec2)>> = triangles
            .iter()
            .map(|t| {
                let [a, b, c] = t.map(|v| positions[v as usize].truncate());
                let lo = a.min(b).min(c) - DVec2::splat(pad);
                let hi = a.max(b).max(c) + DVec2::splat(pad);
                (lo.is_finite() && hi.is_finite()).then_some((lo, hi))
            })
            .collect();
        let mut lo = DVec2::splat(f64::INFINITY);
        let mut hi = DVec2::splat(f64::NEG_INFINITY);
        for (l, h) in boxes.iter().flatten() {
            lo = lo.min(*l);
            hi = hi.max(*h);
        }
        let count = boxes.iter().flatten().count();
        if count == 0 {
            return Grid::default();
        }
        let size = (hi - lo).max(DVec2::splat(pad));
        let cell = (size.x * size.y / count as f64)
            .sqrt()
            .max(f64::MIN_POSITIVE);
        let nx = ((size.x / cell).ceil() as usize).clamp(1, 1 << 12);
        let ny = ((size.y / cell).ceil() as usize).clamp(1, 1 << 12);
        let inv = DVec2::new(nx as f64 / size.x, ny as f64 / size.y);
        let mut grid = Grid {
            lo,
            inv,
            nx,
            ny,
            start: vec![0; nx * ny + 1],
            items: Vec::new(),
        };
        for (l, h) in boxes.iter().flatten() {
            let (x0, y0) = grid.cell(*l);
            let (x1, y1) = grid.cell(*h);
            for y in y0..=y1 {
                for x in x0..=x1 {
                    grid.start[y * nx + x + 1] += 1;
                }
            }
        }
        for i in 0..nx * ny {
            grid.start[i + 1] += grid.start[i];
        }
        let mut fill = grid.start.clone();
        grid.items = vec![0; grid.start[nx * ny] as usize];
        for (t, b) in boxes.iter().enumerate() {
            let Some((l, h)) = b else { continue };
            let (x0, y0) = grid.cell(*l);
            let (x1, y1) = grid.cell(*h);
            for y in y0..=y1 {
                for x in x0..=x1 {
                    let f = &mut fill[y * nx + x];
                    grid.items[*f as usize] = t as u32;
                    *f += 1;
                }
            }
        }
        grid
    }

    /// The cell of a point (clamped to the grid; monotone in x and y, so a box's cells are the
    /// range between its corners' cells).
    fn cell(&self, p: DVec2) -> (usize, usize) {
        let q = (p - self.lo) * self.inv;
        let x = (q.x.floor().max(0.0) as usize).min(self.nx.saturating_sub(1));
        let y = (q.y.floor().max(0.0) as usize).min(self.ny.saturating_sub(1));
        (x, y)
    }

    /// The triangles whose padded box may contain `p`, in triangle order.
    fn at(&self, p: DVec2) -> &[u32] {
        if self.nx == 0 || !p.is_finite() {
            return &[];
        }
        let hi = self.lo + DVec2::new(self.nx as f64, self.ny as f64) / self.inv;
        if p.x < self.lo.x || p.y < self.lo.y || p.x > hi.x || p.y > hi.y {
            return &[];
        }
        let (x, y) = self.cell(p);
        let c = y * self.nx + x;
        &self.items[self.start[c] as usize..self.start[c + 1] as usize]
    }
}

/// Most triangles in a leaf of the [`NearTree`].
const NEAR_LEAF: usize = 4;

/// A bounding-volume tree over the triangles for nearest-point queries, in f64.
///
/// Each node bounds its triangles three ways: a box, a sphere, and a slab along the node's mean
/// normal. A point off a nearly flat patch of skin at distance d is nearer than d to the boxes
/// of every triangle within about √(d·h) of its foot (h the edge length: a box stands off a
/// tilted facet by about h), so with boxes alone the leaves a query visits grow with the
/// density, and the compile's cost with V^1.5. The slab bounds the distance along the normal
/// and the sphere the distance across it, so a node away from the foot is pruned whatever the
/// density: the bound is `√(slab² + (across − radius)²)`, exact for a flat patch.
#[derive(Debug, Default)]
struct NearTree {
    nodes: Vec<NearNode>,
    /// Triangle indices, each leaf's a contiguous run.
    order: Vec<u32>,
}

/// One node of a [`NearTree`]: a leaf (`count` triangles of `order` from `first`) or an inner
/// node (children `first` and `first + 1`).
#[derive(Debug, Clone, Copy, Default)]
struct NearNode {
    lo: DVec3,
    hi: DVec3,
    centre: DVec3,
    radius: f64,
    /// Unit mean normal, or zero where the triangles' normals cancel (then the slab is 0..0).
    normal: DVec3,
    slab: [f64; 2],
    first: u32,
    count: u32,
    leaf: bool,
}

impl NearNode {
    /// The square of the distance from `p` to this node's box: a lower bound of
    /// [`NearNode::lower_bound`]'s square, at a third of its cost.
    fn box_distance_squared(&self, p: DVec3) -> f64 {
        (self.lo - p)
            .max(p - self.hi)
            .max(DVec3::ZERO)
            .length_squared()
    }

    /// A lower bound of the distance from `p` to every triangle below this node.
    fn lower_bound(&self, p: DVec3) -> f64 {
        self.lower_bound_beyond_box(p, self.box_distance_squared(p))
    }

    /// [`NearNode::lower_bound`] given the box's squared distance `box_squared`, for a caller
    /// that has it already.
    fn lower_bound_beyond_box(&self, p: DVec3, box_squared: f64) -> f64 {
        let boxed = box_squared.sqrt();
        let h = self.normal.dot(p);
        let along = (self.slab[0] - h).max(h - self.slab[1]).max(0.0);
        let r = p - self.centre;
        let across = ((r - self.normal * self.normal.dot(r)).length() - self.radius).max(0.0);
        boxed.max((along * along + across * across).sqrt())
    }
}

impl NearTree {
    /// Builds the tree over the triangles whose corners are finite (no other triangle can be
    /// nearest: its distance is not a number). `pad` widens every bound against rounding.
    fn new(positions: &[DVec3], triangles: &[[u32; 3]], pad: f64) -> NearTree {
        let mut order: Vec<u32> = (0..triangles.len() as u32)
            .filter(|&t| {
                triangles[t as usize]
                    .iter()
                    .all(|&v| positions.get(v as usize).is_some_and(|p| p.is_finite()))
            })
            .collect();
        if order.is_empty() {
            return NearTree::default();
        }
        let corners = |t: u32| triangles[t as usize].map(|v| positions[v as usize]);
        let centroid: Vec<DVec3> = triangles
            .iter()
            .map(|t| {
                let [a, b, c] = t.map(|v| positions.get(v as usize).copied().unwrap_or_default());
                (a + b + c) / 3.0
            })
            .collect();
        // Area-weighted normals: their sum over a node is its mean normal.
        let area_normal: Vec<DVec3> = triangles
            .iter()
            .map(|t| {
                let [a, b, c] = t.map(|v| positions.get(v as usize).copied().unwrap_or_default());
                (b - a).cross(c - a)
            })
            .collect();
        let mut nodes = vec![NearNode::default()];
        // (slot, from, to): node `slot` covers `order[from..to]`.
        let mut work = vec![(0usize, 0usize, order.len())];
        while let Some((slot, from, to)) = work.pop() {
            let run = &mut order[from..to];
            let mut lo = DVec3::splat(f64::INFINITY);
            let mut hi = DVec3::splat(f64::NEG_INFINITY);
            let mut sum = DVec3::ZERO;
            let (mut clo, mut chi) = (lo, hi);
            for &t in run.iter() {
                for c in corners(t) {
                    lo = lo.min(c);
                    hi = hi.max(c);
                }
                sum += area_normal[t as usize];
                clo = clo.min(centroid[t as usize]);
                chi = chi.max(centroid[t as usize]);
            }
            let normal = sum.normalize_or_zero();
            let centre = (lo + hi) * 0.5;
            let mut slab = [f64::INFINITY, f64::NEG_INFINITY];
            let mut radius = 0.0f64;
            for &t in run.iter() {
                for c in corners(t) {
                    let h = normal.dot(c);
                    slab = [slab[0].min(h), slab[1].max(h)];
                    radius = radius.max(c.distance(centre));
                }
            }
            let mut node = NearNode {
                lo: lo - DVec3::splat(pad),
                hi: hi + DVec3::splat(pad),
                centre,
                radius: radius + pad,
                normal,
                slab: [slab[0] - pad, slab[1] + pad],
                first: from as u32,
                count: (to - from) as u32,
                leaf: true,
            };
            if to - from > NEAR_LEAF {
                // Median split along the longest side of the centroids' box (ties by index,
                // so the tree is the same on every run).
                let size = chi - clo;
                let axis = if size.x >= size.y && size.x >= size.z {
                    0
                } else if size.y >= size.z {
                    1
                } else {
                    2
                };
                let mid = (to - from) / 2;
                run.select_nth_unstable_by(mid, |a, b| {
                    centroid[*a as usize][axis]
                        .total_cmp(&centroid[*b as usize][axis])
                        .then(a.cmp(b))
                });
                let first = nodes.len();
                nodes.push(NearNode::default());
                nodes.push(NearNode::default());
                node.first = first as u32;
                node.count = 0;
                node.leaf = false;
                work.push((first, from, from + mid));
                work.push((first + 1, from + mid, to));
            }
            nodes[slot] = node;
        }
        NearTree { nodes, order }
    }
}

impl std::fmt::Debug for Surface {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.debug_struct("Surface")
            .field("vertices", &self.positions.len())
            .field("triangles", &self.triangles.len())
            .finish()
    }
}

/// Twice the signed area of the 2-D triangle.
fn cross2(a: DVec2, b: DVec2, c: DVec2) -> f64 {
    (b - a).perp_dot(c - a)
}

impl Surface {
    /// Builds the surface and its search structures (indices must be valid).
    pub fn new(positions: &[DVec3], triangles: &[[u32; 3]]) -> Surface {
        let mut lo = DVec3::splat(f64::INFINITY);
        let mut hi = DVec3::splat(f64::NEG_INFINITY);
        for p in positions {
            lo = lo.min(*p);
            hi = hi.max(*p);
        }
        let extent = (hi - lo).max_element();
        let pad = if extent.is_finite() && extent > 0.0 {
            extent * 1e-5
        } else {
            1e-6
        };
        let facing = triangles
            .iter()
            .map(|t| {
                let [a, b, c] = t.map(|v| positions[v as usize]);
                (b - a).cross(c - a).normalize_or_zero().z.abs()
            })
            .collect();
        let grid = Grid::new(positions, triangles, pad);
        // Rounding of the bounds: far below any distance the modelers compare.
        let magnitude = lo.abs().max(hi.abs()).max_element();
        let near_pad = 1e-9
            * if magnitude.is_finite() {
                magnitude.max(extent)
            } else {
                1.0
            };
        let near = NearTree::new(positions, triangles, near_pad.max(f64::MIN_POSITIVE));
        let corners = triangles
            .iter()
            .map(|t| t.map(|v| positions.get(v as usize).copied().unwrap_or(DVec3::NAN)))
            .collect();
        Surface {
            positions: positions.to_vec(),
            triangles: triangles.to_vec(),
            facing,
            corners,
            grid,
            near,
            pad,
        }
    }

    fn triangle_count(&self) -> usize {
        self.triangles.len()
    }

    fn corners(&self, t: u32) -> [DVec3; 3] {
        self.corners[t as usize]
    }

    /// Triangles whose boxes, padded by 10⁻⁵ of the surface's extent, meet the box `lo..hi`,
    /// sorted.
    pub fn triangles_in_box(&self, lo: DVec3, hi: DVec3) -> Vec<u32> {
        let (lo, hi) = (lo - DVec3::splat(self.pad), hi + DVec3::splat(self.pad));
        let mut out = Vec::new();
        let nodes = &self.near.nodes;
        let mut stack = if nodes.is_empty() { vec![] } else { vec![0u32] };
        while let Some(i) = stack.pop() {
            let Some(n) = nodes.get(i as usize) else {
                continue;
            };
            if n.lo.cmpgt(hi).any() || n.hi.cmplt(lo).any() {
                continue;
            }
            if !n.leaf {
                stack.extend([n.first + 1, n.first]);
                continue;
            }
            let (from, to) = (n.first as usize, (n.first + n.count) as usize);
            for &t in self.near.order.get(from..to).unwrap_or(&[]) {
                let [a, b, c] = self.corners(t);
                let (tlo, thi) = (a.min(b).min(c), a.max(b).max(c));
                if !(tlo.cmpgt(hi).any() || thi.cmplt(lo).any()) {
                    out.push(t);
                }
            }
        }
        out.sort_unstable();
        out
    }

    /// The nearest triangle to `p` within `max` with its distance and nearest point, as
    /// `(distance, triangle, point)`, ties to the lower triangle: the [`NearTree`] walked nearer
    /// child first, skipping every node whose lower bound is farther than the best triangle so
    /// far. The answer is the one a test of every triangle within `max` gives. A `hint` (a
    /// triangle likely near, such as the last answer for a point close by) starts the bound; it
    /// changes the work, not the answer.
    fn nearest_within(&self, p: DVec3, max: f64, hint: Option<u32>) -> Option<(f64, u32, DVec3)> {
        if max.is_nan() || max < 0.0 || !p.is_finite() || self.near.nodes.is_empty() {
            return None;
        }
        let mut best: Option<(f64, u32, DVec3)> = hint
            .filter(|t| (*t as usize) < self.triangle_count())
            .and_then(|t| {
                let [a, b, c] = self.corners(t);
                let q = closest_point_on_triangle(p, a, b, c);
                let d = p.distance(q);
                (d <= max).then_some((d, t, q))
            });
        let nodes = &self.near.nodes;
        let mut stack: Vec<(f64, u32)> = Vec::with_capacity(64);
        stack.push((nodes[0].lower_bound(p), 0));
        while let Some((dist, node)) = stack.pop() {
            let bound = best.map_or(max, |b| b.0.min(max));
            if dist > bound {
                continue;
            }
            let Some(n) = nodes.get(node as usize) else {
                continue;
            };
            if n.leaf {
                let (from, to) = (n.first as usize, (n.first + n.count) as usize);
                for &t in self.near.order.get(from..to).unwrap_or(&[]) {
                    let [a, b, c] = self.corners(t);
                    let q = closest_point_on_triangle(p, a, b, c);
                    let d = p.distance(q);
                    if d <= max && best.is_none_or(|(bd, bt, _)| d < bd || (d == bd && t < bt)) {
                        best = Some((d, t, q));
                    }
                }
                continue;
            }
            // A child whose box is already beyond the bound is not pushed (the bound only
            // shrinks, so it would be skipped when popped); the boxes are padded well beyond
            // the rounding of the squares.
            let kids = [n.first, n.first + 1].map(|k| {
                let d = nodes.get(k as usize).map_or(f64::INFINITY, |c| {
                    let box_squared = c.box_distance_squared(p);
                    if box_squared > bound * bound {
                        f64::INFINITY
                    } else {
                        c.lower_bound_beyond_box(p, box_squared)
                    }
                });
                (d, k)
            });
            // The nearer child on top, so it is searched first.
            let (near, far) = if kids[0].0 <= kids[1].0 {
                (kids[0], kids[1])
            } else {
                (kids[1], kids[0])
            };
            for kid in [far, near] {
                if kid.0 <= bound {
                    stack.push(kid);
                }
            }
        }
        best
    }

    /// The face z of triangle `t`'s plane above (x, y), and whether (x, y) lies inside the
    /// triangle's projection (within `eps` of its edges, in barycentric units). `None` for a
    /// triangle seen edge-on.
    pub fn plane_z(&self, t: u32, p: DVec2, eps: f64) -> Option<(f64, bool)> {
        let [a, b, c] = self.corners(t);
        let (a2, b2, c2) = (a.truncate(), b.truncate(), c.truncate());
        let area = cross2(a2, b2, c2);
        let scale = (b2 - a2).length_squared().max((c2 - a2).length_squared());
        if area.abs() <= 1e-12 * scale || scale == 0.0 {
            return None;
        }
        let u = cross2(p, b2, c2) / area;
        let v = cross2(a2, p, c2) / area;
        let w = 1.0 - u - v;
        let inside = u >= -eps && v >= -eps && w >= -eps;
        Some((u * a.z + v * b.z + w * c.z, inside))
    }

    /// Every place where the vertical line through (x, y) meets the surface, by triangle.
    /// Sorted by triangle.
    pub fn hits(&self, p: DVec2) -> Vec<Hit> {
        self.hits_iter(p).collect()
    }

    fn hits_iter(&self, p: DVec2) -> impl Iterator<Item = Hit> + '_ {
        self.grid
            .at(p)
            .iter()
            .filter_map(move |&t| match self.plane_z(t, p, 1e-9) {
                Some((z, true)) => Some(Hit { triangle: t, z }),
                _ => None,
            })
    }

    /// The hit nearest to `near_z` (ties: the lower triangle index), restricted to triangles for
    /// which `allow` is true.
    pub fn locate(&self, p: DVec2, near_z: f64, allow: impl Fn(u32) -> bool) -> Option<Hit> {
        self.hits_iter(p)
            .filter(|h| allow(h.triangle))
            .min_by(|a, b| {
                (a.z - near_z)
                    .abs()
                    .total_cmp(&(b.z - near_z).abs())
                    .then(a.triangle.cmp(&b.triangle))
            })
    }

    /// The nearest point of the surface to `p` and its triangle, when it is at most `max` away.
    /// Ties go to the lower triangle index.
    pub fn closest_within(&self, p: DVec3, max: f64) -> Option<(u32, DVec3)> {
        self.nearest_within(p, max, None).map(|(_, t, q)| (t, q))
    }

    /// [`Surface::closest_within`] starting from a `hint` triangle (the answer for a point close
    /// by): the same answer, found with less work when the hint is near.
    pub fn closest_within_from(
        &self,
        p: DVec3,
        max: f64,
        hint: Option<u32>,
    ) -> Option<(u32, DVec3)> {
        self.nearest_within(p, max, hint).map(|(_, t, q)| (t, q))
    }

    /// The distance from `p` to triangle `t` (`None` when there is no such triangle): the
    /// distance [`Surface::closest_within`] measures, so an upper bound of its answer.
    pub fn triangle_distance(&self, t: u32, p: DVec3) -> Option<f64> {
        if t as usize >= self.triangle_count() {
            return None;
        }
        let [a, b, c] = self.corners(t);
        Some(p.distance(closest_point_on_triangle(p, a, b, c)))
    }

    /// The distance from `p` to the surface, when it is at most `max`.
    pub fn distance_within(&self, p: DVec3, max: f64) -> Option<f64> {
        self.nearest_within(p, max, None).map(|(d, _, _)| d)
    }
}

/// The distance from a point to a triangle.
pub fn point_triangle_distance(p: DVec3, a: DVec3, b: DVec3, c: DVec3) -> f64 {
    p.distance(closest_point_on_triangle(p, a, b, c))
}

/// The point of a triangle nearest to `p` (Ericson, Real-Time Collision Detection §5.1.5).
pub fn closest_point_on_triangle(p: DVec3, a: DVec3, b: DVec3, c: DVec3) -> DVec3 {
    let ab = b - a;
    let ac = c - a;
    let ap = p - a;
    let d1 = ab.dot(ap);
    let d2 = ac.dot(ap);
    if d1 <= 0.0 && d2 <= 0.0 {
        return a;
    }
    let bp = p - b;
    let d3 = ab.dot(bp);
    let d4 = ac.dot(bp);
    if d3 >= 0.0 && d4 <= d3 {
        return b;
    }
    let vc = d1 * d4 - d3 * d2;
    if vc <= 0.0 && d1 >= 0.0 && d3 <= 0.0 {
        let v = d1 / (d1 - d3);
        return a + ab * v;
    }
    let cp = p - c;
    let d5 = ab.dot(cp);
    let d6 = ac.dot(cp);
    if d6 >= 0.0 && d5 <= d6 {
        return c;
    }
    let vb = d5 * d2 - d1 * d6;
    if vb <= 0.0 && d2 >= 0.0 && d6 <= 0.0 {
        let w = d2 / (d2 - d6);
        return a + ac * w;
    }
    let va = d3 * d6 - d5 * d4;
    if va <= 0.0 && (d4 - d3) >= 0.0 && (d5 - d6) >= 0.0 {
        let w = (d4 - d3) / ((d4 - d3) + (d5 - d6));
        return b + (c - b) * w;
    }
    let denom = 1.0 / (va + vb + vc);
    if !denom.is_finite() {
        // Degenerate triangle: nearest of its edges' ends.
        return [a, b, c]
            .into_iter()
            .min_by(|x, y| p.distance(*x).total_cmp(&p.distance(*y)))
            .unwrap_or(a);
    }
    let v = vb * denom;
    let w = vc * denom;
    a + ab * v + ac * w
}

#[cfg(test)]
mod tests {
    use super::*;

    fn two_layers() -> Surface {
        // A unit square at z = 0 and one at z = 1.
        let p = vec![
            DVec3::new(0.0, 0.0, 0.0),
            DVec3::new(1.0, 0.0, 0.0),
            DVec3::new(1.0, 1.0, 0.0),
            DVec3::new(0.0, 1.0, 0.0),
            DVec3::new(0.0, 0.0, 1.0),
            DVec3::new(1.0, 0.0, 1.0),
            DVec3::new(1.0, 1.0, 1.0),
            DVec3::new(0.0, 1.0, 1.0),
        ];
        let t = vec![[0, 1, 2], [0, 2, 3], [4, 5, 6], [4, 6, 7]];
        Surface::new(&p, &t)
    }

    #[test]
    fn closest_point_is_on_the_nearest_layer() {
        let s = two_layers();
        let (t, c) = s.closest_within(DVec3::new(0.5, 0.25, 0.3), 1.0).unwrap();
        assert!((c - DVec3::new(0.5, 0.25, 0.0)).length() < 1e-12, "{c}");
        assert!(t < 2, "a triangle of the lower layer: {t}");
        let (_, c) = s.closest_within(DVec3::new(0.5, 0.5, 0.8), 1.0).unwrap();
        assert!((c.z - 1.0).abs() < 1e-12);
        // Beyond the square's edge the nearest point is on the edge.
        let (_, c) = s.closest_within(DVec3::new(1.5, 0.5, 0.1), 1.0).unwrap();
        assert!((c - DVec3::new(1.0, 0.5, 0.0)).length() < 1e-12, "{c}");
        assert!(s.closest_within(DVec3::new(5.0, 5.0, 5.0), 1.0).is_none());
    }

    #[test]
    fn hits_every_layer() {
        let s = two_layers();
        let mut z: Vec<f64> = s.hits(DVec2::new(0.3, 0.6)).iter().map(|h| h.z).collect();
        z.sort_by(f64::total_cmp);
        assert_eq!(z, vec![0.0, 1.0]);
        assert!(s.hits(DVec2::new(2.0, 0.5)).is_empty());
    }

    #[test]
    fn the_grid_finds_what_a_search_of_every_triangle_finds() {
        // A bumpy sheet of 12 × 9 quads over a tilted second sheet, probed on a fine lattice
        // that includes every vertex and edge midpoint.
        let mut p = Vec::new();
        let mut t = Vec::new();
        for (layer, (nx, ny)) in [(12u32, 9u32), (5, 7)].into_iter().enumerate() {
            let base = p.len() as u32;
            for j in 0..=ny {
                for i in 0..=nx {
                    let (x, y) = (f64::from(i) / f64::from(nx), f64::from(j) / f64::from(ny));
                    let z = if layer == 0 {
                        0.1 * (7.0 * x).sin() * (5.0 * y).cos()
                    } else {
                        1.0 + 0.5 * x - 0.2 * y
                    };
                    p.push(DVec3::new(x * 1.3 - 0.1, y * 0.9 + 0.05 * layer as f64, z));
                }
            }
            quads(base, nx, ny, &mut t);
        }
        let s = Surface::new(&p, &t);
        for j in -3..=100 {
            for i in -3..=140 {
                let q = DVec2::new(f64::from(i) / 100.0 - 0.1, f64::from(j) / 100.0);
                let every: Vec<Hit> = (0..t.len() as u32)
                    .filter_map(|k| match s.plane_z(k, q, 1e-9) {
                        Some((z, true)) => Some(Hit { triangle: k, z }),
                        _ => None,
                    })
                    .collect();
                assert_eq!(s.hits(q), every, "at {q}");
            }
        }
        assert!(s.hits(DVec2::new(f64::NAN, 0.5)).is_empty());
        // The pruned nearest-point search gives what testing every triangle gives, near the
        // sheets, between them, far off and beyond the search radius.
        for j in 0..=20 {
            for i in 0..=20 {
                for z in [-0.7, -0.05, 0.0, 0.3, 0.55, 1.2, 4.0] {
                    let q = DVec3::new(f64::from(i) / 13.0 - 0.3, f64::from(j) / 17.0, z);
                    for max in [0.05, 0.4, 10.0] {
                        let mut every: Option<(f64, u32, DVec3)> = None;
                        for k in 0..t.len() as u32 {
                            let [a, b, c] = s.corners(k);
                            let c = closest_point_on_triangle(q, a, b, c);
                            let d = q.distance(c);
                            if d <= max && every.is_none_or(|(bd, _, _)| d < bd) {
                                every = Some((d, k, c));
                            }
                        }
                        assert_eq!(
                            s.closest_within(q, max),
                            every.map(|(_, k, c)| (k, c)),
                            "at {q} within {max}"
                        );
                        assert_eq!(s.distance_within(q, max), every.map(|e| e.0));
                        // Any hint, near or far or out of range, gives the same answer.
                        for hint in [0, 7, (t.len() / 2) as u32, t.len() as u32 + 3] {
                            assert_eq!(
                                s.closest_within_from(q, max, Some(hint)),
                                every.map(|(_, k, c)| (k, c)),
                                "at {q} within {max} from {hint}"
                            );
                        }
                    }
                }
            }
        }
    }

    #[test]
    fn locate_picks_the_nearest_layer() {
        let s = two_layers();
        let h = s.locate(DVec2::new(0.5, 0.5), 0.8, |_| true).unwrap();
        assert_eq!(h.z, 1.0);
        let h = s.locate(DVec2::new(0.5, 0.5), 0.8, |t| t < 2).unwrap();
        assert_eq!(h.z, 0.0);
    }

    #[test]
    fn distance_to_triangle() {
        let a = DVec3::ZERO;
        let b = DVec3::X;
        let c = DVec3::Y;
        assert!((point_triangle_distance(DVec3::new(0.2, 0.2, 3.0), a, b, c) - 3.0).abs() < 1e-12);
        assert!((point_triangle_distance(DVec3::new(-1.0, 0.0, 0.0), a, b, c) - 1.0).abs() < 1e-12);
        let s = two_layers();
        assert_eq!(s.distance_within(DVec3::new(0.5, 0.5, 0.4), 0.5), Some(0.4));
        assert_eq!(s.distance_within(DVec3::new(5.0, 0.5, 0.4), 0.5), None);
        // One triangle's distance: the upper layer is 0.6 above, the square's far half beyond
        // the diagonal is the other triangle of the lower layer.
        let p = DVec3::new(0.75, 0.25, 0.4);
        assert_eq!(s.triangle_distance(0, p), Some(0.4));
        assert!((s.triangle_distance(2, p).unwrap() - 0.6).abs() < 1e-12);
        assert!(s.triangle_distance(1, p).unwrap() > 0.4);
        assert_eq!(s.triangle_distance(4, p), None);
    }

    /// The nearest triangle by testing every one: what the tree's search must give.
    fn exhaustive(s: &Surface, q: DVec3, max: f64) -> Option<(f64, u32, DVec3)> {
        let mut every: Option<(f64, u32, DVec3)> = None;
        for k in 0..s.triangles.len() as u32 {
            let [a, b, c] = s.corners(k);
            let c = closest_point_on_triangle(q, a, b, c);
            let d = q.distance(c);
            if d <= max && every.is_none_or(|(bd, _, _)| d < bd) {
                every = Some((d, k, c));
            }
        }
        every
    }

    /// A sheet of `n × n` quads over the unit square, heights from `z` (row-major, cycled),
    /// folded back over itself when `fold` (a second layer under the first, as under a lip).
    fn sheet(n: u32, z: &[f64], fold: bool) -> Surface {
        let mut p = Vec::new();
        let mut t = Vec::new();
        let layers = if fold { 2 } else { 1 };
        for layer in 0..layers {
            let base = p.len() as u32;
            for j in 0..=n {
                for i in 0..=n {
                    let k = (j * (n + 1) + i) as usize;
                    let h = z[k % z.len()] + layer as f64 * 0.3;
                    p.push(DVec3::new(
                        f64::from(i) / f64::from(n),
                        f64::from(j) / f64::from(n),
                        h,
                    ));
                }
            }
            quads(base, n, n, &mut t);
        }
        Surface::new(&p, &t)
    }

    /// The triangles of a grid of `nx × ny` quads whose `(nx + 1) × (ny + 1)` vertices start at
    /// `base`, row-major, each quad split along the same diagonal.
    fn quads(base: u32, nx: u32, ny: u32, t: &mut Vec<[u32; 3]>) {
        for j in 0..ny {
            for i in 0..nx {
                let a = base + j * (nx + 1) + i;
                let (b, c, d) = (a + 1, a + nx + 1, a + nx + 2);
                t.push([a, b, d]);
                t.push([a, d, c]);
            }
        }
    }

    #[test]
    fn a_dense_sheet_gives_the_exhaustive_nearest_point_off_and_on_it() {
        // Fine enough that every leaf is far smaller than the query distances, with shared
        // vertices and edges (ties between triangles) at the feet of the lattice queries.
        let z: Vec<f64> = (0..41 * 41)
            .map(|k| 0.05 * (f64::from(k) * 0.37).sin())
            .collect();
        let s = sheet(40, &z, true);
        for j in 0..=12 {
            for i in 0..=12 {
                for h in [-0.4, 0.0, 0.02, 0.15, 0.9] {
                    let q = DVec3::new(f64::from(i) / 10.0 - 0.1, f64::from(j) / 10.0 - 0.1, h);
                    for max in [0.01, 0.2, 3.0] {
                        let want = exhaustive(&s, q, max);
                        assert_eq!(s.nearest_within(q, max, None), want, "at {q} within {max}");
                        assert_eq!(
                            s.nearest_within(q, max, Some(17)),
                            want,
                            "at {q} within {max} from 17"
                        );
                    }
                }
            }
        }
    }

    #[test]
    fn triangles_in_a_box_are_those_whose_padded_boxes_meet_it() {
        let s = two_layers();
        assert_eq!(
            s.triangles_in_box(DVec3::new(0.1, 0.1, -0.1), DVec3::new(0.2, 0.2, 0.1)),
            vec![0, 1]
        );
        assert_eq!(
            s.triangles_in_box(DVec3::new(0.6, 0.1, 0.9), DVec3::new(0.7, 0.2, 1.1)),
            vec![2, 3]
        );
        assert!(
            s.triangles_in_box(DVec3::splat(3.0), DVec3::splat(4.0))
                .is_empty()
        );
        let z: Vec<f64> = (0..121).map(|k| 0.1 * (f64::from(k) * 0.9).cos()).collect();
        let s = sheet(10, &z, false);
        let (lo, hi) = (DVec3::new(0.33, 0.41, -1.0), DVec3::new(0.52, 0.47, 0.02));
        let every: Vec<u32> = (0..s.triangles.len() as u32)
            .filter(|&t| {
                let [a, b, c] = s.corners(t);
                let pad = DVec3::splat(s.pad);
                let (tlo, thi) = (a.min(b).min(c) - pad, a.max(b).max(c) + pad);
                tlo.cmple(hi).all() && thi.cmpge(lo).all()
            })
            .collect();
        assert!(!every.is_empty());
        assert_eq!(s.triangles_in_box(lo, hi), every);
    }

    proptest::proptest! {
        #[test]
        fn the_nearest_point_is_the_exhaustive_one(
            n in 1u32..9,
            z in proptest::collection::vec(-0.5f64..0.5, 1..100),
            fold in proptest::bool::ANY,
            q in (-0.5f64..1.5, -0.5f64..1.5, -1.0f64..1.0),
            max in 0.0f64..2.0,
            hint in 0u32..200,
        ) {
            let s = sheet(n, &z, fold);
            let q = DVec3::new(q.0, q.1, q.2);
            let want = exhaustive(&s, q, max);
            proptest::prop_assert_eq!(s.nearest_within(q, max, None), want);
            proptest::prop_assert_eq!(s.nearest_within(q, max, Some(hint)), want);
            proptest::prop_assert_eq!(s.distance_within(q, max), want.map(|w| w.0));
        }
    }
}
