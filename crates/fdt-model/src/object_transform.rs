//! The object-transform modeler: FAPs that move a whole scene object through a Transform node
//! (FaceDefTransform): eyeball yaw/pitch 23–26 about the eyeball centre, eyeball thrust 27–28,
//! pupil dilation 29–30 (scale of the pupil), head pitch/yaw/roll 48–50 about FP 7.1.
//!
//! A FaceDefTransform sets one field of one Transform to `def · F` (rotation:
//! axis and angle per unit) on top of the neutral value. Two consequences shape this module:
//!
//! * The rotation has to turn about the right pivot, so the Transform's `center` must sit at the
//!   eyeball centre (or at 7.1) and its neutral rotation must be the identity, else setting the
//!   rotation would move the neutral face. An existing Transform that meets this (named, holding
//!   just that object) is used; otherwise the compiled scene gets a new one
//!   ([`PivotTransform`]) and the plan says so.
//! * A rotation field holds one rotation, so two FAPs cannot share it: yaw and pitch of an eye,
//!   and the three head angles, each get their own Transform, nested (eye: yaw outside, pitch
//!   inside — a Fick gimbal; head: yaw, pitch, roll from outside in). Translation and scale are
//!   other fields and share the outermost eye Transform / the pupil's.
//!
//! Angles: FAPs 23–26 and 48–50 are in AU (1e-5 rad), so `rotationDef` carries the angle of one
//! unit. Thrust is in ES: `translationDef` is ES along the gaze. Dilation is in IRISD: the pupil's
//! diameter grows by F·IRISD, so `scaleDef` is IRISD / pupil diameter in the pupil's plane.

use crate::pivot::{
    EyePivot, PivotTransform, Side, eyeball_pivot, object_world_points, parent_world_matrix,
    unique_node_name,
};
use fdt_scene::{MeshId, NodeId, NodeKind, Scene};
use fdt_semantics::fap_impl::MoveKind;
use fdt_semantics::{FaceModel, FpId, Role};
use fdt_table::{FaceDefTransform, TransformField};
use glam::{DMat3, DMat4, DVec3};
use std::collections::BTreeMap;

/// The FAPs this module implements.
pub const TRANSFORM_FAPS: [u8; 11] = [23, 24, 25, 26, 27, 28, 29, 30, 48, 49, 50];

/// The Transform node a FAP drives, once chosen or created.
#[derive(Debug, Clone, PartialEq)]
pub struct Slot {
    /// The Transform's name (an existing DEF name or a new pivot's).
    pub name: String,
    /// The world matrix of the frame its fields are in (its parent's).
    pub parent_frame: DMat4,
    /// The world matrix of its children's frame (where `scale` acts), at the neutral pose.
    pub local_frame: DMat4,
    /// Its pivot in world coordinates.
    pub pivot: DVec3,
    /// True when it is a new [`PivotTransform`].
    pub inserted: bool,
    /// The existing scene node, when it is not a new pivot.
    pub node: Option<NodeId>,
}

/// Everything the object-transform FAPs need: per FAP its FaceDefTransform or why it cannot be
/// implemented, the pivot Transforms to insert, the eyeballs found, and notes for the output.
#[derive(Debug, Clone, Default)]
pub struct TransformPlan {
    /// FaceDefTransforms per FAP (one each).
    pub tables: BTreeMap<u8, FaceDefTransform>,
    /// FAPs of this kind that cannot be implemented on this model, with the reason.
    pub unavailable: BTreeMap<u8, String>,
    /// Transforms the compiled scene must get, in insertion order.
    pub pivots: Vec<PivotTransform>,
    /// The eyeball found on each side (also used by the eyelid rotation).
    pub eyes: BTreeMap<Side, EyePivot>,
    /// The Transform each FAP drives.
    pub slots: BTreeMap<u8, Slot>,
    /// What was decided, in words (inserted Transforms, fallbacks).
    pub notes: Vec<String>,
}

