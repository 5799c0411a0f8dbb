//! Measurements of compiled tables against the bar (design.md §5): feature-point accuracy,
//! locality, fold-overs, surface departure, leakage across openings and left/right mirroring.
//!
//! Every measurement evaluates the tables as a player would, with [`fdt_table::Evaluator`]
//! (the MPEG-4 decode rule), and compares with the model's neutral geometry in world space.

use crate::context::{Context, MeshGeom};
use crate::region;
use fdt_scene::MeshId;
use fdt_semantics::fap_impl::{FapImpl, MoveKind};
use fdt_table::{Evaluator, FaceDefTables, FapValues};
use glam::DVec3;
use serde::Serialize;
use std::collections::BTreeSet;

/// World positions of every mesh (indexed by `MeshId.0`) for a set of FAP values.
pub fn deform(ctx: &Context, eval: &Evaluator, faps: &FapValues) -> Vec<Vec<DVec3>> {
    ctx.meshes
        .iter()
        .map(|g| {
            let offs = eval.mesh_offsets(&g.target, g.world.len(), faps);
            let local = &ctx.model.scene.mesh(g.id).positions;
            local
                .iter()
                .zip(&offs)
                .map(|(p, o)| {
                    g.world_matrix
                        .transform_point3(*p + DVec3::new(o[0], o[1], o[2]))
                })
                .collect()
        })
        .collect()
}

/// The neutral world positions of every mesh.
pub fn neutral(ctx: &Context) -> Vec<Vec<DVec3>> {
    ctx.meshes.iter().map(|g| g.world.clone()).collect()
}

/// One FAP at one amplitude.
pub fn single(fap: u8, amplitude: f64) -> FapValues {
    let mut v = FapValues::new();
    v.set(fap, amplitude);
    v
}

/// The amplitudes a FAP is measured at: both range ends, halves, quarters and an odd value.
pub fn test_amplitudes(range: [i32; 2]) -> Vec<f64> {
    let mut a = Vec::new();
    for end in [range[0], range[1]] {
        if end != 0 {
            let e = f64::from(end);
            a.extend([
                e,
                e / 2.0,
                e / 4.0,
                (e.abs() / 7.0).round().max(1.0).copysign(e),
            ]);
        }
    }
    a.sort_by(f64::total_cmp);
    a.dedup();
    a
}

/// Feature-point accuracy of one FAP.
#[derive(Debug, Clone, Copy, PartialEq, Serialize)]
pub struct FpAccuracy {
    /// Worst |driven − F·FAPU| / |F·FAPU| over the amplitudes.
    pub driven_error: f64,
    /// Worst displacement across the axis relative to |F·FAPU| (translations must be ~0;
    /// slides move across it only in depth, which is not counted here).
    pub off_axis: f64,
    /// Worst distance of the moved FP from the neutral surface relative to |F·FAPU| (slides).
    pub off_surface: f64,
}

/// Measures how exactly the FP of a slide or translate FAP moves (rotations: along the arc, the
/// driven coordinate is the chord's component and is measured the same way), at the
/// [`test_amplitudes`] of the entry's range.
pub fn fp_accuracy(
    ctx: &Context,
    eval: &Evaluator,
    fap: u8,
    entry: &FapImpl,
) -> Option<FpAccuracy> {
    fp_accuracy_over(ctx, eval, fap, entry, entry.range)
}

