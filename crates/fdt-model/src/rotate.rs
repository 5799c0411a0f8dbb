//! The rotation modeler: eyelids (FAPs 19–22) about the horizontal axis through the eyeball
//! centre, the jaw (FAP 3) about the axis through the jaw corners 2.13–2.14.
//!
//! A rotation FAP is specified by its FP's motion: the FP moves by F·FAPU along
//! the FAP's direction (down for an upper lid and the chin, up for a lower lid). The FP lies on a
//! circle about the axis, so that displacement fixes the angle exactly ([`AngleLaw`]); every other
//! vertex of the group turns by its weight times that angle. The true path of a vertex is an arc,
//! the table is piecewise linear in F: [`choose_borders`] splits the amplitude range where
//! linear interpolation would leave the arc by more than the tolerance (and, for eyelids, where a
//! chord would cut into the eyeball). Before that, the skin's weights go through the rotation's
//! fold guard ([`limit_rotation_weights`]): no skin triangle may be compressed past
//! [`crate::fold::MAX_COMPRESSION`] at either end of the range; the ridges its vertex-by-vertex
//! projection can leave are then flattened ([`flatten_ridges`]) and the limit applied again.

use crate::pivot::{EyePivot, PivotSource as PivotSource2, Sphere};
use crate::projection::Verdict;
use fdt_scene::{MeshId, Scene};
use fdt_semantics::fap_impl::{Axis as FaceAxis, FapImpl, PivotSource};
use fdt_semantics::standard::standard;
use fdt_semantics::{FaceModel, FpId, Role};
use fdt_table::FaceDefMesh;
use glam::{DMat3, DQuat, DVec3};
use std::collections::BTreeMap;

/// How the rotation angle follows from the amplitude: the FP at `fp` must move by `d = F·unit`
/// along `direction` when it turns about the axis (`origin`, `axis`).
///
/// With r the FP's offset perpendicular to the axis, A = r·dir and B = (axis × r)·dir, the FP's
/// displacement along dir after a turn θ is A·cos θ + B·sin θ − A. Solving for θ gives
/// θ = ψ − σ·acos((A + d)/ρ), ρ = √(A² + B²), ψ = atan2(B, A), σ = sign ψ: the branch through
/// θ = 0. The displacement is reachable while |A + d| ≤ ρ; beyond that the FP would have to leave
/// its circle. Near that end the FP moves across the FAP direction (the angle grows like a square
/// root of F), which no piecewise-linear table can follow, so the movement stops where the FP's
/// path turns [`STOP_ANGLE_DEG`] from the FAP direction: |A + d| ≤ ρ·sin(STOP_ANGLE).
///
/// ```
/// use fdt_model::rotate::AngleLaw;
/// use glam::DVec3;
/// // A chin 5 below and 5 in front of a hinge along x, pulled down by 0.001 per unit.
/// let law = AngleLaw::new(DVec3::ZERO, DVec3::X, DVec3::new(0.0, -5.0, 5.0), -DVec3::Y, 0.001)
///     .unwrap();
/// let theta = law.theta(1000.0);
/// let chin = glam::DQuat::from_axis_angle(DVec3::X, theta) * DVec3::new(0.0, -5.0, 5.0);
/// assert!((chin.y - (-6.0)).abs() < 1e-12); // exactly 1000 × 0.001 lower
/// ```
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct AngleLaw {
    a: f64,
    rho: f64,
    psi: f64,
    sigma: f64,
    unit: f64,
}

impl AngleLaw {
    /// The law for an FP at `fp` driven along `direction` (unit) by `unit` per FAP unit, turning
    /// about the axis through `origin` along `axis` (unit). `None` when the FP lies on the axis or
    /// its circle is perpendicular to the direction (the FAP cannot move it by rotation).
    pub fn new(origin: DVec3, axis: DVec3, fp: DVec3, direction: DVec3, unit: f64) -> Option<Self> {
        let axis = axis.try_normalize()?;
        let dir = direction.try_normalize()?;
        let off = fp - origin;
        let r = off - axis * off.dot(axis);
        let a = r.dot(dir);
        let b = axis.cross(r).dot(dir);
        let rho = (a * a + b * b).sqrt();
        if rho <= 0.0
            || rho.is_nan()
            || !unit.is_finite()
            || unit <= 0.0
            || b.abs() < 1e-9 * r.length()
        {
            return None;
        }
        let psi = b.atan2(a);
        Some(AngleLaw {
            a,
            rho,
            psi,
            sigma: psi.signum(),
            unit,
        })
    }

    /// The angle (radians, right-handed about the axis) for amplitude `f`, clamped at the extreme.
    pub fn theta(&self, f: f64) -> f64 {
        let lim = stop_limit();
        let c = ((self.a + f * self.unit) / self.rho).clamp(-lim, lim);
        self.psi - self.sigma * c.acos()
    }

    /// The amplitudes between which the FP's displacement is reachable by turning (the FP reaches
    /// the point of its circle farthest along, or against, the direction).
    pub fn reachable(&self) -> (f64, f64) {
        let r = self.rho * stop_limit();
        ((-r - self.a) / self.unit, (r - self.a) / self.unit)
    }
}

/// How far (degrees) from the FAP direction the FP's path may turn before the rotation stops:
/// at 80° the lid or chin is within 1.5 % of the end of its arc.
pub const STOP_ANGLE_DEG: f64 = 80.0;

fn stop_limit() -> f64 {
    // At cos(θ − ψ) = c the FP's path makes an angle with the direction whose cosine is
    // √(1 − c²); that angle reaches STOP_ANGLE at |c| = sin(STOP_ANGLE).
    STOP_ANGLE_DEG.to_radians().sin()
}

/// One vertex of a rotated group.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct GroupVertex {
    /// The mesh.
    pub mesh: MeshId,
    /// Index into the mesh's positions.
    pub vertex: u32,
    /// Its neutral world position.
    pub world: DVec3,
    /// The fraction of the FP's angle it turns by (1 for rigid objects).
    pub weight: f64,
    /// Extra bound on its table error (world units): the eyelid's clearance above the eyeball.
    pub max_error: f64,
}