/// Plans all object-transform FAPs of a model. FAPs whose table entry is not of kind
/// `transform` are left out (another modeler implements them).
pub fn plan(model: &FaceModel) -> TransformPlan {
    let mut p = TransformPlan::default();
    let mut taken: Vec<String> = Vec::new();
    let wanted = |n: u8| {
        model
            .fap_table
            .get(n)
            .is_some_and(|e| e.kind == MoveKind::Transform)
    };
    // The head's pivots come first: they wrap the eyes, whose own pivots are then inserted
    // directly above the eye nodes, inside the head's.
    if [48, 49, 50].iter().any(|n| wanted(*n)) {
        match head_slots(model, &mut p, &mut taken) {
            Ok(()) => {}
            Err(why) => {
                for n in [48, 49, 50] {
                    p.unavailable.insert(n, why.clone());
                }
            }
        }
    }
    for side in [Side::Left, Side::Right] {
        let (yaw, pitch, thrust, dilate) = match side {
            Side::Left => (23, 25, 27, 29),
            Side::Right => (24, 26, 28, 30),
        };
        let eye_faps = [yaw, pitch, thrust];
        let Some(eye) = model.role(&side.eye_role()) else {
            for n in [yaw, pitch, thrust, dilate] {
                p.unavailable.insert(
                    n,
                    format!(
                        "the model has no {} eye object (role `{}`) to turn",
                        side.name(),
                        side.eye_role().key()
                    ),
                );
            }
            continue;
        };
        let pivot = match eyeball_pivot(model, side) {
            Ok(e) => e,
            Err(err) => {
                for n in [yaw, pitch, thrust, dilate] {
                    p.unavailable.insert(n, err.to_string());
                }
                continue;
            }
        };
        let centre = pivot.sphere.centre;
        p.eyes.insert(side, pivot);
        if eye_faps.iter().any(|n| wanted(*n)) {
            // The pitch (inner) slot may be the eye's own Transform; yaw always wraps outside
            // it. Pivots are recorded outer-first so that a later one above the same node ends
            // up inside the earlier one.
            // A pupil outside the eye's subtree must turn with it: wrap both when they are
            // siblings, else say that it stays behind.
            let scene = &model.scene;
            let pupil = model
                .role(&side.pupil_role())
                .filter(|pu| !is_ancestor_or_self(scene, eye.node, pu.node));
            let mut group = vec![eye.node];
            if let Some(pu) = pupil {
                let cover = sibling_cover(scene, &[eye.node, pu.node]);
                if cover.contains(&eye.node) && cover.contains(&pu.node) && cover.len() == 2 {
                    group = cover;
                } else {
                    p.notes.push(format!(
                        "the {} pupil `{}` is neither inside `{}` nor beside it, so it does not turn with the eye",
                        side.name(),
                        pu.name,
                        eye.name
                    ));
                }
            }
            let existing = if group.len() == 1 {
                suitable_transform(scene, eye.node, &eye.meshes, centre, tol_eye(model))
            } else {
                None
            };
            let base = eye.name.clone();
            let wrap = existing
                .as_ref()
                .and_then(|s| s.node)
                .map_or(group.clone(), |n| vec![n]);
            let outer = new_pivot_over(
                &mut p,
                scene,
                &mut taken,
                &format!("{base}_yaw"),
                wrap,
                centre,
                format!(
                    "yaw and pitch of the {} eye need a Transform each (one rotation field cannot hold both)",
                    side.name()
                ),
            );
            let inner = match existing {
                Some(s) => s,
                None => new_pivot_over(
                    &mut p,
                    scene,
                    &mut taken,
                    &format!("{base}_pitch"),
                    group,
                    centre,
                    format!(
                        "no Transform of `{base}` is centred on the fitted {} eyeball centre with a neutral rotation",
                        side.name()
                    ),
                ),
            };
            p.slots.insert(yaw, outer.clone());
            p.slots.insert(pitch, inner);
            p.slots.insert(thrust, outer);
        }
        if wanted(dilate) {
            match pupil_slot(model, side, &mut p, &mut taken) {
                Ok(s) => {
                    p.slots.insert(dilate, s);
                }
                Err(why) => {
                    p.unavailable.insert(dilate, why);
                }
            }
        }
    }
    for n in TRANSFORM_FAPS {
        if !wanted(n) || p.unavailable.contains_key(&n) {
            continue;
        }
        let Some(slot) = p.slots.get(&n).cloned() else {
            continue;
        };
        match def_for(model, n, &slot) {
            Ok(t) => {
                p.tables.insert(n, t);
            }
            Err(why) => {
                p.unavailable.insert(n, why);
            }
        }
    }
    p
}

