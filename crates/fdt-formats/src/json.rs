//! The JSON output: the tables and what they refer to, under a documented, versioned schema.
//!
//! The schema is `docs/output-formats.md`; in short:
//!
//! ```json
//! { "schema": "fdt-build/faceDefTables", "version": 1, "model": "head",
//!   "objects": [ { "name": "Skin", "kind": "mesh", "vertices": 468, "polygons": 898 },
//!                { "name": "LeftEye", "kind": "transform", "center": [3.1, 2.0, 1.5] } ],
//!   "featurePoints": [ { "label": "2.1", "position": [0, -6.5, 1.2] } ],
//!   "pivots": [ { "name": "LeftEyePivot", "center": [3.1, 2.0, 1.5], "wraps": ["LeftEye"] } ],
//!   "tables": [ { "fapID": 3, "highLevelSelect": 1,
//!                 "faceDefMesh": [ { "target": "Skin", "intervalBorders": [0, 1024],
//!                                    "coordIndex": [17], "displacements": [[0, -0.01, 0]] } ],
//!                 "faceDefTransform": [] } ] }
//! ```
//!
//! Keys always appear in this order; lists are in table order (tables sorted by FAP and
//! highLevelSelect as the compiler produced them), feature points in label order. Numbers are
//! shortest round trip: `f32` for the tables, `f64` for positions.
//!
//! The reader accepts any document of the same major `version`, ignores keys it does not know
//! (later minor additions) and checks the tables with [`FaceDefTables::validate`].

use crate::model::OutputModel;
use crate::names::find_mesh_target;
use crate::number::{push_f32, push_f64};
use fdt_scene::NodeKind;
use fdt_table::{FaceDefMesh, FaceDefTables, FaceDefTransform, FapTable, TransformField};
use serde::Deserialize;
use std::fmt::Write;

/// The `"schema"` value of every document.
pub const SCHEMA_NAME: &str = "fdt-build/faceDefTables";
/// The schema version this crate writes and reads. Bumped on any change a version-1 reader
/// would misread; additions of new keys do not bump it.
pub const SCHEMA_VERSION: u32 = 1;

/// A scene object listed in the document, for tooling that needs no scene parser.
#[derive(Debug, Clone, PartialEq, Deserialize)]
#[serde(tag = "kind", rename_all = "lowercase")]
pub enum JsonObject {
    /// A mesh (a FaceDefMesh target name).
    Mesh {
        /// Its label (what tables call it).
        name: String,
        /// Vertex count.
        vertices: u64,
        /// Polygon count.
        polygons: u64,
    },
    /// A named Transform of the scene, or an added pivot.
    Transform {
        /// Its name.
        name: String,
        /// Its `center` field.
        center: [f64; 3],
    },
}

/// An added pivot Transform, as listed in the document.
#[derive(Debug, Clone, PartialEq, Deserialize)]
pub struct JsonPivot {
    /// The Transform's name.
    pub name: String,
    /// Its center, in the wrapped nodes' parent's coordinates.
    pub center: [f64; 3],
    /// Names of the nodes it wraps (`node#N` for unnamed ones).
    pub wraps: Vec<String>,
}

/// A feature point as listed in the document.
#[derive(Debug, Clone, PartialEq, Deserialize)]
pub struct JsonFeaturePoint {
    /// Label such as `2.1`.
    pub label: String,
    /// World position.
    pub position: [f64; 3],
}

/// A whole document, as read.
#[derive(Debug, Clone, PartialEq)]
pub struct JsonDocument {
    /// The `version` it was written with.
    pub version: u32,
    /// The model's name.
    pub model: String,
    /// Meshes and Transforms of the scene.
    pub objects: Vec<JsonObject>,
    /// Feature points in label order.
    pub feature_points: Vec<JsonFeaturePoint>,
    /// Added pivots.
    pub pivots: Vec<JsonPivot>,
    /// The tables.
    pub tables: FaceDefTables,
}

