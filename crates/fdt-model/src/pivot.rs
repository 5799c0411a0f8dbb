//! Pivots of rigid movements: eyeball centres from fitted spheres, and the pivot Transforms the
//! compiled scene gets where the input has no Transform with the right centre.
//!
//! (The compile dispatcher calls [`eyeball_pivot`] and collects the
//! [`PivotTransform`]s the object-transform modeler asks for; the writers apply them with
//! [`insert_pivots`].)
//!
//! The eyeball centre is the centre of an algebraic least-squares sphere fitted to the eye mesh
//! (refined geometrically, outliers such as a bulging cornea dropped). A model without eyeballs
//! (a scan, the MediaPipe mesh) still has eyelids that lie on the eyeball: a sphere fitted to the
//! eyelid region of the skin gives the centre; when that patch is too flat to fix a radius, the
//! radius is taken from the anatomical ratio to the eye separation and only the centre is fitted.

use fdt_scene::{MeshId, Node, NodeId, NodeKind, Scene, TransformFields};
use fdt_semantics::{FaceModel, FpId, Role};
use glam::{DMat4, DVec3};

/// A sphere.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Sphere {
    /// Centre, in the coordinates of the points it was fitted to.
    pub centre: DVec3,
    /// Radius.
    pub radius: f64,
    /// Root-mean-square distance of the fitted points from the sphere.
    pub rms: f64,
}

/// Why a sphere could not be fitted.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum FitError {
    /// Fewer than four points.
    #[error("a sphere needs at least 4 points, got {0}")]
    TooFewPoints(usize),
    /// The points are (nearly) coplanar or collinear, so no sphere is determined.
    #[error("the points are (nearly) coplanar: no sphere is determined by them")]
    Degenerate,
    /// A coordinate is NaN or infinite.
    #[error("a point has a non-finite coordinate")]
    NonFinite,
}

/// Algebraic least-squares sphere fit: minimises Σ(|p|² − 2c·p − k)² (linear in c and k, with
/// r² = k + |c|²), on points centred at their mean for conditioning.
///
/// ```
/// use fdt_model::pivot::fit_sphere_algebraic;
/// use glam::DVec3;
/// let c = DVec3::new(1.0, 2.0, 3.0);
/// let pts: Vec<DVec3> = [DVec3::X, -DVec3::X, DVec3::Y, -DVec3::Y, DVec3::Z, -DVec3::Z]
///     .iter().map(|d| c + *d * 2.0).collect();
/// let s = fit_sphere_algebraic(&pts).unwrap();
/// assert!((s.centre - c).length() < 1e-12 && (s.radius - 2.0).abs() < 1e-12);
/// ```
pub fn fit_sphere_algebraic(points: &[DVec3]) -> Result<Sphere, FitError> {
    if points.len() < 4 {
        return Err(FitError::TooFewPoints(points.len()));
    }
    if points.iter().any(|p| !p.is_finite()) {
        return Err(FitError::NonFinite);
    }
    let mean = points.iter().copied().sum::<DVec3>() / points.len() as f64;
    let scale = points
        .iter()
        .map(|p| (*p - mean).length())
        .fold(0.0_f64, f64::max);
    if scale <= f64::MIN_POSITIVE {
        return Err(FitError::Degenerate);
    }
    // Normal equations of rows [2q, 1]·[c, k] = |q|², q scaled to unit size.
    let mut a = [[0.0_f64; 4]; 4];
    let mut b = [0.0_f64; 4];
    for p in points {
        let q = (*p - mean) / scale;
        let row = [2.0 * q.x, 2.0 * q.y, 2.0 * q.z, 1.0];
        let rhs = q.length_squared();
        for i in 0..4 {
            for j in 0..4 {
                a[i][j] += row[i] * row[j];
            }
            b[i] += row[i] * rhs;
        }
    }
    let x = solve4(a, b).ok_or(FitError::Degenerate)?;
    let c = DVec3::new(x[0], x[1], x[2]);
    let r2 = x[3] + c.length_squared();
    if r2 <= 0.0 || !r2.is_finite() {
        return Err(FitError::Degenerate);
    }
    let centre = mean + c * scale;
    let radius = r2.sqrt() * scale;
    // A near-flat point set gives a huge sphere: call it degenerate rather than return it.
    if radius > 1e6 * scale {
        return Err(FitError::Degenerate);
    }
    Ok(Sphere {
        centre,
        radius,
        rms: rms(points, centre, radius),
    })
}

