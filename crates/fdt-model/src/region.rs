//! Regions bounded by feature points, respecting the face's openings.
//!
//! A FAP's region (design.md §4) is built from its [`RegionSpec`]:
//!
//! 1. the polygon of the bounding FPs in the face's frontal projection (face x, y), grown by the
//!    margin about its centroid;
//! 2. the seam: the contour FPs (the inner lip line, an eyelid margin) joined by shortest paths
//!    along mesh edges, so the seam is a chain of real mesh edges even where the opening is
//!    closed by triangles; the weights treat it as an opening (full weight up to it). It is not
//!    a half-plane cut: a lip's underside may hang below its own contour in the frontal view,
//!    and cutting it off would fold it over;
//! 3. the excluded contours (the opposite lip or lid), whose chain vertices never belong to the
//!    region and are never crossed; one that closes an opening with the seam keeps out the
//!    whole far side of the opening too ([`across`]), which is otherwise reachable around the
//!    corners;
//! 4. a flood fill over mesh edges from the FP through vertices that pass 1–3: a vertex that
//!    passes the tests but is reached only across an opening, or lies on the back of the head
//!    behind the polygon, stays out.
//!
//! Membership is exact: a vertex outside the region gets no table entry at all.

use crate::compile::NotImplemented;
use crate::context::Context;
use crate::fold;
use crate::weights::{self, WeightField};
use fdt_scene::MeshId;
use fdt_semantics::FpId;
use fdt_semantics::fap_impl::{FapImpl, MoveKind, RegionSpec, Side, WeightFn};
use glam::{DVec2, DVec3};
use std::collections::{BTreeMap, BTreeSet, VecDeque};

/// A region vertex and its weight.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct RegionVertex {
    /// The mesh.
    pub mesh: MeshId,
    /// Index into the mesh's positions.
    pub vertex: u32,
    /// Its weight in (0, 1]; the FP has 1.
    pub weight: f64,
}

/// A seam chain: mesh vertices along a contour of FPs.
#[derive(Debug, Clone, PartialEq)]
pub struct Chain {
    /// The mesh.
    pub mesh: MeshId,
    /// The FPs used (those the model has).
    pub fps: Vec<FpId>,
    /// The vertices in order along the contour.
    pub vertices: Vec<u32>,
    /// Their frontal projection (face x, y).
    pub polyline: Vec<DVec2>,
}

impl Chain {
    /// The chain's x extent.
    pub fn x_span(&self) -> (f64, f64) {
        self.polyline
            .iter()
            .fold((f64::INFINITY, f64::NEG_INFINITY), |(lo, hi), p| {
                (lo.min(p.x), hi.max(p.x))
            })
    }

    /// The contour's y at `x` (the segment nearest in y to `near_y`), when `x` is within the
    /// chain's extent.
    pub fn y_at(&self, x: f64, near_y: f64) -> Option<f64> {
        self.at(x, near_y).map(|(_, _, y)| y)
    }

    /// Where the contour passes `x` (the segment nearest in y to `near_y`): the segment's first
    /// vertex as a position in the chain, the fraction `u` of the way to the next one, and the
    /// contour's y there. `None` when `x` is outside the chain's extent.
    pub fn at(&self, x: f64, near_y: f64) -> Option<(usize, f64, f64)> {
        nearest_crossing(
            (0..self.polyline.len().saturating_sub(1))
                .filter_map(|i| self.crossing(i, x).map(|(u, y)| (i, u, y))),
            near_y,
        )
    }

    /// Where segment `i` (from vertex `i` to `i + 1`) passes `x`: the fraction of the way and
    /// the y there. `None` when `x` is outside the segment's extent.
    fn crossing(&self, i: usize, x: f64) -> Option<(f64, f64)> {
        let (a, b) = (self.polyline[i], self.polyline[i + 1]);
        let (lo, hi) = if a.x <= b.x { (a, b) } else { (b, a) };
        if x < lo.x || x > hi.x {
            return None;
        }
        Some(if hi.x - lo.x > 0.0 {
            (
                (x - a.x) / (b.x - a.x),
                lo.y + (hi.y - lo.y) * (x - lo.x) / (hi.x - lo.x),
            )
        } else if a.y >= b.y {
            (0.0, a.y)
        } else {
            (1.0, b.y)
        })
    }
}

