//! The face's openings: the triangles that close the mouth and the eyes, and the sheet
//! vertices that follow the contours around them.
//!
//! A mesh may close its mouth and eyes with triangles. They are not skin: the fold checks leave
//! them out ([`Openings::triangles`]), and the fold guards the strips among them
//! ([`Openings::strips`], which says why not the sheets). Two kinds are found, for each pair of
//! contours (the upper and lower inner lip, the upper and lower lid of each eye):
//!
//! * a strip: triangles with every vertex on one of the two chains and some vertex on each (a
//!   coarse mesh closes its mouth with one strip);
//! * a sheet: a connected set of triangles whose vertices all lie on a chain or inside the loop
//!   the two chains make in the frontal projection, that meets both chains and crosses no chain
//!   edge, whose area is at most [`SHEET_AREA_RATIO`] times the loop's frontal area, and that
//!   reaches no border of the mesh away from the contours. A dense scan or a subdivided mesh
//!   closes its openings this way, with vertices inside the opening. The area bound keeps out
//!   a mouth cavity attached at the contour: it is deep, so much larger than the opening it is
//!   seen through. The border rule keeps out linings: a strip from each lid margin into the
//!   eyeball (the reference head's sockets) meets both lids at the eye's corners, yet it ends at
//!   the hole the eyeball fills, and each lid's lining moves with its own lid.
//!
//! A sheet's inner vertices belong to no FAP's region, yet they must move, or the sheet folds
//! the moment the lips press or the lids close. Each follows the two contours like a membrane
//! ([`Openings::membrane`]): its displacement is the contours' displacements where its x
//! crosses them, blended by where its y lies between them. That is linear in the contour
//! vertices' displacements, so [`follow_contours`] writes it into every table exactly, from the
//! slopes the table already gives the contour vertices; the sheet then folds only if the
//! contours cross.

use crate::context::{Context, MeshGeom};
use crate::provenance::{FapProvenance, Target, VertexWhy, Why};
use crate::region::{self, Chain};
use fdt_scene::MeshId;
use fdt_semantics::FpId;
use fdt_table::{FaceDefMesh, FapTable};
use glam::DVec2;
use std::collections::{BTreeMap, BTreeSet};

/// How much larger than the frontal area of its loop a sheet may be.
pub const SHEET_AREA_RATIO: f64 = 3.0;

/// A sheet vertex and the contour vertices it follows, with their coefficients (summing to 1).
#[derive(Debug, Clone, PartialEq)]
pub struct SheetVertex {
    /// The vertex, inside an opening.
    pub vertex: u32,
    /// Contour vertices and coefficients: two on each contour.
    pub follows: [(u32, f64); 4],
}

/// The openings of one mesh.
#[derive(Debug, Clone, Default, PartialEq)]
pub struct Openings {
    /// Triangles that close an opening (strips and sheets).
    pub triangles: BTreeSet<u32>,
    /// The strips alone: what the fold guards leave out. They keep the sheets in their
    /// problems, where a sheet vertex still moves with the region's weights and so keeps the
    /// contour's neighbours from overtaking it; the membrane then replaces those movements.
    /// Measured on the 5k face (the shipped MediaPipe face subdivided): guards that skip the
    /// sheets too fold three to six times more skin triangles in the Xface joy and anger streams
    /// (364 and 306 triangle-frames against 114 and 52).
    pub strips: BTreeSet<u32>,
    /// The inner vertices of the sheets, in vertex order.
    pub membrane: Vec<SheetVertex>,
}

impl Openings {
    /// Whether vertex `v` is a sheet's inner vertex, which follows the contours around it.
    pub fn follows(&self, v: u32) -> bool {
        membrane_has(&self.membrane, v)
    }
}

/// The standard openings of a face mesh (what [`Context::openings`] caches).
pub(crate) fn of_face(ctx: &Context, mesh: MeshId) -> Openings {
    let f = |g, i| FpId::new(g, i);
    let ui = [f(2, 5), f(2, 7), f(2, 2), f(2, 6), f(2, 4)];
    let li = [f(2, 5), f(2, 9), f(2, 3), f(2, 8), f(2, 4)];
    let ul = [f(3, 11), f(3, 1), f(3, 7)];
    let ll = [f(3, 11), f(3, 3), f(3, 7)];
    let ur = [f(3, 12), f(3, 2), f(3, 8)];
    let lr = [f(3, 12), f(3, 4), f(3, 8)];
    find(
        ctx,
        mesh,
        &[(&ui[..], &li[..]), (&ul[..], &ll[..]), (&ur[..], &lr[..])],
    )
}