/// Why a JSON document could not be read.
#[derive(Debug, Clone, PartialEq, Eq, thiserror::Error)]
pub enum JsonError {
    /// Not JSON, or not this schema's shape.
    #[error("{line}:{column}: {message}")]
    Syntax {
        /// 1-based line.
        line: usize,
        /// 1-based column.
        column: usize,
        /// What the JSON parser said.
        message: String,
    },
    /// `"schema"` is not [`SCHEMA_NAME`].
    #[error(
        "not an fdt-build tables document: \"schema\" is {found:?}, expected \"{SCHEMA_NAME}\""
    )]
    WrongSchema {
        /// The value found.
        found: String,
    },
    /// Written with a schema version this reader does not know.
    #[error(
        "schema version {found} is not supported (this fdt-build reads version {SCHEMA_VERSION}); use a newer fdt-build"
    )]
    Version {
        /// The version found.
        found: u32,
    },
    /// A table breaks a rule (borders, counts, ids).
    #[error("invalid table: {0}")]
    Table(String),
}

impl JsonError {
    /// Where in the text the error is (1-based line and column), when known.
    pub fn line_col(&self) -> Option<(usize, usize)> {
        match self {
            JsonError::Syntax { line, column, .. } => Some((*line, *column)),
            _ => None,
        }
    }

    /// As a diagnostic pointing into `text` (file `file` of a source map).
    pub fn to_diagnostic(&self, file: fdt_diag::FileId, text: &str) -> fdt_diag::Diagnostic {
        let mut d = fdt_diag::Diagnostic::error(match self {
            JsonError::Syntax { message, .. } => message.clone(),
            other => other.to_string(),
        })
        .with_code("json::read");
        if let Some((line, col)) = self.line_col() {
            let off = offset_of(text, line, col);
            let end = text[off..]
                .char_indices()
                .nth(1)
                .map_or(text.len(), |(i, _)| off + i);
            d = d.with_label(file, fdt_diag::Span::new(off, end), "here");
        }
        let help = match self {
            JsonError::Syntax { .. } => {
                "the file must follow the schema in docs/output-formats.md; regenerate it with `fdt-build --format json`"
            }
            JsonError::WrongSchema { .. } => {
                "only JSON written by `fdt-build --format json` can be read"
            }
            JsonError::Version { .. } => {
                "upgrade fdt-build, or regenerate the file with this version"
            }
            JsonError::Table(_) => {
                "regenerate the file with fdt-build; it was edited or is damaged"
            }
        };
        d.with_help(help)
    }
}

/// Byte offset of a 1-based line and (character) column.
fn offset_of(text: &str, line: usize, col: usize) -> usize {
    let mut off = 0;
    for (i, l) in text.split_inclusive('\n').enumerate() {
        if i + 1 == line {
            return off
                + l.char_indices()
                    .nth(col.saturating_sub(1))
                    .map_or(l.len(), |(c, _)| c);
        }
        off += l.len();
    }
    text.len()
}

/// Writes the document. The same model always gives the same bytes.
///
/// ```
/// use fdt_formats::{OutputModel, json};
/// let scene = fdt_scene::Scene::default();
/// let tables = fdt_table::FaceDefTables::default();
/// let text = json::write(&OutputModel::new("head", &scene, &tables));
/// let doc = json::read(&text).unwrap();
/// assert_eq!(doc.model, "head");
/// assert_eq!(doc.version, json::SCHEMA_VERSION);
/// ```
pub fn write(model: &OutputModel) -> String {
    let mut out = String::with_capacity(1 << 16);
    out.push_str("{\n");
    let _ = writeln!(out, "  \"schema\": {},", quote(SCHEMA_NAME));
    let _ = writeln!(out, "  \"version\": {SCHEMA_VERSION},");
    let _ = writeln!(out, "  \"model\": {},", quote(&model.name));
    write_objects(&mut out, model);
    write_feature_points(&mut out, model);
    write_pivots(&mut out, model);
    out.push_str("  \"tables\": [");
    for (i, t) in model.tables.tables.iter().enumerate() {
        out.push_str(if i == 0 { "\n" } else { ",\n" });
        write_table(&mut out, t);
    }
    out.push_str(if model.tables.tables.is_empty() {
        "]\n"
    } else {
        "\n  ]\n"
    });
    out.push_str("}\n");
    out
}