fn tol_eye(model: &FaceModel) -> f64 {
    // Fitted centres scatter by a fraction of a millimetre; 1 % of ES0 is ~0.6 mm on an adult.
    0.01 * model.fapu.es * 1024.0
}

/// The FaceDefTransform of FAP `n` on its slot.
fn def_for(model: &FaceModel, n: u8, slot: &Slot) -> Result<FaceDefTransform, String> {
    let entry = model
        .fap_table
        .get(n)
        .ok_or_else(|| format!("FAP {n} has no implementation entry"))?;
    let spec = entry
        .transform
        .as_ref()
        .ok_or_else(|| format!("FAP {n}: the entry has no `transform` table"))?;
    let sign = if entry.sign < 0 { -1.0 } else { 1.0 };
    let f = &model.frame;
    let face_axis = |a: fdt_semantics::fap_impl::Axis| {
        let u = a.unit();
        f.dir_to_world(DVec3::new(u[0], u[1], u[2]))
    };
    let unit = model.fapu.get(entry.fapu);
    let lin = DMat3::from_mat4(slot.parent_frame);
    let det = lin.determinant();
    if det.abs() <= 0.0 || !det.is_finite() {
        return Err(format!(
            "FAP {n}: the frame of `{}` is singular (a zero scale above it)",
            slot.name
        ));
    }
    let inv = lin.inverse();
    let mut t = FaceDefTransform {
        target: slot.name.clone(),
        field: TransformField::Rotation,
        rotation: [0.0, 0.0, 1.0, 0.0],
        scale: [1.0, 1.0, 1.0],
        translation: [0.0, 0.0, 0.0],
    };
    use fdt_semantics::fap_impl::TransformKind;
    match spec.field {
        TransformKind::Rotation => {
            let axis_w = face_axis(spec.axis) * sign;
            let a = (inv * axis_w)
                .try_normalize()
                .ok_or_else(|| format!("FAP {n}: the rotation axis vanishes in `{}`", slot.name))?;
            // A mirroring frame turns the other way.
            let angle = if det < 0.0 { -unit } else { unit };
            t.field = TransformField::Rotation;
            t.rotation = [a.x as f32, a.y as f32, a.z as f32, angle as f32];
        }
        TransformKind::Translation => {
            let d = inv * (face_axis(spec.axis) * sign * unit);
            t.field = TransformField::Translation;
            t.translation = [d.x as f32, d.y as f32, d.z as f32];
        }
        TransformKind::Scale => {
            let role = match n {
                29 => Role::LeftPupil,
                _ => Role::RightPupil,
            };
            let pupil = model
                .role(&role)
                .ok_or_else(|| format!("the model has no `{}` object", role.key()))?;
            let pts = object_world_points(&model.scene, &pupil.meshes);
            let diameter = pupil_diameter(&pts, f.x, f.y);
            if diameter <= 0.0 || diameter.is_nan() {
                return Err(format!(
                    "the `{}` object has no extent to scale",
                    pupil.name
                ));
            }
            let per_unit = sign * unit / diameter;
            // Scale acts in the children's frame: find which local axes span the pupil's plane.
            let llin = DMat3::from_mat4(slot.local_frame);
            let linv = if llin.determinant().abs() > 0.0 {
                llin.inverse()
            } else {
                DMat3::IDENTITY
            };
            let gaze = (linv * f.z).try_normalize().unwrap_or(DVec3::Z);
            let axes = if spec.scale_axes.is_empty() {
                vec![
                    fdt_semantics::fap_impl::Axis::X,
                    fdt_semantics::fap_impl::Axis::Y,
                ]
            } else {
                spec.scale_axes.clone()
            };
            let mut s = [0.0_f32; 3];
            let aligned = gaze.abs().max_element() > 0.999;
            if aligned {
                // The local axes that map onto the face's scale axes get the scale.
                for a in &axes {
                    let w = (linv * face_axis(*a))
                        .try_normalize()
                        .unwrap_or(DVec3::ZERO);
                    let k = w.abs().max_position();
                    s[k] = per_unit as f32;
                }
            } else {
                s = [per_unit as f32; 3];
            }
            t.field = TransformField::Scale;
            t.scale = s;
        }
    }
    Ok(t)
}

