//! The report's data model: what the JSON output holds, field for field (schema
//! [`SCHEMA`], documented in `docs/report.md`).

use fdt_model::OffSkin;
use serde::{Deserialize, Serialize};

/// The schema name and version written in every JSON report's `schema` field. A change that
/// removes or renames a field, or changes a field's meaning, bumps the number.
pub const SCHEMA: &str = "fdt-build-report/1";

/// A whole report: the model, every FAP, the visemes and expressions, and the findings.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct Report {
    /// Always [`SCHEMA`].
    pub schema: String,
    /// The model and its measured face.
    pub model: ModelInfo,
    /// The thresholds the checks were judged by.
    pub thresholds: crate::gate::Thresholds,
    /// One entry per low-level FAP 3..=68, in FAP order.
    pub faps: Vec<FapReport>,
    /// One entry per viseme (FAP 1) and expression (FAP 2), in (fap, select) order.
    pub high_level: Vec<HighLevelReport>,
    /// Regions that share vertices: pairs of low-level FAPs, in FAP order.
    pub overlaps: Vec<Overlap>,
    /// The FAP streams the report was asked to play (`--fap`), in the order given; left out of
    /// the JSON when there are none.
    #[serde(default, skip_serializing_if = "Vec::is_empty")]
    pub streams: Vec<StreamReport>,
    /// Everything that fails a check or deserves attention, in a stable order.
    pub findings: Vec<Finding>,
    /// Counts for a build script.
    pub summary: Summary,
}

/// The model, its face frame, FAPU and feature points.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct ModelInfo {
    /// `[model] name`.
    pub name: String,
    /// The face frame in world coordinates.
    pub frame: Frame,
    /// The FAPU.
    pub fapu: Vec<FapuValue>,
    /// The objects that play a role.
    pub objects: Vec<ObjectInfo>,
    /// Feature points found, absent (declared by the author) and missing (neither).
    pub feature_points: FeaturePoints,
    /// Skin vertices no FAP moves.
    pub unmoved: Unmoved,
}

/// The face frame (design.md §3): +x the face's left, +y up, +z out of the face.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct Frame {
    /// Origin, world coordinates.
    pub origin: [f64; 3],
    /// The face's left, a world direction.
    pub x: [f64; 3],
    /// Up.
    pub y: [f64; 3],
    /// Out of the face.
    pub z: [f64; 3],
}

/// One FAPU.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct FapuValue {
    /// `IRISD0`, `ES0`, `ENS0`, `MNS0`, `MW0` or `AU`.
    pub name: String,
    /// The neutral-face distance in model units (the unit × 1024; for AU the unit, radians).
    pub distance: f64,
    /// One FAP unit (distance / 1024; AU in radians).
    pub unit: f64,
}

/// An object with a role.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct ObjectInfo {
    /// The role key (`skin`, `left_eye`, …).
    pub role: String,
    /// The scene name the semantics gave.
    pub name: String,
    /// The meshes below it (table target names).
    pub meshes: Vec<String>,
    /// Their vertex count.
    pub vertices: usize,
}

/// Feature points of the standard against the model.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct FeaturePoints {
    /// Every FP the model has, in FP order.
    pub found: Vec<FpPlacement>,
    /// FPs the semantics declared absent, with the author's reason.
    pub absent: Vec<AbsentFp>,
    /// FPs of the standard the model neither has nor declares absent.
    pub missing: Vec<String>,
}

/// Where one FP sits.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct FpPlacement {
    /// Its label (`8.3`).
    pub fp: String,
    /// `vertex`, `centroid` or `point`.
    pub source: String,
    /// The table target of its mesh, for vertex and centroid FPs.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub mesh: Option<String>,
    /// Its vertex, for vertex FPs.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub vertex: Option<u32>,
    /// World position.
    pub position: [f64; 3],
}

/// An FP declared absent.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct AbsentFp {
    /// Its label.
    pub fp: String,
    /// Why, as the author wrote.
    pub reason: String,
}

/// Skin vertices no table moves.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct Unmoved {
    /// Skin vertices in all.
    pub skin_vertices: usize,
    /// Those no low-level FAP moves.
    pub count: usize,
}