/// A rotation of a weighted vertex group about a fixed axis, driven by an [`AngleLaw`].
#[derive(Debug, Clone, PartialEq)]
pub struct Rotation {
    /// A point of the axis (world).
    pub origin: DVec3,
    /// The unit axis (world).
    pub axis: DVec3,
    /// The angle as a function of the amplitude.
    pub law: AngleLaw,
    /// The vertices.
    pub group: Vec<GroupVertex>,
}

impl Rotation {
    /// The true world position of group vertex `i` at amplitude `f`.
    pub fn position(&self, i: usize, f: f64) -> DVec3 {
        let v = &self.group[i];
        let q = DQuat::from_axis_angle(self.axis, v.weight * self.law.theta(f));
        self.origin + q * (v.world - self.origin)
    }

    /// The world displacement of every vertex at amplitude `f`.
    pub fn displacements(&self, f: f64) -> Vec<DVec3> {
        (0..self.group.len())
            .map(|i| self.position(i, f) - self.group[i].world)
            .collect()
    }
}

/// The result of [`choose_borders`].
#[derive(Debug, Clone, PartialEq)]
pub struct Borders {
    /// Interval borders (FAP units), increasing, containing 0 and the range's ends.
    pub borders: Vec<i32>,
    /// The largest distance, over all vertices and sampled amplitudes, between the linear
    /// interpolation and the true arc (world units).
    pub max_error: f64,
}

/// Samples per interval at which the interpolation is compared with the arc.
const SAMPLES: usize = 16;
/// At most this many intervals.
const MAX_INTERVALS: usize = 64;

/// Chooses interval borders over `range` so that, at every sampled amplitude, every vertex's
/// interpolated position lies within `tolerance` (and its own `max_error`) of its true position.
/// Intervals are split at their worst sample until they comply or are one unit wide.
pub fn choose_borders(rot: &Rotation, range: [i32; 2], tolerance: f64) -> Borders {
    choose_borders_by(|f| rot.displacements(f), &bounds_of(rot, tolerance), range)
}

/// Per-vertex error bounds: the tolerance, or the vertex's own tighter bound.
fn bounds_of(rot: &Rotation, tolerance: f64) -> Vec<f64> {
    rot.group
        .iter()
        .map(|v| tolerance.min(v.max_error).max(0.0))
        .collect()
}

/// How far linear interpolation over `[a, b]` strays from the true path, at [`SAMPLES`] points.
#[derive(Debug, Clone, Copy)]
struct Assessment {
    /// Largest error / bound over vertices and samples.
    ratio: f64,
    /// Largest error (world units).
    error: f64,
    /// The amplitude of the worst ratio.
    at: i32,
}

/// [`choose_borders`] over any path: `path(f)` gives every vertex's displacement at amplitude
/// `f`, `bound[i]` the largest error allowed for vertex `i`. Also used for high-level tables.
pub fn choose_borders_by(
    path: impl Fn(f64) -> Vec<DVec3>,
    bound: &[f64],
    range: [i32; 2],
) -> Borders {
    let (lo, hi) = (range[0].min(0), range[1].max(0));
    let mut borders: Vec<i32> = vec![lo, 0, hi];
    borders.dedup();
    let mut at_border: BTreeMap<i32, Vec<DVec3>> = BTreeMap::new();
    let mut memo: BTreeMap<(i32, i32), Assessment> = BTreeMap::new();
    let mut assess = |a: i32, b: i32| -> Assessment {
        if let Some(x) = memo.get(&(a, b)) {
            return *x;
        }
        let da = at_border.entry(a).or_insert_with(|| path(a as f64)).clone();
        let db = at_border.entry(b).or_insert_with(|| path(b as f64)).clone();
        let mut worst = Assessment {
            ratio: 0.0,
            error: 0.0,
            at: a,
        };
        for s in 1..SAMPLES {
            let t = s as f64 / SAMPLES as f64;
            let f = a as f64 + t * (b - a) as f64;
            let truth = path(f);
            let mut ratio = 0.0_f64;
            for (i, tr) in truth.iter().enumerate() {
                let (Some(pa), Some(pb)) = (da.get(i), db.get(i)) else {
                    continue;
                };
                let e = (*pa + (*pb - *pa) * t - *tr).length();
                worst.error = worst.error.max(e);
                let bnd = bound.get(i).copied().unwrap_or(0.0);
                let r = if bnd > 0.0 {
                    e / bnd
                } else if e > 0.0 {
                    f64::INFINITY
                } else {
                    0.0
                };
                ratio = ratio.max(r);
            }
            if ratio > worst.ratio {
                worst.ratio = ratio;
                worst.at = f.round() as i32;
            }
        }
        memo.insert((a, b), worst);
        worst
    };
    while borders.len() <= MAX_INTERVALS {
        let mut split: Option<(f64, i32)> = None;
        for w in borders.windows(2) {
            if w[1] - w[0] < 2 {
                continue;
            }
            let x = assess(w[0], w[1]);
            if x.ratio > 1.0 && split.is_none_or(|(r, _)| x.ratio > r) {
                split = Some((x.ratio, x.at.clamp(w[0] + 1, w[1] - 1)));
            }
        }
        let Some((_, at)) = split else { break };
        let pos = borders.partition_point(|b| *b < at);
        borders.insert(pos, at);
    }
    let max_error = borders
        .windows(2)
        .map(|w| assess(w[0], w[1]).error)
        .fold(0.0_f64, f64::max);
    Borders { borders, max_error }
}

