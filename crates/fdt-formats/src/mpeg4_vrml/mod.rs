//! The MPEG-4 scene output: `Face { fdp FDP { featurePointsCoord … faceSceneGraph [ … ]
//! faceDefTables [ … ] } }`, in three flavours, and its reader.
//!
//! The writer puts the model's own scene graph (Groups, Transforms with their non-default
//! fields, Shapes with Appearance/Material/ImageTexture, IndexedFaceSets with every field as read)
//! into `faceSceneGraph`, with the input's DEF names, added pivot Transforms where the modelers
//! asked for them, then one `FaceDefTables` node per table. It follows GPAC's BIFS-text rules:
//!
//! * `faceSceneGraphNode` USEs the **Shape** that holds a deformed IndexedFaceSet (GPAC types
//!   the field SF3DNode and rejects a USE of an IndexedFaceSet) or the Transform a
//!   FaceDefTransform drives. Shapes without a DEF name get a generated one.
//! * No PROTO in `.bt`, which starts directly with its top node (a `Group` holding the Face).
//! * Field names exactly as GPAC's node tables spell them.
//!
//! A table target that a reader could not infer from the DEF names (a name that is not a valid
//! identifier, a generated Shape name) is recorded in a comment line
//! `# fdt-build:mesh <ShapeDEF> "<target>"` or `# fdt-build:transform <DEF> "<target>"`, which
//! [`read`] uses to give back exactly the targets that were written.
//!
//! Numbers are printed shortest-round-trip (`f64` for the scene, `f32` for the tables), so a
//! re-read gives the same floats.

mod protos;
mod reader;
mod writer;

pub use protos::VRML97_PROTOS;
pub use reader::{Mpeg4Document, model_name, read, read_document};

use crate::model::OutputModel;

/// Comment keyword that maps a Shape DEF back to the FaceDefMesh target it stands for.
pub const MAP_MESH: &str = "fdt-build:mesh";
/// Comment keyword that maps a Transform DEF back to a FaceDefTransform target.
pub const MAP_TRANSFORM: &str = "fdt-build:transform";

/// Which of the three MPEG-4 scene texts to write.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash)]
pub enum Flavour {
    /// `.wrl`: `#VRML V2.0 utf8` header, the MPEG-4 nodes used without declaration (for MPEG-4
    /// aware VRML tools).
    Wrl,
    /// `.bt`: GPAC BIFS-text: no header line, no PROTOs, the Face inside a top-level Group.
    Bt,
    /// `.wrl` for plain VRML97 tools: the header, then PROTO declarations of Face, FDP,
    /// FaceDefTables, FaceDefMesh and FaceDefTransform.
    Vrml97,
}

/// Why a model cannot be written as an MPEG-4 scene (each is a bug of the stage that built the
/// [`OutputModel`], not of the user's input).
#[derive(Debug, Clone, PartialEq, Eq, thiserror::Error)]
pub enum WriteError {
    /// A FaceDefMesh names a mesh the scene does not have.
    #[error("FAP {fap_id}: FaceDefMesh target `{target}` is not a mesh of the scene")]
    UnknownMeshTarget {
        /// The target as written in the table.
        target: String,
        /// The table's FAP.
        fap_id: u8,
    },
    /// A FaceDefTransform names no Transform of the scene and no added pivot.
    #[error(
        "FAP {fap_id}: FaceDefTransform target `{target}` is neither a Transform of the scene nor an added pivot"
    )]
    UnknownTransformTarget {
        /// The target.
        target: String,
        /// The table's FAP.
        fap_id: u8,
    },
    /// The mesh is not held by a Shape reachable from the scene's roots.
    #[error("mesh `{target}` is deformed but not held by a Shape in the scene graph")]
    MeshWithoutShape {
        /// The target.
        target: String,
    },
    /// An added pivot wraps no node.
    #[error("added pivot `{pivot}` wraps no node")]
    EmptyPivot {
        /// The pivot's name.
        pivot: String,
    },
    /// An added pivot wraps nodes of different parents (once the earlier pivots are in
    /// place), or a node that does not exist.
    #[error("added pivot `{pivot}` wraps nodes that are not siblings")]
    PivotNotSiblings {
        /// The pivot's name.
        pivot: String,
    },
}

/// Writes the model with its tables in the given flavour.
///
/// The same model always gives the same bytes.
///
/// ```
/// use fdt_formats::{OutputModel, mpeg4_vrml::{self, Flavour}};
/// let scene = fdt_scene::Scene::default();
/// let tables = fdt_table::FaceDefTables::default();
/// let text = mpeg4_vrml::write(&OutputModel::new("empty", &scene, &tables), Flavour::Wrl).unwrap();
/// assert!(text.starts_with("#VRML V2.0 utf8\n"));
/// assert!(text.contains("Face {"));
/// ```
pub fn write(model: &OutputModel, flavour: Flavour) -> Result<String, WriteError> {
    writer::write(model, flavour)
}
