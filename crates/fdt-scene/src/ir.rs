//! The scene IR: the scene graph as the file has it.
//!
//! Nodes live in an arena ([`Scene::nodes`], addressed by [`NodeId`]) with parent links; meshes
//! live in [`Scene::meshes`] ([`MeshId`]) in their *local* coordinates, exactly as written, so
//! that FaceDefMesh displacements (which are local) and a written-back model agree with the input.

use crate::transform::TransformFields;
use fdt_diag::{FileId, Span};
use glam::{DMat4, DVec2, DVec3};
use std::path::PathBuf;

/// Index into [`Scene::nodes`].
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash, PartialOrd, Ord)]
pub struct NodeId(pub u32);

/// Index into [`Scene::meshes`].
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash, PartialOrd, Ord)]
pub struct MeshId(pub u32);

/// Index into [`Scene::materials`].
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash, PartialOrd, Ord)]
pub struct MaterialId(pub u32);

/// Index into [`Scene::textures`].
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash, PartialOrd, Ord)]
pub struct TextureId(pub u32);

/// Where in which source file something was written.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash)]
pub struct SrcSpan {
    /// The file in the build's [`fdt_diag::SourceMap`].
    pub file: FileId,
    /// Bytes in that file.
    pub span: Span,
}

/// A whole scene read from one input file (plus the files it Inlines).
#[derive(Debug, Clone, Default)]
pub struct Scene {
    /// Every node; a node's children and parent refer into this list.
    pub nodes: Vec<Node>,
    /// Top-level nodes in file order.
    pub roots: Vec<NodeId>,
    /// Every mesh, in local coordinates.
    pub meshes: Vec<Mesh>,
    /// Materials referenced by [`Appearance`]s.
    pub materials: Vec<Material>,
    /// Image textures referenced by [`Appearance`]s.
    pub textures: Vec<Texture>,
    /// Every file read to build this scene (the input first, then Inlines, textures not included).
    pub files_read: Vec<PathBuf>,
}

/// One node of the scene graph.
#[derive(Debug, Clone)]
pub struct Node {
    /// The DEF name (VRML), object or group name (OBJ), node name (glTF).
    pub name: Option<String>,
    /// The enclosing node; `None` for roots.
    pub parent: Option<NodeId>,
    /// Children in file order.
    pub children: Vec<NodeId>,
    /// What kind of node it is.
    pub kind: NodeKind,
    /// When this node is a `USE` of an earlier node, that node.
    pub use_of: Option<NodeId>,
    /// Where it was written.
    pub span: Option<SrcSpan>,
}

/// The kinds of node the modelers and writers distinguish.
#[derive(Debug, Clone, PartialEq)]
pub enum NodeKind {
    /// A grouping node; `kind` says which one it was in the file.
    Group(GroupKind),
    /// A transform (VRML Transform, glTF node TRS or matrix).
    Transform(TransformFields),
    /// A shape: one mesh with its appearance.
    Shape {
        /// The geometry, when it is a mesh the IR keeps.
        mesh: Option<MeshId>,
        /// Material and texture.
        appearance: Appearance,
    },
    /// A node the IR does not model, kept by its type name so a writer can say what was dropped.
    Other {
        /// The node type as written (`PointLight`, `Viewpoint`, …).
        type_name: String,
    },
}

/// Grouping nodes, kept apart so a writer can write them back as they were.
#[derive(Debug, Clone, PartialEq)]
pub enum GroupKind {
    /// VRML Group, OBJ file root, glTF scene.
    Group,
    /// VRML Switch with its `whichChoice` (only that child is shown; children are kept).
    Switch {
        /// Index of the shown child, -1 for none.
        which_choice: i32,
    },
    /// VRML LOD: the first level is the one modelled.
    Lod,
    /// VRML Billboard.
    Billboard,
    /// VRML Collision.
    Collision,
    /// VRML Anchor.
    Anchor,
    /// The contents of an Inline'd file, with its URL as written.
    Inline {
        /// The URL as written in the file.
        url: String,
    },
}

/// Material and texture of a shape.
#[derive(Debug, Clone, Default, PartialEq)]
pub struct Appearance {
    /// DEF name of the Appearance node, if any.
    pub name: Option<String>,
    /// The material.
    pub material: Option<MaterialId>,
    /// The image texture.
    pub texture: Option<TextureId>,
}

