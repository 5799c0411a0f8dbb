//! Mesh topology: which vertices share an edge, which triangles meet at a vertex, and shortest
//! paths along edges (the seam chains between contour feature points).
//!
//! Vertices at the same position (a mesh split along a texture seam) count as neighbours, so a
//! region grows across such splits as it would across a welded mesh.

use glam::DVec3;
use std::cmp::Ordering;
use std::collections::BinaryHeap;

/// Vertex and triangle adjacency of one mesh, in compressed rows (sorted, deterministic).
#[derive(Debug, Clone, Default)]
pub struct Topology {
    nbr_start: Vec<u32>,
    nbr: Vec<u32>,
    tri_start: Vec<u32>,
    tri: Vec<u32>,
}

fn rows(n: usize, pairs: &mut [(u32, u32)]) -> (Vec<u32>, Vec<u32>) {
    pairs.sort_unstable();
    let mut start = vec![0u32; n + 1];
    let mut out = Vec::with_capacity(pairs.len());
    let mut last = None;
    for &(a, b) in pairs.iter() {
        if last == Some((a, b)) {
            continue;
        }
        last = Some((a, b));
        start[a as usize + 1] += 1;
        out.push(b);
    }
    for i in 0..n {
        start[i + 1] += start[i];
    }
    (start, out)
}

impl Topology {
    /// Builds the adjacency of `triangles` over `positions.len()` vertices (indices must be valid).
    pub fn new(positions: &[DVec3], triangles: &[[u32; 3]]) -> Topology {
        let n = positions.len();
        let mut edges = Vec::with_capacity(triangles.len() * 6);
        let mut vt = Vec::with_capacity(triangles.len() * 3);
        for (ti, t) in triangles.iter().enumerate() {
            for k in 0..3 {
                let (a, b) = (t[k], t[(k + 1) % 3]);
                edges.push((a, b));
                edges.push((b, a));
                vt.push((t[k], ti as u32));
            }
        }
        // Coincident vertices: sort by position, link equal runs.
        let mut order: Vec<u32> = (0..n as u32).collect();
        let key = |i: u32| {
            let p = positions[i as usize];
            (p.x.to_bits(), p.y.to_bits(), p.z.to_bits())
        };
        order.sort_unstable_by_key(|&i| (key(i), i));
        let mut i = 0;
        while i < order.len() {
            let mut j = i + 1;
            while j < order.len() && positions[order[j] as usize] == positions[order[i] as usize] {
                j += 1;
            }
            for a in i..j {
                for b in i..j {
                    if a != b {
                        edges.push((order[a], order[b]));
                    }
                }
            }
            i = j;
        }
        let (nbr_start, nbr) = rows(n, &mut edges);
        let (tri_start, tri) = rows(n, &mut vt);
        Topology {
            nbr_start,
            nbr,
            tri_start,
            tri,
        }
    }

    /// Number of vertices.
    pub fn len(&self) -> usize {
        self.nbr_start.len().saturating_sub(1)
    }

    /// True for a mesh without vertices.
    pub fn is_empty(&self) -> bool {
        self.len() == 0
    }

    /// The neighbours of vertex `v` (sorted).
    pub fn neighbours(&self, v: u32) -> &[u32] {
        let v = v as usize;
        if v + 1 >= self.nbr_start.len() {
            return &[];
        }
        &self.nbr[self.nbr_start[v] as usize..self.nbr_start[v + 1] as usize]
    }

    /// The triangles that use vertex `v` (sorted).
    pub fn triangles_of(&self, v: u32) -> &[u32] {
        let v = v as usize;
        if v + 1 >= self.tri_start.len() {
            return &[];
        }
        &self.tri[self.tri_start[v] as usize..self.tri_start[v + 1] as usize]
    }

