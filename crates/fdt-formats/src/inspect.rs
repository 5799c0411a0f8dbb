//! `fdt-build inspect FILE`: a summary of any output file (tables, objects, sizes, FAPs covered).
//!
//! The format is recognised by content first (the `.fdt` magic bytes, the `glTF` binary magic,
//! a JSON object with `"schema"` or `"asset"`), then by extension, so a renamed file still
//! inspects. Every reader used here is the one the round-trip tests check.

use crate::format::Format;
use fdt_table::FaceDefTables;
use serde::Serialize;
use std::collections::{BTreeMap, BTreeSet};
use std::fmt;
use std::path::{Path, PathBuf};

/// What `inspect` found in a file.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct InspectSummary {
    /// The file inspected.
    pub path: PathBuf,
    /// Its format.
    pub format: Format,
    /// File size in bytes.
    pub file_size: u64,
    /// The model's name, when the format stores it.
    pub model: Option<String>,
    /// Format-specific facts (`format version`, `written by`, section list …), in display order.
    pub details: Vec<(String, String)>,
    /// Scene objects (meshes with their sizes; Transforms).
    pub objects: Vec<ObjectSummary>,
    /// Number of feature points, when the format stores them.
    pub feature_points: Option<usize>,
    /// The tables, for every format that carries FaceDefTables (not glTF).
    pub tables: Option<TableSummary>,
}

/// One scene object.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct ObjectSummary {
    /// Its name as the file has it.
    pub name: String,
    /// `mesh`, `transform` or `gltf-mesh`.
    pub kind: String,
    /// Vertex count (meshes).
    pub vertices: Option<u64>,
    /// Polygon or triangle count (meshes).
    pub polygons: Option<u64>,
    /// Morph targets (glTF meshes).
    pub morph_targets: Option<usize>,
    /// Morph target names (glTF `extras.targetNames`), if given.
    pub morph_target_names: Vec<String>,
}

/// The tables in numbers.
#[derive(Debug, Clone, PartialEq, Eq, Serialize)]
pub struct TableSummary {
    /// FaceDefTables entries.
    pub tables: usize,
    /// FaceDefMesh entries.
    pub mesh_entries: usize,
    /// FaceDefTransform entries.
    pub transform_entries: usize,
    /// Vertex entries over all FaceDefMesh (a vertex in two tables counts twice).
    pub vertex_entries: usize,
    /// Displacement vectors.
    pub displacements: usize,
    /// Interval borders.
    pub borders: usize,
    /// Bytes the tables take in memory as a player holds them (i32 borders, u32 indices, three
    /// f32 per displacement, 40 bytes per transform).
    pub payload_bytes: usize,
    /// Low-level FAPs (3..=68) with at least one table.
    pub low_level_faps: Vec<u8>,
    /// Visemes defined (highLevelSelect of FAP 1 tables).
    pub visemes: Vec<u8>,
    /// Expressions defined (highLevelSelect of FAP 2 tables).
    pub expressions: Vec<u8>,
    /// Per target (meshes first, then transforms, each by name): what drives it.
    pub targets: Vec<TargetSummary>,
}

/// One target of the tables.
#[derive(Debug, Clone, PartialEq, Eq, Serialize)]
pub struct TargetSummary {
    /// The target name.
    pub name: String,
    /// `mesh` or `transform`.
    pub kind: String,
    /// FAPs with a table on it.
    pub faps: Vec<u8>,
    /// Distinct vertices moved (meshes).
    pub vertices_moved: usize,
}