fn quote(s: &str) -> String {
    serde_json::to_string(s).unwrap_or_else(|_| "\"\"".to_string())
}

fn push_vec3_f64(out: &mut String, v: [f64; 3]) {
    out.push('[');
    push_f64(out, v[0]);
    out.push_str(", ");
    push_f64(out, v[1]);
    out.push_str(", ");
    push_f64(out, v[2]);
    out.push(']');
}

fn push_f32s(out: &mut String, v: &[f32]) {
    out.push('[');
    for (i, x) in v.iter().enumerate() {
        if i > 0 {
            out.push_str(", ");
        }
        push_f32(out, *x);
    }
    out.push(']');
}

/// Writes `"key": [` items `]` with one item a line, or `[]` when empty.
fn write_list<T>(
    out: &mut String,
    key: &str,
    indent: &str,
    items: &[T],
    last: bool,
    mut item: impl FnMut(&mut String, &T),
) {
    let _ = write!(out, "{indent}\"{key}\": [");
    for (i, it) in items.iter().enumerate() {
        out.push_str(if i == 0 { "\n" } else { ",\n" });
        out.push_str(indent);
        out.push_str("  ");
        item(out, it);
    }
    if !items.is_empty() {
        out.push('\n');
        out.push_str(indent);
    }
    out.push(']');
    out.push_str(if last { "\n" } else { ",\n" });
}

fn write_objects(out: &mut String, model: &OutputModel) {
    let scene = model.scene;
    let mut items: Vec<String> = Vec::new();
    for (i, m) in scene.meshes.iter().enumerate() {
        let label = scene.mesh_label(fdt_scene::MeshId(i as u32));
        items.push(format!(
            "{{ \"name\": {}, \"kind\": \"mesh\", \"vertices\": {}, \"polygons\": {} }}",
            quote(&label),
            m.positions.len(),
            m.polygons.len()
        ));
    }
    for n in &scene.nodes {
        if let (None, Some(name), NodeKind::Transform(t)) = (n.use_of, &n.name, &n.kind) {
            let mut s = format!(
                "{{ \"name\": {}, \"kind\": \"transform\", \"center\": ",
                quote(name)
            );
            push_vec3_f64(&mut s, t.center.to_array());
            s.push_str(" }");
            items.push(s);
        }
    }
    for p in &model.pivots {
        let mut s = format!(
            "{{ \"name\": {}, \"kind\": \"transform\", \"center\": ",
            quote(&p.name)
        );
        push_vec3_f64(&mut s, p.center);
        s.push_str(" }");
        items.push(s);
    }
    write_list(out, "objects", "  ", &items, false, |o, s| o.push_str(s));
}

fn write_feature_points(out: &mut String, model: &OutputModel) {
    let fps = model.feature_points_in_label_order();
    write_list(out, "featurePoints", "  ", &fps, false, |o, (label, p)| {
        let _ = write!(o, "{{ \"label\": {}, \"position\": ", quote(label));
        push_vec3_f64(o, *p);
        o.push_str(" }");
    });
}

fn write_pivots(out: &mut String, model: &OutputModel) {
    let scene = model.scene;
    write_list(out, "pivots", "  ", &model.pivots, false, |o, p| {
        let _ = write!(o, "{{ \"name\": {}, \"center\": ", quote(&p.name));
        push_vec3_f64(o, p.center);
        o.push_str(", \"wraps\": [");
        for (i, n) in p.wraps.iter().enumerate() {
            if i > 0 {
                o.push_str(", ");
            }
            let name = scene
                .nodes
                .get(n.0 as usize)
                .and_then(|nd| nd.name.clone())
                .unwrap_or_else(|| format!("node#{}", n.0));
            o.push_str(&quote(&name));
        }
        o.push_str("] }");
    });
}

