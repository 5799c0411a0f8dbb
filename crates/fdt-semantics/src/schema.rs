//! The contents of a `semantics.toml`, checked against the schema but not yet against a scene.
//!
//! Every value keeps where it was written ([`SrcSpan`]), so that [`crate::resolve()`] can point
//! at the right place when the scene disagrees (an object that does not exist, a vertex index
//! past the end of a mesh).

use crate::model::{FapuKind, FpId, Role};
use fdt_diag::FileId;
pub use fdt_scene::SrcSpan;
use glam::DVec3;
use std::path::PathBuf;

/// A value with the place it was written.
#[derive(Debug, Clone, PartialEq)]
pub struct Located<T> {
    /// The value.
    pub value: T,
    /// Where it was written.
    pub at: SrcSpan,
}

/// A parsed and schema-checked semantics file.
#[derive(Debug, Clone, PartialEq)]
pub struct SemanticsFile {
    /// The file in the [`fdt_diag::SourceMap`].
    pub file: FileId,
    /// The path it was read from (`None` when parsed from memory).
    pub path: Option<PathBuf>,
    /// `[model]`.
    pub model: ModelInfo,
    /// `[objects]` and `[objects.extra]`, in file order.
    pub objects: Vec<ObjectBinding>,
    /// `[feature_points]` followed by the entries of `feature_point_file`, in file order.
    pub feature_points: Vec<FpBinding>,
    /// The top-level `feature_point_file`, as written (relative to the semantics file).
    pub feature_point_file: Option<Located<String>>,
    /// `[absent]`: feature points the model lacks, with the reason.
    pub absent: Vec<AbsentFp>,
    /// `[frame]`: an explicit face frame.
    pub frame: Option<FrameOverride>,
    /// `[fapu]`: explicit FAPU values.
    pub fapu: Vec<FapuOverride>,
    /// `[faps.N]`: overrides of the FAP implementation table, by FAP number, ascending.
    pub faps: Vec<FapOverride>,
    /// `[lip_contours]`: lip contours replaced, added or removed, in the order written.
    pub lip_contours: Vec<LipContourOverride>,
    /// Where each top-level key or table (`model`, `feature_points`, …) was written.
    pub sections: Vec<(String, SrcSpan)>,
}

impl SemanticsFile {
    /// The explicit value of a FAPU, if the file sets it (model units before /1024; AU in rad).
    pub fn fapu_override(&self, kind: FapuKind) -> Option<&FapuOverride> {
        self.fapu.iter().find(|o| o.kind == kind)
    }

    /// Whether the file declares this feature point absent.
    pub fn absent(&self, id: FpId) -> Option<&AbsentFp> {
        self.absent.iter().find(|a| a.id == id)
    }

    /// Where a top-level key or table was written.
    pub fn section(&self, name: &str) -> Option<SrcSpan> {
        self.sections
            .iter()
            .find(|(k, _)| k == name)
            .map(|(_, at)| *at)
    }

    /// The binding of a feature point, if the file has one.
    pub fn feature_point(&self, id: FpId) -> Option<&FpBinding> {
        self.feature_points.iter().find(|b| b.id == id)
    }
}

/// `[model]`: what the model is.
#[derive(Debug, Clone, PartialEq)]
pub struct ModelInfo {
    /// `name` (required).
    pub name: Located<String>,
    /// `description`.
    pub description: Option<String>,
    /// `units` (informative: `cm`, `m`, `mm`).
    pub units: Option<String>,
    /// `source`: where the model comes from.
    pub source: Option<String>,
    /// `license`.
    pub license: Option<String>,
}

/// One `role = "object"` line.
#[derive(Debug, Clone, PartialEq)]
pub struct ObjectBinding {
    /// The role.
    pub role: Role,
    /// Where the role key was written.
    pub role_at: SrcSpan,
    /// The scene object's name.
    pub object: Located<String>,
}

/// One feature point binding, from `[feature_points]` or the feature point list.
#[derive(Debug, Clone, PartialEq)]
pub struct FpBinding {
    /// The label.
    pub id: FpId,
    /// Where the label was written.
    pub id_at: SrcSpan,
    /// How the point is given.
    pub spec: FpSpec,
}

/// How a feature point is given.
#[derive(Debug, Clone, PartialEq)]
pub enum FpSpec {
    /// A vertex of an object's mesh: `{ object = "face", vertex = 152 }`.
    Vertex {
        /// The scene object (node or mesh name).
        object: Located<String>,
        /// The index into that mesh's positions.
        vertex: Located<u32>,
    },
    /// The centroid of vertices of one mesh: `{ object = "LeftEye", centroid = [0, 1, 2] }`.
    Centroid {
        /// The scene object.
        object: Located<String>,
        /// The vertex indices averaged.
        vertices: Vec<Located<u32>>,
    },
    /// Explicit world coordinates: `{ point = [0.0, -6.5, -2.0] }`.
    Point(Located<DVec3>),
}

impl FpSpec {
    /// The object it names, if any.
    pub fn object(&self) -> Option<&Located<String>> {
        match self {
            FpSpec::Vertex { object, .. } | FpSpec::Centroid { object, .. } => Some(object),
            FpSpec::Point(_) => None,
        }
    }
}

/// One `[absent]` line.
#[derive(Debug, Clone, PartialEq)]
pub struct AbsentFp {
    /// The label.
    pub id: FpId,
    /// Where it was written.
    pub id_at: SrcSpan,
    /// Why the model lacks it.
    pub reason: String,
}

/// `[frame]`: the face frame given explicitly, in world coordinates.
#[derive(Debug, Clone, PartialEq)]
pub struct FrameOverride {
    /// The face's left.
    pub x: Located<DVec3>,
    /// Up.
    pub y: Located<DVec3>,
    /// The origin (default: the pupils' midpoint when known, else the world origin).
    pub origin: Option<Located<DVec3>>,
    /// The `[frame]` key.
    pub at: SrcSpan,
}

/// One `[fapu]` line.
#[derive(Debug, Clone, PartialEq)]
pub struct FapuOverride {
    /// Which unit.
    pub kind: FapuKind,
    /// The neutral distance in model units, before /1024 (for AU: the unit in radians).
    pub value: Located<f64>,
}

/// One entry of `[lip_contours]`, kept as TOML for the FAP implementation table to interpret.
#[derive(Debug, Clone, PartialEq)]
pub struct LipContourOverride {
    /// The contour's name (`lower_inner`, …, or a new one).
    pub name: String,
    /// Where the value was written.
    pub at: SrcSpan,
    /// The value: a list of FP ids, empty to remove the contour.
    pub value: toml::Value,
}

/// One `[faps.N]` table, kept as TOML for the FAP implementation table to interpret.
#[derive(Debug, Clone, PartialEq)]
pub struct FapOverride {
    /// The FAP number, 1..=68.
    pub fap: u8,
    /// Where `N` was written.
    pub at: SrcSpan,
    /// The table's contents.
    pub value: toml::Value,
    /// Where each key of the table was written (for errors the table reports).
    pub keys: Vec<(String, SrcSpan)>,
}