/// Geometric refinement (Gauss–Newton on Σ(|p − c| − r)²) from a starting sphere; `fixed_radius`
/// keeps r and moves only the centre.
pub fn refine_sphere(points: &[DVec3], start: Sphere, fixed_radius: bool) -> Sphere {
    let mut c = start.centre;
    let mut r = start.radius;
    for _ in 0..50 {
        let n = if fixed_radius { 3 } else { 4 };
        let mut a = [[0.0_f64; 4]; 4];
        let mut g = [0.0_f64; 4];
        for p in points {
            let d = *p - c;
            let len = d.length();
            if len <= f64::MIN_POSITIVE {
                continue;
            }
            let u = d / len;
            // residual e = |p − c| − r; de/dc = −u, de/dr = −1.
            let e = len - r;
            let jrow = [-u.x, -u.y, -u.z, -1.0];
            for i in 0..n {
                for j in 0..n {
                    a[i][j] += jrow[i] * jrow[j];
                }
                g[i] += jrow[i] * e;
            }
        }
        if fixed_radius {
            a[3][3] = 1.0;
            g[3] = 0.0;
        }
        let Some(step) = solve4(a, g) else { break };
        c -= DVec3::new(step[0], step[1], step[2]);
        r -= step[3];
        if DVec3::new(step[0], step[1], step[2]).length() + step[3].abs() < 1e-13 * r.abs().max(1.0)
        {
            break;
        }
    }
    if !c.is_finite() || r <= 0.0 || r.is_nan() {
        return start;
    }
    Sphere {
        centre: c,
        radius: r,
        rms: rms(points, c, r),
    }
}

/// Robust fit: algebraic fit, geometric refinement, then twice drop the points farther than three
/// times the median distance from the sphere (a cornea, an iris disc) and refit.
pub fn fit_sphere_robust(points: &[DVec3]) -> Result<Sphere, FitError> {
    let mut s = refine_sphere(points, fit_sphere_algebraic(points)?, false);
    let mut kept: Vec<DVec3> = points.to_vec();
    for _ in 0..2 {
        let mut dev: Vec<f64> = kept
            .iter()
            .map(|p| ((*p - s.centre).length() - s.radius).abs())
            .collect();
        dev.sort_by(f64::total_cmp);
        let median = dev[dev.len() / 2];
        let limit = (3.0 * median).max(1e-9 * s.radius);
        let inliers: Vec<DVec3> = kept
            .iter()
            .copied()
            .filter(|p| ((*p - s.centre).length() - s.radius).abs() <= limit)
            .collect();
        if inliers.len() == kept.len() || inliers.len() < 8 {
            break;
        }
        match fit_sphere_algebraic(&inliers) {
            Ok(f) => s = refine_sphere(&inliers, f, false),
            Err(_) => break,
        }
        kept = inliers;
    }
    Ok(s)
}

fn rms(points: &[DVec3], c: DVec3, r: f64) -> f64 {
    let sum: f64 = points.iter().map(|p| ((*p - c).length() - r).powi(2)).sum();
    (sum / points.len().max(1) as f64).sqrt()
}

/// Solves a 4×4 system by Gaussian elimination with partial pivoting; `None` when singular.
fn solve4(mut a: [[f64; 4]; 4], mut b: [f64; 4]) -> Option<[f64; 4]> {
    let norm = a
        .iter()
        .flat_map(|r| r.iter())
        .fold(0.0_f64, |m, v| m.max(v.abs()));
    if norm <= 0.0 || !norm.is_finite() {
        return None;
    }
    for col in 0..4 {
        let piv = (col..4).max_by(|&i, &j| a[i][col].abs().total_cmp(&a[j][col].abs()))?;
        if a[piv][col].abs() <= 1e-12 * norm {
            return None;
        }
        a.swap(col, piv);
        b.swap(col, piv);
        let pivot_row = a[col];
        for row in col + 1..4 {
            let f = a[row][col] / pivot_row[col];
            for (x, p) in a[row].iter_mut().zip(pivot_row.iter()).skip(col) {
                *x -= f * p;
            }
            b[row] -= f * b[col];
        }
    }
    let mut x = [0.0; 4];
    for row in (0..4).rev() {
        let mut s = b[row];
        for k in row + 1..4 {
            s -= a[row][k] * x[k];
        }
        x[row] = s / a[row][row];
    }
    x.iter().all(|v| v.is_finite()).then_some(x)
}