/// The pupil's diameter: its mean extent along the face's x and y axes.
pub fn pupil_diameter(points: &[DVec3], x: DVec3, y: DVec3) -> f64 {
    if points.is_empty() {
        return 0.0;
    }
    let ext = |axis: DVec3| {
        let (lo, hi) = points.iter().fold((f64::MAX, f64::MIN), |(lo, hi), p| {
            let v = p.dot(axis);
            (lo.min(v), hi.max(v))
        });
        hi - lo
    };
    0.5 * (ext(x) + ext(y))
}

/// An existing Transform usable as a rotation pivot for the object at `node`: the node itself
/// or an ancestor holding nothing but the object's meshes, named, with an identity neutral
/// rotation and its centre at `pivot` (world, within `tol`).
pub fn suitable_transform(
    scene: &Scene,
    node: NodeId,
    meshes: &[MeshId],
    pivot: DVec3,
    tol: f64,
) -> Option<Slot> {
    let mut cur = Some(node);
    while let Some(n) = cur {
        let nd = scene.node(n);
        let under = scene.meshes_under(n);
        if !under.iter().all(|m| meshes.contains(m)) {
            return None;
        }
        if let (NodeKind::Transform(tf), Some(name)) = (&nd.kind, &nd.name)
            && nd.use_of.is_none()
            && tf.rotation.angle == 0.0
        {
            let parent = parent_world_matrix(scene, n);
            let c = parent.transform_point3(tf.translation + tf.center);
            if (c - pivot).length() <= tol {
                return Some(Slot {
                    name: name.clone(),
                    parent_frame: parent,
                    local_frame: scene.world_matrix(n),
                    pivot,
                    inserted: false,
                    node: Some(n),
                });
            }
        }
        cur = nd.parent;
    }
    None
}

/// Records a new pivot Transform above `wrap` and returns its slot.
fn new_pivot(
    p: &mut TransformPlan,
    scene: &Scene,
    taken: &mut Vec<String>,
    base: &str,
    wrap: NodeId,
    pivot_world: DVec3,
    reason: String,
) -> Slot {
    new_pivot_over(p, scene, taken, base, vec![wrap], pivot_world, reason)
}

fn new_pivot_over(
    p: &mut TransformPlan,
    scene: &Scene,
    taken: &mut Vec<String>,
    base: &str,
    wraps: Vec<NodeId>,
    pivot_world: DVec3,
    reason: String,
) -> Slot {
    let name = unique_node_name(scene, base, taken);
    taken.push(name.clone());
    let parent = parent_world_matrix(scene, wraps[0]);
    let center = parent.inverse().transform_point3(pivot_world);
    p.notes.push(format!(
        "inserted Transform `{name}` (center {:.6} {:.6} {:.6}) around {}: {reason}",
        center.x,
        center.y,
        center.z,
        wraps
            .iter()
            .map(|w| format!(
                "`{}`",
                scene.node(*w).name.as_deref().unwrap_or("(unnamed)")
            ))
            .collect::<Vec<_>>()
            .join(", ")
    ));
    p.pivots.push(PivotTransform {
        name: name.clone(),
        center,
        wraps,
        reason,
    });
    Slot {
        name,
        parent_frame: parent,
        local_frame: parent,
        pivot: pivot_world,
        inserted: true,
        node: None,
    }
}

