//! The sliding modeler: the FP moves along the FAP's axis and stays on the skin (most lip and
//! eyebrow FAPs).
//!
//! In face coordinates the FP's frontal position moves linearly, `(x, y) + F·FAPU·axis`, and its
//! depth z is wherever the surface is there. The path is walked triangle by triangle: inside one
//! facet z is linear in F, so the path is exactly piecewise linear with a break wherever it
//! crosses a facet edge. Those crossings are the candidate interval borders; borders are then
//! merged while the chord stays within the tolerance of the true path (a fraction of the FP's
//! displacement). Where the path leaves the mesh, it continues on the last facet's plane.
//!
//! Every other region vertex moves by its weight times the FP's frontal displacement and is put
//! on the surface the same way, at every border; intervals where a vertex's true position strays
//! from the table's line by more than the tolerance are split, a few rounds at most. Where the
//! surface depths would turn a triangle over at some border, the vertices of that triangle blend
//! towards following the FP's own depth change by their weight (see [`crate::fold`]); for the
//! FAPs of [`ON_SURFACE_BLEND`] that blend is projected onto the nearest point of the neutral
//! skin, steps only where it tilts no triangle further, and leaves the skin only where the
//! projected blend still turns a triangle; a blend that never leaves the skin (the last check
//! then scales its paths on the skin) is kept instead where it turns no more triangles, tilts
//! none nearer the fold and departs less. Where the FP's path has a cliff in depth (the step
//! off the lip line onto the lip's front), a second fallback follows its depth limited to
//! [`MAX_SLOPE`], kept when it turns no more triangles and leaves the skin less
//! ([`limited_depths`]). A last check ([`fold::unfold_paths`]) scales single vertices' paths
//! where a triangle would still turn; for the FAPs of [`ON_SURFACE_BLEND`] the scaled paths go
//! back onto the skin where that leaves the triangles as clear of the fold.
//!
//! Two cases follow the FP by weight throughout instead of the skin (each vertex its weight
//! times the FP's displacement, depth included, under the same guards): an FP in a recess of
//! the frontal view, which keeps its depth off the skin towards one end of its range
//! ([`Path::recess`]), takes its region along rather than leave it on skin the FP does not
//! follow; and a region whose guarded paths on the skin still turn triangles over takes the
//! rigid paths when they turn fewer.
//!
//! Each region vertex's provenance says where the guards took its path off the skin, and how
//! ([`OffSkin`]): the report names it beside the vertices that depart.

use crate::compile::{FapOutput, NotImplemented};
use crate::context::{Context, MeshGeom};
use crate::fold;
use crate::provenance::{FapProvenance, OffSkin, Target, VertexWhy, Why};
use crate::region::{self, RegionVertex};
use crate::surface::Surface;
use crate::table::mesh_table;
use fdt_scene::MeshId;
use fdt_semantics::fap_impl::{Axis, FapImpl, MoveKind};
use fdt_table::FapTable;
use glam::{DVec2, DVec3};
use std::collections::BTreeMap;

/// Most interval borders a slide table gets.
pub const MAX_BORDERS: usize = 64;
/// Rounds of border refinement for the region's vertices.
pub const REFINE_ROUNDS: usize = 4;

/// The FP's path on the surface: `(F, z)` breaks in increasing F, exactly piecewise linear.
#[derive(Debug, Clone, PartialEq)]
pub struct Path {
    /// Breaks (amplitude, face z), increasing in amplitude; includes 0 and the range ends.
    pub breaks: Vec<(f64, f64)>,
    /// True when the path left the mesh and was continued on a facet plane.
    pub left_surface: bool,
    /// How often the path passed a fold of the frontal view onto another sheet.
    pub sheets: usize,
    /// Where the FP sits in a recess of the frontal view: towards one end of the range its own
    /// facets end at it, and the skin found there lies this far off its depth (face z, nearer
    /// the viewer when positive). The path keeps the FP's depth that way (see [`walk`]).
    pub recess: Option<f64>,
}

impl Path {
    /// The path's z at amplitude `f` (linear between breaks, extrapolated beyond).
    pub fn z(&self, f: f64) -> f64 {
        let b = &self.breaks;
        if b.len() == 1 {
            return b[0].1;
        }
        let i = b.partition_point(|p| p.0 < f).clamp(1, b.len() - 1);
        let (f0, z0) = b[i - 1];
        let (f1, z1) = b[i];
        if f1 == f0 {
            z1
        } else {
            z0 + (z1 - z0) * (f - f0) / (f1 - f0)
        }
    }
}

/// Where the line `p0 + d·g` leaves triangle `t`'s projection, for `g > g_from`.
fn exit_distance(s: &Surface, t: u32, p0: DVec2, d: DVec2, g_from: f64) -> f64 {
    let tri = s.triangles[t as usize];
    let c = tri.map(|v| s.positions[v as usize].truncate());
    let area = (c[1] - c[0]).perp_dot(c[2] - c[0]);
    if area == 0.0 {
        return g_from;
    }
    let mut exit = f64::INFINITY;
    for k in 0..3 {
        let (e0, e1) = (c[k], c[(k + 1) % 3]);
        let e = e1 - e0;
        // Signed side s(g) = e × (p0 + d g − e0), inside when it has the sign of `area`.
        let s0 = e.perp_dot(p0 - e0) * area.signum();
        let s1 = e.perp_dot(d) * area.signum();
        if s1 < 0.0 {
            let g = -s0 / s1;
            if g > g_from {
                exit = exit.min(g);
            }
        }
    }
    exit
}