/// [`fp_accuracy`] at the [`test_amplitudes`] of `range` instead of the entry's: a rotation
/// whose FP reaches the end of its arc inside the range is measured where it can follow
/// (see [`crate::FapProvenance::reach`]).
pub fn fp_accuracy_over(
    ctx: &Context,
    eval: &Evaluator,
    fap: u8,
    entry: &FapImpl,
    range: [i32; 2],
) -> Option<FpAccuracy> {
    let fp = entry.fp?;
    let meshes = region::object_meshes(ctx, entry).ok()?;
    let (m, v) = ctx.fp_vertex(fp, &meshes)?;
    let g = ctx.mesh(m)?;
    // The FAP's own direction from the standard (for rotations the entry's axis is the
    // rotation axis, not the FP's direction).
    let dir = fdt_semantics::standard::standard()
        .fap(fap)
        .and_then(|d| d.direction.vector())
        .map_or_else(|| ctx.direction_world(entry), |v| ctx.frame.dir_to_world(v));
    let unit = ctx.unit(entry);
    let mut acc = FpAccuracy {
        driven_error: 0.0,
        off_axis: 0.0,
        off_surface: 0.0,
    };
    for f in test_amplitudes(range) {
        let pos = deform(ctx, eval, &single(fap, f));
        let p = pos[m.0 as usize][v as usize];
        let d = p - g.world[v as usize];
        let want = f * unit;
        let driven = d.dot(dir);
        acc.driven_error = acc.driven_error.max((driven - want).abs() / want.abs());
        let across = d - dir * driven;
        let depth = ctx.frame.z * across.dot(ctx.frame.z);
        let off = if entry.kind == MoveKind::Slide {
            across - depth
        } else {
            across
        };
        acc.off_axis = acc.off_axis.max(off.length() / want.abs());
        if entry.kind == MoveKind::Slide {
            let face = ctx.frame.to_face(p);
            let dist = g
                .surface()
                .distance_within(face, want.abs())
                .unwrap_or(want.abs());
            acc.off_surface = acc.off_surface.max(dist / want.abs());
        }
    }
    Some(acc)
}

/// Every (mesh, vertex) a FAP moves at any of `amplitudes`, exactly (any nonzero offset).
pub fn moved(
    ctx: &Context,
    eval: &Evaluator,
    fap: u8,
    amplitudes: &[f64],
) -> BTreeSet<(MeshId, u32)> {
    let mut out = BTreeSet::new();
    for &f in amplitudes {
        let faps = single(fap, f);
        for g in &ctx.meshes {
            let offs = eval.mesh_offsets(&g.target, g.world.len(), &faps);
            for (i, o) in offs.iter().enumerate() {
                if o.iter().any(|c| *c != 0.0) {
                    out.insert((g.id, i as u32));
                }
            }
        }
    }
    out
}

/// The standard openings of a face: inner lips, and each eye's lids (computed once per mesh
/// and kept in the [`Context`], see [`Context::openings`]).
pub fn face_openings(ctx: &Context, mesh: MeshId) -> BTreeSet<u32> {
    ctx.openings(mesh).clone()
}

/// [`face_openings`] of every skin mesh, as (mesh, triangle): the triangles that close the
/// mouth and the eyes, which the fold checks leave out (they are not skin).
pub fn skin_openings(ctx: &Context) -> BTreeSet<(MeshId, u32)> {
    ctx.role_meshes("skin")
        .into_iter()
        .flat_map(|m| ctx.openings(m).iter().map(move |&t| (m, t)))
        .collect()
}

/// Every triangle that moves between `before` and `after` (world positions per mesh), leaving
/// out `skip` (mesh, triangle), with its neutral normal `n₀` and its moved normal `n₁` (both
/// unnormalised).
fn moved_normals<'a>(
    ctx: &'a Context,
    before: &'a [Vec<DVec3>],
    after: &'a [Vec<DVec3>],
    skip: &'a BTreeSet<(MeshId, u32)>,
) -> impl Iterator<Item = ((MeshId, u32), DVec3, DVec3)> + 'a {
    ctx.meshes.iter().flat_map(move |g| {
        let pair = before.get(g.id.0 as usize).zip(after.get(g.id.0 as usize));
        g.triangles.iter().enumerate().filter_map(move |(t, tri)| {
            let (b, a) = pair?;
            if skip.contains(&(g.id, t as u32)) {
                return None;
            }
            let [i, j, k] = tri.map(|v| v as usize);
            if b[i] == a[i] && b[j] == a[j] && b[k] == a[k] {
                return None;
            }
            let n0 = (b[j] - b[i]).cross(b[k] - b[i]);
            let n1 = (a[j] - a[i]).cross(a[k] - a[i]);
            Some(((g.id, t as u32), n0, n1))
        })
    })
}