fn pupil_slot(
    model: &FaceModel,
    side: Side,
    p: &mut TransformPlan,
    taken: &mut Vec<String>,
) -> Result<Slot, String> {
    let role = side.pupil_role();
    let pupil = model.role(&role).ok_or_else(|| {
        format!(
            "the model has no {} pupil object (role `{}`) to scale",
            side.name(),
            role.key()
        )
    })?;
    if let Some(eye) = model.role(&side.eye_role())
        && (pupil.node == eye.node || eye.meshes.iter().all(|m| pupil.meshes.contains(m)))
    {
        return Err(format!(
            "the {} pupil `{}` is not a separate object from the eye: scaling it would scale the eyeball",
            side.name(),
            pupil.name
        ));
    }
    let pts = object_world_points(&model.scene, &pupil.meshes);
    if pts.is_empty() {
        return Err(format!("the pupil `{}` has no vertices", pupil.name));
    }
    let centre = pts.iter().copied().sum::<DVec3>() / pts.len() as f64;
    let tol = 0.05 * pupil_diameter(&pts, model.frame.x, model.frame.y);
    if let Some(s) = suitable_scale_transform(&model.scene, pupil.node, &pupil.meshes, centre, tol)
    {
        return Ok(s);
    }
    Ok(new_pivot(
        p,
        &model.scene,
        taken,
        &format!("{}_dilate", pupil.name),
        pupil.node,
        centre,
        format!(
            "no Transform of `{}` is centred on the pupil with a neutral scale",
            pupil.name
        ),
    ))
}

fn suitable_scale_transform(
    scene: &Scene,
    node: NodeId,
    meshes: &[MeshId],
    pivot: DVec3,
    tol: f64,
) -> Option<Slot> {
    let nd = scene.node(node);
    if !scene.meshes_under(node).iter().all(|m| meshes.contains(m)) {
        return None;
    }
    if let (NodeKind::Transform(tf), Some(name)) = (&nd.kind, &nd.name)
        && tf.scale == DVec3::ONE
        && tf.scale_orientation.angle == 0.0
        && nd.use_of.is_none()
    {
        let parent = parent_world_matrix(scene, node);
        // The scale centre, in world coordinates, at the neutral pose.
        let c = scene.world_matrix(node).transform_point3(tf.center);
        // Only the in-plane position matters for an in-plane scale, but require the full point.
        if (c - pivot).length() <= tol {
            return Some(Slot {
                name: name.clone(),
                parent_frame: parent,
                local_frame: scene.world_matrix(node),
                pivot,
                inserted: false,
                node: Some(node),
            });
        }
    }
    None
}