/// The face's left or right side (the face's own left is +x).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash, PartialOrd, Ord)]
pub enum Side {
    /// The face's own left (+x).
    Left,
    /// The face's own right.
    Right,
}

impl Side {
    /// The eye role of this side.
    pub fn eye_role(self) -> Role {
        match self {
            Side::Left => Role::LeftEye,
            Side::Right => Role::RightEye,
        }
    }
    /// The pupil role of this side.
    pub fn pupil_role(self) -> Role {
        match self {
            Side::Left => Role::LeftPupil,
            Side::Right => Role::RightPupil,
        }
    }
    /// The pupil feature point (3.5 left, 3.6 right).
    pub fn pupil_fp(self) -> FpId {
        self.eye_fp(5)
    }
    /// The eye feature point `3.n` of this side, given the left eye's index (odd ones are left).
    fn eye_fp(self, left_index: u8) -> FpId {
        match self {
            Side::Left => FpId::new(3, left_index),
            Side::Right => FpId::new(3, left_index + 1),
        }
    }
    /// `"left"` or `"right"`.
    pub fn name(self) -> &'static str {
        match self {
            Side::Left => "left",
            Side::Right => "right",
        }
    }
}

/// Where an eyeball centre came from.
#[derive(Debug, Clone, PartialEq)]
pub enum PivotSource {
    /// A sphere fitted to the vertices of the eye object.
    EyeMesh {
        /// The eye object's name.
        object: String,
        /// Vertices fitted.
        vertices: usize,
    },
    /// A sphere fitted to the skin around the eye opening (the model has no usable eyeball).
    EyelidRegion {
        /// Skin vertices fitted.
        vertices: usize,
        /// True when the patch was too flat and the radius came from the eye separation.
        radius_from_es: bool,
    },
}

/// An eyeball: its sphere in world coordinates and how it was found.
#[derive(Debug, Clone, PartialEq)]
pub struct EyePivot {
    /// Which eye.
    pub side: Side,
    /// The sphere, world coordinates.
    pub sphere: Sphere,
    /// How it was found.
    pub source: PivotSource,
}

/// Why no eyeball centre could be found.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum PivotError {
    /// Neither an eye object nor enough eye feature points.
    #[error("no {side} eye object and no feature points 3.x around the {side} eye to fit one to")]
    NoEye {
        /// Which eye.
        side: &'static str,
    },
    /// The fit failed.
    #[error("no sphere fits the {side} {what}: {err}")]
    Fit {
        /// Which eye.
        side: &'static str,
        /// What was fitted.
        what: &'static str,
        /// Why.
        err: FitError,
    },
    /// A pivot Transform cannot be inserted as asked.
    #[error("pivot Transform `{name}`: {why}")]
    Insert {
        /// The pivot's name.
        name: String,
        /// Why.
        why: String,
    },
}

/// Ratio of the eyeball radius to the eye separation in adults (≈12 mm / ≈63 mm): the prior
/// radius when the eyelid patch is too flat to fix one.
pub const EYEBALL_RADIUS_PER_ES0: f64 = 0.19;

/// World positions of every vertex of the meshes of an object.
pub fn object_world_points(scene: &Scene, meshes: &[MeshId]) -> Vec<DVec3> {
    meshes
        .iter()
        .filter(|m| (m.0 as usize) < scene.meshes.len())
        .flat_map(|m| scene.world_positions(*m))
        .collect()
}

/// The eyeball of one side: a sphere fitted to the eye object when the model has one that is
/// spherical enough, else to the eyelid region of the skin.
pub fn eyeball_pivot(model: &FaceModel, side: Side) -> Result<EyePivot, PivotError> {
    let es0 = model.fapu.es * 1024.0;
    if let Some(eye) = model.role(&side.eye_role()) {
        let pts = object_world_points(&model.scene, &eye.meshes);
        if let Ok(s) = fit_sphere_robust(&pts) {
            // An iris disc or a flat patch is no eyeball: accept only a sphere with a sane size.
            let plausible = es0 <= 0.0 || (s.radius > 0.05 * es0 && s.radius < 0.6 * es0);
            if plausible && s.rms < 0.05 * s.radius {
                return Ok(EyePivot {
                    side,
                    sphere: s,
                    source: PivotSource::EyeMesh {
                        object: eye.name.clone(),
                        vertices: pts.len(),
                    },
                });
            }
        }
    }
    eyelid_sphere(model, side)
}