/// Builds the FaceDefMesh tables of a rotation over the given borders: for each mesh touched,
/// the vertices in index order, each interval's displacement per FAP unit in the mesh's local
/// coordinates (the exact positions at the borders, so the table lies on the arc there).
pub fn tables(scene: &Scene, rot: &Rotation, borders: &[i32]) -> Vec<FaceDefMesh> {
    let at: Vec<Vec<DVec3>> = borders
        .iter()
        .map(|b| rot.displacements(*b as f64))
        .collect();
    let mut by_mesh: BTreeMap<MeshId, Vec<usize>> = BTreeMap::new();
    for (i, v) in rot.group.iter().enumerate() {
        by_mesh.entry(v.mesh).or_default().push(i);
    }
    let mut out = Vec::new();
    for (mesh, mut members) in by_mesh {
        if mesh.0 as usize >= scene.meshes.len() {
            continue;
        }
        members.sort_by_key(|i| rot.group[*i].vertex);
        members.dedup_by_key(|i| rot.group[*i].vertex);
        // World displacements become local ones through the inverse of the mesh's linear part.
        let lin = DMat3::from_mat4(scene.mesh_world_matrix(mesh));
        let inv = if lin.determinant().abs() > 0.0 {
            lin.inverse()
        } else {
            DMat3::IDENTITY
        };
        let mut table = FaceDefMesh {
            target: scene.mesh_label(mesh),
            borders: borders.to_vec(),
            indices: Vec::with_capacity(members.len()),
            displacements: Vec::with_capacity(members.len() * (borders.len() - 1)),
        };
        for i in members {
            table.indices.push(rot.group[i].vertex);
            for k in 0..borders.len() - 1 {
                let width = (borders[k + 1] - borders[k]) as f64;
                let d = inv * ((at[k + 1][i] - at[k][i]) / width);
                table
                    .displacements
                    .push([d.x as f32, d.y as f32, d.z as f32]);
            }
        }
        out.push(table);
    }
    out
}

/// The clearance bound of an eyelid vertex: a chord between two points of its arc must not dip
/// into the eyeball, so its table error stays below half its height above the sphere.
pub fn eyelid_clearance(world: DVec3, eyeball: &Sphere) -> f64 {
    let h = (world - eyeball.centre).length() - eyeball.radius;
    if h > 0.0 { 0.5 * h } else { f64::INFINITY }
}

/// A skin vertex of a rotation's region with its weight (from the region and weight modules).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct WeightedVertex {
    /// The mesh.
    pub mesh: MeshId,
    /// Index into the mesh's positions.
    pub vertex: u32,
    /// The fraction of the FP's angle it turns by.
    pub weight: f64,
}

/// What the rotation modeler produced for one FAP.
#[derive(Debug, Clone, PartialEq)]
pub struct RotateOutput {
    /// One table per mesh moved, all on the same borders.
    pub meshes: Vec<FaceDefMesh>,
    /// The borders chosen.
    pub borders: Vec<i32>,
    /// The tolerance (world units) the borders were chosen for.
    pub tolerance: f64,
    /// The largest sampled departure of the table from the true arcs (world units).
    pub max_error: f64,
    /// The amplitudes within which the FP's displacement is reachable by turning.
    pub reachable: (f64, f64),
    /// The rotation itself (exact paths, for metrics and tests).
    pub rotation: Rotation,
    /// What the modeler decided, in words.
    pub notes: Vec<String>,
}

/// Builds a rotation FAP (eyelids 19–22, jaw 3) from its implementation entry.
///
/// `skin` are the weighted vertices of the FAP's region (the region and weight modules compute
/// them); the entry's `rotate.rigid` roles join with weight 1, and of its `rotate.lower_part`
/// roles the vertices below the plane through the axis and the mouth line (between 2.2 and 2.3)
/// join with weight 1, fading to 0 over a band above it. `eye` is the eyeball for eyelid FAPs
/// (its sphere is the pivot; when it was fitted to an eye mesh, lid chords are kept out of it).
pub fn build(
    model: &FaceModel,
    fap: u8,
    entry: &FapImpl,
    skin: &[WeightedVertex],
    eye: Option<&EyePivot>,
) -> Result<RotateOutput, String> {
    let spec = entry
        .rotate
        .as_ref()
        .ok_or_else(|| format!("FAP {fap}: the entry has no `rotate` table"))?;
    let fp_id = entry
        .fp
        .ok_or_else(|| format!("FAP {fap}: a rotation needs the FP it moves (`fp`)"))?;
    let fp = model.fp(fp_id).ok_or_else(|| {
        format!("FAP {fap}: feature point {fp_id} is not given, so the angle cannot be measured")
    })?;
    let f = &model.frame;
    let face_axis = |a: FaceAxis| {
        let u = a.unit();
        f.dir_to_world(DVec3::new(u[0], u[1], u[2]))
    };
    let mut notes = Vec::new();
    let (origin, axis, sphere) = match &spec.pivot {
        PivotSource::FpAxis { fps } => {
            let a = model.fp(fps[0]);
            let b = model.fp(fps[1]);
            let (Some(a), Some(b)) = (a, b) else {
                return Err(format!(
                    "FAP {fap}: the rotation axis runs through {} and {}, and the model lacks {}",
                    fps[0],
                    fps[1],
                    if a.is_none() { fps[0] } else { fps[1] }
                ));
            };
            let axis = (b - a)
                .try_normalize()
                .ok_or_else(|| format!("FAP {fap}: {} and {} coincide", fps[0], fps[1]))?;
            (a, axis, None)
        }
        PivotSource::Fp { fp: p } => {
            let o = model
                .fp(*p)
                .ok_or_else(|| format!("FAP {fap}: the pivot FP {p} is not given"))?;
            (o, face_axis(spec.axis), None)
        }
        PivotSource::SphereFit { .. } | PivotSource::EyeCentre { .. } => {
            let Some(e) = eye else {
                return match &spec.pivot {
                    PivotSource::EyeCentre { fps, depth, .. } => {
                        let pts: Vec<DVec3> = fps.iter().filter_map(|p| model.fp(*p)).collect();
                        if pts.is_empty() {
                            return Err(format!(
                                "FAP {fap}: no eyeball and none of the FPs {fps:?} to place its centre"
                            ));
                        }
                        let c = pts.iter().copied().sum::<DVec3>() / pts.len() as f64
                            - f.z * depth * model.fapu.irisd * 1024.0;
                        notes.push(format!(
                            "FAP {fap}: eyeball centre placed {depth} IRISD0 behind the centroid of the eye FPs"
                        ));
                        build_with(
                            model,
                            fap,
                            entry,
                            skin,
                            fp,
                            c,
                            face_axis(spec.axis),
                            None,
                            notes,
                        )
                    }
                    _ => Err(format!(
                        "FAP {fap}: no eyeball sphere to turn the lid about"
                    )),
                };
            };
            let clear = matches!(e.source, PivotSource2::EyeMesh { .. }).then_some(e.sphere);
            notes.push(format!(
                "FAP {fap}: lid turns about the {} eyeball centre ({}), radius {:.4}",
                e.side.name(),
                match &e.source {
                    PivotSource2::EyeMesh { object, .. } => format!("sphere fitted to `{object}`"),
                    PivotSource2::EyelidRegion { vertices, .. } =>
                        format!("sphere fitted to {vertices} eyelid-region vertices"),
                },
                e.sphere.radius
            ));
            (e.sphere.centre, face_axis(spec.axis), clear)
        }
    };
    build_with(model, fap, entry, skin, fp, origin, axis, sphere, notes)
}

