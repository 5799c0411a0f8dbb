//! DEF names for the VRML/BIFS-text output.
//!
//! Input names come from VRML DEFs, OBJ groups or glTF nodes, so they may contain characters
//! VRML identifiers forbid, repeat, or be missing where the output needs one: every USE needs a
//! DEF, and every FaceDefMesh needs a DEF on the *Shape* holding its mesh (GPAC accepts only an
//! SF3DNode in `faceSceneGraphNode`). `Names::plan` assigns every name once, in a fixed order
//! (added pivots, then nodes, meshes, Coordinates, materials, textures in arena order), so the
//! output is the same on every run.

use crate::model::OutputModel;
use fdt_scene::{MaterialId, MeshId, NodeId, NodeKind, TextureId};
use std::collections::{BTreeMap, BTreeSet};

/// Words that cannot be DEF names in VRML97 or BIFS-text.
const RESERVED: &[&str] = &[
    "DEF",
    "USE",
    "PROTO",
    "EXTERNPROTO",
    "IS",
    "ROUTE",
    "TO",
    "TRUE",
    "FALSE",
    "NULL",
    "eventIn",
    "eventOut",
    "field",
    "exposedField",
];

/// A name as a valid identifier for both VRML97 and GPAC's BIFS-text parser: ASCII letters,
/// digits and `_`, not starting with a digit, not a keyword. Other characters become `_`.
///
/// ```
/// assert_eq!(fdt_formats::names::sanitize("Eye.L"), "Eye_L");
/// assert_eq!(fdt_formats::names::sanitize("3d head"), "_3d_head");
/// assert_eq!(fdt_formats::names::sanitize("USE"), "USE_");
/// ```
pub fn sanitize(name: &str) -> String {
    let mut s: String = name
        .chars()
        .map(|c| {
            if c.is_ascii_alphanumeric() || c == '_' {
                c
            } else {
                '_'
            }
        })
        .collect();
    if s.is_empty() {
        s.push('_');
    }
    if s.starts_with(|c: char| c.is_ascii_digit()) {
        s.insert(0, '_');
    }
    if RESERVED.contains(&s.as_str()) {
        s.push('_');
    }
    s
}

/// Every DEF name the writer uses, decided before anything is written.
#[derive(Debug, Default)]
pub(crate) struct Names {
    taken: BTreeSet<String>,
    /// DEF of each node (by [`NodeId`] index).
    pub node: Vec<Option<String>>,
    /// DEF of each mesh's IndexedFaceSet.
    pub mesh: Vec<Option<String>>,
    /// DEF of each mesh's Coordinate.
    pub coord: Vec<Option<String>>,
    /// DEF of each material.
    pub material: Vec<Option<String>>,
    /// DEF of each texture.
    pub texture: Vec<Option<String>>,
    /// DEF of each added pivot (same order as [`OutputModel::pivots`]).
    pub pivot: Vec<String>,
    /// Appearance DEF names: (shape node, name) for each Shape whose Appearance is named.
    pub appearance: BTreeMap<NodeId, String>,
}

impl Names {
    /// Claims `wanted` or, when taken, `wanted_2`, `wanted_3`, …
    fn claim(&mut self, wanted: &str) -> String {
        let base = sanitize(wanted);
        let mut name = base.clone();
        let mut n = 2;
        while self.taken.contains(&name) {
            name = format!("{base}_{n}");
            n += 1;
        }
        self.taken.insert(name.clone());
        name
    }

