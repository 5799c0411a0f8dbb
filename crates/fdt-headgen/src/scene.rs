//! The generated head as a small tree of named VRML nodes, before it is written.

use glam::{DVec2, DVec3};

/// A whole generated scene: header comment lines, `WorldInfo` strings and the top-level items.
#[derive(Debug, Clone, Default)]
pub struct HeadScene {
    /// Comment lines written after the VRML header (without the leading `#`).
    pub comments: Vec<String>,
    /// The `WorldInfo` title.
    pub title: String,
    /// The `WorldInfo` info strings.
    pub info: Vec<String>,
    /// Named viewpoints: description, position, orientation (axis, angle).
    pub viewpoints: Vec<(String, DVec3, DVec3, f64)>,
    /// Top-level nodes.
    pub roots: Vec<Item>,
}

/// A node of the generated scene.
#[derive(Debug, Clone)]
pub enum Item {
    /// `DEF name Group { children [...] }`.
    Group {
        /// DEF name.
        def: String,
        /// Children.
        children: Vec<Item>,
    },
    /// `DEF name Transform { center c children [...] }` (no rotation, scale or translation:
    /// its children are written in world coordinates, `center` is the pivot for animation).
    Transform {
        /// DEF name.
        def: String,
        /// The pivot.
        center: DVec3,
        /// Children.
        children: Vec<Item>,
    },
    /// `DEF name Shape { appearance … geometry DEF geometry_def IndexedFaceSet {…} }`.
    Shape(Shape),
}

/// A shape with its triangle mesh and material.
#[derive(Debug, Clone)]
pub struct Shape {
    /// DEF name of the Shape.
    pub def: String,
    /// DEF name of the IndexedFaceSet.
    pub geometry_def: String,
    /// Its material.
    pub material: Material,
    /// Its mesh.
    pub mesh: TriMesh,
}

/// The VRML97 Material fields the head uses.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Material {
    /// `diffuseColor`.
    pub diffuse: DVec3,
    /// `specularColor`.
    pub specular: DVec3,
    /// `shininess`.
    pub shininess: f64,
}

impl Material {
    /// A matte material of this colour.
    pub fn matte(r: f64, g: f64, b: f64) -> Material {
        Material {
            diffuse: DVec3::new(r, g, b),
            specular: DVec3::ZERO,
            shininess: 0.1,
        }
    }

    /// A glossy material of this colour (eyes, teeth).
    pub fn glossy(r: f64, g: f64, b: f64) -> Material {
        Material {
            diffuse: DVec3::new(r, g, b),
            specular: DVec3::splat(0.5),
            shininess: 0.6,
        }
    }
}

/// An indexed triangle mesh with optional per-vertex texture coordinates and colours.
#[derive(Debug, Clone, Default, PartialEq)]
pub struct TriMesh {
    /// Vertex positions (world coordinates).
    pub positions: Vec<DVec3>,
    /// Triangles, counter-clockwise seen from the side the normal points to.
    pub triangles: Vec<[u32; 3]>,
    /// Per-vertex texture coordinates (same length as `positions`), if any.
    pub tex_coords: Option<Vec<DVec2>>,
    /// Per-vertex colours (same length as `positions`), if any.
    pub colors: Option<Vec<DVec3>>,
    /// VRML `creaseAngle` in radians.
    pub crease_angle: f64,
}

impl TriMesh {
    /// Appends another mesh's vertices and triangles (reindexed); returns the offset of its
    /// first vertex.
    pub fn append(&mut self, other: &TriMesh) -> u32 {
        let off = self.positions.len() as u32;
        self.positions.extend_from_slice(&other.positions);
        self.triangles.extend(
            other
                .triangles
                .iter()
                .map(|t| [t[0] + off, t[1] + off, t[2] + off]),
        );
        off
    }
}

impl Item {
    /// The DEF name of this node.
    pub fn def(&self) -> &str {
        match self {
            Item::Group { def, .. } | Item::Transform { def, .. } => def,
            Item::Shape(s) => &s.def,
        }
    }

    /// Every shape at or below this node, depth first.
    pub fn shapes(&self) -> Vec<&Shape> {
        let mut out = Vec::new();
        self.collect(&mut out);
        out
    }

    fn collect<'a>(&'a self, out: &mut Vec<&'a Shape>) {
        match self {
            Item::Group { children, .. } | Item::Transform { children, .. } => {
                for c in children {
                    c.collect(out);
                }
            }
            Item::Shape(s) => out.push(s),
        }
    }
}

impl HeadScene {
    /// The shape with this Shape DEF name, anywhere in the tree.
    pub fn shape(&self, def: &str) -> Option<&Shape> {
        self.roots
            .iter()
            .flat_map(|r| r.shapes())
            .find(|s| s.def == def)
    }
}