/// VRML97 Material fields (glTF and OBJ materials are mapped onto these).
#[derive(Debug, Clone, PartialEq)]
pub struct Material {
    /// DEF or material name.
    pub name: Option<String>,
    /// `diffuseColor`.
    pub diffuse_color: DVec3,
    /// `emissiveColor`.
    pub emissive_color: DVec3,
    /// `specularColor`.
    pub specular_color: DVec3,
    /// `ambientIntensity`.
    pub ambient_intensity: f64,
    /// `shininess`.
    pub shininess: f64,
    /// `transparency`.
    pub transparency: f64,
}

impl Default for Material {
    /// The VRML97 defaults.
    fn default() -> Material {
        Material {
            name: None,
            diffuse_color: DVec3::splat(0.8),
            emissive_color: DVec3::ZERO,
            specular_color: DVec3::ZERO,
            ambient_intensity: 0.2,
            shininess: 0.2,
            transparency: 0.0,
        }
    }
}

/// An image texture, by URL as written.
#[derive(Debug, Clone, PartialEq)]
pub struct Texture {
    /// DEF name.
    pub name: Option<String>,
    /// URLs as written (VRML allows several).
    pub url: Vec<String>,
    /// `repeatS`.
    pub repeat_s: bool,
    /// `repeatT`.
    pub repeat_t: bool,
}

/// Polygons as written: `indices[starts[i]..starts[i+1]]` is polygon `i`.
#[derive(Debug, Clone, Default, PartialEq, Eq)]
pub struct Polygons {
    /// Concatenated vertex indices of all polygons.
    pub indices: Vec<u32>,
    /// Start of each polygon in `indices`, plus one final entry equal to `indices.len()`.
    pub starts: Vec<u32>,
}

impl Polygons {
    /// Number of polygons.
    pub fn len(&self) -> usize {
        self.starts.len().saturating_sub(1)
    }
    /// True when there are none.
    pub fn is_empty(&self) -> bool {
        self.len() == 0
    }
    /// Polygon `i`'s vertex indices.
    pub fn polygon(&self, i: usize) -> &[u32] {
        &self.indices[self.starts[i] as usize..self.starts[i + 1] as usize]
    }
    /// Iterates over polygons.
    pub fn iter(&self) -> impl Iterator<Item = &[u32]> + '_ {
        (0..self.len()).map(move |i| self.polygon(i))
    }
    /// Appends one polygon.
    pub fn push(&mut self, poly: &[u32]) {
        if self.starts.is_empty() {
            self.starts.push(0);
        }
        self.indices.extend_from_slice(poly);
        self.starts.push(self.indices.len() as u32);
    }
}

/// A polygon mesh in its local coordinates (a VRML IndexedFaceSet, an OBJ object, a glTF primitive).
#[derive(Debug, Clone, Default)]
pub struct Mesh {
    /// DEF name of the IndexedFaceSet, OBJ object/group name, glTF mesh name.
    pub name: Option<String>,
    /// DEF name of the Coordinate node, if any (kept for writing back).
    pub coord_name: Option<String>,
    /// The Shape node that holds this mesh (the first, when it is USEd several times).
    pub node: Option<NodeId>,
    /// Vertex positions, local coordinates, as written.
    pub positions: Vec<DVec3>,
    /// Polygons as written (VRML `coordIndex` without the -1 separators).
    pub polygons: Polygons,
    /// A triangulation of `polygons` (fan or ear clipping), for modelling.
    pub triangles: Vec<[u32; 3]>,
    /// For each triangle, the polygon it came from.
    pub triangle_polygon: Vec<u32>,
    /// Texture coordinates.
    pub tex_coords: Vec<DVec2>,
    /// Per-polygon-corner texture coordinate indices; `None` means `polygons` indexes `tex_coords`.
    pub tex_coord_index: Option<Polygons>,
    /// Normals as written.
    pub normals: Vec<DVec3>,
    /// Per-corner normal indices; `None` means `polygons` indexes `normals`.
    pub normal_index: Option<Polygons>,
    /// VRML `normalPerVertex`.
    pub normal_per_vertex: bool,
    /// VRML `ccw`.
    pub ccw: bool,
    /// VRML `solid`.
    pub solid: bool,
    /// VRML `convex`.
    pub convex: bool,
    /// VRML `creaseAngle`.
    pub crease_angle: f64,
    /// glTF morph targets read with the mesh (name, per-vertex position offsets).
    pub morph_targets: Vec<MorphTarget>,
    /// Where the mesh was written.
    pub span: Option<SrcSpan>,
}