#[allow(clippy::too_many_arguments)]
fn build_with(
    model: &FaceModel,
    fap: u8,
    entry: &FapImpl,
    skin: &[WeightedVertex],
    fp: DVec3,
    origin: DVec3,
    axis: DVec3,
    clearance: Option<Sphere>,
    mut notes: Vec<String>,
) -> Result<RotateOutput, String> {
    let f = &model.frame;
    let def = standard().fap(fap);
    let dir_face = def
        .and_then(|d| d.direction.vector())
        .ok_or_else(|| format!("FAP {fap} has no direction along an axis in the standard table"))?;
    let dir = f.dir_to_world(dir_face);
    let unit = model.fapu.get(entry.fapu);
    let law = AngleLaw::new(origin, axis, fp, dir, unit).ok_or_else(|| {
        format!(
            "FAP {fap}: the FP lies on the rotation axis, or its arc cannot move it {dir_face:?}"
        )
    })?;
    // The FP must be able to travel a fair part of the range along its arc; an axis straight
    // above or below it (jaw corners placed on the front of a flat face) cannot move it so.
    let reach = law.reachable();
    let range = entry.range;
    let short = |r: i32, reach: f64| r != 0 && reach / f64::from(r) < 0.25;
    if short(range[1], reach.1) || short(range[0], reach.0) {
        let off = fp - origin;
        let perp = off - axis.normalize() * off.dot(axis.normalize());
        return Err(format!(
            "FAP {fap}: turning about its axis cannot move the FP {} over its range [{}, {}] \
             (it would stop between F = {:.0} and {:.0}): the FP is {:.3} {} the axis and {:.3} {} it; \
             the axis must lie behind the FP (for the jaw, 2.13 and 2.14 are the jaw angles below \
             the ears, well behind the chin)",
            standard().fap(fap).map_or("", |d| d.direction.word()),
            range[0],
            range[1],
            reach.0.clamp(f64::from(range[0]), 0.0),
            reach.1.clamp(0.0, f64::from(range[1])),
            perp.dot(f.z).abs(),
            if perp.dot(f.z) >= 0.0 {
                "in front of"
            } else {
                "behind"
            },
            perp.dot(f.y).abs(),
            if perp.dot(f.y) >= 0.0 {
                "above"
            } else {
                "below"
            },
        ));
    }
    let scene = &model.scene;
    let mut group: Vec<GroupVertex> = Vec::new();
    let push = |mesh: MeshId, vertex: u32, weight: f64, group: &mut Vec<GroupVertex>| {
        let Some(m) = scene.meshes.get(mesh.0 as usize) else {
            return;
        };
        let Some(p) = m.positions.get(vertex as usize) else {
            return;
        };
        if weight <= 0.0 || weight.is_nan() {
            return;
        }
        let world = scene.mesh_world_matrix(mesh).transform_point3(*p);
        let max_error = clearance.map_or(f64::INFINITY, |s| eyelid_clearance(world, &s));
        group.push(GroupVertex {
            mesh,
            vertex,
            world,
            weight: weight.min(1.0),
            max_error,
        });
    };
    // Skin on the far side of the axis from the FP (the back of the head, behind the jaw
    // hinge) would swing the opposite way: it fades out as its offset from the axis turns away
    // from the FP's, and stays still beyond a right angle.
    let unit_axis = axis.normalize();
    let perp = |p: DVec3| {
        let o = p - origin;
        o - unit_axis * o.dot(unit_axis)
    };
    let fp_dir = perp(fp).normalize_or_zero();
    let mut behind = 0usize;
    for v in skin {
        let Some(p) = scene
            .meshes
            .get(v.mesh.0 as usize)
            .and_then(|m| m.positions.get(v.vertex as usize))
        else {
            continue;
        };
        let world = scene.mesh_world_matrix(v.mesh).transform_point3(*p);
        let c = perp(world).normalize_or_zero().dot(fp_dir);
        let side = if c >= 0.5 {
            1.0
        } else if c <= 0.0 {
            0.0
        } else {
            let t = c / 0.5;
            t * t * (3.0 - 2.0 * t)
        };
        if side < 1.0 && v.weight > 0.0 {
            behind += 1;
        }
        push(v.mesh, v.vertex, v.weight * side, &mut group);
    }
    if behind > 0 {
        notes.push(format!(
            "FAP {fap}: {behind} region vertices lie more than 60° round the axis from the FP (behind the hinge); their weight fades to 0 there"
        ));
    }
    let spec = entry.rotate.as_ref();
    let mut rigid_meshes: Vec<MeshId> = Vec::new();
    for role in spec.map(|s| s.rigid.as_slice()).unwrap_or(&[]) {
        match model.role(&Role::from_key(role)) {
            Some(o) => rigid_meshes.extend(o.meshes.iter().copied()),
            None => notes.push(format!(
                "FAP {fap}: the model has no `{role}` object to move rigidly"
            )),
        }
    }
    for m in &rigid_meshes {
        let n = scene
            .meshes
            .get(m.0 as usize)
            .map_or(0, |x| x.positions.len());
        for v in 0..n as u32 {
            push(*m, v, 1.0, &mut group);
        }
    }
    // The lower part of the mouth cavity: below the plane through the axis and the mouth line.
    let mouth = match (model.fp(FpId::new(2, 2)), model.fp(FpId::new(2, 3))) {
        (Some(a), Some(b)) => Some((a + b) * 0.5),
        (Some(a), None) | (None, Some(a)) => Some(a),
        _ => None,
    };
    for role in spec.map(|s| s.lower_part.as_slice()).unwrap_or(&[]) {
        let Some(o) = model.role(&Role::from_key(role)) else {
            notes.push(format!("FAP {fap}: the model has no `{role}` object"));
            continue;
        };
        let Some(mouth) = mouth else {
            notes.push(format!(
                "FAP {fap}: neither 2.2 nor 2.3 is given, so the lower part of `{}` is unknown and it stays",
                o.name
            ));
            continue;
        };
        // Normal of the plane, pointing up (away from the chin side).
        let to_mouth = mouth - origin;
        let mut n = axis.cross(to_mouth).try_normalize().unwrap_or(f.y);
        if n.dot(f.y) < 0.0 {
            n = -n;
        }
        let band = 0.25 * model.fapu.mns * 1024.0;
        for m in &o.meshes {
            let Some(mesh) = scene.meshes.get(m.0 as usize) else {
                continue;
            };
            let w = scene.mesh_world_matrix(*m);
            for (v, p) in mesh.positions.iter().enumerate() {
                let h = (w.transform_point3(*p) - mouth).dot(n);
                let weight = if h <= 0.0 {
                    1.0
                } else if band > 0.0 && h < band {
                    let t = h / band;
                    1.0 - t * t * (3.0 - 2.0 * t)
                } else {
                    0.0
                };
                push(*m, v as u32, weight, &mut group);
            }
        }
    }
    // A vertex listed twice (skin region and a rigid object sharing a mesh) keeps its largest weight.
    group.sort_by(|a, b| {
        (a.mesh, a.vertex)
            .cmp(&(b.mesh, b.vertex))
            .then(b.weight.total_cmp(&a.weight))
    });
    group.dedup_by_key(|g| (g.mesh, g.vertex));
    if group.is_empty() {
        return Err(format!("FAP {fap}: the region holds no vertex to turn"));
    }
    let mut rotation = Rotation {
        origin,
        axis: axis.normalize(),
        law,
        group,
    };
    let skin_meshes: Vec<MeshId> = {
        let mut m: Vec<MeshId> = skin
            .iter()
            .map(|v| v.mesh)
            .filter(|m| !rigid_meshes.contains(m))
            .collect();
        m.sort();
        m.dedup();
        m
    };
    let (limited, worst) = guard_folds(model, &mut rotation, &skin_meshes, fp, range);
    if limited > 0 {
        notes.push(format!(
            "FAP {fap}: {limited} weights lowered {}",
            crate::fold::compression_note(worst, "skin triangle", "group")
        ));
    }
    let extent = range[0].unsigned_abs().max(range[1].unsigned_abs()) as f64 * unit;
    let tolerance = entry.tolerance * extent;
    let mut b = choose_borders_with_reach(&rotation, range, tolerance, reach);
    if (range[1] as f64) > reach.1 || (range[0] as f64) < reach.0 {
        notes.push(format!(
            "FAP {fap}: its FP can move along the arc only between F = {:.0} and {:.0}; beyond, the angle stays at the arc's end",
            reach.0.max(range[0] as f64),
            reach.1.min(range[1] as f64)
        ));
    }
    b.borders.dedup();
    if b.borders.len() < 2 {
        return Err(format!(
            "FAP {fap}: the range [{}, {}] holds no interval to build a table on",
            range[0], range[1]
        ));
    }
    let meshes = tables(scene, &rotation, &b.borders);
    Ok(RotateOutput {
        meshes,
        borders: b.borders,
        tolerance,
        max_error: b.max_error,
        reachable: reach,
        rotation,
        notes,
    })
}