impl TableSummary {
    /// Summarises tables.
    ///
    /// ```
    /// use fdt_table::{FaceDefMesh, FaceDefTables, FapTable};
    /// let t = FaceDefTables { tables: vec![FapTable { fap_id: 3, high_level_select: 1,
    ///     meshes: vec![FaceDefMesh { target: "Skin".into(), borders: vec![0, 10],
    ///         indices: vec![4, 5], displacements: vec![[0.0; 3]; 2] }], transforms: vec![] }] };
    /// let s = fdt_formats::inspect::TableSummary::of(&t);
    /// assert_eq!(s.low_level_faps, [3]);
    /// assert_eq!(s.payload_bytes, 2 * 4 + 2 * 4 + 2 * 12);
    /// ```
    pub fn of(tables: &FaceDefTables) -> TableSummary {
        let mut s = TableSummary {
            tables: tables.tables.len(),
            mesh_entries: 0,
            transform_entries: 0,
            vertex_entries: 0,
            displacements: 0,
            borders: 0,
            payload_bytes: 0,
            low_level_faps: Vec::new(),
            visemes: Vec::new(),
            expressions: Vec::new(),
            targets: Vec::new(),
        };
        let mut faps = BTreeSet::new();
        let mut vis = BTreeSet::new();
        let mut exp = BTreeSet::new();
        let mut targets: BTreeMap<(&str, String), TargetAcc> = BTreeMap::new();
        for t in &tables.tables {
            match t.fap_id {
                1 => {
                    vis.insert(t.high_level_select);
                }
                2 => {
                    exp.insert(t.high_level_select);
                }
                f => {
                    faps.insert(f);
                }
            }
            for m in &t.meshes {
                s.mesh_entries += 1;
                s.vertex_entries += m.indices.len();
                s.displacements += m.displacements.len();
                s.borders += m.borders.len();
                s.payload_bytes +=
                    4 * m.borders.len() + 4 * m.indices.len() + 12 * m.displacements.len();
                let e = targets.entry(("mesh", m.target.clone())).or_default();
                e.0.insert(t.fap_id);
                e.1.extend(m.indices.iter().copied());
            }
            for x in &t.transforms {
                s.transform_entries += 1;
                s.payload_bytes += 40;
                targets
                    .entry(("transform", x.target.clone()))
                    .or_default()
                    .0
                    .insert(t.fap_id);
            }
        }
        s.low_level_faps = faps.into_iter().collect();
        s.visemes = vis.into_iter().collect();
        s.expressions = exp.into_iter().collect();
        s.targets = targets
            .into_iter()
            .map(|((kind, name), (f, v))| TargetSummary {
                name,
                kind: kind.to_string(),
                faps: f.into_iter().collect(),
                vertices_moved: v.len(),
            })
            .collect();
        s
    }
}

/// FAPs and vertices seen per target while summarising.
type TargetAcc = (BTreeSet<u8>, BTreeSet<u32>);

/// Why a file could not be inspected.
#[derive(Debug, Clone, PartialEq, Eq, thiserror::Error)]
pub enum InspectError {
    /// The file could not be read.
    #[error("{}: {message}", path.display())]
    Io {
        /// The path.
        path: PathBuf,
        /// The system's message.
        message: String,
    },
    /// Neither content nor extension says which format it is.
    #[error("{}: not a file fdt-build writes (expected .fdt, .wrl, .bt, .json, .glb or .gltf)", path.display())]
    UnknownFormat {
        /// The path.
        path: PathBuf,
    },
    /// The file is damaged or not what its format requires; `message` is ready to print
    /// (rendered diagnostics with file:line:col for the text formats).
    #[error("{message}")]
    Invalid {
        /// The path.
        path: PathBuf,
        /// What is wrong.
        message: String,
    },
}

impl InspectError {
    /// The process exit code: 2 when the file could not be read, 1 otherwise.
    pub fn exit_code(&self) -> i32 {
        match self {
            InspectError::Io { .. } => 2,
            InspectError::UnknownFormat { .. } | InspectError::Invalid { .. } => 1,
        }
    }
}

/// The format of a file, by its first bytes, else by its extension.
pub fn sniff(path: &Path, bytes: &[u8]) -> Option<Format> {
    if bytes.starts_with(&fdt_table::format::MAGIC) {
        return Some(Format::Fdt);
    }
    if bytes.starts_with(b"glTF") {
        return Some(Format::Glb);
    }
    let head = String::from_utf8_lossy(&bytes[..bytes.len().min(4096)]);
    let trimmed = head.trim_start_matches('\u{feff}').trim_start();
    if trimmed.starts_with('{') {
        if head.contains("\"asset\"") {
            return Some(Format::Gltf);
        }
        if head.contains("\"schema\"") {
            return Some(Format::Json);
        }
    }
    if trimmed.starts_with("#VRML") {
        return Some(if head.contains("PROTO Face [") {
            Format::Vrml97
        } else {
            Format::Wrl
        });
    }
    Format::from_path(path)
}