/// The crossing nearest in y to `near_y`, the first in chain order on a tie.
fn nearest_crossing(
    crossings: impl Iterator<Item = (usize, f64, f64)>,
    near_y: f64,
) -> Option<(usize, f64, f64)> {
    let mut best: Option<(usize, f64, f64)> = None;
    for (i, u, y) in crossings {
        if best.is_none_or(|(bi, _, by)| {
            let (d, bd) = ((y - near_y).abs(), (by - near_y).abs());
            d < bd || (d == bd && i < bi)
        }) {
            best = Some((i, u, y));
        }
    }
    best
}

/// A chain's segments ordered by their least x, for many [`Chain::y_at`] queries on a long
/// chain: only the segments that can reach `x` are looked at, with the same answer.
struct Crossings<'c> {
    chain: &'c Chain,
    /// (least x, segment), by least x.
    by_x: Vec<(f64, usize)>,
    /// The widest segment's x extent.
    widest: f64,
}

impl<'c> Crossings<'c> {
    fn new(chain: &'c Chain) -> Crossings<'c> {
        let mut by_x: Vec<(f64, usize)> = chain
            .polyline
            .windows(2)
            .enumerate()
            .map(|(i, w)| (w[0].x.min(w[1].x), i))
            .collect();
        by_x.sort_by(|a, b| a.0.total_cmp(&b.0).then(a.1.cmp(&b.1)));
        let widest = chain
            .polyline
            .windows(2)
            .map(|w| (w[1].x - w[0].x).abs())
            .fold(0.0, f64::max);
        Crossings {
            chain,
            by_x,
            widest,
        }
    }

    fn y_at(&self, x: f64, near_y: f64) -> Option<f64> {
        let end = self.by_x.partition_point(|s| s.0 <= x);
        let start = self.by_x[..end].partition_point(|s| s.0 < x - self.widest);
        let found = self.by_x[start..end]
            .iter()
            .filter_map(|&(_, i)| self.chain.crossing(i, x).map(|(u, y)| (i, u, y)));
        nearest_crossing(found, near_y).map(|(_, _, y)| y)
    }
}

/// A FAP's region on the model.
#[derive(Debug, Clone, PartialEq)]
pub struct Region {
    /// The FAP.
    pub fap: u8,
    /// The FP the FAP moves.
    pub fp: FpId,
    /// Its world position.
    pub fp_world: DVec3,
    /// The vertex it is (or the nearest vertex of the objects).
    pub fp_vertex: (MeshId, u32),
    /// The grown polygon in the frontal projection (empty for whole-object regions).
    pub polygon: Vec<DVec2>,
    /// The bounding FPs used.
    pub bounds: Vec<FpId>,
    /// The seam and the side kept.
    pub seam: Option<(Chain, Side)>,
    /// The excluded contours.
    pub excluded: Vec<Chain>,
    /// Every member with weight > 0, sorted by (mesh, vertex).
    pub vertices: Vec<RegionVertex>,
    /// Decisions, in words (FPs the model lacks, fallbacks).
    pub notes: Vec<String>,
}

impl Region {
    /// The region in words, for provenance and reports.
    pub fn describe(&self) -> String {
        let fps = |l: &[FpId]| {
            l.iter()
                .map(|f| f.to_string())
                .collect::<Vec<_>>()
                .join("–")
        };
        let mut s = if self.bounds.is_empty() {
            "the whole object".to_string()
        } else {
            format!("polygon {}", fps(&self.bounds))
        };
        if let Some((c, side)) = &self.seam {
            s.push_str(&format!(
                "; {} the seam {} ({} mesh vertices)",
                match side {
                    Side::Above => "above",
                    Side::Below => "below",
                },
                fps(&c.fps),
                c.vertices.len()
            ));
        }
        for c in &self.excluded {
            s.push_str(&format!(
                "; never across {} ({} mesh vertices)",
                fps(&c.fps),
                c.vertices.len()
            ));
        }
        s.push_str(&format!("; {} vertices", self.vertices.len()));
        s
    }