/// [`choose_borders`], with the amplitudes where the FP reaches the end of its arc (a kink in
/// the path) made borders from the start.
fn choose_borders_with_reach(
    rot: &Rotation,
    range: [i32; 2],
    tolerance: f64,
    reach: (f64, f64),
) -> Borders {
    let mut b = choose_borders(rot, range, tolerance);
    let kinks: Vec<i32> = [reach.0.ceil(), reach.1.floor()]
        .iter()
        .filter(|k| k.is_finite() && **k > range[0] as f64 && **k < range[1] as f64)
        .map(|k| *k as i32)
        .collect();
    if kinks.is_empty() {
        return b;
    }
    // Re-run with the kinks as fixed borders: split each side separately and merge.
    let mut fixed: Vec<i32> = vec![range[0].min(0), 0, range[1].max(0)];
    fixed.extend(kinks);
    fixed.sort_unstable();
    fixed.dedup();
    let mut all: Vec<i32> = Vec::new();
    let mut max_error = 0.0_f64;
    for w in fixed.windows(2) {
        let sub = choose_borders_by(
            |f| rot.displacements(f),
            &bounds_of(rot, tolerance),
            [w[0], w[1]],
        );
        max_error = max_error.max(sub.max_error);
        all.extend(sub.borders.iter().filter(|x| **x >= w[0] && **x <= w[1]));
    }
    all.sort_unstable();
    all.dedup();
    b.borders = all;
    b.max_error = max_error;
    b
}