/// A morph target as read from glTF.
#[derive(Debug, Clone, Default, PartialEq)]
pub struct MorphTarget {
    /// From `extras.targetNames`, if given.
    pub name: Option<String>,
    /// Position offsets, one per vertex.
    pub position_offsets: Vec<DVec3>,
}

impl Scene {
    /// The node with this id.
    pub fn node(&self, id: NodeId) -> &Node {
        &self.nodes[id.0 as usize]
    }

    /// The mesh with this id.
    pub fn mesh(&self, id: MeshId) -> &Mesh {
        &self.meshes[id.0 as usize]
    }

    /// The first node (in arena order) with this name, not counting `USE` copies.
    pub fn find_node(&self, name: &str) -> Option<NodeId> {
        self.nodes
            .iter()
            .position(|n| n.use_of.is_none() && n.name.as_deref() == Some(name))
            .map(|i| NodeId(i as u32))
    }

    /// The first mesh with this name.
    pub fn find_mesh(&self, name: &str) -> Option<MeshId> {
        self.meshes
            .iter()
            .position(|m| m.name.as_deref() == Some(name))
            .map(|i| MeshId(i as u32))
    }

    /// Every mesh at or below `node`, in depth-first order, each once.
    ///
    /// A `USE` node stands for the node it uses, so its subtree counts too. Each node is visited
    /// once, which keeps a file that USEs a group many times over (an exponential fan-out) linear.
    pub fn meshes_under(&self, node: NodeId) -> Vec<MeshId> {
        let mut out = Vec::new();
        let mut seen_mesh = vec![false; self.meshes.len()];
        let mut seen_node = vec![false; self.nodes.len()];
        let mut stack = vec![node];
        while let Some(n) = stack.pop() {
            let Some(flag) = seen_node.get_mut(n.0 as usize) else {
                continue;
            };
            if std::mem::replace(flag, true) {
                continue;
            }
            let nd = self.node(n);
            if let NodeKind::Shape { mesh: Some(m), .. } = nd.kind
                && let Some(seen) = seen_mesh.get_mut(m.0 as usize)
                && !std::mem::replace(seen, true)
            {
                out.push(m);
            }
            if let Some(orig) = nd.use_of {
                stack.push(orig);
            }
            stack.extend(nd.children.iter().rev().copied());
        }
        out
    }

    /// The local-to-world matrix of a node: the product of the Transforms on the path from the root.
    pub fn world_matrix(&self, node: NodeId) -> DMat4 {
        let mut m = DMat4::IDENTITY;
        let mut cur = Some(node);
        while let Some(n) = cur {
            let nd = self.node(n);
            if let NodeKind::Transform(t) = &nd.kind {
                m = t.matrix() * m;
            }
            cur = nd.parent;
        }
        m
    }

    /// The local-to-world matrix of a mesh (through the Shape that holds it).
    pub fn mesh_world_matrix(&self, mesh: MeshId) -> DMat4 {
        self.mesh(mesh)
            .node
            .map_or(DMat4::IDENTITY, |n| self.world_matrix(n))
    }

    /// A mesh's vertex positions in world coordinates.
    pub fn world_positions(&self, mesh: MeshId) -> Vec<DVec3> {
        let m = self.mesh_world_matrix(mesh);
        self.mesh(mesh)
            .positions
            .iter()
            .map(|p| m.transform_point3(*p))
            .collect()
    }

    /// A display name for a mesh: its own name, else its Shape's, else `mesh#N`.
    pub fn mesh_label(&self, mesh: MeshId) -> String {
        let m = self.mesh(mesh);
        if let Some(n) = &m.name {
            return n.clone();
        }
        if let Some(node) = m.node
            && let Some(n) = &self.node(node).name
        {
            return n.clone();
        }
        format!("mesh#{}", mesh.0)
    }

    /// The mesh a table target names: the first mesh whose [`Scene::mesh_label`] is `label`
    /// (the rule every writer follows).
    pub fn find_mesh_by_label(&self, label: &str) -> Option<MeshId> {
        (0..self.meshes.len())
            .map(|i| MeshId(i as u32))
            .find(|&id| self.mesh_label(id) == label)
    }
}