fn write_table(out: &mut String, t: &FapTable) {
    out.push_str("    {\n");
    let _ = writeln!(out, "      \"fapID\": {},", t.fap_id);
    let _ = writeln!(out, "      \"highLevelSelect\": {},", t.high_level_select);
    write_list(out, "faceDefMesh", "      ", &t.meshes, false, write_mesh);
    write_list(
        out,
        "faceDefTransform",
        "      ",
        &t.transforms,
        true,
        write_transform,
    );
    out.push_str("    }");
}

fn write_mesh(out: &mut String, m: &FaceDefMesh) {
    const IN: &str = "          ";
    out.push_str("{\n");
    let _ = writeln!(out, "{IN}\"target\": {},", quote(&m.target));
    let _ = write!(out, "{IN}\"intervalBorders\": [");
    for (i, b) in m.borders.iter().enumerate() {
        let _ = write!(out, "{}{b}", if i > 0 { ", " } else { "" });
    }
    out.push_str("],\n");
    let _ = write!(out, "{IN}\"coordIndex\": [");
    for (i, b) in m.indices.iter().enumerate() {
        let _ = write!(out, "{}{b}", if i > 0 { ", " } else { "" });
    }
    out.push_str("],\n");
    let _ = write!(out, "{IN}\"displacements\": [");
    for (i, d) in m.displacements.iter().enumerate() {
        out.push_str(if i > 0 { ", " } else { "" });
        push_f32s(out, d);
    }
    out.push_str("]\n        }");
}

fn write_transform(out: &mut String, t: &FaceDefTransform) {
    const IN: &str = "          ";
    let field_id = match t.field {
        TransformField::Rotation => 1,
        TransformField::Scale => 2,
        TransformField::Translation => 3,
    };
    out.push_str("{\n");
    let _ = writeln!(out, "{IN}\"target\": {},", quote(&t.target));
    let _ = writeln!(out, "{IN}\"fieldId\": {field_id},");
    let _ = write!(out, "{IN}\"rotationDef\": ");
    push_f32s(out, &t.rotation);
    let _ = write!(out, ",\n{IN}\"scaleDef\": ");
    push_f32s(out, &t.scale);
    let _ = write!(out, ",\n{IN}\"translationDef\": ");
    push_f32s(out, &t.translation);
    out.push_str("\n        }");
}

#[derive(Deserialize)]
#[serde(rename_all = "camelCase")]
struct RawDoc {
    schema: String,
    version: u32,
    #[serde(default)]
    model: String,
    #[serde(default)]
    objects: Vec<JsonObject>,
    #[serde(default)]
    feature_points: Vec<JsonFeaturePoint>,
    #[serde(default)]
    pivots: Vec<JsonPivot>,
    #[serde(default)]
    tables: Vec<RawTable>,
}

#[derive(Deserialize)]
struct RawHead {
    schema: Option<serde_json::Value>,
    version: Option<serde_json::Value>,
}

#[derive(Deserialize)]
#[serde(rename_all = "camelCase")]
struct RawTable {
    #[serde(rename = "fapID")]
    fap_id: u8,
    #[serde(default = "one")]
    high_level_select: u8,
    #[serde(default)]
    face_def_mesh: Vec<RawMesh>,
    #[serde(default)]
    face_def_transform: Vec<RawTransform>,
}

fn one() -> u8 {
    1
}

#[derive(Deserialize)]
#[serde(rename_all = "camelCase")]
struct RawMesh {
    target: String,
    interval_borders: Vec<i32>,
    coord_index: Vec<u32>,
    displacements: Vec<[f32; 3]>,
}

#[derive(Deserialize)]
#[serde(rename_all = "camelCase")]
struct RawTransform {
    target: String,
    field_id: u8,
    #[serde(default = "default_rotation")]
    rotation_def: [f32; 4],
    #[serde(default = "default_scale")]
    scale_def: [f32; 3],
    #[serde(default)]
    translation_def: [f32; 3],
}