/// Triangles whose normal turns by more than 90° between `before` and `after` (world
/// positions per mesh), leaving out `skip` (mesh, triangle) and triangles that do not move.
pub fn normal_flips(
    ctx: &Context,
    before: &[Vec<DVec3>],
    after: &[Vec<DVec3>],
    skip: &BTreeSet<(MeshId, u32)>,
) -> Vec<(MeshId, u32)> {
    moved_normals(ctx, before, after, skip)
        .filter(|(_, n0, n1)| n0.dot(*n1) < 0.0)
        .map(|(id, _, _)| id)
        .collect()
}

/// The least orientation `n₀·n₁/|n₀|²` of a moved triangle outside `skip` (the triangles
/// [`normal_flips`] looks at): 1 for a triangle that keeps its shape and facing, 0 for one
/// squashed flat or turned edge-on, below 0 for one turned over. A FAP whose least orientation
/// is near 0 alone leaves little room for the FAPs sent with it. `None` when nothing moved.
pub fn least_orientation(
    ctx: &Context,
    before: &[Vec<DVec3>],
    after: &[Vec<DVec3>],
    skip: &BTreeSet<(MeshId, u32)>,
) -> Option<f64> {
    moved_normals(ctx, before, after, skip)
        .filter(|(_, n0, _)| n0.length_squared() > 0.0)
        .map(|(_, n0, n1)| n0.dot(n1) / n0.length_squared())
        .reduce(f64::min)
}

/// The worst distance of a moved vertex from the neutral surface of its mesh, relative to
/// `displacement` (the FAP's displacement F·FAPU).
pub fn surface_departure(ctx: &Context, after: &[Vec<DVec3>], displacement: f64) -> f64 {
    surface_departures(ctx, after, displacement)
        .iter()
        .map(|d| d.2)
        .fold(0.0, f64::max)
}

/// Every moved vertex's distance from the neutral surface of its mesh, relative to
/// `displacement`, as (mesh, vertex, fraction) in mesh and vertex order.
pub fn surface_departures(
    ctx: &Context,
    after: &[Vec<DVec3>],
    displacement: f64,
) -> Vec<(MeshId, u32, f64)> {
    let mut out = Vec::new();
    for g in &ctx.meshes {
        let Some(a) = after.get(g.id.0 as usize) else {
            continue;
        };
        for (i, p) in a.iter().enumerate() {
            if *p == g.world[i] {
                continue;
            }
            let face = ctx.frame.to_face(*p);
            let d = g
                .surface()
                .distance_within(face, displacement.abs())
                .unwrap_or(displacement.abs());
            out.push((g.id, i as u32, d / displacement.abs()));
        }
    }
    out
}

/// True when vertex `v` of `g` lies on an open border of its mesh: one of its edges belongs to
/// a single triangle (the edge of a face mesh that stops at the hairline, a lip of an open
/// mouth). Such a vertex moved outwards leaves the mesh, where no surface continues it.
pub fn on_open_border(g: &MeshGeom, v: u32) -> bool {
    let topo = g.topology();
    let tris = &g.triangles;
    topo.neighbours(v).iter().any(|&w| {
        topo.triangles_of(v)
            .iter()
            .filter(|&&t| tris[t as usize].contains(&w))
            .count()
            == 1
    })
}