/// The neighbourhood search: the triangle containing `p` nearest in z to `near_z`, looked for
/// first around `last` (its vertices' triangles), then in the whole surface with the BVH.
fn locate_near(
    g: &MeshGeom,
    last: Option<u32>,
    p: DVec2,
    near_z: f64,
    jump: f64,
) -> Option<(u32, f64)> {
    locate_around(g, last, p, near_z, jump).or_else(|| {
        g.surface()
            .locate(p, near_z, |_| true)
            .filter(|h| (h.z - near_z).abs() <= jump)
            .map(|h| (h.triangle, h.z))
    })
}

/// The part of [`locate_near`] around `last`: `last` itself, else the triangles of its vertices.
fn locate_around(
    g: &MeshGeom,
    last: Option<u32>,
    p: DVec2,
    near_z: f64,
    jump: f64,
) -> Option<(u32, f64)> {
    let s = g.surface();
    if let Some(t) = last {
        if let Some((z, true)) = s.plane_z(t, p, 1e-9)
            && (z - near_z).abs() <= jump
        {
            return Some((t, z));
        }
        let topo = g.topology();
        let mut best: Option<(u32, f64)> = None;
        for &v in &s.triangles[t as usize] {
            for &n in topo.triangles_of(v) {
                if let Some((z, true)) = s.plane_z(n, p, 1e-9)
                    && (z - near_z).abs() <= jump
                    && best.is_none_or(|(bt, bz)| {
                        let (da, db) = ((z - near_z).abs(), (bz - near_z).abs());
                        da < db || (da == db && n < bt)
                    })
                {
                    best = Some((n, z));
                }
            }
        }
        if best.is_some() {
            return best;
        }
    }
    None
}

/// Walks the surface from `start` (face coordinates) along `dir` (unit, frontal plane) at `unit`
/// world units per FAP unit, to amplitude `f_end` (either sign). Returns the breaks from 0 to
/// `f_end`, in the order walked.
pub fn walk(g: &MeshGeom, start: DVec3, dir: DVec2, unit: f64, f_end: f64, scale: f64) -> Path {
    let s = g.surface();
    let sign = if f_end < 0.0 { -1.0 } else { 1.0 };
    let d = dir * sign;
    let p0 = start.truncate();
    let g_end = f_end.abs() * unit;
    let to_f = |gg: f64| sign * gg / unit;
    let jump = 1e-3 * scale;
    let min_step = 1e-9 * scale;
    let mut breaks = vec![(0.0, start.z)];
    let mut left_surface = false;
    let mut sheets = 0;
    let probe = (1e-7 * scale).min(g_end * 1e-3).max(min_step);
    let Some((mut tri, _)) = locate_near(g, None, p0 + d * probe, start.z, jump) else {
        // The FP's own facets end at it this way (an inner lip corner tucked behind the skin
        // in front of it). It keeps its depth rather than step onto the skin there: measured
        // on the MediaPipe face's inner lip corners, the step puts the FP on the surface but
        // folds the corners whenever the inner and outer corner FAPs act together (the Xface
        // joy stream: 0 -> 39 triangle-frames, 221 on the reference head).
        breaks.push((f_end, start.z));
        let recess = s
            .locate(p0 + d * probe, start.z, |_| true)
            .map(|h| h.z - start.z);
        return Path {
            breaks,
            left_surface: recess.is_none(),
            sheets: 0,
            recess,
        };
    };
    let mut gg = 0.0;
    for _ in 0..100_000 {
        let exit = exit_distance(s, tri, p0, d, gg);
        if exit >= g_end {
            let z = s.plane_z(tri, p0 + d * g_end, 1.0).map_or(start.z, |r| r.0);
            breaks.push((f_end, z));
            break;
        }
        let ze = s.plane_z(tri, p0 + d * exit, 1.0).map_or(start.z, |r| r.0);
        if exit > gg + min_step {
            breaks.push((to_f(exit), ze));
        }
        let step = (exit.abs() * 1e-9).max(min_step);
        let probe = p0 + d * (exit + step);
        match locate_near(g, Some(tri), probe, ze, jump) {
            Some((t, _)) if t != tri => {
                tri = t;
                gg = exit.max(gg);
                continue;
            }
            _ => {}
        }
        // The sheet ends here in the frontal view (a fold, such as the underside of a lip):
        // the point goes on to the nearest other sheet below or above it.
        match s.locate(probe, ze, |t| t != tri) {
            Some(h) => {
                let g2 = (exit + step).min(g_end);
                breaks.push((to_f(g2), h.z));
                sheets += 1;
                tri = h.triangle;
                gg = g2;
            }
            None => {
                // Off the mesh: continue on this facet's plane.
                left_surface = true;
                let z = s.plane_z(tri, p0 + d * g_end, 1.0).map_or(ze, |r| r.0);
                breaks.push((f_end, z));
                break;
            }
        }
    }
    if breaks.last().is_some_and(|b| b.0 != f_end) {
        let z = breaks.last().map_or(start.z, |b| b.1);
        breaks.push((f_end, z));
    }
    Path {
        breaks,
        left_surface,
        sheets,
        recess: None,
    }
}