fn default_rotation() -> [f32; 4] {
    [0.0, 0.0, 1.0, 0.0]
}

fn default_scale() -> [f32; 3] {
    [1.0, 1.0, 1.0]
}

fn syntax(e: &serde_json::Error) -> JsonError {
    // serde_json appends " at line L column C"; the fields carry those already.
    let full = e.to_string();
    let message = match full.rfind(" at line ") {
        Some(i) => full[..i].to_string(),
        None => full,
    };
    JsonError::Syntax {
        line: e.line().max(1),
        column: e.column().max(1),
        message,
    }
}

/// Reads a document written by [`write()`] (of this schema version).
pub fn read(text: &str) -> Result<JsonDocument, JsonError> {
    // Check the schema and version first, so a wrong file gets that message rather than a
    // complaint about some missing key.
    let head: RawHead = serde_json::from_str(text).map_err(|e| syntax(&e))?;
    match head.schema.as_ref().and_then(|v| v.as_str()) {
        Some(SCHEMA_NAME) => {}
        _ => {
            return Err(JsonError::WrongSchema {
                found: head.schema.map_or("missing".to_string(), |v| v.to_string()),
            });
        }
    }
    if let Some(v) = head.version.as_ref().and_then(|v| v.as_u64())
        && v != u64::from(SCHEMA_VERSION)
    {
        return Err(JsonError::Version {
            found: u32::try_from(v).unwrap_or(u32::MAX),
        });
    }
    let raw: RawDoc = serde_json::from_str(text).map_err(|e| syntax(&e))?;
    debug_assert_eq!(raw.schema, SCHEMA_NAME);
    let mut tables = Vec::with_capacity(raw.tables.len());
    for t in raw.tables {
        let mut meshes = Vec::with_capacity(t.face_def_mesh.len());
        for m in t.face_def_mesh {
            meshes.push(FaceDefMesh {
                target: m.target,
                borders: m.interval_borders,
                indices: m.coord_index,
                displacements: m.displacements,
            });
        }
        let mut transforms = Vec::with_capacity(t.face_def_transform.len());
        for x in t.face_def_transform {
            let field = match x.field_id {
                1 => TransformField::Rotation,
                2 => TransformField::Scale,
                3 => TransformField::Translation,
                other => {
                    return Err(JsonError::Table(format!(
                        "FAP {}: FaceDefTransform `{}` has fieldId {other}; expected 1 (rotation), 2 (scale) or 3 (translation)",
                        t.fap_id, x.target
                    )));
                }
            };
            transforms.push(FaceDefTransform {
                target: x.target,
                field,
                rotation: x.rotation_def,
                scale: x.scale_def,
                translation: x.translation_def,
            });
        }
        tables.push(FapTable {
            fap_id: t.fap_id,
            high_level_select: t.high_level_select,
            meshes,
            transforms,
        });
    }
    let tables = FaceDefTables { tables };
    tables
        .validate()
        .map_err(|e| JsonError::Table(e.to_string()))?;
    Ok(JsonDocument {
        version: raw.version,
        model: raw.model,
        objects: raw.objects,
        feature_points: raw.feature_points,
        pivots: raw.pivots,
        tables,
    })
}

/// Checks that every table target of `model` names a mesh or Transform of its scene, so the
/// JSON a tool reads refers to objects it lists.
pub fn unresolved_targets(model: &OutputModel) -> Vec<String> {
    let mut out = Vec::new();
    for t in &model.tables.tables {
        for m in &t.meshes {
            if find_mesh_target(model, &m.target).is_none() && !out.contains(&m.target) {
                out.push(m.target.clone());
            }
        }
        for x in &t.transforms {
            if crate::names::find_transform_target(model, &x.target).is_none()
                && !out.contains(&x.target)
            {
                out.push(x.target.clone());
            }
        }
    }
    out
}