/// What the report says about one low-level FAP.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct FapReport {
    /// 3..=68.
    pub fap: u8,
    /// The standard's name (`open_jaw`).
    pub name: String,
    /// True when a table was written.
    pub implemented: bool,
    /// Why not, or what it acts on (from the compiler's coverage).
    pub reason: String,
    /// `slide`, `rotate`, `translate` or `transform`, when the table has an entry.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub kind: Option<String>,
    /// The FP it drives.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub fp: Option<String>,
    /// The FAPU (`MNS`, …).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub fapu: Option<String>,
    /// The amplitude range the table is built for.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub range: Option<[i32; 2]>,
    /// Table targets (meshes and Transforms) it acts on.
    pub objects: Vec<String>,
    /// The region in words (bounds, seam, excluded contours).
    pub region: String,
    /// The weight function's name.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub weight: Option<String>,
    /// Vertices in its tables.
    pub region_vertices: usize,
    /// Intervals of its most finely divided FaceDefMesh (borders − 1).
    pub intervals: usize,
    /// Largest world displacement of any vertex at either end of the range (model units).
    pub peak_displacement: f64,
    /// The measured checks (none when not implemented).
    pub checks: Checks,
}

/// The checks of design.md §5 for one FAP; `None` where a check does not apply.
#[derive(Debug, Clone, Default, PartialEq, Serialize, Deserialize)]
pub struct Checks {
    /// How exactly the FP follows amplitude × FAPU (over [`Checks::reach`] when that is given).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub fp_accuracy: Option<FpAccuracy>,
    /// The amplitudes the FP can follow, where they are less than the range: a rotated FP (an
    /// upper lid at the top of its eyeball, the chin) reaches the end of its arc there and
    /// stays.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub reach: Option<[i32; 2]>,
    /// Vertices that move although they lie outside the FAP's region.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub locality: Option<VertexCheck>,
    /// Triangle normal flips at the low and the high end of the range.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub flips: Option<Flips>,
    /// Worst distance of a moved vertex from the neutral surface / the FAP's displacement
    /// (slide FAPs), over the range ends.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub surface_departure: Option<f64>,
    /// Which moved vertices leave the surface (slide FAPs): how many by more than the limit
    /// the report was collected with, and the worst of them.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub departed: Option<Departed>,
    /// Vertices across an opening (the other lip, the other lid) that move.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub leakage: Option<Leakage>,
    /// Left/right mirror error against the partner FAP.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub mirror: Option<Mirror>,
}

/// Feature-point accuracy (fractions of |F·FAPU|, worst over the test amplitudes).
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct FpAccuracy {
    /// |driven − F·FAPU| / |F·FAPU|.
    pub driven_error: f64,
    /// Movement across the axis / |F·FAPU| (slides: depth not counted).
    pub off_axis: f64,
    /// Distance of the moved FP from the neutral surface / |F·FAPU| (slides).
    pub off_surface: f64,
}

/// The moved vertices of a slide FAP that leave the neutral surface, at either end of its range.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct Departed {
    /// The limit they were counted against (the surface-departure threshold).
    pub limit: f64,
    /// How many vertices leave the surface by more than `limit` of the displacement.
    pub over: usize,
    /// Up to ten of those, worst first.
    pub worst: Vec<DepartedVertex>,
}

/// One vertex that leaves the surface.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct DepartedVertex {
    /// `target:vertex`.
    pub vertex: String,
    /// Its distance from the neutral surface / the FAP's displacement, worst over the range
    /// ends.
    pub departure: f64,
    /// It lies on an open border of its mesh (moved outwards, it leaves the mesh, which no
    /// surface continues).
    pub on_border: bool,
    /// What the fold guards made its path do instead of following the skin, as the table's
    /// provenance says (`None`: the slide's own placement, on the skin wherever frontal
    /// localisation can put it; the FAP's FP).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub off_skin: Option<OffSkin>,
    /// It is the FAP's own feature point (how far it leaves the surface is the `fp-surface`
    /// check's, with its reason in the modelers' notes).
    #[serde(default, skip_serializing_if = "std::ops::Not::not")]
    pub feature_point: bool,
}

/// A count of offending vertices, with the first few named.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct VertexCheck {
    /// How many.
    pub count: usize,
    /// Up to ten of them, as `target:vertex`.
    pub examples: Vec<String>,
}

/// Flips at the two range ends.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct Flips {
    /// At `range[0]` (0 when the range starts at 0).
    pub low: usize,
    /// At `range[1]`.
    pub high: usize,
    /// The least orientation `n₀·n₁/|n₀|²` of a moved skin triangle at either end (1: as in
    /// the neutral face, 0: squashed flat or edge-on, below 0: turned over): how much room the
    /// FAP alone leaves for the FAPs a stream sends with it.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub least_orientation: Option<f64>,
}

/// Leakage across one opening.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct Leakage {
    /// The opening and the side that must stay still (`mouth: upper inner lip`).
    pub opening: String,
    /// The moved vertices of that side's contour.
    pub vertices: VertexCheck,
}

/// Mirror error against the partner FAP.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct Mirror {
    /// The partner (the other side's FAP).
    pub partner: u8,
    /// Worst offset difference / |F·FAPU| over the range ends; `None` when the skin is not
    /// symmetric (no vertex mirror map).
    pub error: Option<f64>,
}