/// The openings between each pair of contours (upper, lower) on `mesh`.
pub fn find(ctx: &Context, mesh: MeshId, pairs: &[(&[FpId], &[FpId])]) -> Openings {
    let mut out = Openings::default();
    let Some(g) = ctx.mesh(mesh) else { return out };
    let mut membrane = BTreeMap::new();
    for (a, b) in pairs {
        let (Some(ca), Some(cb)) = (region::chain(ctx, mesh, a), region::chain(ctx, mesh, b))
        else {
            continue;
        };
        let sa: BTreeSet<u32> = ca.vertices.iter().copied().collect();
        let sb: BTreeSet<u32> = cb.vertices.iter().copied().collect();
        for (t, tri) in g.triangles.iter().enumerate() {
            let in_a = tri.iter().any(|v| sa.contains(v));
            let in_b = tri.iter().any(|v| sb.contains(v));
            let all = tri.iter().all(|v| sa.contains(v) || sb.contains(v));
            if in_a && in_b && all {
                out.strips.insert(t as u32);
            }
        }
        let sheet = sheet(g, &ca, &cb, &sa, &sb);
        for v in inner_vertices(g, &sheet, &sa, &sb) {
            if let Some(s) = follow(g, v, &ca, &cb) {
                membrane.entry(v).or_insert(s);
            }
        }
        out.triangles.extend(sheet);
    }
    out.triangles.extend(out.strips.iter().copied());
    out.membrane = membrane.into_values().collect();
    out
}

/// The triangles of the sheet the chains `a` and `b` enclose, if any.
fn sheet(g: &MeshGeom, a: &Chain, b: &Chain, sa: &BTreeSet<u32>, sb: &BTreeSet<u32>) -> Vec<u32> {
    let on_chain = |v: u32| sa.contains(&v) || sb.contains(&v);
    // The loop in the frontal projection: along `a`, back along `b`.
    let poly: Vec<DVec2> = a
        .polyline
        .iter()
        .chain(b.polyline.iter().rev())
        .copied()
        .collect();
    let loop_area = 0.5
        * poly
            .iter()
            .zip(poly.iter().cycle().skip(1))
            .map(|(p, q)| p.perp_dot(*q))
            .sum::<f64>()
            .abs();
    if poly.len() < 3 || loop_area.is_nan() || loop_area <= 0.0 {
        return Vec::new();
    }
    let (lo, hi) = poly.iter().fold(
        (DVec2::splat(f64::INFINITY), DVec2::splat(f64::NEG_INFINITY)),
        |(lo, hi), p| (lo.min(*p), hi.max(*p)),
    );
    let inside = |v: u32| {
        let p = g.face[v as usize].truncate();
        on_chain(v) || (p.cmpge(lo).all() && p.cmple(hi).all() && region::inside_polygon(&poly, p))
    };
    let chain_edges = |c: &Chain| {
        c.vertices
            .windows(2)
            .map(|w| (w[0].min(w[1]), w[0].max(w[1])))
            .collect::<Vec<_>>()
    };
    let loop_edges: BTreeSet<(u32, u32)> =
        chain_edges(a).into_iter().chain(chain_edges(b)).collect();
    // The candidates: triangles inside the loop (a handful of the mesh), joined across the
    // edges that are not the contours'.
    let cand: Vec<u32> = (0..g.triangles.len() as u32)
        .filter(|&t| g.triangles[t as usize].iter().all(|&v| inside(v)))
        .collect();
    let edges = |t: u32| {
        let [p, q, r] = g.triangles[t as usize];
        [(p, q), (q, r), (r, p)].map(|(u, v)| (u.min(v), u.max(v)))
    };
    let mut by_edge: BTreeMap<(u32, u32), Vec<usize>> = BTreeMap::new();
    for (i, &t) in cand.iter().enumerate() {
        for e in edges(t).into_iter().filter(|e| !loop_edges.contains(e)) {
            by_edge.entry(e).or_default().push(i);
        }
    }
    let area = |t: u32| {
        let [p, q, r] = g.triangles[t as usize].map(|v| g.face[v as usize]);
        0.5 * (q - p).cross(r - p).length()
    };
    let mut seen = vec![false; cand.len()];
    let mut out = Vec::new();
    for start in 0..cand.len() {
        if seen[start] {
            continue;
        }
        seen[start] = true;
        let mut part = vec![start];
        let mut next = 0;
        while let Some(&i) = part.get(next) {
            next += 1;
            for e in edges(cand[i]) {
                for &j in by_edge.get(&e).into_iter().flatten() {
                    if !seen[j] {
                        seen[j] = true;
                        part.push(j);
                    }
                }
            }
        }
        let verts = || part.iter().flat_map(|&i| g.triangles[cand[i] as usize]);
        let meets_a = verts().any(|v| sa.contains(&v));
        let meets_b = verts().any(|v| sb.contains(&v));
        let sheet_area: f64 = part.iter().map(|&i| area(cand[i])).sum();
        if meets_a
            && meets_b
            && sheet_area <= SHEET_AREA_RATIO * loop_area
            && !lines_a_hole(g, part.iter().map(|&i| cand[i]), &loop_edges)
        {
            out.extend(part.iter().map(|&i| cand[i]));
        }
    }
    out.sort_unstable();
    out
}