/// The FP path over the whole range: the negative walk reversed, then the positive walk.
pub fn fp_path(
    g: &MeshGeom,
    start: DVec3,
    dir: DVec2,
    unit: f64,
    range: [i32; 2],
    scale: f64,
) -> Path {
    let mut breaks = Vec::new();
    let mut left = false;
    let mut sheets = 0;
    let mut recess = None;
    if range[0] < 0 {
        let n = walk(g, start, dir, unit, f64::from(range[0]), scale);
        left |= n.left_surface;
        sheets += n.sheets;
        recess = recess.or(n.recess);
        breaks.extend(n.breaks.iter().rev().filter(|b| b.0 != 0.0));
    }
    breaks.push((0.0, start.z));
    if range[1] > 0 {
        let p = walk(g, start, dir, unit, f64::from(range[1]), scale);
        left |= p.left_surface;
        sheets += p.sheets;
        recess = recess.or(p.recess);
        breaks.extend(p.breaks.iter().filter(|b| b.0 != 0.0));
    }
    breaks.dedup_by(|a, b| a.0 == b.0);
    Path {
        breaks,
        left_surface: left,
        sheets,
        recess,
    }
}

/// Interval borders for the FP's path: from 0 outwards, each border the farthest whole
/// amplitude among the facet crossings (and the range end) whose chord stays within
/// `tol·|F|·unit` of the path at every crossing in between.
pub fn choose_borders(path: &Path, range: [i32; 2], tol: f64, unit: f64, floor: f64) -> Vec<i32> {
    let mut borders = vec![0i32];
    for side in [1.0f64, -1.0] {
        let end = if side > 0.0 { range[1] } else { range[0] };
        if end == 0 {
            continue;
        }
        let mut cands: Vec<i32> = path
            .breaks
            .iter()
            .filter(|b| b.0 * side > 0.0 && b.0.abs() <= f64::from(end.abs()))
            .map(|b| b.0.round() as i32)
            .filter(|c| *c != 0)
            .chain(std::iter::once(end))
            .collect();
        cands.sort_by_key(|c| c.abs());
        cands.dedup();
        let inner: Vec<(f64, f64)> = path
            .breaks
            .iter()
            .copied()
            .filter(|b| b.0 * side > 0.0)
            .collect();
        let mut cur = 0i32;
        while cur != end {
            let zc = path.z(f64::from(cur));
            let mut pick = None;
            for &c in cands.iter().filter(|c| c.abs() > cur.abs()) {
                let zn = path.z(f64::from(c));
                let (a, b) = (f64::from(cur), f64::from(c));
                let ok = inner
                    .iter()
                    .filter(|x| x.0.abs() > a.abs() && x.0.abs() < b.abs())
                    .all(|x| {
                        let lin = zc + (zn - zc) * (x.0 - a) / (b - a);
                        (lin - x.1).abs() <= tol * x.0.abs() * unit + floor
                    });
                if ok {
                    pick = Some(c);
                } else if pick.is_some() {
                    break;
                }
            }
            let next = pick.unwrap_or_else(|| {
                cands
                    .iter()
                    .copied()
                    .find(|c| c.abs() > cur.abs())
                    .unwrap_or(end)
            });
            borders.push(next);
            cur = next;
        }
    }
    borders.sort_unstable();
    borders.dedup();
    borders
}

/// One vertex's samples at the borders.
struct Track {
    z: Vec<f64>,
    tri: Vec<Option<u32>>,
    /// Where frontal localisation found no facet (the vertex's surface faces sideways, or the
    /// path would climb too steep a facet): the face-frame displacement to the nearest point
    /// of the neutral surface, so the vertex still stays on the skin.
    off: Vec<Option<DVec3>>,
}

/// Puts the border samples that frontal localisation could not place on the nearest point of
/// the neutral surface (within the vertex's frontal displacement).
fn project_unplaced(g: &MeshGeom, q: DVec3, moves: &[DVec2], jump: f64, t: &mut Track) {
    let mut hint = None;
    for (k, xy) in moves.iter().enumerate() {
        if *xy == DVec2::ZERO || t.tri.get(k).is_none_or(|x| x.is_some()) {
            continue;
        }
        let target = q + xy.extend(t.z[k] - q.z);
        let found = g
            .surface()
            .closest_within_from(target, xy.length() + jump, hint);
        hint = found.map(|(t, _)| t);
        if let Some((_, c)) = found {
            t.off[k] = Some(c - q);
        }
    }
}

/// Localises a vertex (face `q`, weight `w`) at amplitude `f`, continuing from `(z, tri)`.
#[allow(clippy::too_many_arguments)]
fn localise(
    g: &MeshGeom,
    q: DVec3,
    w: f64,
    dir: DVec2,
    unit: f64,
    f: f64,
    from: (f64, Option<u32>),
    from_f: f64,
    jump: f64,
) -> (f64, Option<u32>) {
    let p = q.truncate() + dir * (w * f * unit);
    // Around the last triangle, else the whole surface's hit nearest in depth (what
    // `locate_near` and then an unbounded search would give, with one search).
    let found = locate_around(g, from.1, p, from.0, jump).or_else(|| {
        g.surface()
            .locate(p, from.0, |_| true)
            .map(|h| (h.triangle, h.z))
    });
    // A point never climbs a facet steeper than MAX_SLOPE in the frontal view (a grazing facet
    // would swing it in depth and fold its triangles); it keeps its depth instead.
    let step = (w * (f - from_f) * unit).abs();
    let found = found.filter(|(_, z)| (z - from.0).abs() <= MAX_SLOPE * step + jump);
    match found {
        Some((t, z)) => (z, Some(t)),
        None => match from.1 {
            Some(t) => {
                let z = g.surface().plane_z(t, p, 1.0).map_or(from.0, |r| r.0);
                if (z - from.0).abs() <= MAX_SLOPE * step + jump {
                    (z, Some(t))
                } else {
                    (from.0, None)
                }
            }
            None => (from.0, None),
        },
    }
}

