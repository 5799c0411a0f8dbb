//! The VRML97 front end: lexer, parser, PROTO expansion and conversion to the scene IR.
//!
//! Two levels of API:
//!
//! * [`parse`] turns text into a generic [`ast::Document`]: every node as written (built-in,
//!   PROTO instance or unknown), with its DEF name, byte spans and **typed** field values for all
//!   VRML97 field types (`SFBool` … `MFNode`). `USE` is resolved (a [`ast::NodeRef`] names the
//!   DEF'd node), PROTO instances are expanded (see [`ast::ProtoInstance`]), and ROUTEs are kept
//!   but not executed. The MPEG-4 face nodes (`Face`, `FDP`, `FaceDefTables`, `FaceDefMesh`,
//!   `FaceDefTransform`, `FIT`, `FAP`, `Viseme`, `Expression`) are built in, so fdt-build reads its
//!   own BIFS-text output back with typed fields; they may also be declared as PROTOs or
//!   EXTERNPROTOs (the plain-VRML97 flavour) and are then still found by type name.
//! * [`to_scene`] / [`read`] turn a document into a [`Scene`]: Group, Transform
//!   (`T·C·R·SR·S·SR⁻¹·C⁻¹`), Shape, IndexedFaceSet (polygons as written, split at `-1`; a last
//!   polygon without `-1` is accepted), Coordinate, TextureCoordinate, Normal, Appearance,
//!   Material and ImageTexture; Switch (all choices kept, `whichChoice` recorded), LOD (`level`),
//!   Billboard, Collision (`children`; `proxy` is not rendered) and Anchor as groups, as VRML97
//!   defines them; Inline resolved relative to the including file. Primitive geometry (Box,
//!   Sphere, Cylinder, Cone, ElevationGrid, Extrusion, Text) is reported as not modelled; other
//!   nodes become [`NodeKind::Other`](crate::NodeKind::Other).
//!
//! [`read`] also handles compressed input (`.wrl.gz`, `.wrz`, or any file starting with the gzip
//! magic bytes) and guards Inline recursion against cycles.
//!
//! # Errors and recovery
//!
//! The parser never stops at the first problem. Every diagnostic has a span and, where one
//! exists, a hint (an unknown field or node type gets the nearest known name; a wrong value says
//! what the field's type expects). After an error the parser skips to the next token that can
//! start a field of the current node, the closing `]` of the broken array or the closing `}` of
//! the node, and carries on, so one run reports every independent error. Limits keep hostile input
//! harmless: node nesting is bounded ([`parser::MAX_DEPTH`], an error instead of a stack
//! overflow), parsing stops after [`parser::MAX_ERRORS`] errors, and PROTO expansion is bounded
//! by [`parser::MAX_NODES`]. No input makes the parser panic.
//!
//! ```
//! use fdt_diag::SourceMap;
//! let mut sources = SourceMap::new();
//! let text = "#VRML V2.0 utf8\nShape { geometry IndexedFaceSet { coordIndx [0 1 2] } }\n";
//! let file = sources.add("bad.wrl", text);
//! let (_doc, diags) = fdt_scene::vrml::parse(text, file);
//! let shown = sources.render_all(&diags);
//! assert!(shown.contains("unknown field `coordIndx` in `IndexedFaceSet`"));
//! assert!(shown.contains("did you mean `coordIndex`?"));
//! assert!(shown.contains("bad.wrl:2:35"));
//! ```
//!
//! # Speed
//!
//! The lexer works on bytes and allocates nothing; inside numeric arrays the parser calls a
//! hand-written number scanner directly (Clinger's exact fast path, the standard library for
//! the rare long or extreme numbers), so big `MFVec3f` / `MFInt32` arrays parse at memory speed
//! rather than token speed. `cargo bench -p fdt-scene --bench vrml_parse` measures it.

pub mod ast;
pub mod fields;
pub mod input;
pub mod lexer;
pub mod parser;
mod proto;
mod to_scene;

pub use parser::parse;
pub use to_scene::to_scene;

use crate::{LoadError, LoadResult, Scene};
use fdt_diag::{Diagnostics, SourceMap};
use std::path::Path;

/// Reads a VRML97 file (plain or gzip-compressed) and its Inlines into a [`Scene`].
///
/// Every file read is added to `sources` (so diagnostics render) and listed in
/// [`Scene::files_read`], the input first. Warnings come back with the scene; any error makes
/// the result [`LoadError::Invalid`] with every diagnostic found. A file that cannot be read
/// (the input or an Inline'd one) gives [`LoadError::Io`].
///
/// ```
/// # let dir = tempfile::tempdir().unwrap();
/// let path = dir.path().join("tri.wrl");
/// std::fs::write(&path, "#VRML V2.0 utf8\nDEF Tri Shape { geometry IndexedFaceSet {\
///     coord Coordinate { point [0 0 0, 1 0 0, 0 1 0] } coordIndex [0 1 2 -1] } }").unwrap();
/// let mut sources = fdt_diag::SourceMap::new();
/// let (scene, warnings) = fdt_scene::vrml::read(&path, &mut sources).unwrap();
/// assert!(warnings.is_empty());
/// let shape = scene.find_node("Tri").unwrap();
/// assert_eq!(scene.meshes_under(shape).len(), 1);
/// assert_eq!(scene.files_read, vec![path]);
/// ```
pub fn read(path: &Path, sources: &mut SourceMap) -> LoadResult {
    let mut diags = Diagnostics::new();
    let mut loader = input::Loader::new(sources);
    let opened = loader.open(path, &mut diags)?;
    let (doc, d) = parse(&opened.text, opened.file);
    diags.extend(d);
    let (mut scene, d) = to_scene::to_scene_with(&doc, &opened.text, &mut loader, Scene::default());
    diags.extend(d);
    if let Some(e) = loader.io_error.take() {
        return Err(e);
    }
    scene.files_read = std::mem::take(&mut loader.files_read);
    if diags.has_errors() {
        Err(LoadError::Invalid(diags))
    } else {
        Ok((scene, diags))
    }
}

/// True for file names this front end reads: `.wrl`, `.wrl.gz`, `.wrz`, `.vrml` (any case).
pub fn is_vrml_path(path: &Path) -> bool {
    let name = path
        .file_name()
        .map(|n| n.to_string_lossy().to_ascii_lowercase())
        .unwrap_or_default();
    [".wrl", ".wrl.gz", ".wrz", ".vrml", ".vrml.gz"]
        .iter()
        .any(|e| name.ends_with(e))
}