/// Applies [`limit_rotation_weights`] to the skin of a rotation: every group vertex of
/// `skin_meshes` but the one at the FP may lower its weight; rigid objects keep theirs.
/// Members whose weight falls to 0 leave the group. Returns how many weights changed and the
/// worst compression (`1 − g`, [`turned_orientation`]) of a skin triangle at the range ends,
/// sheets aside.
fn guard_folds(
    model: &FaceModel,
    rot: &mut Rotation,
    skin_meshes: &[MeshId],
    fp: DVec3,
    range: [i32; 2],
) -> (usize, f64) {
    let ends: Vec<f64> = range
        .iter()
        .filter(|f| **f != 0)
        .map(|f| f64::from(*f))
        .collect();
    let ctx = crate::context::Context::new(model);
    let fp_row = rot
        .group
        .iter()
        .enumerate()
        .filter(|(_, g)| skin_meshes.contains(&g.mesh))
        .min_by(|a, b| {
            a.1.world
                .distance_squared(fp)
                .total_cmp(&b.1.world.distance_squared(fp))
        })
        .map(|(i, _)| i);
    let before: Vec<f64> = rot.group.iter().map(|g| g.weight).collect();
    let mut worst = 0.0f64;
    let thetas: Vec<f64> = ends.iter().map(|f| rot.law.theta(*f)).collect();
    for &m in skin_meshes {
        let Some(g) = ctx.mesh(m) else { continue };
        let mut row = vec![usize::MAX; g.world.len()];
        let mut free = vec![false; rot.group.len()];
        for (i, v) in rot.group.iter().enumerate() {
            if v.mesh == m
                && let Some(r) = row.get_mut(v.vertex as usize)
            {
                *r = i;
                free[i] = Some(i) != fp_row;
            }
        }
        // Triangles with a corner outside the group get that corner as a still member of
        // weight 0: an extra row that is not free.
        let skip = ctx.guard_openings(m);
        // The sheets' triangles are guarded too, but only against turning over.
        let openings = ctx.openings(m);
        let mut sheet: Vec<bool> = Vec::new();
        let mut extra: Vec<GroupVertex> = Vec::new();
        let base = rot.group.len();
        let mut tris = Vec::new();
        for (t, tri) in g.triangles.iter().enumerate() {
            if skip.contains(&(t as u32)) || !tri.iter().any(|&v| row[v as usize] != usize::MAX) {
                continue;
            }
            let idx = tri.map(|v| {
                let v = v as usize;
                if row[v] == usize::MAX {
                    row[v] = base + extra.len();
                    extra.push(GroupVertex {
                        mesh: m,
                        vertex: v as u32,
                        world: g.world[v],
                        weight: 0.0,
                        max_error: f64::INFINITY,
                    });
                }
                row[v]
            });
            tris.push(idx);
            sheet.push(openings.contains(&(t as u32)));
        }
        rot.group.extend(extra);
        free.resize(rot.group.len(), false);
        let unguarded: Vec<f64> = rot.group.iter().map(|g| g.weight).collect();
        // Folds counted along the range, not only at its ends.
        let probes: Vec<f64> = ends
            .iter()
            .flat_map(|f| [0.25, 0.5, 0.75, 1.0].map(|k| k * f))
            .collect();
        let census = |rot: &Rotation| -> Vec<usize> {
            probes
                .iter()
                .map(|f| turned_over(rot, &tris, &[*f]))
                .collect()
        };
        let restore = |rot: &mut Rotation, weights: &[f64]| {
            for (g, w) in rot.group.iter_mut().zip(weights) {
                g.weight = *w;
            }
        };
        let guard = |rot: &mut Rotation| {
            limit_rotation_weights(
                rot,
                &tris,
                &free,
                &ends,
                crate::fold::MAX_COMPRESSION,
                &sheet,
            )
        };
        let folded = census(rot);
        guard(rot);
        // Where the limit cannot be met everywhere (a lid rolled far up its arc), the rounds
        // end between conflicting triangles, which may turn over a triangle that was not.
        // Keep their result only when no amplitude folds more than before.
        let now = census(rot);
        if now.iter().zip(&folded).any(|(n, b)| n > b) {
            restore(rot, &unguarded);
        } else {
            // The guard's projection lowers the weights of the triangles it corrects, vertex by
            // vertex, and can leave a ridge (a column of vertices whose left and right
            // corrections cancel) that turns a chin or a lip into a V. A rotated group is one
            // body: flatten such ridges, keeping the result only where it folds no more.
            let guarded: Vec<f64> = rot.group.iter().map(|g| g.weight).collect();
            flatten_ridges(rot, &tris, &free, RIDGE_ROUNDS);
            guard(rot);
            if census(rot).iter().zip(&now).any(|(n, b)| n > b) {
                restore(rot, &guarded);
            }
        }
        for (t, _) in tris.iter().zip(&sheet).filter(|(_, s)| !**s) {
            let (p, w) = (
                t.map(|v| rot.group[v].world),
                t.map(|v| rot.group[v].weight),
            );
            for &theta in &thetas {
                if let Some((g, _)) = turned_orientation(rot.origin, rot.axis, p, w, theta) {
                    worst = worst.max(1.0 - g);
                }
            }
        }
        rot.group.truncate(base);
    }
    let changed = rot
        .group
        .iter()
        .zip(&before)
        .filter(|(g, b)| g.weight != **b)
        .count();
    rot.group.retain(|g| g.weight > 0.0);
    (changed, worst)
}

/// Rounds of [`flatten_ridges`] after the rotation fold guard.
pub const RIDGE_ROUNDS: usize = 8;

/// The compression the rotation guard lets a triangle of a sheet reach (the triangles with
/// inner vertices that close an eye or the mouth, [`crate::opening`]): one lid closing onto
/// the other squashes the sheet between them flat by design, and the membrane moves its inner
/// vertices anyway; it must only not turn over. Held to the skin's limit, the sheet's triangles
/// could not settle and the guard lowered the weights beside a lid's FP until the FP's own
/// triangles turned (the 30k bench face, FAPs 19/20 at F = 1080: 2 triangles, least
/// orientation −0.22; 0.44 with this limit).
pub const SHEET_COMPRESSION: f64 = 0.95;

/// Lowers every `free` group weight that stands above the mean of its neighbours (by the
/// edges of `triangles`, group indices) to that mean, `rounds` times (Jacobi). A weight field
/// that the fold guard left smooth does not change much; a ridge one vertex wide (a vertex far
/// above its neighbours) comes down to them. Weights only decrease; lowering one can still
/// steepen the field towards a lower neighbour, so the caller applies the fold limit again and
/// keeps the result only where it folds no more.
pub fn flatten_ridges(rot: &mut Rotation, triangles: &[[usize; 3]], free: &[bool], rounds: usize) {
    let n = rot.group.len();
    let mut nb: Vec<Vec<usize>> = vec![Vec::new(); n];
    for t in triangles {
        if t.iter().any(|&v| v >= n) {
            continue;
        }
        for k in 0..3 {
            let (a, b) = (t[k], t[(k + 1) % 3]);
            nb[a].push(b);
            nb[b].push(a);
        }
    }
    for list in &mut nb {
        list.sort_unstable();
        list.dedup();
    }
    for _ in 0..rounds {
        let w: Vec<f64> = rot.group.iter().map(|g| g.weight).collect();
        for i in 0..n {
            if !free.get(i).copied().unwrap_or(false) || nb[i].is_empty() {
                continue;
            }
            let mean = nb[i].iter().map(|&j| w[j]).sum::<f64>() / nb[i].len() as f64;
            if mean < w[i] {
                rot.group[i].weight = mean;
            }
        }
    }
}