/// The slides whose fold guard blends along the neutral surface (see
/// [`fold::blend_on_surface`]) rather than off it, towards the FP's depth change by weight,
/// and whose last check puts the paths it scales back on the surface ([`fold::unfold_paths`]
/// with the projection): the brows, whose skin is one open sheet. The blend takes a step only
/// where it leaves the vertex's triangles no more tilted; with that rule the inner brows
/// (31, 32) leave the skin by 6.5 % of their displacement on the shipped models, not 31 % as
/// with the off-surface blend, and fold nothing on them or the bench faces, at the range ends,
/// in the expressions or over the Xface streams (before the rule, on the skin they moved onto
/// the lid's fold, where the 5k bench face folded four triangles at −400). On the lips the
/// nearest surface point lies on the other lip or the lip's underside, so visemes fold more,
/// and a step rule there lets combined lip FAPs fold (measured with a first form of the rule:
/// the Xface streams folded 967 / 161 / 1451 triangle-frames on the reference head, against
/// 0 / 0 / 187): they keep the off-surface blend, which takes every step. Trying the skin-only blend as well for every slide but the
/// lip bands' extended tables took MediaPipe's 55/56 from 0.77 to 0.15 of the displacement off
/// the skin, but the 30k face's compile from 14.8 to 40.8 s: not kept.
pub const ON_SURFACE_BLEND: &[u8] = &[31, 32, 33, 34, 35, 36];

/// Below this |n·z| a facet or a vertex's surface faces sideways or down (the underside of a
/// lip, the side of the nose): frontal localisation there is ill-conditioned (z changes much
/// faster than x, y), so points are never put on such facets, and such a vertex follows the
/// FP's frontal displacement rigidly.
pub const MIN_FACING: f64 = 0.3;

/// The steepest depth change per unit of frontal movement a localised vertex follows.
pub const MAX_SLOPE: f64 = 1.5;

/// The area-weighted normal of a vertex in face coordinates (unit, or zero).
pub fn vertex_normal(g: &MeshGeom, v: u32) -> DVec3 {
    let mut n = DVec3::ZERO;
    for &t in g.topology().triangles_of(v) {
        let [a, b, c] = g.triangles[t as usize].map(|i| g.face[i as usize]);
        n += (b - a).cross(c - a);
    }
    n.normalize_or_zero()
}

/// Samples every vertex's depth and facet at every border, outwards from 0 for continuity
/// (without the off-surface fallback, see [`place_unplaced`]).
#[allow(clippy::too_many_arguments)]
fn sample(
    g: &MeshGeom,
    verts: &[RegionVertex],
    borders: &[i32],
    dir: DVec2,
    unit: f64,
    jump: f64,
    fp: Option<(u32, &Path)>,
) -> Vec<Track> {
    let z0 = borders.iter().position(|&b| b == 0).unwrap_or(0);
    verts
        .iter()
        .map(|v| {
            let q = g.face[v.vertex as usize];
            let mut z = vec![q.z; borders.len()];
            let mut tri = vec![None; borders.len()];
            let off = vec![None; borders.len()];
            if let Some((fv, path)) = fp
                && fv == v.vertex
            {
                for (k, b) in borders.iter().enumerate() {
                    z[k] = path.z(f64::from(*b));
                }
                return Track { z, tri, off };
            }
            if vertex_normal(g, v.vertex).z.abs() < MIN_FACING {
                return Track { z, tri, off };
            }
            let mut state = (q.z, None);
            for k in z0 + 1..borders.len() {
                let from_f = f64::from(borders[k - 1]);
                state = localise(
                    g,
                    q,
                    v.weight,
                    dir,
                    unit,
                    f64::from(borders[k]),
                    state,
                    from_f,
                    jump,
                );
                z[k] = state.0;
                tri[k] = state.1;
            }
            let mut state = (q.z, None);
            for k in (0..z0).rev() {
                let from_f = f64::from(borders[k + 1]);
                state = localise(
                    g,
                    q,
                    v.weight,
                    dir,
                    unit,
                    f64::from(borders[k]),
                    state,
                    from_f,
                    jump,
                );
                z[k] = state.0;
                tri[k] = state.1;
            }
            Track { z, tri, off }
        })
        .collect()
}

/// Puts the samples of [`sample`]'s tracks that found no facet on the nearest point of the
/// neutral surface ([`project_unplaced`]); only the final tracks need it (the refinement looks
/// at the depths alone).
#[allow(clippy::too_many_arguments)]
fn place_unplaced(
    g: &MeshGeom,
    verts: &[RegionVertex],
    borders: &[i32],
    dir: DVec2,
    unit: f64,
    jump: f64,
    fp: Option<(u32, &Path)>,
    tracks: &mut [Track],
) {
    for (v, t) in verts.iter().zip(tracks.iter_mut()) {
        if fp.is_some_and(|(fv, _)| fv == v.vertex) {
            continue;
        }
        let q = g.face[v.vertex as usize];
        let moves: Vec<DVec2> = borders
            .iter()
            .map(|b| dir * (v.weight * f64::from(*b) * unit))
            .collect();
        project_unplaced(g, q, &moves, jump, t);
    }
}