/// For each vertex of a mesh, its mirror image (x → −x in the face frame) when one lies within
/// `tol` (world units); `None` when some vertex has none.
///
/// Where several vertices lie at the mirrored place (the two lips' vertices of a closed mouth
/// drawn as one seam with separate vertices, each lip's own), the mirror is the one whose
/// neighbours lie where the vertex's own neighbours' mirror images do: an upper-lip vertex maps
/// to the upper-lip vertex of the other side, not to whichever of the pair comes first.
pub fn mirror_map(ctx: &Context, mesh: MeshId, tol: f64) -> Option<Vec<u32>> {
    let g = ctx.mesh(mesh)?;
    let mut order: Vec<u32> = (0..g.face.len() as u32).collect();
    order.sort_by(|a, b| g.face[*a as usize].x.total_cmp(&g.face[*b as usize].x));
    let xs: Vec<f64> = order.iter().map(|&i| g.face[i as usize].x).collect();
    let topology = g.topology();
    let around = |v: u32| -> DVec3 {
        let n = topology.neighbours(v);
        n.iter().map(|&w| g.face[w as usize]).sum::<DVec3>() / n.len().max(1) as f64
    };
    let mut map = Vec::with_capacity(g.face.len());
    for (v, q) in g.face.iter().enumerate() {
        let m = DVec3::new(-q.x, q.y, q.z);
        let lo = xs.partition_point(|x| *x < m.x - tol);
        let hi = xs.partition_point(|x| *x <= m.x + tol);
        let near: Vec<(f64, u32)> = order[lo..hi]
            .iter()
            .map(|&j| (g.face[j as usize].distance(m), j))
            .filter(|(d, _)| *d <= tol)
            .collect();
        let closest = near.iter().map(|c| c.0).min_by(f64::total_cmp)?;
        let tied: Vec<u32> = near
            .iter()
            .filter(|c| c.0 == closest)
            .map(|c| c.1)
            .collect();
        let best = match tied[..] {
            [j] => j,
            _ => {
                let a = around(v as u32);
                let want = DVec3::new(-a.x, a.y, a.z);
                tied.iter()
                    .map(|&j| (around(j).distance(want), j))
                    .min_by(|x, y| x.0.total_cmp(&y.0).then(x.1.cmp(&y.1)))?
                    .1
            }
        };
        map.push(best);
    }
    Some(map)
}

/// How well FAP `right` mirrors FAP `left` at amplitude `f`: the worst difference between a
/// vertex's face-frame offset under `left` and the x-mirrored offset of its mirror vertex under
/// `right`, relative to `scale` (the FAP's displacement F·FAPU).
pub fn mirror_error(
    ctx: &Context,
    eval: &Evaluator,
    mesh: MeshId,
    map: &[u32],
    (left, right): (u8, u8),
    f: f64,
    scale: f64,
) -> f64 {
    let Some(g) = ctx.mesh(mesh) else {
        return f64::INFINITY;
    };
    let off = |fap: u8| -> Vec<DVec3> {
        let pos = deform(ctx, eval, &single(fap, f));
        pos[mesh.0 as usize]
            .iter()
            .zip(&g.world)
            .map(|(p, q)| ctx.frame.dir_to_face(*p - *q))
            .collect()
    };
    let l = off(left);
    let r = off(right);
    let mut worst: f64 = 0.0;
    for (i, d) in l.iter().enumerate() {
        let Some(&j) = map.get(i) else {
            return f64::INFINITY;
        };
        let m = r[j as usize];
        let mirrored = DVec3::new(-m.x, m.y, m.z);
        worst = worst.max((*d - mirrored).length() / scale.abs());
    }
    worst
}

/// The tables' total size: (tables, mesh entries, vertex entries, displacement vectors).
pub fn table_size(tables: &FaceDefTables) -> (usize, usize, usize, usize) {
    let meshes: usize = tables.tables.iter().map(|t| t.meshes.len()).sum();
    let verts: usize = tables
        .tables
        .iter()
        .flat_map(|t| &t.meshes)
        .map(|m| m.indices.len())
        .sum();
    let disp: usize = tables
        .tables
        .iter()
        .flat_map(|t| &t.meshes)
        .map(|m| m.displacements.len())
        .sum();
    (tables.tables.len(), meshes, verts, disp)
}