/// How many of `triangles` (group indices) turn over at some amplitude of `ends`.
fn turned_over(rot: &Rotation, triangles: &[[usize; 3]], ends: &[f64]) -> usize {
    let at: Vec<Vec<DVec3>> = ends
        .iter()
        .map(|f| {
            let theta = rot.law.theta(*f);
            rot.group
                .iter()
                .map(|v| {
                    let q = DQuat::from_axis_angle(rot.axis, v.weight * theta);
                    rot.origin + q * (v.world - rot.origin)
                })
                .collect()
        })
        .collect();
    triangles
        .iter()
        .filter(|t| {
            let p0 = t.map(|v| rot.group[v].world);
            let n0 = (p0[1] - p0[0]).cross(p0[2] - p0[0]);
            at.iter().any(|p| {
                let p1 = t.map(|v| p[v]);
                n0.dot((p1[1] - p1[0]).cross(p1[2] - p1[0])) <= 0.0
            })
        })
        .count()
}

/// The fold guard of a rotation: lowers the weights of `free` group members until no
/// triangle of `triangles` (group vertex indices of one mesh, triangles closing an opening
/// left out) is compressed beyond `limit` at either of the `ends` (amplitudes).
///
/// A translated group's triangle keeps its orientation while `1 + D·∇w > 0`
/// ([`crate::fold`]); a rotated one moves each corner along its own arc, so the same measure is
/// taken on the exact turned positions, relative to the triangle's own mean turn:
/// `g = (R(w̄θ)·n)·n′ / |n|²`, n the neutral normal, n′ the moved one, w̄ the corners' mean
/// weight. `g` is 1 for a triangle that turns rigidly, `1 + D·∇w` where the arc is short, and
/// 0 where the triangle stands on edge; the guard keeps `g ≥ 1 − limit`, and
/// `g ≥ 1 − `[`SHEET_COMPRESSION`] for the triangles `sheet` marks (by index in `triangles`;
/// the triangles of a sheet, see there). Violating triangles
/// move their free weights (least norm, along the gradient of `g`) onto the limit, all at once
/// (Jacobi, so a symmetric mesh keeps symmetric weights), round after round on the recomputed
/// positions. Returns the worst compression `1 − g` left.
pub fn limit_rotation_weights(
    rot: &mut Rotation,
    triangles: &[[usize; 3]],
    free: &[bool],
    ends: &[f64],
    limit: f64,
    sheet: &[bool],
) -> f64 {
    let n = rot.group.len();
    let thetas: Vec<f64> = ends.iter().map(|f| rot.law.theta(*f)).collect();
    let kept: Vec<usize> = (0..triangles.len())
        .filter(|&i| {
            let t = triangles[i];
            t.iter().all(|&v| v < n) && t.iter().any(|&v| free.get(v) == Some(&true))
        })
        .collect();
    let tris: Vec<[usize; 3]> = kept.iter().map(|&i| triangles[i]).collect();
    let limits: Vec<f64> = kept
        .iter()
        .map(|&i| {
            if sheet.get(i) == Some(&true) {
                SHEET_COMPRESSION
            } else {
                limit
            }
        })
        .collect();
    let neutral: Vec<[DVec3; 3]> = tris.iter().map(|t| t.map(|v| rot.group[v].world)).collect();
    let (origin, axis) = (rot.origin, rot.axis);
    let mut weights: Vec<f64> = rot.group.iter().map(|g| g.weight).collect();
    crate::projection::run(
        &tris,
        &mut weights,
        (0.0, 1.0),
        Some(crate::projection::STALL_ROUNDS),
        |i, w, pushes| {
            let t = &tris[i];
            let w = t.map(|v| w[v]);
            let limit = limits[i];
            let target = 1.0 - limit * 0.98;
            let mut verdict = Verdict::default();
            for &theta in &thetas {
                let Some((g, s)) = turned_orientation(origin, axis, neutral[i], w, theta) else {
                    continue;
                };
                if g >= 1.0 - limit {
                    continue;
                }
                verdict.violated = true;
                verdict.flipped |= g <= 0.0;
                verdict.excess = verdict.excess.max(1.0 - limit - g);
                let denom: f64 = (0..3).filter(|&k| free[t[k]]).map(|k| s[k] * s[k]).sum();
                if denom.is_nan() || denom <= 0.0 {
                    continue;
                }
                let need = target - g;
                for k in 0..3 {
                    if free[t[k]] {
                        pushes.push(t[k], need * s[k] / denom);
                    }
                }
            }
            verdict
        },
    );
    for (g, w) in rot.group.iter_mut().zip(&weights) {
        g.weight = *w;
    }
    let mut worst = 0.0f64;
    for (i, t) in tris.iter().enumerate() {
        let w = t.map(|v| weights[v]);
        for &theta in &thetas {
            if let Some((g, _)) = turned_orientation(origin, axis, neutral[i], w, theta) {
                worst = worst.max(1.0 - g);
            }
        }
    }
    worst
}

/// A rotated triangle's orientation relative to its mean turn, `g = (R(w̄θ)·n)·n′ / |n|²`,
/// and its derivatives by the corners' weights; `None` for a degenerate triangle.
fn turned_orientation(
    origin: DVec3,
    axis: DVec3,
    p0: [DVec3; 3],
    w: [f64; 3],
    theta: f64,
) -> Option<(f64, [f64; 3])> {
    let n0 = (p0[1] - p0[0]).cross(p0[2] - p0[0]);
    let nn = n0.length_squared();
    if nn.is_nan() || nn <= 0.0 {
        return None;
    }
    let turned = |k: usize| {
        let q = DQuat::from_axis_angle(axis, w[k] * theta);
        origin + q * (p0[k] - origin)
    };
    let p1 = [turned(0), turned(1), turned(2)];
    let mean = (w[0] + w[1] + w[2]) / 3.0;
    let r0 = DQuat::from_axis_angle(axis, mean * theta) * n0;
    let n1 = (p1[1] - p1[0]).cross(p1[2] - p1[0]);
    let g = r0.dot(n1) / nn;
    // d n′ / d w_k = t_k × (p′_{k+1} − p′_{k+2}), t_k the corner's arc tangent.
    let s: [f64; 3] = [0, 1, 2].map(|k| {
        let tk = axis.cross(p1[k] - origin) * theta;
        r0.dot(tk.cross(p1[(k + 1) % 3] - p1[(k + 2) % 3])) / nn
    });
    Some((g, s))
}

#[cfg(test)]
mod tests {
    use super::*;