/// The FP path's depth at each border, walked outwards from 0 with each step's depth change
/// limited to [`MAX_SLOPE`] times its frontal length (`unit` world units per FAP unit).
pub fn limited_depths(path: &Path, borders: &[i32], unit: f64) -> Vec<f64> {
    let Some(z0) = borders.iter().position(|&b| b == 0) else {
        return borders.iter().map(|b| path.z(f64::from(*b))).collect();
    };
    let mut z = vec![path.z(0.0); borders.len()];
    let step = |from: usize, to: usize, z: &mut [f64]| {
        let (a, b) = (f64::from(borders[from]), f64::from(borders[to]));
        let want = path.z(b) - path.z(a);
        let max = MAX_SLOPE * (b - a).abs() * unit;
        z[to] = z[from] + want.clamp(-max, max);
    };
    for k in z0 + 1..borders.len() {
        step(k - 1, k, &mut z);
    }
    for k in (0..z0).rev() {
        step(k + 1, k, &mut z);
    }
    z
}

/// Per row, how its path leaves the skin after a blend and the last check: off it towards the
/// FP's depth where the blend left it, a chord where the check scaled it and left it so.
fn off_skin_rows(
    rows: usize,
    blend: &fold::Blended,
    unfold: &fold::Unfolded,
) -> Vec<Option<OffSkin>> {
    let mut off = vec![None; rows];
    for &r in &unfold.chords {
        if let Some(o) = off.get_mut(r) {
            *o = Some(OffSkin::Scaled);
        }
    }
    for &r in &blend.off {
        if let Some(o) = off.get_mut(r) {
            *o = Some(OffSkin::FollowsDepth);
        }
    }
    off
}

/// The worst distance of a moved vertex from the neutral surface at any border, as a fraction
/// of the FP's frontal displacement there (`fp_move`, per border), as the report measures it.
fn departure(g: &MeshGeom, ids: &[u32], paths: &[Vec<DVec3>], fp_move: &[f64]) -> f64 {
    let s = g.surface();
    let mut worst = 0.0f64;
    for (r, &v) in ids.iter().enumerate() {
        let Some(q) = g.face.get(v as usize) else {
            continue;
        };
        // The last border's nearest triangle (first: one of the vertex's own) bounds the
        // distance from above; where that bound cannot raise the worst, no search is needed.
        let mut near = g.topology().triangles_of(v).first().copied();
        for (d, m) in paths[r].iter().zip(fp_move) {
            if *m <= 0.0 || *d == DVec3::ZERO {
                continue;
            }
            let p = *q + *d;
            if near
                .and_then(|t| s.triangle_distance(t, p))
                .is_some_and(|up| up <= *m && up / m <= worst)
            {
                continue;
            }
            let found = s.closest_within_from(p, *m, near);
            near = found.map(|(t, _)| t).or(near);
            let dist = found.map_or(*m, |(_, c)| p.distance(c));
            worst = worst.max(dist / m);
        }
    }
    worst
}

/// The paths hold the same numbers, bit for bit (so a zero's sign counts and NaN is itself).
fn same_bits(a: &[Vec<DVec3>], b: &[Vec<DVec3>]) -> bool {
    let bits = |d: &DVec3| d.to_array().map(f64::to_bits);
    a.len() == b.len()
        && a.iter()
            .zip(b)
            .all(|(p, q)| p.len() == q.len() && p.iter().zip(q).all(|(x, y)| bits(x) == bits(y)))
}

/// The path guard's stall limit for a lip band's FAP (rounds without progress): beyond its
/// fitted range the FAP alone folds the band by design, so the guard cannot settle there, and
/// with [`crate::projection::STALL_ROUNDS`] it made FAPs 5, 10 and 11 cost 5–6× more on the 30k
/// face (5: 0.21 → 1.02 s, 10: 0.33 → 2.10 s; 0.23 and 0.40 s with this limit). The Xface
/// streams fold the same with either limit (none on the reference head).
pub const BAND_STALL_ROUNDS: usize = 50;