/// Head rotations: three nested Transforms centred on 7.1 around everything of the head.
fn head_slots(
    model: &FaceModel,
    p: &mut TransformPlan,
    taken: &mut Vec<String>,
) -> Result<(), String> {
    let spine = FpId::new(7, 1);
    let centre = model.fp(spine).ok_or_else(|| {
        "feature point 7.1 (top of the spine, the head's pivot) is not given: add it to \
         [feature_points] as a point, e.g. \"7.1\" = { point = [x, y, z] }"
            .to_string()
    })?;
    let scene = &model.scene;
    let body: Vec<NodeId> = model
        .role(&Role::Shoulders)
        .map(|o| vec![o.node])
        .unwrap_or_default();
    // Everything but the body: objects at or below the shoulders (a neck, a jacket) and objects
    // holding the shoulders stay still.
    let head: Vec<NodeId> = model
        .roles
        .iter()
        .filter(|(r, o)| {
            **r != Role::Shoulders
                && !body.iter().any(|b| {
                    is_ancestor_or_self(scene, *b, o.node) || is_ancestor_or_self(scene, o.node, *b)
                })
        })
        .map(|(_, o)| o.node)
        .collect();
    if head.is_empty() {
        return Err("the model has no objects".to_string());
    }
    let wraps = sibling_cover(scene, &head);
    for b in &body {
        if wraps.iter().any(|w| is_ancestor_or_self(scene, *w, *b)) {
            return Err(
                "the shoulders sit in the same scene subtree as the head: turning the head would turn them too; \
                 give the head and the body separate group nodes"
                    .to_string(),
            );
        }
    }
    // An existing named Transform that holds exactly the head and pivots at 7.1 takes the roll.
    let mut inner: Option<Slot> = None;
    if wraps.len() == 1 {
        let all: Vec<MeshId> = scene.meshes_under(wraps[0]);
        inner = suitable_transform(scene, wraps[0], &all, centre, 0.01 * model.fapu.es * 1024.0)
            .filter(|s| s.node == Some(wraps[0]));
    }
    let yaw = new_pivot_over(
        p,
        scene,
        taken,
        "Head_yaw",
        wraps.clone(),
        centre,
        "head yaw about the top of the spine (7.1)".into(),
    );
    let pitch = new_pivot_over(
        p,
        scene,
        taken,
        "Head_pitch",
        wraps.clone(),
        centre,
        "head pitch about the top of the spine (7.1)".into(),
    );
    let roll = match inner {
        Some(s) => s,
        None => new_pivot_over(
            p,
            scene,
            taken,
            "Head_roll",
            wraps,
            centre,
            "head roll about the top of the spine (7.1)".into(),
        ),
    };
    p.slots.insert(48, pitch);
    p.slots.insert(49, yaw);
    p.slots.insert(50, roll);
    Ok(())
}

fn is_ancestor_or_self(scene: &Scene, a: NodeId, mut n: NodeId) -> bool {
    loop {
        if n == a {
            return true;
        }
        match scene.node(n).parent {
            Some(p) => n = p,
            None => return false,
        }
    }
}

fn path_to_root(scene: &Scene, n: NodeId) -> Vec<NodeId> {
    let mut out = vec![n];
    let mut cur = n;
    while let Some(p) = scene.node(cur).parent {
        out.push(p);
        cur = p;
    }
    out.reverse();
    out
}

/// The smallest set of siblings (children of the nodes' lowest common ancestor, or roots) that
/// together contain all `nodes`, in their order in the scene.
pub fn sibling_cover(scene: &Scene, nodes: &[NodeId]) -> Vec<NodeId> {
    if nodes.is_empty() {
        return Vec::new();
    }
    let paths: Vec<Vec<NodeId>> = nodes.iter().map(|n| path_to_root(scene, *n)).collect();
    let mut depth = 0;
    while let Some(first) = paths[0].get(depth) {
        if !paths.iter().all(|p| p.get(depth) == Some(first)) {
            break;
        }
        depth += 1;
    }
    // `depth` = length of the common prefix; the cover are the path entries at that depth (or
    // the deepest common node itself when one node contains all others).
    let mut cover: Vec<NodeId> = if paths.iter().any(|p| p.len() == depth) {
        vec![paths[0][depth - 1]]
    } else {
        paths.iter().map(|p| p[depth]).collect()
    };
    let siblings: Vec<NodeId> = match scene.node(cover[0]).parent {
        Some(p) => scene.node(p).children.clone(),
        None => scene.roots.clone(),
    };
    cover.sort_by_key(|c| siblings.iter().position(|s| s == c).unwrap_or(usize::MAX));
    cover.dedup();
    cover
}