/// Inspects a file written by fdt-build.
pub fn inspect(path: &Path) -> Result<InspectSummary, InspectError> {
    let bytes = std::fs::read(path).map_err(|e| InspectError::Io {
        path: path.to_path_buf(),
        message: e.to_string(),
    })?;
    let format = sniff(path, &bytes).ok_or_else(|| InspectError::UnknownFormat {
        path: path.to_path_buf(),
    })?;
    inspect_bytes(path, format, &bytes)
}

/// Inspects bytes already read, as `format`; `path` names them in messages.
pub fn inspect_bytes(
    path: &Path,
    format: Format,
    bytes: &[u8],
) -> Result<InspectSummary, InspectError> {
    let invalid = |message: String| InspectError::Invalid {
        path: path.to_path_buf(),
        message,
    };
    let mut s = InspectSummary {
        path: path.to_path_buf(),
        format,
        file_size: bytes.len() as u64,
        model: None,
        details: Vec::new(),
        objects: Vec::new(),
        feature_points: None,
        tables: None,
    };
    match format {
        Format::Fdt => {
            let f = fdt_table::read_fdt(bytes)
                .map_err(|e| invalid(format!("{}: {e}", path.display())))?;
            s.model = Some(f.model_name.clone());
            s.details.push((
                "format version".into(),
                format!("{}.{}", f.header.version_major, f.header.version_minor),
            ));
            s.details
                .push(("written by".into(), f.tool_version.clone()));
            let kinds: Vec<String> = f
                .sections
                .iter()
                .map(|x| format!("{} ({} B)", String::from_utf8_lossy(&x.kind), x.length))
                .collect();
            s.details.push(("sections".into(), kinds.join(", ")));
            if !f.pivots.is_empty() {
                let list: Vec<String> = f
                    .pivots
                    .iter()
                    .map(|p| format!("{} (around {})", p.name, p.wraps.join(", ")))
                    .collect();
                s.details
                    .push(("pivots the compiler inserted".into(), list.join("; ")));
            }
            for (name, count) in &f.vertex_counts {
                s.objects.push(ObjectSummary {
                    name: name.clone(),
                    kind: "mesh".into(),
                    vertices: Some(u64::from(*count)),
                    polygons: None,
                    morph_targets: None,
                    morph_target_names: Vec::new(),
                });
            }
            s.tables = Some(TableSummary::of(&f.tables));
        }
        Format::Json => {
            let text = std::str::from_utf8(bytes)
                .map_err(|e| invalid(format!("{}: not UTF-8: {e}", path.display())))?;
            let doc = crate::json::read(text).map_err(|e| {
                let mut map = fdt_diag::SourceMap::new();
                let f = map.add(path.display().to_string(), text.to_string());
                invalid(map.render(&e.to_diagnostic(f, text)))
            })?;
            s.model = Some(doc.model.clone());
            s.details
                .push(("schema version".into(), doc.version.to_string()));
            for o in &doc.objects {
                s.objects.push(match o {
                    crate::json::JsonObject::Mesh {
                        name,
                        vertices,
                        polygons,
                    } => ObjectSummary {
                        name: name.clone(),
                        kind: "mesh".into(),
                        vertices: Some(*vertices),
                        polygons: Some(*polygons),
                        morph_targets: None,
                        morph_target_names: Vec::new(),
                    },
                    crate::json::JsonObject::Transform { name, .. } => transform_object(name),
                });
            }
            s.feature_points = Some(doc.feature_points.len());
            s.tables = Some(TableSummary::of(&doc.tables));
        }
        Format::Wrl | Format::Bt | Format::Vrml97 => {
            let text = std::str::from_utf8(bytes)
                .map_err(|e| invalid(format!("{}: not UTF-8: {e}", path.display())))?;
            let mut map = fdt_diag::SourceMap::new();
            let f = map.add(path.display().to_string(), text.to_string());
            let doc = crate::mpeg4_vrml::read_document(text, f, &map)
                .map_err(|ds| invalid(map.render_all(&ds)))?;
            s.model = crate::mpeg4_vrml::model_name(text);
            let flavour = match format {
                Format::Bt => "bt (BIFS-text, no PROTOs)",
                Format::Vrml97 => "vrml97 (MPEG-4 nodes declared as PROTOs)",
                _ => "wrl (MPEG-4 nodes, no PROTOs)",
            };
            s.details.push(("flavour".into(), flavour.into()));
            for i in 0..doc.scene.meshes.len() {
                let id = fdt_scene::MeshId(i as u32);
                let m = doc.scene.mesh(id);
                s.objects.push(ObjectSummary {
                    name: doc.scene.mesh_label(id),
                    kind: "mesh".into(),
                    vertices: Some(m.positions.len() as u64),
                    polygons: Some(m.polygons.len() as u64),
                    morph_targets: None,
                    morph_target_names: Vec::new(),
                });
            }
            for n in &doc.scene.nodes {
                if let (None, Some(name), fdt_scene::NodeKind::Transform(_)) =
                    (n.use_of, &n.name, &n.kind)
                {
                    s.objects.push(transform_object(name));
                }
            }
            s.feature_points = Some(doc.feature_points.len());
            s.tables = Some(TableSummary::of(&doc.tables));
        }
        Format::Glb | Format::Gltf => {
            let g = gltf::Gltf::from_slice(bytes)
                .map_err(|e| invalid(format!("{}: {e}", path.display())))?;
            s.model = g
                .document
                .default_scene()
                .and_then(|sc| sc.name().map(str::to_string));
            let asset = &g.document.as_json().asset;
            s.details
                .push(("glTF version".into(), asset.version.clone()));
            if let Some(generator) = &asset.generator {
                s.details.push(("generator".into(), generator.clone()));
            }
            for (i, mesh) in g.meshes().enumerate() {
                let mut vertices = 0u64;
                let mut triangles = 0u64;
                let mut targets = 0usize;
                for p in mesh.primitives() {
                    if let Some(a) = p.get(&gltf::Semantic::Positions) {
                        vertices += a.count() as u64;
                    }
                    if let Some(ix) = p.indices() {
                        triangles += ix.count() as u64 / 3;
                    }
                    targets = targets.max(p.morph_targets().count());
                }
                let names = mesh
                    .extras()
                    .as_ref()
                    .and_then(|raw| serde_json::from_str::<serde_json::Value>(raw.get()).ok())
                    .and_then(|v| {
                        v.get("targetNames")?.as_array().map(|a| {
                            a.iter()
                                .filter_map(|x| x.as_str().map(str::to_string))
                                .collect()
                        })
                    })
                    .unwrap_or_default();
                s.objects.push(ObjectSummary {
                    name: mesh
                        .name()
                        .map_or_else(|| format!("mesh#{i}"), str::to_string),
                    kind: "gltf-mesh".into(),
                    vertices: Some(vertices),
                    polygons: Some(triangles),
                    morph_targets: Some(targets),
                    morph_target_names: names,
                });
            }
            s.details
                .push(("animations".into(), g.animations().count().to_string()));
            match crate::gltf_tables::read_tables(bytes) {
                Ok(t) => s.tables = Some(TableSummary::of(&t)),
                Err(e) => s.details.push(("tables".into(), e.to_string())),
            }
        }
    }
    Ok(s)
}