/// A sphere fitted to the skin vertices of the eyelid region of one eye.
pub fn eyelid_sphere(model: &FaceModel, side: Side) -> Result<EyePivot, PivotError> {
    let pts = eyelid_region_points(model, side)?;
    let es0 = model.fapu.es * 1024.0;
    let prior_r = EYEBALL_RADIUS_PER_ES0 * es0;
    let fitted = fit_sphere_algebraic(&pts).map(|s| refine_sphere(&pts, s, false));
    let plausible =
        |s: &Sphere| prior_r <= 0.0 || (s.radius > 0.6 * prior_r && s.radius < 1.8 * prior_r);
    match fitted {
        Ok(s) if plausible(&s) => Ok(EyePivot {
            side,
            sphere: s,
            source: PivotSource::EyelidRegion {
                vertices: pts.len(),
                radius_from_es: false,
            },
        }),
        _ if prior_r > 0.0 => {
            // Flat patch: fix the radius, fit the centre, starting behind the patch.
            let centroid = pts.iter().copied().sum::<DVec3>() / pts.len() as f64;
            let start = Sphere {
                centre: centroid - model.frame.z * prior_r,
                radius: prior_r,
                rms: 0.0,
            };
            let s = refine_sphere(&pts, start, true);
            Ok(EyePivot {
                side,
                sphere: s,
                source: PivotSource::EyelidRegion {
                    vertices: pts.len(),
                    radius_from_es: true,
                },
            })
        }
        Err(err) => Err(PivotError::Fit {
            side: side.name(),
            what: "eyelid region",
            err,
        }),
        Ok(_) => Err(PivotError::Fit {
            side: side.name(),
            what: "eyelid region",
            err: FitError::Degenerate,
        }),
    }
}

/// Skin vertices (world) around one eye opening: inside the ellipse, in the face's frontal
/// projection, through the eye corners (3.7/3.11 left, 3.8/3.12 right) with the lid FPs' height,
/// and in front of the corners (so that the back of the head is not taken).
pub fn eyelid_region_points(model: &FaceModel, side: Side) -> Result<Vec<DVec3>, PivotError> {
    let f = &model.frame;
    let fp = |i: u8| model.fp(side.eye_fp(i)).map(|p| f.to_face(p));
    let corners = (fp(7), fp(11));
    let lids: Vec<DVec3> = [1, 3, 9, 13].iter().filter_map(|i| fp(*i)).collect();
    let pupil = fp(5);
    let (cx, cy, a, zref) = match (corners, pupil) {
        ((Some(c1), Some(c2)), _) => {
            let mid = (c1 + c2) * 0.5;
            let a = 0.5 * (c1 - c2).truncate().length();
            (mid.x, mid.y, a, mid.z)
        }
        ((_, _), Some(p)) if model.fapu.es > 0.0 => {
            let a = 0.22 * model.fapu.es * 1024.0;
            (p.x, p.y, a, p.z)
        }
        _ => return Err(PivotError::NoEye { side: side.name() }),
    };
    if a <= 0.0 || a.is_nan() {
        return Err(PivotError::NoEye { side: side.name() });
    }
    let half_gap = lids
        .iter()
        .map(|l| (l.y - cy).abs())
        .fold(0.0_f64, f64::max);
    let b = (0.75 * a).max(1.6 * half_gap);
    let Some(skin) = model.role(&Role::Skin) else {
        return Err(PivotError::NoEye { side: side.name() });
    };
    let pts: Vec<DVec3> = object_world_points(&model.scene, &skin.meshes)
        .into_iter()
        .filter(|p| {
            let q = f.to_face(*p);
            let u = (q.x - cx) / a;
            let v = (q.y - cy) / b;
            u * u + v * v <= 1.0 && q.z > zref - 0.5 * a
        })
        .collect();
    if pts.len() < 8 {
        return Err(PivotError::Fit {
            side: side.name(),
            what: "eyelid region",
            err: FitError::TooFewPoints(pts.len()),
        });
    }
    Ok(pts)
}