    /// The shortest path along edges from `from` to `to` (Euclidean edge lengths, ties broken by
    /// vertex index), both ends included; `None` when they are not connected.
    ///
    /// An edge between coincident vertices (where a closed mouth joins its two lips' copies of
    /// the lip line) costs as much as the straight line from `from` to `to`: a contour walked
    /// along one lip must not slip onto the other lip's copy of the same points.
    pub fn shortest_path(&self, positions: &[DVec3], from: u32, to: u32) -> Option<Vec<u32>> {
        let n = self.len();
        if from as usize >= n || to as usize >= n {
            return None;
        }
        let (Some(a), Some(b)) = (positions.get(from as usize), positions.get(to as usize)) else {
            return None;
        };
        let jump = a.distance(*b).max(f64::MIN_POSITIVE);
        let mut dist = vec![f64::INFINITY; n];
        let mut prev = vec![u32::MAX; n];
        let mut heap = BinaryHeap::new();
        dist[from as usize] = 0.0;
        heap.push(Item(0.0, from));
        while let Some(Item(d, v)) = heap.pop() {
            if d > dist[v as usize] {
                continue;
            }
            if v == to {
                break;
            }
            for &w in self.neighbours(v) {
                let (Some(p), Some(q)) = (positions.get(v as usize), positions.get(w as usize))
                else {
                    continue;
                };
                let len = p.distance(*q);
                let nd = d + if len > 0.0 { len } else { jump };
                if nd < dist[w as usize] {
                    dist[w as usize] = nd;
                    prev[w as usize] = v;
                    heap.push(Item(nd, w));
                }
            }
        }
        if !dist[to as usize].is_finite() {
            return None;
        }
        let mut path = vec![to];
        let mut cur = to;
        while cur != from {
            cur = prev[cur as usize];
            if cur == u32::MAX {
                return None;
            }
            path.push(cur);
        }
        path.reverse();
        Some(path)
    }
}

/// A heap item ordered by smallest distance first, then smallest vertex.
#[derive(Debug, Clone, Copy, PartialEq)]
struct Item(f64, u32);

impl Eq for Item {}

impl Ord for Item {
    fn cmp(&self, other: &Self) -> Ordering {
        other
            .0
            .total_cmp(&self.0)
            .then_with(|| other.1.cmp(&self.1))
    }
}

impl PartialOrd for Item {
    fn partial_cmp(&self, other: &Self) -> Option<Ordering> {
        Some(self.cmp(other))
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn strip() -> (Vec<DVec3>, Vec<[u32; 3]>) {
        // 0-1-2 on top, 3-4-5 below.
        let p = vec![
            DVec3::new(0.0, 1.0, 0.0),
            DVec3::new(1.0, 1.0, 0.0),
            DVec3::new(2.0, 1.0, 0.0),
            DVec3::new(0.0, 0.0, 0.0),
            DVec3::new(1.0, 0.0, 0.0),
            DVec3::new(2.0, 0.0, 0.0),
        ];
        let t = vec![[3, 4, 0], [4, 1, 0], [4, 5, 1], [5, 2, 1]];
        (p, t)
    }

    #[test]
    fn neighbours_and_triangles() {
        let (p, t) = strip();
        let topo = Topology::new(&p, &t);
        assert_eq!(topo.neighbours(4), &[0, 1, 3, 5]);
        assert_eq!(topo.triangles_of(1), &[1, 2, 3]);
        assert!(topo.neighbours(99).is_empty());
    }

    #[test]
    fn shortest_path_follows_edges() {
        let (p, t) = strip();
        let topo = Topology::new(&p, &t);
        assert_eq!(topo.shortest_path(&p, 0, 2), Some(vec![0, 1, 2]));
        assert_eq!(topo.shortest_path(&p, 3, 5), Some(vec![3, 4, 5]));
        assert_eq!(topo.shortest_path(&p, 0, 42), None);
    }

    #[test]
    fn coincident_vertices_are_neighbours() {
        let p = vec![
            DVec3::ZERO,
            DVec3::X,
            DVec3::Y,
            DVec3::X,
            DVec3::new(1.0, 1.0, 0.0),
        ];
        let t = vec![[0, 1, 2], [3, 4, 2]];
        let topo = Topology::new(&p, &t);
        assert!(topo.neighbours(1).contains(&3));
    }
}