/// Whether the triangles `part` reach a border of the mesh away from the contours: then they
/// line the opening (a socket lining that runs from the lid margins into the eyeball, the
/// inner roll of a lip) rather than close it, and each lining belongs to its own side.
fn lines_a_hole(
    g: &MeshGeom,
    part: impl Iterator<Item = u32>,
    loop_edges: &BTreeSet<(u32, u32)>,
) -> bool {
    let topo = g.topology();
    let mut edges: BTreeSet<(u32, u32)> = BTreeSet::new();
    for t in part {
        let [p, q, r] = g.triangles[t as usize];
        for (u, v) in [(p, q), (q, r), (r, p)] {
            edges.insert((u.min(v), u.max(v)));
        }
    }
    // An edge of one triangle only is a border of the mesh.
    edges
        .iter()
        .filter(|e| !loop_edges.contains(e))
        .any(|&(u, v)| {
            topo.triangles_of(u)
                .iter()
                .filter(|&&t| g.triangles[t as usize].contains(&v))
                .count()
                < 2
        })
}

/// The sheet's vertices off both chains that no triangle outside the sheet uses.
fn inner_vertices(
    g: &MeshGeom,
    sheet: &[u32],
    sa: &BTreeSet<u32>,
    sb: &BTreeSet<u32>,
) -> BTreeSet<u32> {
    let topo = g.topology();
    sheet
        .iter()
        .flat_map(|&t| g.triangles[t as usize])
        .filter(|v| !sa.contains(v) && !sb.contains(v))
        .filter(|&v| {
            topo.triangles_of(v)
                .iter()
                .all(|t| sheet.binary_search(t).is_ok())
        })
        .collect()
}

/// The contour vertices sheet vertex `v` follows: where its x crosses each chain, blended by
/// where its y lies between them.
fn follow(g: &MeshGeom, v: u32, a: &Chain, b: &Chain) -> Option<SheetVertex> {
    let p = g.face[v as usize].truncate();
    let (ia, ua, ya) = a.at(p.x, p.y)?;
    let (ib, ub, yb) = b.at(p.x, p.y)?;
    let gap = ya - yb;
    let s = if gap.abs() > 1e-12 {
        ((ya - p.y) / gap).clamp(0.0, 1.0)
    } else {
        0.5
    };
    let pick = |c: &Chain, i: usize, u: f64| {
        let j = (i + 1).min(c.vertices.len() - 1);
        [(c.vertices[i], 1.0 - u), (c.vertices[j], u)]
    };
    let [a0, a1] = pick(a, ia, ua.clamp(0.0, 1.0));
    let [b0, b1] = pick(b, ib, ub.clamp(0.0, 1.0));
    Some(SheetVertex {
        vertex: v,
        follows: [
            (a0.0, a0.1 * (1.0 - s)),
            (a1.0, a1.1 * (1.0 - s)),
            (b0.0, b0.1 * s),
            (b1.0, b1.1 * s),
        ],
    })
}

/// Gives every sheet vertex of the meshes `table` moves the blend of its contour vertices'
/// slopes ([`Openings::membrane`]), replacing what a modeler gave it, and records why in
/// `provenance`. Meshes without sheets are left as they are.
pub fn follow_contours(ctx: &Context, table: &mut FapTable, provenance: &mut FapProvenance) {
    let mut changed = false;
    for m in &mut table.meshes {
        let Some(g) = ctx.meshes.iter().find(|g| g.target == m.target) else {
            continue;
        };
        let membrane = &ctx.openings_of(g.id).membrane;
        if membrane.is_empty() {
            continue;
        }
        let added = blend_into(m, membrane);
        let target = Target::from(m.target.as_str());
        provenance
            .vertices
            .retain(|w| !(*w.target == *m.target && membrane_has(membrane, w.vertex)));
        provenance
            .vertices
            .extend(added.into_iter().map(|v| VertexWhy {
                target: target.clone(),
                vertex: v,
                why: Why::Opening,
            }));
        changed = true;
    }
    if changed {
        provenance.sort();
    }
}

fn membrane_has(membrane: &[SheetVertex], v: u32) -> bool {
    membrane.binary_search_by_key(&v, |s| s.vertex).is_ok()
}