/// Builds a sliding FAP.
pub fn build(ctx: &Context, fap: u8, entry: &FapImpl) -> Result<FapOutput, NotImplemented> {
    if entry.axis == Axis::Z {
        return Err(NotImplemented::new(
            "a slide moves the FP in the frontal plane (axis x or y); use kind = \"translate\" for depth",
        ));
    }
    let unit = ctx.unit(entry);
    if !(unit.is_finite() && unit > 0.0) {
        return Err(NotImplemented::new(format!(
            "its unit {:?} is {unit} on this model",
            entry.fapu
        )));
    }
    let reg = region::build(ctx, fap, entry)?;
    let [dx, dy, _] = entry.direction();
    let dir = DVec2::new(dx, dy);
    let scale = ctx.face_scale();
    let jump = 1e-3 * scale;
    let floor = 1e-7 * scale;
    let (fm, fv) = reg.fp_vertex;
    let fg = ctx
        .mesh(fm)
        .ok_or_else(|| NotImplemented::new("the FP's mesh is missing"))?;
    let start = fg.face[fv as usize];
    // A lip band's FAP is built beyond its fitted range, out to the default one. The fold
    // guards below run over all its borders: beyond the range the FAP alone still folds the
    // band, but their blend towards the FP's depth keeps the band's depth coherent for the
    // FAPs sent with it (the surface paths left unguarded there folded 496 triangle-frames of
    // the Xface fear stream on the reference head, against none).
    let extent = entry.table_range();
    let stall = if entry.extent.is_some() {
        BAND_STALL_ROUNDS
    } else {
        crate::projection::STALL_ROUNDS
    };
    let path = fp_path(fg, start, dir, unit, extent, scale);
    let crossings = path.breaks.len().saturating_sub(3);
    let mut borders = choose_borders(&path, extent, entry.tolerance, unit, floor);
    let merged = borders.len();

    let mut by_mesh: BTreeMap<MeshId, Vec<RegionVertex>> = BTreeMap::new();
    for v in &reg.vertices {
        by_mesh.entry(v.mesh).or_default().push(*v);
    }

    // Refine the shared borders where some vertex's true position leaves the table's line.
    let mut refined = 0;
    // The tracks of the last round, when its borders are the final ones (no split).
    let mut last_tracks: Option<BTreeMap<MeshId, Vec<Track>>> = None;
    // Which region vertices face sideways (never localised), per mesh, worked out once.
    let sideways: BTreeMap<MeshId, Vec<bool>> = by_mesh
        .iter()
        .filter_map(|(m, verts)| {
            let g = ctx.mesh(*m)?;
            Some((
                *m,
                verts
                    .iter()
                    .map(|v| vertex_normal(g, v.vertex).z.abs() < MIN_FACING)
                    .collect(),
            ))
        })
        .collect();
    // An FP in a recess of the frontal view keeps its depth towards one end of its range, off
    // the neutral surface (`walk`). Its region then follows it rigidly, each vertex by its
    // weight (the fold-free fallback below), rather than the skin the FP itself does not
    // follow: on the MediaPipe face the inner lip corners' regions, localised on the skin
    // around the corner, needed a vertex beside the corner pushed past the corner by the path
    // guard (1.14 of the FP's displacement), and with the outer corner FAP sent at the same
    // value the Xface fear stream folded 99 triangle-frames there (none when rigid). The
    // borders are still refined for the skin around it: the guards check the rigid rows at
    // every border, and on the 30k face FAPs 6 and 7 kept 8 and 3 folds at their range ends
    // without the added ones (none with them).
    let rigid = path.recess.is_some();
    for _ in 0..REFINE_ROUNDS {
        if borders.len() >= MAX_BORDERS {
            break;
        }
        let mut split: Vec<i32> = Vec::new();
        let mut round_tracks = BTreeMap::new();
        for (m, verts) in &by_mesh {
            let Some(g) = ctx.mesh(*m) else { continue };
            let fp = (*m == fm).then_some((fv, &path));
            let tracks = sample(g, verts, &borders, dir, unit, jump, fp);
            let Some(side) = sideways.get(m) else {
                continue;
            };
            let z0 = borders.iter().position(|&b| b == 0).unwrap_or(0);
            for k in 0..borders.len() - 1 {
                let (a, b) = (borders[k], borders[k + 1]);
                if b - a < 2 {
                    continue;
                }
                let mid = a + (b - a) / 2;
                let inner = if k >= z0 { k } else { k + 1 };
                let bad = verts.iter().zip(&tracks).zip(side).any(|((v, t), side)| {
                    if fp.is_some_and(|(x, _)| x == v.vertex) || *side {
                        return false;
                    }
                    let q = g.face[v.vertex as usize];
                    let (zt, _) = localise(
                        g,
                        q,
                        v.weight,
                        dir,
                        unit,
                        f64::from(mid),
                        (t.z[inner], t.tri[inner]),
                        f64::from(borders[inner]),
                        jump,
                    );
                    let lin =
                        t.z[k] + (t.z[k + 1] - t.z[k]) * f64::from(mid - a) / f64::from(b - a);
                    (lin - zt).abs()
                        > entry.tolerance * v.weight * f64::from(mid.abs()) * unit + floor
                });
                if bad {
                    split.push(mid);
                }
            }
            round_tracks.insert(*m, tracks);
        }
        if split.is_empty() {
            last_tracks = Some(round_tracks);
            break;
        }
        split.sort_unstable();
        split.dedup();
        let room = MAX_BORDERS.saturating_sub(borders.len());
        // Keep the splits nearest to 0 when there are too many: they matter most for speech.
        split.sort_by_key(|s| (s.abs(), *s));
        split.truncate(room);
        refined += split.len();
        borders.extend(split);
        borders.sort_unstable();
        borders.dedup();
    }

    // The FP's depth for a steadier fallback: its path, but never climbing a facet steeper
    // than MAX_SLOPE (where the FP steps off the lip line onto the lip's front its depth
    // jumps within a few units, and a region that follows that jump by weight leaves the skin).
    let exact_z: Vec<f64> = borders.iter().map(|b| path.z(f64::from(*b))).collect();
    let steady_z = limited_depths(&path, &borders, unit);
    let frame = ctx.frame;
    let mut table = FapTable {
        fap_id: fap,
        high_level_select: 1,
        meshes: Vec::new(),
        transforms: Vec::new(),
    };
    let mut prov = FapProvenance::new(fap, Some(MoveKind::Slide), Some(reg.fp));
    prov.region = reg.describe();
    let mut unfolded = 0;
    // Meshes whose region follows the FP by weight as the last resort: the triangles turned
    // over on the skin and by weight.
    let mut followed: Vec<(usize, usize)> = Vec::new();
    for (m, verts) in &by_mesh {
        let Some(g) = ctx.mesh(*m) else { continue };
        let fp = (*m == fm).then_some((fv, &path));
        let ids: Vec<u32> = verts.iter().map(|v| v.vertex).collect();
        let fixed: Vec<bool> = verts
            .iter()
            .map(|v| fp.is_some_and(|(x, _)| x == v.vertex))
            .collect();
        // The fold-free fallbacks: every vertex follows the FP's depth change (`depths`, per
        // border) by its weight, a common displacement vector that the fold guard has
        // cleared. Made when a guard needs them, one at a time.
        let fallback = |depths: &[f64]| -> Vec<Vec<DVec3>> {
            verts
                .iter()
                .zip(&fixed)
                .map(|(v, is_fp)| {
                    let w = if *is_fp { 1.0 } else { v.weight };
                    borders
                        .iter()
                        .zip(depths)
                        .map(|(b, z)| (dir * (w * f64::from(*b) * unit)).extend(w * (z - start.z)))
                        .collect()
                })
                .collect()
        };
        let mut surface_paths = if rigid {
            fallback(&exact_z)
        } else {
            let mut tracks = match last_tracks.as_mut().and_then(|t| t.remove(m)) {
                Some(t) => t,
                None => sample(g, verts, &borders, dir, unit, jump, fp),
            };
            place_unplaced(g, verts, &borders, dir, unit, jump, fp, &mut tracks);
            let mut paths = Vec::with_capacity(verts.len());
            // The tracks go as their paths are made: on a dense scan each is kilobytes.
            for ((v, t), is_fp) in verts.iter().zip(tracks).zip(&fixed) {
                let q = g.face[v.vertex as usize];
                let w = if *is_fp { 1.0 } else { v.weight };
                let xy = |b: i32| dir * (w * f64::from(b) * unit);
                paths.push(
                    borders
                        .iter()
                        .zip(&t.z)
                        .zip(&t.off)
                        .map(|((b, z), off)| off.unwrap_or_else(|| xy(*b).extend(z - q.z)))
                        .collect::<Vec<DVec3>>(),
                );
            }
            paths
        };
        let skip = ctx.guard_openings(*m);
        let surf = g.surface();
        let hint = std::cell::Cell::new(None);
        let project = |r: usize, d: DVec3| -> DVec3 {
            let Some(q) = ids.get(r).and_then(|v| g.face.get(*v as usize)) else {
                return d;
            };
            // Calls come row by row, border by border: the last answer is a near hint.
            let found = surf.closest_within_from(*q + d, d.length() + jump, hint.get());
            hint.set(found.map(|(t, _)| t));
            found.map_or(d, |(_, c)| c - *q)
        };
        let on_surface = ON_SURFACE_BLEND
            .contains(&fap)
            .then_some(&project as &dyn Fn(usize, DVec3) -> DVec3);
        // Blends towards the fallback of `depths` (off the skin only where `may_leave`, for
        // the FAPs that blend along it).
        let blend = |paths: &mut Vec<Vec<DVec3>>, depths: &[f64], may_leave: bool| {
            let safe = fallback(depths);
            fold::blend_on_surface(
                &g.face,
                &g.triangles,
                &ids,
                &fixed,
                paths,
                &safe,
                skip,
                on_surface,
                may_leave,
            )
        };
        let unfold = |paths: &mut Vec<Vec<DVec3>>| {
            fold::unfold_paths(
                &g.face,
                &g.triangles,
                &ids,
                &fixed,
                paths,
                skip,
                on_surface,
                stall,
            )
        };
        // Where the FP's path has a cliff (the step from the lip line onto the lip's front),
        // the steady fallback is tried from the same surface paths: only there they are copied.
        let steady = (steady_z != exact_z).then(|| surface_paths.clone());
        // For the FAPs that blend along the skin, a blend that never leaves it (what it cannot
        // unfold there is scaled by `unfold_paths`, back on the skin) is tried from the same
        // surface paths, where the first blend left it.
        let skin_only = on_surface.is_some().then(|| surface_paths.clone());
        let fp_move: Vec<f64> = borders.iter().map(|b| f64::from(*b).abs() * unit).collect();
        let departs = |paths: &[Vec<DVec3>]| departure(g, &ids, paths, &fp_move);
        let first = blend(&mut surface_paths, &exact_z, true);
        // Vertices blended, the triangles the chosen paths still turn over (as
        // `unfold_paths` counted them), and whether their blend left the skin.
        let (blended, on_skin, left_skin, mut off) = match steady {
            Some(mut steady) => {
                let second = blend(&mut steady, &steady_z, true);
                if same_bits(&steady, &surface_paths) {
                    // Both blends came to the same paths, so unfolding them gives the same
                    // paths too, which turn no more triangles and depart no further: the
                    // steady try is kept, and unfolded once.
                    drop(steady);
                    let left = unfold(&mut surface_paths);
                    (
                        second.changed + left.changed,
                        left.turned,
                        second.stepped_off > 0,
                        off_skin_rows(ids.len(), &second, &left),
                    )
                } else {
                    let left = unfold(&mut surface_paths);
                    let (changed, turned) = (first.changed + left.changed, left.turned);
                    let off1 = off_skin_rows(ids.len(), &first, &left);
                    let left = unfold(&mut steady);
                    let (c2, t2) = (second.changed + left.changed, left.turned);
                    // It keeps the region on the skin; it is kept when it turns no more
                    // triangles.
                    if t2 <= turned && departs(&steady) <= departs(&surface_paths) {
                        surface_paths = steady;
                        (
                            c2,
                            t2,
                            second.stepped_off > 0,
                            off_skin_rows(ids.len(), &second, &left),
                        )
                    } else {
                        (changed, turned, first.stepped_off > 0, off1)
                    }
                }
            }
            None => {
                let left = unfold(&mut surface_paths);
                (
                    first.changed + left.changed,
                    left.turned,
                    first.stepped_off > 0,
                    off_skin_rows(ids.len(), &first, &left),
                )
            }
        };
        // The paths on the skin alone are kept when they turn no more triangles, tilt none
        // nearer the fold (than the margin, or than the other paths do) and leave the skin
        // less: on the MediaPipe face the outer brows' vertex at the hairline (332, 103) then
        // stays on the skin, not 19 % of the displacement off it.
        let (blended, on_skin) = match skin_only.filter(|_| left_skin) {
            Some(mut alt) => {
                let alt_blend = blend(&mut alt, &exact_z, false);
                let c = alt_blend.changed;
                let left = unfold(&mut alt);
                let tilt = |paths: &[Vec<DVec3>]| {
                    fold::least_cosine_by_paths(&g.face, &g.triangles, &ids, paths, skip)
                };
                if left.turned <= on_skin
                    && tilt(&alt) >= tilt(&surface_paths).min(fold::MIN_NORMAL_COSINE)
                    && departs(&alt) < departs(&surface_paths)
                {
                    surface_paths = alt;
                    off = off_skin_rows(ids.len(), &alt_blend, &left);
                    (c + left.changed, left.turned)
                } else {
                    (blended, on_skin)
                }
            }
            None => (blended, on_skin),
        };
        unfolded += blended;
        // The last resort: where the guarded paths on the skin still turn triangles over, the
        // region follows the FP by weight, guarded the same way, when that turns fewer. On the
        // 30k face it takes the range-end folds of FAP 4 from 75 to none and of 53/54 from 166
        // to 24, and most visemes' folds with them. A lip band's FAP folds beyond its fitted
        // range by design, and keeps its paths.
        if !rigid && entry.extent.is_none() && on_skin > 0 {
            let mut by_weight = fallback(&exact_z);
            let left = unfold(&mut by_weight).turned;
            if left < on_skin {
                surface_paths = by_weight;
                followed.push((on_skin, left));
                off = vec![Some(OffSkin::FollowsFp); ids.len()];
            }
        }
        if rigid {
            off = vec![Some(OffSkin::FollowsFp); ids.len()];
        }
        // To world directions in place: the table is made from these.
        let mut paths = surface_paths;
        for p in &mut paths {
            for d in p.iter_mut() {
                *d = frame.dir_to_world(*d);
            }
        }
        if let Some(t) = mesh_table(g, &borders, &ids, &paths) {
            // Each vertex's weight by index (the first entry of a vertex, as a search would),
            // and how its path leaves the skin (its last row, as the table has it).
            let mut weight_of: BTreeMap<u32, f64> = BTreeMap::new();
            for v in verts {
                weight_of.entry(v.vertex).or_insert(v.weight);
            }
            let mut off_of: Vec<Option<OffSkin>> = vec![None; g.face.len()];
            for (r, &v) in ids.iter().enumerate() {
                if let Some(o) = off_of.get_mut(v as usize) {
                    *o = off.get(r).copied().flatten();
                }
            }
            let target = Target::from(t.target.as_str());
            for &i in &t.indices {
                let why = if *m == fm && i == fv {
                    Why::FeaturePoint { fp: reg.fp }
                } else {
                    let w = weight_of.get(&i).copied().unwrap_or(0.0);
                    Why::Weighted {
                        weight: w,
                        off_skin: off_of.get(i as usize).copied().flatten(),
                    }
                };
                prov.vertices.push(VertexWhy {
                    target: target.clone(),
                    vertex: i,
                    why,
                });
            }
            table.meshes.push(t);
        }
    }
    prov.sort();
    let mut notes = reg.notes.clone();
    if let Some(e) = entry.extent {
        notes.push(format!(
            "its range is fitted to the lip band's height on this model, [{}, {}] (alone it compresses the band by at most {}); its table follows the skin on to [{}, {}], where the other contour's FAPs, sent with it, keep the band whole",
            entry.range[0], entry.range[1], fold::MAX_COMPRESSION, e[0], e[1]
        ));
    }
    for (on_skin, left) in &followed {
        notes.push(format!(
            "its region follows the FP by weight rather than the skin, where its paths on the skin still turned {on_skin} triangles over at some border ({left} this way)"
        ));
    }
    // A region that follows the FP by weight does so throughout, as its own note says.
    if unfolded > 0 && !rigid && followed.is_empty() {
        notes.push(format!(
            "{unfolded} vertices follow the FP's depth by their weight rather than the surface, where the surface's depth would fold a triangle"
        ));
    }
    notes.push(format!(
        "{} borders: the FP path crosses {crossings} facet edges, merged to {merged} borders within {} of its displacement, {refined} added for the region's vertices",
        borders.len(),
        entry.tolerance
    ));
    if path.sheets > 0 {
        notes.push(format!(
            "the FP's path passes {} fold(s) of the frontal view onto the next sheet of the skin",
            path.sheets
        ));
    }
    if let Some(dz) = path.recess {
        notes.push(format!(
            "the FP sits in a recess of the frontal view: towards one end of the range its own facets end at it, and the skin found there is {:.3} {} it; it keeps its depth that way, off the neutral surface, and its region follows it by weight rather than the surface",
            dz.abs(),
            if dz > 0.0 { "in front of" } else { "behind" }
        ));
    }
    if path.left_surface {
        notes.push(
            "the FP's path leaves the mesh within the range; it continues on the last facet's plane".to_string(),
        );
    }
    prov.notes = notes.clone();
    Ok(FapOutput {
        table,
        provenance: prov,
        notes,
        pivots: Vec::new(),
    })
}