fn transform_object(name: &str) -> ObjectSummary {
    ObjectSummary {
        name: name.to_string(),
        kind: "transform".into(),
        vertices: None,
        polygons: None,
        morph_targets: None,
        morph_target_names: Vec::new(),
    }
}

/// Writes numbers as `1-5, 8, 10-12`.
fn ranges(v: &[u8]) -> String {
    let mut out: Vec<String> = Vec::new();
    let mut i = 0;
    while i < v.len() {
        let start = v[i];
        let mut end = start;
        while i + 1 < v.len() && v[i + 1] == end.wrapping_add(1) {
            i += 1;
            end = v[i];
        }
        out.push(if start == end {
            start.to_string()
        } else {
            format!("{start}-{end}")
        });
        i += 1;
    }
    if out.is_empty() {
        "none".into()
    } else {
        out.join(", ")
    }
}

impl fmt::Display for InspectSummary {
    /// The text `fdt-build inspect` prints.
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        writeln!(
            f,
            "{}: {} ({} bytes)",
            self.path.display(),
            self.format,
            self.file_size
        )?;
        if let Some(m) = &self.model {
            writeln!(f, "  model: {m}")?;
        }
        for (k, v) in &self.details {
            writeln!(f, "  {k}: {v}")?;
        }
        if let Some(n) = self.feature_points {
            writeln!(f, "  feature points: {n}")?;
        }
        if !self.objects.is_empty() {
            writeln!(f, "  objects ({}):", self.objects.len())?;
            for o in &self.objects {
                write!(f, "    {} {}", o.kind, o.name)?;
                if let Some(v) = o.vertices {
                    write!(f, ": {v} vertices")?;
                }
                if let Some(p) = o.polygons {
                    write!(
                        f,
                        ", {p} {}",
                        if o.kind == "gltf-mesh" {
                            "triangles"
                        } else {
                            "polygons"
                        }
                    )?;
                }
                if let Some(t) = o.morph_targets {
                    write!(f, ", {t} morph targets")?;
                }
                writeln!(f)?;
            }
        }
        if let Some(t) = &self.tables {
            writeln!(
                f,
                "  tables: {} FaceDefTables, {} FaceDefMesh ({} vertex entries, {} displacements, {} borders), {} FaceDefTransform, {} bytes of table data",
                t.tables,
                t.mesh_entries,
                t.vertex_entries,
                t.displacements,
                t.borders,
                t.transform_entries,
                t.payload_bytes
            )?;
            writeln!(
                f,
                "  low-level FAPs covered ({} of 66): {}",
                t.low_level_faps.len(),
                ranges(&t.low_level_faps)
            )?;
            writeln!(f, "  visemes: {}", ranges(&t.visemes))?;
            writeln!(f, "  expressions: {}", ranges(&t.expressions))?;
            if !t.targets.is_empty() {
                writeln!(f, "  targets ({}):", t.targets.len())?;
            }
            for x in &t.targets {
                write!(f, "    {} {}: FAPs {}", x.kind, x.name, ranges(&x.faps))?;
                if x.kind == "mesh" {
                    write!(f, ", {} vertices moved", x.vertices_moved)?;
                }
                writeln!(f)?;
            }
        }
        Ok(())
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn ranges_compress_runs() {
        assert_eq!(ranges(&[3, 4, 5, 8, 10, 11]), "3-5, 8, 10-11");
        assert_eq!(ranges(&[]), "none");
        assert_eq!(ranges(&[255]), "255");
    }

    #[test]
    fn sniff_by_content_then_extension() {
        let p = Path::new("x.bin");
        assert_eq!(sniff(p, b"glTF\x02\0\0\0"), Some(Format::Glb));
        assert_eq!(sniff(p, b"{\"asset\": {}}"), Some(Format::Gltf));
        assert_eq!(sniff(p, b"  {\"schema\": \"x\"}"), Some(Format::Json));
        assert_eq!(sniff(p, b"#VRML V2.0 utf8\nFace {}"), Some(Format::Wrl));
        assert_eq!(
            sniff(p, b"#VRML V2.0 utf8\nPROTO Face [ ]"),
            Some(Format::Vrml97)
        );
        assert_eq!(sniff(Path::new("a.bt"), b"Group {}"), Some(Format::Bt));
        assert_eq!(sniff(p, b"hello"), None);
    }
}