/// Rewrites the sheet vertices of one FaceDefMesh; returns those that move.
fn blend_into(m: &mut FaceDefMesh, membrane: &[SheetVertex]) -> Vec<u32> {
    let n = m.borders.len().saturating_sub(1);
    if n == 0 {
        return Vec::new();
    }
    let slots: BTreeMap<u32, usize> = m.indices.iter().enumerate().map(|(i, &v)| (v, i)).collect();
    let mut entries: BTreeMap<u32, Vec<[f32; 3]>> = BTreeMap::new();
    for s in membrane {
        let mut d = vec![[0.0f64; 3]; n];
        for &(c, w) in &s.follows {
            if let Some(&i) = slots.get(&c).filter(|_| w != 0.0) {
                for (k, dk) in d.iter_mut().enumerate() {
                    let e = m.displacements[i * n + k];
                    for (x, ex) in dk.iter_mut().zip(e) {
                        *x += w * f64::from(ex);
                    }
                }
            }
        }
        let d: Vec<[f32; 3]> = d.iter().map(|v| v.map(|x| x as f32)).collect();
        if d.iter().any(|v| v.iter().any(|x| *x != 0.0)) {
            entries.insert(s.vertex, d);
        }
    }
    // Rebuild the entry in vertex order: the modeler's vertices off the sheet, then the sheet's.
    let old_indices = std::mem::take(&mut m.indices);
    let old = std::mem::take(&mut m.displacements);
    let mut rows: BTreeMap<u32, &[[f32; 3]]> = BTreeMap::new();
    for (i, &v) in old_indices.iter().enumerate() {
        if !membrane_has(membrane, v) {
            rows.insert(v, &old[i * n..(i + 1) * n]);
        }
    }
    for (v, d) in &entries {
        rows.insert(*v, d);
    }
    for (v, d) in rows {
        m.indices.push(v);
        m.displacements.extend_from_slice(d);
    }
    entries.into_keys().collect()
}

#[cfg(test)]
mod tests {
    use super::*;

    fn sheet_vertex(vertex: u32, follows: [(u32, f64); 4]) -> SheetVertex {
        SheetVertex { vertex, follows }
    }

    #[test]
    fn a_sheet_vertex_gets_the_blend_of_its_contour_vertices_slopes() {
        // Two intervals; contour vertices 1, 2 (upper) and 5, 6 (lower); vertex 3 is on the
        // sheet and had a region's movement, vertex 4 is on the sheet and had none.
        let mut m = FaceDefMesh {
            target: "face".into(),
            borders: vec![-100, 0, 100],
            indices: vec![1, 2, 3, 5, 6],
            displacements: vec![
                [1.0, 0.0, 0.0],
                [2.0, 0.0, 0.0],
                [3.0, 0.0, 0.0],
                [4.0, 0.0, 0.0],
                [9.0, 9.0, 9.0],
                [9.0, 9.0, 9.0],
                [0.0, 1.0, 0.0],
                [0.0, 2.0, 0.0],
                [0.0, 3.0, 0.0],
                [0.0, 4.0, 0.0],
            ],
        };
        let membrane = [
            sheet_vertex(3, [(1, 0.25), (2, 0.25), (5, 0.25), (6, 0.25)]),
            sheet_vertex(4, [(1, 0.5), (2, 0.0), (5, 0.5), (6, 0.0)]),
        ];
        let moved = blend_into(&mut m, &membrane);
        assert_eq!(moved, vec![3, 4]);
        assert_eq!(m.indices, vec![1, 2, 3, 4, 5, 6]);
        let at = |v: u32| {
            let i = m.indices.iter().position(|&x| x == v).unwrap();
            [m.displacements[2 * i], m.displacements[2 * i + 1]]
        };
        assert_eq!(at(3), [[1.0, 1.0, 0.0], [1.5, 1.5, 0.0]]);
        assert_eq!(at(4), [[0.5, 0.5, 0.0], [1.0, 1.0, 0.0]]);
        // The contour vertices keep theirs.
        assert_eq!(at(2), [[3.0, 0.0, 0.0], [4.0, 0.0, 0.0]]);
        assert_eq!(at(6), [[0.0, 3.0, 0.0], [0.0, 4.0, 0.0]]);
    }

    #[test]
    fn a_sheet_whose_contours_do_not_move_drops_out() {
        let mut m = FaceDefMesh {
            target: "face".into(),
            borders: vec![0, 100],
            indices: vec![3, 7],
            displacements: vec![[1.0, 0.0, 0.0], [0.0, 0.0, 2.0]],
        };
        let membrane = [sheet_vertex(3, [(1, 0.5), (2, 0.5), (5, 0.0), (6, 0.0)])];
        assert!(blend_into(&mut m, &membrane).is_empty());
        assert_eq!(m.indices, vec![7]);
        assert_eq!(m.displacements, vec![[0.0, 0.0, 2.0]]);
    }
}