/// A viseme or an expression at full intensity.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct HighLevelReport {
    /// 1 (viseme) or 2 (expression).
    pub fap: u8,
    /// The viseme/expression number.
    pub select: u8,
    /// Its name (`joy`, `p b m`).
    pub name: String,
    /// True when a table was written.
    pub implemented: bool,
    /// The low-level FAPs it combines, with their amplitudes.
    pub combines: Vec<(u8, i32)>,
    /// Vertices it moves.
    pub moved_vertices: usize,
    /// Largest world displacement (model units).
    pub peak_displacement: f64,
    /// Triangle flips at full intensity.
    pub flips: usize,
}

/// A FAP stream played on the tables ([`crate::streams::measure`]).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct StreamReport {
    /// The stream's file name.
    pub name: String,
    /// Frames per second (the stream's header).
    pub fps: f64,
    /// Frames played.
    pub frames: usize,
    /// Skin triangles turned over, summed over the frames (triangle-frames).
    pub turned: usize,
    /// Frames that turn a triangle over.
    pub folding_frames: usize,
    /// The FAPs the folding frames need most often (up to 12), the most often first.
    pub needed: Vec<StreamPart>,
    /// The most folded frames (up to 10), the most folded first, each taken apart.
    pub worst: Vec<StreamFrame>,
}

/// A FAP and how often a stream's folding frames need it.
#[derive(Debug, Clone, PartialEq, Eq, Serialize, Deserialize)]
pub struct StreamPart {
    /// The FAP (1: the viseme blend, 2: the expression blend).
    pub fap: u8,
    /// Its name.
    pub name: String,
    /// Folding frames that need it (fewer triangles turn over without it).
    pub frames: usize,
    /// Triangles those frames turn over.
    pub triangle_frames: usize,
}

/// One folding frame taken apart ([`crate::streams::explain_frame`]); FAPs with a triangle
/// count.
#[derive(Debug, Clone, PartialEq, Eq, Serialize, Deserialize)]
pub struct StreamFrame {
    /// The frame's index in the stream.
    pub frame: usize,
    /// Skin triangles it turns over.
    pub turned: usize,
    /// The FAPs that turn triangles over sent alone, with how many.
    pub alone: Vec<(u8, usize)>,
    /// The FAPs without which it turns fewer over, with the count without each.
    pub needed: Vec<(u8, usize)>,
    /// The FAPs without which it turns more over, with the count without each.
    pub countering: Vec<(u8, usize)>,
    /// Triangles the needed FAPs turn over sent alone.
    pub together: usize,
    /// The vertex most of its turned triangles share (`mesh:vertex`, as `explain --vertex`
    /// takes it).
    pub around: Option<String>,
}

/// Two regions that share vertices.
#[derive(Debug, Clone, PartialEq, Eq, Serialize, Deserialize)]
pub struct Overlap {
    /// The lower FAP number.
    pub a: u8,
    /// The higher.
    pub b: u8,
    /// Vertices both move.
    pub shared: usize,
}

/// How serious a finding is.
#[derive(Debug, Clone, Copy, PartialEq, Eq, PartialOrd, Ord, Serialize, Deserialize)]
#[serde(rename_all = "lowercase")]
pub enum Severity {
    /// Informative; never fails a build.
    Note,
    /// Fails the build under `--deny warnings`.
    Warning,
    /// Fails the build.
    Error,
}

impl Severity {
    /// `note`, `warning`, `error`.
    pub fn name(self) -> &'static str {
        match self {
            Severity::Note => "note",
            Severity::Warning => "warning",
            Severity::Error => "error",
        }
    }
}

/// One thing the report wants a reader to look at.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct Finding {
    /// How serious.
    pub severity: Severity,
    /// The check (`locality`, `leakage`, `flips`, …: see [`crate::gate::CHECKS`]).
    pub check: String,
    /// The FAP it concerns (1 and 2 with `select`).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub fap: Option<u8>,
    /// The viseme/expression number for FAPs 1 and 2.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub select: Option<u8>,
    /// In words, with the measured value and the threshold.
    pub message: String,
}

/// Counts.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
pub struct Summary {
    /// Low-level FAPs with a table.
    pub implemented: usize,
    /// Low-level FAPs considered (3..=68).
    pub low_level: usize,
    /// Visemes and expressions with a table.
    pub high_level_implemented: usize,
    /// Visemes and expressions considered.
    pub high_level: usize,
    /// Findings by severity.
    pub errors: usize,
    /// Warnings.
    pub warnings: usize,
    /// Notes.
    pub notes: usize,
}