/// A Transform the compiled scene must get because the input has none with the right pivot.
///
/// Writers insert them in list order, each directly above the nodes it wraps (so a later pivot
/// that wraps the same nodes as an earlier one ends up inside it); [`insert_pivots`] does exactly
/// that on a [`Scene`].
#[derive(Debug, Clone, PartialEq)]
pub struct PivotTransform {
    /// DEF name of the new Transform (unique in the scene).
    pub name: String,
    /// Its `center`, in the coordinates of the wrapped nodes' parent.
    pub center: DVec3,
    /// The nodes it wraps: siblings (same parent, or all roots), in their order there.
    pub wraps: Vec<NodeId>,
    /// Why it is needed, for the build's notes.
    pub reason: String,
}

/// Inserts the pivot Transforms into the scene (see [`PivotTransform`]); returns the new nodes.
/// The scene's geometry is unchanged: a Transform with only a centre is the identity.
pub fn insert_pivots(
    scene: &mut Scene,
    pivots: &[PivotTransform],
) -> Result<Vec<NodeId>, PivotError> {
    let mut out = Vec::with_capacity(pivots.len());
    for pv in pivots {
        let err = |why: &str| PivotError::Insert {
            name: pv.name.clone(),
            why: why.to_string(),
        };
        if pv.wraps.is_empty() {
            return Err(err("it wraps no node"));
        }
        if pv.wraps.iter().any(|n| n.0 as usize >= scene.nodes.len()) {
            return Err(err("it wraps a node that is not in the scene"));
        }
        if scene.find_node(&pv.name).is_some() {
            return Err(err("the scene already has a node of that name"));
        }
        let parent = scene.node(pv.wraps[0]).parent;
        if pv.wraps.iter().any(|n| scene.node(*n).parent != parent) {
            return Err(err("the nodes it wraps are not siblings"));
        }
        let id = NodeId(scene.nodes.len() as u32);
        let siblings: &Vec<NodeId> = match parent {
            Some(p) => &scene.node(p).children,
            None => &scene.roots,
        };
        let first = siblings
            .iter()
            .position(|c| pv.wraps.contains(c))
            .ok_or_else(|| err("a wrapped node is missing from its parent's children"))?;
        let children: Vec<NodeId> = siblings
            .iter()
            .copied()
            .filter(|c| pv.wraps.contains(c))
            .collect();
        let mut new_siblings: Vec<NodeId> = Vec::with_capacity(siblings.len());
        for (i, c) in siblings.iter().enumerate() {
            if i == first {
                new_siblings.push(id);
            }
            if !pv.wraps.contains(c) {
                new_siblings.push(*c);
            }
        }
        match parent {
            Some(p) => scene.nodes[p.0 as usize].children = new_siblings,
            None => scene.roots = new_siblings,
        }
        for c in &children {
            scene.nodes[c.0 as usize].parent = Some(id);
        }
        scene.nodes.push(Node {
            name: Some(pv.name.clone()),
            parent,
            children,
            kind: NodeKind::Transform(TransformFields {
                center: pv.center,
                ..TransformFields::default()
            }),
            use_of: None,
            span: None,
        });
        out.push(id);
    }
    Ok(out)
}

/// `base`, or `base_2`, `base_3`, … : the first name no node of the scene has and `taken` lacks.
pub fn unique_node_name(scene: &Scene, base: &str, taken: &[String]) -> String {
    let free = |n: &str| scene.find_node(n).is_none() && !taken.iter().any(|t| t == n);
    if free(base) {
        return base.to_string();
    }
    (2..)
        .map(|i| format!("{base}_{i}"))
        .find(|n| free(n))
        .unwrap_or_else(|| base.to_string())
}

/// The world matrix of the coordinates a node's children are in (the node's parent's frame when
/// the node itself is not a Transform) — for a pivot wrapping `node`, its parent's frame.
pub fn parent_world_matrix(scene: &Scene, node: NodeId) -> DMat4 {
    scene
        .node(node)
        .parent
        .map_or(DMat4::IDENTITY, |p| scene.world_matrix(p))
}