    /// Assigns the names for one model.
    pub fn plan(model: &OutputModel) -> Names {
        let scene = model.scene;
        let mut names = Names {
            node: vec![None; scene.nodes.len()],
            mesh: vec![None; scene.meshes.len()],
            coord: vec![None; scene.meshes.len()],
            material: vec![None; scene.materials.len()],
            texture: vec![None; scene.textures.len()],
            ..Names::default()
        };
        // Pivots first: the modelers chose those names for the tables to refer to.
        for p in &model.pivots {
            let n = names.claim(&p.name);
            names.pivot.push(n);
        }
        for (i, node) in scene.nodes.iter().enumerate() {
            if node.use_of.is_none()
                && let Some(n) = &node.name
            {
                names.node[i] = Some(names.claim(n));
            }
        }
        for (i, m) in scene.meshes.iter().enumerate() {
            if let Some(n) = &m.name {
                names.mesh[i] = Some(names.claim(n));
            }
            if let Some(n) = &m.coord_name {
                names.coord[i] = Some(names.claim(n));
            }
        }
        for (i, m) in scene.materials.iter().enumerate() {
            if let Some(n) = &m.name {
                names.material[i] = Some(names.claim(n));
            }
        }
        for (i, t) in scene.textures.iter().enumerate() {
            if let Some(n) = &t.name {
                names.texture[i] = Some(names.claim(n));
            }
        }
        // Appearances are stored per Shape; the same name on equal values was one DEF/USE.
        let mut appearance_by_name: BTreeMap<&str, (NodeId, String)> = BTreeMap::new();
        for (i, node) in scene.nodes.iter().enumerate() {
            if node.use_of.is_some() {
                continue;
            }
            if let NodeKind::Shape { appearance, .. } = &node.kind
                && let Some(n) = &appearance.name
            {
                let id = NodeId(i as u32);
                let shared =
                    appearance_by_name.get(n.as_str()).and_then(|(first, def)| {
                        match &scene.nodes[first.0 as usize].kind {
                            NodeKind::Shape { appearance: a, .. } if a == appearance => {
                                Some(def.clone())
                            }
                            _ => None,
                        }
                    });
                let def = match shared {
                    Some(d) => d,
                    None => {
                        let d = names.claim(n);
                        appearance_by_name.insert(n, (id, d.clone()));
                        d
                    }
                };
                names.appearance.insert(id, def);
            }
        }

        // Names the output needs where the input has none.
        for i in 0..scene.nodes.len() {
            if let Some(orig) = scene.nodes[i].use_of
                && let Some(slot) = names.node.get(orig.0 as usize)
                && slot.is_none()
            {
                let n = names.claim(&generated_node_name(model, orig));
                names.node[orig.0 as usize] = Some(n);
            }
        }
        for t in &model.tables.tables {
            for fm in &t.meshes {
                if let Some(mesh) = find_mesh_target(model, &fm.target)
                    && let Some(shape) = scene.meshes[mesh.0 as usize].node
                    && let Some(slot) = names.node.get(shape.0 as usize)
                    && slot.is_none()
                {
                    let n = names.claim(&format!("{}_shape", scene.mesh_label(mesh)));
                    names.node[shape.0 as usize] = Some(n);
                }
            }
        }
        // A mesh written in several Shapes is DEF'd in the first and USEd in the others.
        let mut uses: Vec<u32> = vec![0; scene.meshes.len()];
        for node in &scene.nodes {
            if node.use_of.is_none()
                && let NodeKind::Shape { mesh: Some(m), .. } = node.kind
                && let Some(u) = uses.get_mut(m.0 as usize)
            {
                *u += 1;
            }
        }
        for (i, &u) in uses.iter().enumerate() {
            if u > 1 && names.mesh[i].is_none() {
                let n = names.claim(&format!("{}_ifs", scene.mesh_label(MeshId(i as u32))));
                names.mesh[i] = Some(n);
            }
        }
        let mut mat_uses: Vec<u32> = vec![0; scene.materials.len()];
        let mut tex_uses: Vec<u32> = vec![0; scene.textures.len()];
        for node in &scene.nodes {
            if node.use_of.is_some() {
                continue;
            }
            if let NodeKind::Shape { appearance, .. } = &node.kind {
                if let Some(MaterialId(m)) = appearance.material
                    && let Some(u) = mat_uses.get_mut(m as usize)
                {
                    *u += 1;
                }
                if let Some(TextureId(t)) = appearance.texture
                    && let Some(u) = tex_uses.get_mut(t as usize)
                {
                    *u += 1;
                }
            }
        }
        for (i, &u) in mat_uses.iter().enumerate() {
            if u > 1 && names.material[i].is_none() {
                names.material[i] = Some(names.claim(&format!("material_{i}")));
            }
        }
        for (i, &u) in tex_uses.iter().enumerate() {
            if u > 1 && names.texture[i].is_none() {
                names.texture[i] = Some(names.claim(&format!("texture_{i}")));
            }
        }
        names
    }
}

/// A name for an unnamed node that is USEd: its type and arena index.
fn generated_node_name(model: &OutputModel, id: NodeId) -> String {
    let kind = match model.scene.nodes.get(id.0 as usize).map(|n| &n.kind) {
        Some(NodeKind::Transform(_)) => "Transform",
        Some(NodeKind::Shape { .. }) => "Shape",
        Some(NodeKind::Group(_)) => "Group",
        _ => "Node",
    };
    format!("{kind}_{}", id.0)
}

/// The mesh a FaceDefMesh target names: the first mesh whose label
/// ([`fdt_scene::Scene::mesh_label`]) is the target.
pub(crate) fn find_mesh_target(model: &OutputModel, target: &str) -> Option<MeshId> {
    let scene = model.scene;
    (0..scene.meshes.len())
        .map(|i| MeshId(i as u32))
        .find(|&m| scene.mesh_label(m) == target)
}

/// The Transform a FaceDefTransform target names: an added pivot (by index) or a Transform
/// node of the scene.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub(crate) enum TransformTarget {
    Pivot(usize),
    Node(NodeId),
}

/// Resolves a FaceDefTransform target.
pub(crate) fn find_transform_target(model: &OutputModel, target: &str) -> Option<TransformTarget> {
    if let Some(i) = model.pivots.iter().position(|p| p.name == target) {
        return Some(TransformTarget::Pivot(i));
    }
    model
        .scene
        .nodes
        .iter()
        .position(|n| {
            n.use_of.is_none()
                && n.name.as_deref() == Some(target)
                && matches!(n.kind, NodeKind::Transform(_))
        })
        .map(|i| TransformTarget::Node(NodeId(i as u32)))
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn sanitize_keeps_valid_names() {
        assert_eq!(sanitize("Skin"), "Skin");
        assert_eq!(sanitize("left_eye2"), "left_eye2");
    }

    #[test]
    fn sanitize_fixes_invalid_names() {
        assert_eq!(sanitize(""), "_");
        assert_eq!(sanitize("a b-c#d"), "a_b_c_d");
        assert_eq!(sanitize("Gesicht\u{e4}"), "Gesicht_");
        assert_eq!(sanitize("TRUE"), "TRUE_");
    }

    #[test]
    fn claim_makes_names_unique() {
        let mut n = Names::default();
        assert_eq!(n.claim("a"), "a");
        assert_eq!(n.claim("a"), "a_2");
        assert_eq!(n.claim("a"), "a_3");
        assert_eq!(n.claim("a.b"), "a_b");
        assert_eq!(n.claim("a_b"), "a_b_2");
    }
}
