//! A scene posed by FAP values: deformed meshes and driven Transforms.

use fdt_scene::{AxisAngle, MeshId, NodeKind, Scene};
use fdt_table::{Evaluator, FapValues, TransformState};
use glam::DVec3;

/// The triangles of a mesh in the winding that faces outwards (counter-clockwise seen from the
/// front), indices checked against the vertex count: the front end's triangulation if it has
/// one, else a fresh one of the polygons.
pub fn mesh_triangles(scene: &Scene, mesh: MeshId) -> Vec<[u32; 3]> {
    let Some(m) = scene.meshes.get(mesh.0 as usize) else {
        return Vec::new();
    };
    let tris = if m.triangles.len() == m.triangle_polygon.len() && !m.triangles.is_empty() {
        m.triangles.clone()
    } else {
        fdt_scene::triangulate::triangulate(&m.positions, &m.polygons).0
    };
    let n = m.positions.len();
    tris.into_iter()
        .filter(|t| t.iter().all(|&i| (i as usize) < n))
        .map(|t| if m.ccw { t } else { [t[0], t[2], t[1]] })
        .collect()
}

/// The neutral fields of a Transform as the evaluator sees them.
pub fn neutral_state(t: &fdt_scene::TransformFields) -> TransformState {
    TransformState {
        translation: t.translation.to_array(),
        rotation: [
            t.rotation.axis.x,
            t.rotation.axis.y,
            t.rotation.axis.z,
            t.rotation.angle,
        ],
        scale: t.scale.to_array(),
    }
}

/// A copy of `scene` with every table-driven mesh deformed and every table-driven Transform
/// set for `faps`. Meshes stay in local coordinates, so [`Scene::world_positions`] of the copy
/// gives the posed face.
///
/// ```
/// let scene = fdt_scene::Scene::default();
/// let ev = fdt_table::Evaluator::new(&Default::default());
/// let posed = fdt_render::pose::posed_scene(&scene, &ev, &fdt_table::FapValues::new());
/// assert!(posed.meshes.is_empty());
/// ```
pub fn posed_scene(scene: &Scene, ev: &Evaluator, faps: &FapValues) -> Scene {
    let mut out = scene.clone();
    for label in ev.mesh_targets() {
        if let Some(id) = scene.find_mesh_by_label(label) {
            let m = &mut out.meshes[id.0 as usize];
            let neutral: Vec<[f64; 3]> = m.positions.iter().map(|p| p.to_array()).collect();
            let posed = ev.deform(label, &neutral, faps);
            m.positions = posed.into_iter().map(DVec3::from_array).collect();
        }
    }
    for name in ev.transform_targets() {
        let Some(id) = scene.find_node(name) else {
            continue;
        };
        if let NodeKind::Transform(t) = &mut out.nodes[id.0 as usize].kind {
            let s = ev.transform_state(name, neutral_state(t), faps);
            t.translation = DVec3::from_array(s.translation);
            t.rotation = AxisAngle {
                axis: DVec3::new(s.rotation[0], s.rotation[1], s.rotation[2]),
                angle: s.rotation[3],
            };
            t.scale = DVec3::from_array(s.scale);
        }
    }
    out
}

/// World positions of every mesh of `scene`, indexed like `scene.meshes`.
pub fn world_positions(scene: &Scene) -> Vec<Vec<DVec3>> {
    (0..scene.meshes.len())
        .map(|i| scene.world_positions(MeshId(i as u32)))
        .collect()
}

/// Number of triangles whose normal turned by more than 90° from `neutral` to `posed` (a
/// triangle flip: the surface folded over). Degenerate neutral triangles are not counted.
pub fn triangle_flips(neutral: &[DVec3], posed: &[DVec3], tris: &[[u32; 3]]) -> usize {
    flipped_triangles(neutral, posed, tris).count()
}

/// The triangles of `tris` that [`triangle_flips`] counts.
pub fn flipped_triangles<'a>(
    neutral: &'a [DVec3],
    posed: &'a [DVec3],
    tris: &'a [[u32; 3]],
) -> impl Iterator<Item = [u32; 3]> + 'a {
    let normal = |p: &[DVec3], t: &[u32; 3]| -> Option<DVec3> {
        let [a, b, c] = [
            p.get(t[0] as usize)?,
            p.get(t[1] as usize)?,
            p.get(t[2] as usize)?,
        ];
        Some((*b - *a).cross(*c - *a))
    };
    tris.iter().copied().filter(move |t| {
        let (Some(n0), Some(n1)) = (normal(neutral, t), normal(posed, t)) else {
            return false;
        };
        n0.length_squared() > 0.0 && n0.dot(n1) <= 0.0
    })
}
