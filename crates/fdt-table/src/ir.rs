//! The FaceDefTables IR: what an MPEG-4 decoder needs to animate a model, and nothing else.
//!
//! Mirrors the BIFS nodes `FaceDefTables`, `FaceDefMesh` and `FaceDefTransform`: for each FAP
//! (and, for FAPs 1 and 2, each viseme or expression selected by `high_level_select`), the
//! piecewise-linear vertex displacements of meshes and the transform changes of Transform nodes.
//! Targets are named: a mesh by the name of its IndexedFaceSet (or Shape) in the scene, a
//! transform by its Transform node's name.

use serde::{Deserialize, Serialize};

/// All tables of one model.
#[derive(Debug, Clone, Default, PartialEq, Serialize, Deserialize)]
pub struct FaceDefTables {
    /// One entry per (fapID, highLevelSelect), sorted by that pair.
    pub tables: Vec<FapTable>,
}

/// The deformations driven by one FAP (or one viseme/expression).
#[derive(Debug, Clone, Default, PartialEq, Serialize, Deserialize)]
pub struct FapTable {
    /// 1..=68.
    pub fap_id: u8,
    /// For FAP 1 the viseme (1..=14), for FAP 2 the expression (1..=6); 1 otherwise, as BIFS defaults.
    pub high_level_select: u8,
    /// Vertex displacement tables.
    pub meshes: Vec<FaceDefMesh>,
    /// Transform node changes.
    pub transforms: Vec<FaceDefTransform>,
}

/// Piecewise-linear displacements of some vertices of one mesh.
///
/// `borders` are strictly increasing and contain exactly one 0. `displacements` has
/// `(borders.len() - 1) * indices.len()` entries, vertex-major: all intervals of `indices[0]`,
/// then all of `indices[1]`, …, in the mesh's local coordinates, per FAP unit.
#[derive(Debug, Clone, Default, PartialEq, Serialize, Deserialize)]
pub struct FaceDefMesh {
    /// Name of the mesh (IndexedFaceSet) in the scene.
    pub target: String,
    /// Interval borders in FAP units.
    pub borders: Vec<i32>,
    /// Vertex indices into the mesh's coordinates.
    pub indices: Vec<u32>,
    /// Displacement per FAP unit, per vertex per interval.
    pub displacements: Vec<[f32; 3]>,
}

/// Which field of a Transform a [`FaceDefTransform`] drives (BIFS `fieldId`).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "lowercase")]
pub enum TransformField {
    /// `fieldId 1`: rotation = (axis, angle · F).
    Rotation,
    /// `fieldId 2`: scale.
    Scale,
    /// `fieldId 3`: translation.
    Translation,
}

/// A change of one Transform node's field, proportional to the FAP value.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct FaceDefTransform {
    /// Name of the Transform node in the scene.
    pub target: String,
    /// Which field.
    pub field: TransformField,
    /// `rotationDef`: axis x, y, z and angle per FAP unit (radians).
    pub rotation: [f32; 4],
    /// `scaleDef`: scale change per FAP unit.
    pub scale: [f32; 3],
    /// `translationDef`: translation per FAP unit.
    pub translation: [f32; 3],
}

impl FaceDefTables {
    /// The table of `(fap_id, high_level_select)`, if there is one (the first, if several).
    pub fn get(&self, fap_id: u8, high_level_select: u8) -> Option<&FapTable> {
        self.tables
            .iter()
            .find(|t| t.fap_id == fap_id && t.high_level_select == high_level_select)
    }

    /// Sorts the tables by `(fap_id, high_level_select)`, keeping the order of equal keys:
    /// the canonical order the compiler emits and the evaluator composes rotations in.
    pub fn sort(&mut self) {
        self.tables.sort_by_key(|t| (t.fap_id, t.high_level_select));
    }
}