    /// A strip in the plane z = 0 (x in {0, 1}, y from −1 to 0 in steps of 0.05), turning about
    /// the x axis through (0, 0, −1): the row y = 0 (the FP's) moves down into the rows below.
    fn strip() -> (Vec<GroupVertex>, Vec<[usize; 3]>) {
        let rows = 21;
        let mut group = Vec::new();
        for j in 0..rows {
            for i in 0..2 {
                let y = -(j as f64) * 0.05;
                // Full weight at the top row, falling to 0 within one row: far too steep.
                let weight = (1.0 + y / 0.05).max(0.0);
                group.push(GroupVertex {
                    mesh: MeshId(0),
                    vertex: (j * 2 + i) as u32,
                    world: DVec3::new(i as f64, y, 0.0),
                    weight,
                    max_error: f64::INFINITY,
                });
            }
        }
        let mut tris = Vec::new();
        for j in 0..rows - 1 {
            let (a, b, c, d) = (2 * j, 2 * j + 1, 2 * j + 2, 2 * j + 3);
            tris.push([a, b, d]);
            tris.push([a, d, c]);
        }
        (group, tris)
    }

    /// [`strip`] turning about the x axis through (0, 0, −1), and which of its vertices may
    /// change weight (all but the FP row).
    fn turning_strip() -> (Rotation, Vec<[usize; 3]>, Vec<bool>) {
        let (group, tris) = strip();
        let origin = DVec3::new(0.0, 0.0, -1.0);
        let law = AngleLaw::new(origin, DVec3::X, DVec3::ZERO, -DVec3::Y, 0.001).unwrap();
        let free: Vec<bool> = group.iter().map(|g| g.world.y < 0.0).collect();
        let rot = Rotation {
            origin,
            axis: DVec3::X,
            law,
            group,
        };
        (rot, tris, free)
    }

    #[test]
    fn the_rotation_guard_unfolds_a_steep_falloff_and_keeps_the_fp() {
        let (mut rot, tris, free) = turning_strip();
        // The FP row moves 0.2 down at F = 200, four rows past the still ones.
        let ends = [200.0];
        assert!(turned_over(&rot, &tris, &ends) > 0);
        let left = limit_rotation_weights(&mut rot, &tris, &free, &ends, 0.35, &[]);
        assert!(left <= 0.35 + 1e-6, "{left}");
        assert_eq!(turned_over(&rot, &tris, &ends), 0);
        for g in &rot.group {
            if g.world.y == 0.0 {
                assert_eq!(g.weight, 1.0, "the FP row keeps its weight");
            }
            assert!((0.0..=1.0).contains(&g.weight));
        }
        // The falloff is stretched downwards, not removed: the last row stays still.
        assert!(
            rot.group
                .iter()
                .filter(|g| g.world.y < -0.99)
                .all(|g| g.weight < 0.05)
        );
    }

    #[test]
    fn a_sheets_triangles_may_be_squashed_but_not_turned() {
        let (mut rot, tris, free) = turning_strip();
        let ends = [200.0];
        // The band under the FP row is a sheet.
        let sheet: Vec<bool> = (0..tris.len()).map(|i| i < 2).collect();
        limit_rotation_weights(&mut rot, &tris, &free, &ends, 0.35, &sheet);
        assert_eq!(turned_over(&rot, &tris, &ends), 0);
        let theta = rot.law.theta(ends[0]);
        let compression = |t: &[usize; 3]| {
            let p0 = t.map(|v| rot.group[v].world);
            let w = t.map(|v| rot.group[v].weight);
            1.0 - turned_orientation(rot.origin, rot.axis, p0, w, theta)
                .unwrap()
                .0
        };
        let squashed = compression(&tris[0]).max(compression(&tris[1]));
        assert!(
            squashed > 0.35 && squashed <= SHEET_COMPRESSION + 1e-6,
            "the sheet is squashed past the skin's limit, within its own: {squashed}"
        );
        for t in &tris[2..] {
            assert!(compression(t) <= 0.35 + 1e-6, "{}", compression(t));
        }
    }

    #[test]
    fn flatten_ridges_lowers_a_one_vertex_ridge_and_raises_nothing() {
        // A 5 × 5 grid of weight 0.5 with a ridge of weight 1 down its middle column.
        let n = 5;
        let mut group = Vec::new();
        for j in 0..n {
            for i in 0..n {
                group.push(GroupVertex {
                    mesh: MeshId(0),
                    vertex: (j * n + i) as u32,
                    world: DVec3::new(i as f64, -(j as f64), 0.0),
                    weight: if i == 2 { 1.0 } else { 0.5 },
                    max_error: f64::INFINITY,
                });
            }
        }
        let mut tris = Vec::new();
        for j in 0..n - 1 {
            for i in 0..n - 1 {
                let (a, b, c, d) = (
                    j * n + i,
                    j * n + i + 1,
                    (j + 1) * n + i,
                    (j + 1) * n + i + 1,
                );
                tris.push([a, b, d]);
                tris.push([a, d, c]);
            }
        }
        let origin = DVec3::new(0.0, 0.0, -1.0);
        let law = AngleLaw::new(origin, DVec3::X, DVec3::ZERO, -DVec3::Y, 0.001).unwrap();
        let mut rot = Rotation {
            origin,
            axis: DVec3::X,
            law,
            group,
        };
        // The FP (top of the ridge) is not free and keeps its weight.
        let free: Vec<bool> = (0..n * n).map(|k| k != 2).collect();
        let before: Vec<f64> = rot.group.iter().map(|g| g.weight).collect();
        flatten_ridges(&mut rot, &tris, &free, 8);
        assert_eq!(rot.group[2].weight, 1.0);
        for (g, b) in rot.group.iter().zip(&before) {
            assert!(g.weight <= *b, "a weight rose: {b} -> {}", g.weight);
        }
        // Below the FP the ridge comes most of the way down to its sides.
        let mid = rot.group[2 * n + 2].weight;
        assert!(mid < 0.75, "{mid}");
        // A flat field does not change.
        for g in rot.group.iter_mut() {
            g.weight = 0.5;
        }
        flatten_ridges(&mut rot, &tris, &free, 8);
        assert!(rot.group.iter().all(|g| g.weight == 0.5));
    }
}
