//! Scene IR and front ends for fdt-build.
//!
//! A face model arrives as a VRML97 scene graph, an OBJ file or a glTF asset. Each front end
//! turns its input into one [`Scene`]: the scene graph *as the file has it*, so that the tables
//! computed on it and a model written back from it agree with the input.
//!
//! # Concepts
//!
//! - **Nodes** ([`Node`], addressed by [`NodeId`]) form a tree with parent links: groups
//!   ([`NodeKind::Group`], which remembers whether it was a Switch, LOD, Billboard, Collision,
//!   Anchor or an Inline'd file), transforms ([`NodeKind::Transform`] with the VRML fields
//!   [`TransformFields`]), shapes ([`NodeKind::Shape`]: one mesh and its [`Appearance`]) and the
//!   nodes the IR does not model ([`NodeKind::Other`]). A VRML `USE` is a node whose
//!   [`Node::use_of`] names the DEF'd node. Names are DEF names (VRML), object or group names
//!   (OBJ) and node names (glTF); the semantics file addresses objects by these names.
//! - **Meshes** ([`Mesh`], addressed by [`MeshId`]) hold f64 positions in their *local*
//!   coordinates, the polygons as written ([`Polygons`]) plus a triangulation for modelling
//!   ([`triangulate`]), texture coordinates, normals, the VRML solid/ccw/convex flags, and, from
//!   glTF, morph targets. FaceDefMesh displacements are local too, so nothing is lost in between.
//! - **World coordinates** are derived, never stored: [`Scene::world_matrix`] composes the
//!   Transforms from the root (each `T·C·R·SR·S·SR⁻¹·C⁻¹`, [`TransformFields::matrix`]) and
//!   [`Scene::world_positions`] applies it to a mesh.
//! - **Spans** ([`SrcSpan`]) tie nodes and meshes back to the bytes they came from, so later
//!   stages can point at the source in their diagnostics.
//!
//! # Front ends
//!
//! [`load::load`] chooses by extension and by the first bytes of the file:
//!
//! - [`vrml`]: the project's own VRML97 lexer and parser (`.wrl`, `.wrl.gz`, `.wrz`), with
//!   DEF/USE, PROTO/EXTERNPROTO expansion, Inline, gzip and error recovery;
//! - [`obj`]: Wavefront OBJ: its own one-pass scan of the geometry (at `f64`, vertex numbers
//!   kept as the file's), `tobj` for objects, groups, materials and `.mtl` libraries;
//! - [`gltf_in`]: glTF 2.0 (`.gltf`, `.glb`) through `gltf`, node hierarchy and morph targets.
//!
//! Each returns the scene with its warnings, or a [`LoadError`]: an I/O failure (the binary exits
//! with 2) or the input's errors as diagnostics (exit 1).
//!
//! ```
//! use fdt_diag::SourceMap;
//! let dir = tempfile::tempdir().unwrap();
//! let path = dir.path().join("tri.wrl");
//! std::fs::write(&path, "#VRML V2.0 utf8\nDEF T Transform { translation 0 0 1 children [\n  DEF Tri Shape { geometry IndexedFaceSet {\n    coord Coordinate { point [0 0 0, 1 0 0, 0 1 0] } coordIndex [0 1 2 -1] } } ] }\n").unwrap();
//! let mut sources = SourceMap::new();
//! let (scene, warnings) = fdt_scene::load::load(&path, &mut sources).unwrap();
//! assert!(warnings.is_empty());
//! let mesh = scene.find_mesh("Tri").or_else(|| scene.meshes.first().map(|_| fdt_scene::MeshId(0))).unwrap();
//! assert_eq!(scene.world_positions(mesh)[1], glam::DVec3::new(1.0, 0.0, 1.0));
//! ```

pub mod gltf_in;
pub mod ir;
pub mod load;
pub mod obj;
pub mod transform;
pub mod triangulate;
pub mod vrml;

pub use ir::*;
pub use transform::{AxisAngle, TransformFields};

use fdt_diag::Diagnostics;

/// Why a model could not be loaded.
#[derive(Debug)]
pub enum LoadError {
    /// The file (or an Inline'd file) could not be read: exit code 2.
    Io {
        /// The path as given.
        path: std::path::PathBuf,
        /// The operating system's message.
        message: String,
    },
    /// The input has errors (at least one in the list): exit code 1.
    Invalid(Diagnostics),
}

/// A loaded scene with its warnings, or why it could not be loaded.
pub type LoadResult = Result<(Scene, Diagnostics), LoadError>;