    /// True when (mesh, vertex) is a member.
    pub fn contains(&self, mesh: MeshId, vertex: u32) -> bool {
        self.vertices
            .binary_search_by(|v| (v.mesh, v.vertex).cmp(&(mesh, vertex)))
            .is_ok()
    }
}

/// Even–odd point-in-polygon test of the closed polygon: a point on its boundary is inside.
///
/// Mirroring in x negates every computed crossing exactly, so a point strictly inside or
/// outside gets the same answer as its mirror image; only a crossing exactly at the point
/// would count on one side and not on the other, which is why the boundary is decided
/// explicitly (a grid vertex at a bounding FP of the left eye and its mirror at the right one
/// are both members).
pub fn inside_polygon(poly: &[DVec2], p: DVec2) -> bool {
    let n = poly.len();
    if n < 3 {
        return false;
    }
    let mut inside = false;
    let mut j = n - 1;
    for i in 0..n {
        let (a, b) = (poly[i], poly[j]);
        if a == p || (a.y == p.y && b.y == p.y && (a.x.min(b.x)..=a.x.max(b.x)).contains(&p.x)) {
            return true;
        }
        if (a.y > p.y) != (b.y > p.y) {
            let x = a.x + (p.y - a.y) * (b.x - a.x) / (b.y - a.y);
            if p.x == x {
                return true;
            }
            if p.x < x {
                inside = !inside;
            }
        }
        j = i;
    }
    inside
}

/// The polygon of `bounds` in the frontal projection, grown by `margin` about its centroid.
/// Returns the points and the FPs used; FPs the model lacks are skipped.
pub fn polygon(ctx: &Context, bounds: &[FpId], margin: f64) -> (Vec<DVec2>, Vec<FpId>) {
    let mut pts = Vec::new();
    let mut used = Vec::new();
    for &b in bounds {
        if let Some(p) = ctx.fp_face(b) {
            pts.push(p.truncate());
            used.push(b);
        }
    }
    if pts.is_empty() {
        return (pts, used);
    }
    let c = pts.iter().copied().sum::<DVec2>() / pts.len() as f64;
    let k = 1.0 + margin.max(-0.9);
    (pts.iter().map(|p| c + (*p - c) * k).collect(), used)
}

/// The chain of mesh vertices along a contour of FPs on `mesh` (shortest edge paths between
/// consecutive FPs the model has). `None` with fewer than two of them.
pub fn chain(ctx: &Context, mesh: MeshId, contour: &[FpId]) -> Option<Chain> {
    let g = ctx.mesh(mesh)?;
    let mut fps = Vec::new();
    let mut ends = Vec::new();
    for &f in contour {
        if ctx.fp(f).is_some()
            && let Some((m, v)) = ctx.fp_vertex(f, &[mesh])
            && m == mesh
        {
            fps.push(f);
            ends.push(v);
        }
    }
    if ends.len() < 2 {
        return None;
    }
    let topo = g.topology();
    let mut vertices: Vec<u32> = vec![ends[0]];
    for w in ends.windows(2) {
        let path = topo.shortest_path(&g.world, w[0], w[1])?;
        vertices.extend(path.into_iter().skip(1));
    }
    let polyline = vertices
        .iter()
        .map(|&v| g.face[v as usize].truncate())
        .collect();
    Some(Chain {
        mesh,
        fps,
        vertices,
        polyline,
    })
}

/// The vertices across an opening from `seam`: the inner vertices of `other` (the contour on
/// the opening's far side; the corners it shares with `seam` excepted) and every vertex reached
/// from them over mesh edges through vertices that lie strictly within both contours' x extent,
/// frontally on the `far` side of the line halfway between the two contours, off `seam` and off
/// the opening's sheet (which follows both contours by design).
///
/// This is the far lip or lid as far as the opening can tell it apart: beyond the corners the
/// two sides are one skin (the cheek), so nothing there is across. The halfway line, not the
/// contour, decides the side: a lip's underside may hang below its own contour in the frontal
/// view (the MediaPipe face's upper lip does near its corners, by a sixth of the mouth's
/// opening there), and it is still that lip. Where the mouth is closed the two contours coincide and
/// the line is the contour itself, which is why the side is given rather than read off the
/// contours. Reaching a vertex only from `other` keeps out the seam side's own skin however it
/// hangs. Empty when the chains lie on different meshes.
pub fn across(ctx: &Context, seam: &Chain, other: &Chain, far: Side) -> BTreeSet<u32> {
    let Some(g) = ctx.mesh(other.mesh).filter(|_| seam.mesh == other.mesh) else {
        return BTreeSet::new();
    };
    let on_seam: BTreeSet<u32> = seam.vertices.iter().copied().collect();
    let (a0, a1) = seam.x_span();
    let (b0, b1) = other.x_span();
    let (lo, hi) = (a0.max(b0), a1.min(b1));
    let sheet = ctx.openings_of(other.mesh);
    let (seam_at, other_at) = (Crossings::new(seam), Crossings::new(other));
    let is_far = |v: u32| -> bool {
        let p = g.face[v as usize].truncate();
        if !(p.x > lo && p.x < hi) || on_seam.contains(&v) || sheet.follows(v) {
            return false;
        }
        match (seam_at.y_at(p.x, p.y), other_at.y_at(p.x, p.y)) {
            (Some(ys), Some(yo)) => {
                let mid = 0.5 * (ys + yo);
                match far {
                    Side::Above => p.y > mid,
                    Side::Below => p.y < mid,
                }
            }
            _ => false,
        }
    };
    // Each vertex is judged once: 0 not yet, 1 across, 2 not.
    let mut state = vec![0u8; g.face.len()];
    let mut queue: VecDeque<u32> = VecDeque::new();
    for &v in &other.vertices {
        if let Some(s) = state.get_mut(v as usize)
            && *s == 0
            && !on_seam.contains(&v)
        {
            *s = 1;
            queue.push_back(v);
        }
    }
    while let Some(v) = queue.pop_front() {
        for &w in g.topology().neighbours(v) {
            let Some(s) = state.get_mut(w as usize) else {
                continue;
            };
            if *s == 0 {
                *s = if is_far(w) { 1 } else { 2 };
                if *s == 1 {
                    queue.push_back(w);
                }
            }
        }
    }
    state
        .iter()
        .enumerate()
        .filter(|(_, s)| **s == 1)
        .map(|(v, _)| v as u32)
        .collect()
}

fn missing_fp(ctx: &Context, fp: FpId) -> NotImplemented {
    match ctx.model.absent_feature_points.get(&fp) {
        Some(why) => NotImplemented::new(format!("feature point {fp} is absent: {why}")),
        None => NotImplemented::new(format!(
            "feature point {fp} is not given in the semantics file"
        )),
    }
}

/// The meshes of an entry's objects (roles), or why there are none.
pub fn object_meshes(ctx: &Context, entry: &FapImpl) -> Result<Vec<MeshId>, NotImplemented> {
    let mut meshes = Vec::new();
    let mut missing = Vec::new();
    for role in &entry.objects {
        let m = ctx.role_meshes(role);
        if m.is_empty() {
            missing.push(role.as_str());
        }
        meshes.extend(m);
    }
    meshes.sort();
    meshes.dedup();
    if meshes.is_empty() {
        return Err(NotImplemented::new(format!(
            "the model has no {} object",
            missing
                .iter()
                .map(|r| format!("`{r}`"))
                .collect::<Vec<_>>()
                .join(" or ")
        )));
    }
    Ok(meshes)
}

/// Builds a FAP's region and the weights of its vertices.
pub fn build(ctx: &Context, fap: u8, entry: &FapImpl) -> Result<Region, NotImplemented> {
    let fp = entry
        .fp
        .ok_or_else(|| NotImplemented::new("the entry names no feature point (`fp`)"))?;
    let fp_world = ctx.fp(fp).ok_or_else(|| missing_fp(ctx, fp))?;
    let meshes = object_meshes(ctx, entry)?;
    let fp_vertex = ctx
        .fp_vertex(fp, &meshes)
        .ok_or_else(|| NotImplemented::new("its objects have no vertices"))?;
    match &entry.region {
        Some(spec) => build_bounded(ctx, fap, entry, spec, fp, fp_world, fp_vertex, &meshes),
        None => Ok(build_whole(
            ctx, fap, entry, fp, fp_world, fp_vertex, &meshes,
        )),
    }
}

/// A region that is every vertex of the objects, weighted by a radial or constant function.
fn build_whole(
    ctx: &Context,
    fap: u8,
    entry: &FapImpl,
    fp: FpId,
    fp_world: DVec3,
    fp_vertex: (MeshId, u32),
    meshes: &[MeshId],
) -> Region {
    let unit = ctx.unit(entry);
    let mut vertices = Vec::new();
    for &m in meshes {
        let Some(g) = ctx.mesh(m) else { continue };
        for (i, p) in g.world.iter().enumerate() {
            let w = if (m, i as u32) == fp_vertex {
                1.0
            } else {
                match entry.weight {
                    WeightFn::Radial { radius } => {
                        weights::radial(p.distance(fp_world), radius * unit)
                    }
                    _ => 1.0,
                }
            };
            if w > 0.0 {
                vertices.push(RegionVertex {
                    mesh: m,
                    vertex: i as u32,
                    weight: w,
                });
            }
        }
    }
    Region {
        fap,
        fp,
        fp_world,
        fp_vertex,
        polygon: Vec::new(),
        bounds: Vec::new(),
        seam: None,
        excluded: Vec::new(),
        vertices,
        notes: Vec::new(),
    }
}

#[allow(clippy::too_many_arguments)]
fn build_bounded(
    ctx: &Context,
    fap: u8,
    entry: &FapImpl,
    spec: &RegionSpec,
    fp: FpId,
    fp_world: DVec3,
    fp_vertex: (MeshId, u32),
    meshes: &[MeshId],
) -> Result<Region, NotImplemented> {
    let mut notes = Vec::new();
    let (poly, used) = polygon(ctx, &spec.bounds, spec.margin);
    let lacking: Vec<String> = spec
        .bounds
        .iter()
        .filter(|b| !used.contains(b))
        .map(|b| b.to_string())
        .collect();
    if poly.len() < 3 {
        return Err(NotImplemented::new(format!(
            "its region needs at least 3 of the bounding feature points {}; the model lacks {}",
            spec.bounds
                .iter()
                .map(|b| b.to_string())
                .collect::<Vec<_>>()
                .join(", "),
            lacking.join(", ")
        )));
    }
    if !lacking.is_empty() {
        notes.push(format!(
            "region bounded without {} (not given)",
            lacking.join(", ")
        ));
    }
    let fp_face = ctx.frame.to_face(fp_world);
    let home = fp_vertex.0;
    let seam = match &spec.seam {
        Some(s) => match chain(ctx, home, &s.contour) {
            Some(c) => Some((c, s.side)),
            None => {
                notes.push("seam contour not found on the mesh: no seam".to_string());
                None
            }
        },
        None => None,
    };
    if !inside_polygon(&poly, fp_face.truncate()) {
        return Err(NotImplemented::new(format!(
            "feature point {fp} lies outside its region polygon {} on this model; override `faps.{fap}.region.bounds` or `margin`",
            used.iter()
                .map(|b| b.to_string())
                .collect::<Vec<_>>()
                .join("–")
        )));
    }
    let excluded: Vec<Chain> = spec
        .exclude
        .iter()
        .filter_map(|c| chain(ctx, home, c))
        .collect();
    let mut blocked: BTreeSet<(MeshId, u32)> = excluded
        .iter()
        .flat_map(|c| c.vertices.iter().map(move |&v| (c.mesh, v)))
        .collect();
    // An excluded contour that closes an opening with the seam (the other lip or lid) keeps
    // out the whole far side, not only its own line: around the corners the far lip is
    // reachable without crossing it.
    if let Some((s, side)) = &seam {
        let far = side.opposite();
        let ends = |c: &Chain| {
            let mut e = [c.vertices.first().copied(), c.vertices.last().copied()];
            e.sort();
            e
        };
        for e in excluded.iter().filter(|e| ends(e) == ends(s)) {
            blocked.extend(across(ctx, s, e, far).into_iter().map(|v| (e.mesh, v)));
        }
    }
    blocked.remove(&fp_vertex);

    let passes = |m: MeshId, v: u32| -> bool {
        if blocked.contains(&(m, v)) {
            return false;
        }
        let Some(g) = ctx.mesh(m) else { return false };
        let q = g.face[v as usize];
        inside_polygon(&poly, q.truncate())
    };

    // Flood fill from the FP over its mesh, then into other meshes of the objects through
    // vertices coincident with reached ones (meshes split along seams).
    let mut reached: BTreeSet<(MeshId, u32)> = BTreeSet::new();
    let mut queue: VecDeque<(MeshId, u32)> = VecDeque::new();
    reached.insert(fp_vertex);
    queue.push_back(fp_vertex);
    let flood = |reached: &mut BTreeSet<(MeshId, u32)>, queue: &mut VecDeque<(MeshId, u32)>| {
        while let Some((m, v)) = queue.pop_front() {
            let Some(g) = ctx.mesh(m) else { continue };
            for &w in g.topology().neighbours(v) {
                if !reached.contains(&(m, w)) && passes(m, w) {
                    reached.insert((m, w));
                    queue.push_back((m, w));
                }
            }
        }
    };
    flood(&mut reached, &mut queue);
    for &m in meshes.iter().filter(|&&m| m != home) {
        let Some(g) = ctx.mesh(m) else { continue };
        let keys: BTreeMap<[u64; 3], ()> = reached
            .iter()
            .filter_map(|&(rm, rv)| ctx.mesh(rm).map(|rg| rg.world[rv as usize]))
            .map(|p| ([p.x.to_bits(), p.y.to_bits(), p.z.to_bits()], ()))
            .collect();
        for (i, p) in g.world.iter().enumerate() {
            let k = [p.x.to_bits(), p.y.to_bits(), p.z.to_bits()];
            if keys.contains_key(&k) && passes(m, i as u32) && reached.insert((m, i as u32)) {
                queue.push_back((m, i as u32));
            }
        }
        flood(&mut reached, &mut queue);
    }

    let field = WeightField::new(ctx, entry, &poly, fp_face, seam.as_ref())
        .with_share(crate::contour_group::share(ctx, fap, entry))
        .with_band(crate::lip_band::band(ctx, fap, home));
    let mut vertices = Vec::with_capacity(reached.len());
    for (m, v) in reached {
        let Some(g) = ctx.mesh(m) else { continue };
        let w = if (m, v) == fp_vertex {
            1.0
        } else {
            field.weight(g.face[v as usize], g.world[v as usize], fp_world)
        };
        if w > 0.0 {
            vertices.push(RegionVertex {
                mesh: m,
                vertex: v,
                weight: w,
            });
        }
    }
    if matches!(entry.kind, MoveKind::Slide | MoveKind::Translate) {
        let (limited, worst) = limit_folds(ctx, fap, entry, fp_vertex, &mut vertices);
        if limited > 0 {
            notes.push(format!(
                "{limited} weights lowered or raised {}",
                fold::compression_note(worst, "triangle", "region")
            ));
        }
    }
    Ok(Region {
        fap,
        fp,
        fp_world,
        fp_vertex,
        polygon: poly,
        bounds: used,
        seam,
        excluded,
        vertices,
        notes,
    })
}

/// The displacement of an entry's group at weight 1 at both ends of its range (world): the
/// frontal displacement, and for slides also the FP's displacement along its path on the skin
/// (the group follows that one where the skin's own depth would fold it, see `slide`).
fn end_displacements(ctx: &Context, entry: &FapImpl, fp_vertex: (MeshId, u32)) -> Vec<DVec3> {
    let unit = ctx.unit(entry);
    let dir = ctx.direction_world(entry) * unit;
    let ends: Vec<f64> = entry
        .range
        .iter()
        .filter(|f| **f != 0)
        .map(|f| f64::from(*f))
        .collect();
    let mut ds: Vec<DVec3> = ends.iter().map(|f| dir * *f).collect();
    if entry.kind == MoveKind::Slide
        && entry.axis != fdt_semantics::fap_impl::Axis::Z
        && let Some(g) = ctx.mesh(fp_vertex.0)
    {
        let [dx, dy, _] = entry.direction();
        let d2 = glam::DVec2::new(dx, dy);
        let start = g.face[fp_vertex.1 as usize];
        let path = crate::slide::fp_path(g, start, d2, unit, entry.range, ctx.face_scale());
        for f in ends {
            let xy = d2 * (f * unit);
            ds.push(ctx.frame.dir_to_world(xy.extend(path.z(f) - start.z)));
        }
    }
    ds
}

/// Where the weight guard of an inner lip-band FAP alone stalls on the lip's curl beyond its
/// contour (a triangle still folded in `stalled`, the guard's weights, with every corner on the
/// far side of the inner contour), keeps the FAP's weights between the band's contours out of
/// the guard's reach (clears their `free`) and says so; else leaves `free` as it is.
///
/// Between the contours the inner and outer groups are a partition of unity (`1 − s` and `s`),
/// so at one value they move the band as one piece whatever each does alone, and the fitted
/// range keeps the band itself within the guard's limit (`fdt_semantics::lip_band`). A guard
/// that cannot settle the curl (whose triangles, nearly edge-on to the view, the slide's depth
/// change compresses) lowers the band's weights in its stead and breaks the partition: on the
/// 30k bench face FAPs 10 and 11 stopped at a compression of 1.55 on the curl above 2.9/2.8,
/// and the Xface streams folded the band. Held, the path guard (which still checks every
/// border) leaves 10 and 11 fold-free at their range ends, where they turned 2 triangles over.
/// Where the guard settles (the shipped models' inner FAPs at 0.35 to 0.38), or stalls on a fold
/// that touches the contour or the band (the synthetic mouth's corners), nothing is held.
fn hold_band(
    g: &crate::context::MeshGeom,
    band: &crate::lip_band::Band,
    stalled: &[f64],
    ds: &[DVec3],
    skip: &BTreeSet<u32>,
    free: &mut [bool],
) -> bool {
    let s = |v: usize| {
        g.face
            .get(v)
            .and_then(|p| band.across(p.truncate()))
            .map(|at| at.s)
    };
    // A fold beyond the inner contour (the lip's curl into the mouth), with no corner on the
    // band or its contours.
    let folds_curl = fold::compressions(&g.world, &g.triangles, stalled, ds, skip).any(|(t, c)| {
        c >= 1.0
            && g.triangles[t]
                .iter()
                .all(|&v| s(v as usize).is_some_and(|s| s < -BAND_EDGE))
    });
    if !folds_curl {
        return false;
    }
    for (v, f) in free.iter_mut().enumerate() {
        if s(v).is_some_and(|s| s > BAND_EDGE && s <= 1.0 + BAND_EDGE) {
            *f = false;
        }
    }
    true
}

/// How near a contour (in the band coordinate) a vertex counts as on it: the inner contour
/// itself is the FAP's own and stays the guard's.
const BAND_EDGE: f64 = 1e-9;

/// The tighter compression limits a region's weights are taken to, in turn, after
/// [`fold::MAX_COMPRESSION`], as far as the region leaves room for them.
pub const MARGIN_LADDER: &[f64] = &[0.3, 0.25, 0.2];

/// The looser compression limits tried where the rounds towards [`fold::MAX_COMPRESSION`]
/// stop with a triangle still folded (compression 1 or more). Where that limit cannot be met
/// (an FP that moves more than about a third of the way to the region's border ahead of it),
/// the rounds never settle, and the state they stop in can fold more steeply than the weights
/// they started from; a limit the region can meet settles. Each limit is tried from the
/// stalled state (which keeps the rest of the region at the tighter limit) and, unless that
/// meets it, from the region's own weights; the least compression below 1 is kept, else the
/// stalled state (keeping a smaller one that still folds, the 30k face's 10/11 folded 3
/// triangles rather than 2). Where the first rounds end below 1 nothing is tried, so the
/// shipped models (worst 0.94) keep their tables. On the 30k bench face this takes the
/// range-end folds of FAPs 53/54 from 24 each, of 55/56 from 7 and of 31–34 from 1 to none, and
/// the Xface streams' from 472, 861 and 13 892 triangle-frames to 359, 278 and 13 357; with the
/// visemes' looser bounds (`high_level::LOOSER_ORIENTATIONS`) its expressions fold nothing.
/// These three limits cost 7 % more CPU there; six (0.95 down to 0.5) cost 20 % and left the
/// anger expression's 12 folded triangles.
pub const LOOSER_LADDER: &[f64] = &[0.95, 0.8, 0.6];

/// Applies the fold guard ([`fold::limit_weights`]) to a region's weights, mesh by mesh, for the
/// displacement at both ends of the entry's range. Returns how many weights changed and the
/// worst compression left over the meshes; members whose weight falls to 0 leave the region.
fn limit_folds(
    ctx: &Context,
    fap: u8,
    entry: &FapImpl,
    fp_vertex: (MeshId, u32),
    vertices: &mut Vec<RegionVertex>,
) -> (usize, f64) {
    let mut ds = end_displacements(ctx, entry, fp_vertex);
    if !ds.iter().any(|d| d.is_finite() && *d != DVec3::ZERO) {
        return (0, 0.0);
    }
    ds.retain(|d| d.is_finite());
    let meshes: BTreeSet<MeshId> = vertices.iter().map(|v| v.mesh).collect();
    let (mut changed, mut worst) = (0, 0.0_f64);
    for m in meshes {
        let Some(g) = ctx.mesh(m) else { continue };
        let mut w = vec![0.0; g.world.len()];
        let mut free = vec![false; g.world.len()];
        for v in vertices.iter().filter(|v| v.mesh == m) {
            if let Some(x) = w.get_mut(v.vertex as usize) {
                *x = v.weight;
                free[v.vertex as usize] = (m, v.vertex) != fp_vertex;
            }
        }
        let skip = ctx.guard_openings(m);
        let guard = |w: &mut [f64], free: &[bool], limit: f64| {
            fold::limit_weights(&g.world, &g.triangles, w, free, &ds, skip, limit)
        };
        let before = w.clone();
        let mut left = guard(&mut w, &free, fold::MAX_COMPRESSION);
        if left >= 1.0
            && let Some(band) = crate::lip_band::band(ctx, fap, m)
            && band.role == crate::lip_band::Role::Inner
            && hold_band(g, &band, &w, &ds, skip, &mut free)
        {
            w.clone_from(&before);
            left = guard(&mut w, &free, fold::MAX_COMPRESSION);
        }
        if left >= 1.0 {
            // Each limit from the stalled state, then (unless that met it) from the region's
            // own weights; the least compression below 1 is kept.
            let stalled = w.clone();
            for &limit in LOOSER_LADDER {
                for start in [&stalled, &before] {
                    let mut looser = start.clone();
                    let l = guard(&mut looser, &free, limit);
                    if l < 1.0 && l < left {
                        (w, left) = (looser, l);
                    }
                    if l <= limit * 1.001 {
                        break;
                    }
                }
            }
        }
        // (The steps below keep what this met.)
        worst = worst.max(left);
        // Then as much margin as the region affords: FAPs that act together (the lip FAPs of
        // a stream, each at a large amplitude) add their compressions. Each step starts from
        // the last feasible weights and is kept only when it is met.
        for &limit in MARGIN_LADDER {
            if left > fold::MAX_COMPRESSION * 1.001 {
                break;
            }
            let mut tighter = w.clone();
            left = guard(&mut tighter, &free, limit);
            if left > limit * 1.001 {
                break;
            }
            w = tighter;
        }
        for v in vertices.iter_mut().filter(|v| v.mesh == m) {
            let i = v.vertex as usize;
            if w[i] != before[i] {
                changed += 1;
                v.weight = w[i];
            }
        }
    }
    vertices.retain(|v| v.weight > 0.0);
    (changed, worst)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn point_in_polygon() {
        let sq = [
            DVec2::new(0.0, 0.0),
            DVec2::new(1.0, 0.0),
            DVec2::new(1.0, 1.0),
            DVec2::new(0.0, 1.0),
        ];
        assert!(inside_polygon(&sq, DVec2::new(0.5, 0.5)));
        assert!(!inside_polygon(&sq, DVec2::new(1.5, 0.5)));
        assert!(!inside_polygon(&sq[..2], DVec2::new(0.5, 0.0)));
        // The boundary is inside, for a polygon and for its mirror image alike.
        let left = [
            DVec2::new(2.0, 2.5),
            DVec2::new(1.0, 5.0),
            DVec2::new(3.0, 6.0),
            DVec2::new(5.0, 5.0),
            DVec2::new(3.0, 2.0),
        ];
        let right = left.map(|p| DVec2::new(-p.x, p.y));
        let probes = [(1.0, 5.0), (3.0, 6.0), (4.0, 5.5), (3.0, 2.0), (2.5, 2.25)];
        for (x, y) in probes {
            assert!(inside_polygon(&left, DVec2::new(x, y)), "({x}, {y})");
            assert!(inside_polygon(&right, DVec2::new(-x, y)), "({}, {y})", -x);
        }
        for x in (-12..=12).map(|i| f64::from(i) * 0.5) {
            for y in (0..=16).map(|i| f64::from(i) * 0.5) {
                assert_eq!(
                    inside_polygon(&left, DVec2::new(x, y)),
                    inside_polygon(&right, DVec2::new(-x, y)),
                    "({x}, {y})"
                );
            }
        }
    }

    #[test]
    fn crossings_find_what_y_at_finds() {
        // A chain that doubles back in x, with a vertical step and a repeated segment.
        let pts = [
            (0.0, 0.0),
            (1.0, 0.5),
            (1.0, 1.0),
            (0.5, 1.5),
            (2.0, 1.0),
            (3.0, -0.5),
            (2.0, 1.0),
            (4.0, 0.0),
        ];
        let chain = Chain {
            mesh: MeshId(0),
            fps: Vec::new(),
            vertices: (0..pts.len() as u32).collect(),
            polyline: pts.iter().map(|&(x, y)| DVec2::new(x, y)).collect(),
        };
        let idx = Crossings::new(&chain);
        for i in -10..=50 {
            let x = f64::from(i) * 0.1;
            for near in [-1.0, 0.0, 0.25, 0.75, 1.0, 2.0] {
                assert_eq!(
                    idx.y_at(x, near).map(f64::to_bits),
                    chain.y_at(x, near).map(f64::to_bits),
                    "x {x} near {near}"
                );
            }
        }
    }

    #[test]
    fn chain_y_at() {
        let c = Chain {
            mesh: MeshId(0),
            fps: vec![],
            vertices: vec![0, 1, 2],
            polyline: vec![
                DVec2::new(-1.0, 0.0),
                DVec2::new(0.0, -1.0),
                DVec2::new(1.0, 0.0),
            ],
        };
        assert_eq!(c.x_span(), (-1.0, 1.0));
        assert_eq!(c.y_at(0.5, 0.0), Some(-0.5));
        assert_eq!(c.y_at(2.0, 0.0), None);
    }
}
