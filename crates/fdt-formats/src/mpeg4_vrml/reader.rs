//! Reads an MPEG-4 face scene back into the scene IR and the table IR.
//!
//! Parsing is the project's VRML front end ([`fdt_scene::vrml::parse`], which knows the MPEG-4
//! face nodes, whether built in or declared as PROTOs); the scene is its
//! [`fdt_scene::vrml::to_scene`] of the Face's `faceSceneGraph`. This module reads the
//! `FaceDefTables` nodes and names each table target as the writer had it: a FaceDefMesh
//! target is the label of the mesh in the USEd Shape (its IndexedFaceSet's DEF name, else the
//! Shape's), a FaceDefTransform target the Transform's DEF name, unless a
//! `# fdt-build:mesh` / `# fdt-build:transform` comment maps the DEF name to another target.

use super::{MAP_MESH, MAP_TRANSFORM};
use fdt_diag::{Diagnostic, Diagnostics, FileId, SourceMap, Span};
use fdt_scene::vrml::ast::{self, Atom, Document, FieldValue, NodeRef};
use fdt_scene::{NodeKind, Scene};
use fdt_table::{FaceDefMesh, FaceDefTables, FaceDefTransform, FapTable, TransformField};
use std::collections::BTreeMap;

/// Everything read from an MPEG-4 face scene.
#[derive(Debug, Clone, Default)]
pub struct Mpeg4Document {
    /// The contents of `faceSceneGraph`.
    pub scene: Scene,
    /// The tables, with targets named as the writer had them.
    pub tables: FaceDefTables,
    /// The points of `featurePointsCoord`, in file order (label order, as written).
    pub feature_points: Vec<[f64; 3]>,
    /// Warnings.
    pub diagnostics: Diagnostics,
}

/// Reads a face scene (any flavour); `file` is `text`'s id in `sources`.
///
/// Errors (syntax, a missing Face, a FaceDefMesh that USEs no Shape, counts that do not match)
/// come back as diagnostics with spans into `text`; warnings come back with the result.
///
/// ```
/// use fdt_formats::{OutputModel, mpeg4_vrml::{self, Flavour}};
/// let scene = fdt_scene::Scene::default();
/// let tables = fdt_table::FaceDefTables::default();
/// let text = mpeg4_vrml::write(&OutputModel::new("m", &scene, &tables), Flavour::Bt).unwrap();
/// let mut sources = fdt_diag::SourceMap::new();
/// let file = sources.add("m.bt", text.clone());
/// let (_scene, read_back, _warnings) = mpeg4_vrml::read(&text, file, &sources).unwrap();
/// assert_eq!(read_back, tables);
/// ```
pub fn read(
    text: &str,
    file: FileId,
    sources: &SourceMap,
) -> Result<(Scene, FaceDefTables, Diagnostics), Diagnostics> {
    read_document(text, file, sources).map(|d| (d.scene, d.tables, d.diagnostics))
}

/// The model's name as the writer's opening comment gives it (`… MPEG-4 face model "name" …`
/// in the first three lines), if the text has that comment.
pub fn model_name(text: &str) -> Option<String> {
    let line = text
        .lines()
        .take(3)
        .find(|l| l.contains("MPEG-4 face model"))?;
    let q = line.find('"')?;
    serde_json::Deserializer::from_str(&line[q..])
        .into_iter::<String>()
        .next()?
        .ok()
}

/// Where a table's target points in the document, before the scene exists.
enum Pending {
    Mesh {
        table: usize,
        item: usize,
        node: ast::NodeId,
        span: Span,
    },
    Transform {
        table: usize,
        item: usize,
        node: ast::NodeId,
        span: Span,
    },
}

/// Like [`read`], with the feature points too.
pub fn read_document(
    text: &str,
    file: FileId,
    _sources: &SourceMap,
) -> Result<Mpeg4Document, Diagnostics> {
    let (mut doc, mut diags) = fdt_scene::vrml::parse(text, file);
    if !text.starts_with("#VRML") {
        // BIFS-text (.bt) has no header line; the VRML parser's warning does not apply.
        diags
            .0
            .retain(|d| d.code.as_deref() != Some("vrml::header"));
    }
    if diags.has_errors() {
        return Err(diags);
    }
    normalise_fdp(&mut doc);
    let Some(face_id) = find_face(&doc) else {
        diags.push(
            Diagnostic::error("no `Face` node: this is not an MPEG-4 face scene")
                .with_code("mpeg4::no-face")
                .with_label(file, Span::new(0, text.len().min(1)), "in this file")
                .with_help("write the model with `fdt-build --format wrl` (or bt, vrml97)"),
        );
        return Err(diags);
    };
    let mut r = TableReader {
        doc: &doc,
        file,
        diags: Diagnostics::new(),
        pending: Vec::new(),
    };
    let face = doc.node(face_id);
    let face_span = face.type_span;
    let fdp = doc
        .field(face, "fdp")
        .and_then(FieldValue::as_node)
        .and_then(|n| doc.get(n.id))
        .filter(|n| n.type_name == "FDP");
    let Some(fdp) = fdp else {
        diags.push(
            Diagnostic::error("the `Face` has no `fdp FDP { … }`")
                .with_code("mpeg4::no-fdp")
                .with_label(file, face.type_span, "this Face")
                .with_help("the tables and the model live in `fdp FDP { faceSceneGraph [ … ] faceDefTables [ … ] }`"),
        );
        return Err(diags);
    };
    let feature_points = r.feature_points(fdp);
    let mut tables = Vec::new();
    if let Some(v) = doc.field(fdp, "faceDefTables") {
        for nr in v.as_nodes() {
            if let Some(t) = r.table(*nr, tables.len()) {
                tables.push(t);
            }
        }
    }
    let pending = std::mem::take(&mut r.pending);
    diags.extend(std::mem::take(&mut r.diags));
    if diags.has_errors() {
        return Err(diags);
    }

    // The scene: only the Face's graph (a .bt wraps the Face in a top-level Group).
    doc.roots = vec![NodeRef {
        id: face_id,
        use_span: None,
    }];
    let (mut scene, d) = fdt_scene::vrml::to_scene(&doc, text);
    diags.extend(d);
    if diags.has_errors() {
        return Err(diags);
    }

    let (mesh_map, transform_map) = mapping_comments(text);
    for p in pending {
        match p {
            Pending::Mesh { table, item, node, span } => {
                match mesh_target(&doc, &mut scene, node, &mesh_map) {
                    Ok(t) => tables[table].meshes[item].target = t,
                    Err(msg) => diags.push(
                        Diagnostic::error(msg)
                            .with_code("mpeg4::bad-mesh-node")
                            .with_label(file, span, "this faceSceneGraphNode")
                            .with_help("write `faceSceneGraphNode USE <DEF of the Shape holding the IndexedFaceSet>`"),
                    ),
                }
            }
            Pending::Transform { table, item, node, span } => {
                match transform_target(&doc, &mut scene, node, &transform_map) {
                    Ok(t) => tables[table].transforms[item].target = t,
                    Err(msg) => diags.push(
                        Diagnostic::error(msg)
                            .with_code("mpeg4::bad-transform-node")
                            .with_label(file, span, "this faceSceneGraphNode")
                            .with_help("write `faceSceneGraphNode USE <DEF of a Transform in faceSceneGraph>`"),
                    ),
                }
            }
        }
    }
    if diags.has_errors() {
        return Err(diags);
    }
    let tables = FaceDefTables { tables };
    if let Err(e) = tables.validate() {
        diags.push(
            Diagnostic::error(format!("invalid FaceDefTables: {e}"))
                .with_code("mpeg4::invalid-table")
                .with_label(file, face_span, "in this Face"),
        );
        return Err(diags);
    }
    Ok(Mpeg4Document {
        scene,
        tables,
        feature_points,
        diagnostics: diags,
    })
}

/// The VRML97 flavour declares `Face.fdp` as `MFNode` (so browsers render it; see
/// [`super::VRML97_PROTOS`]): a single FDP there is the standard's `SFNode` value.
fn normalise_fdp(doc: &mut Document) {
    for node in &mut doc.nodes {
        if node.type_name != "Face" {
            continue;
        }
        for f in &mut node.fields {
            if f.name == "fdp"
                && let FieldValue::MFNode(v) = &f.value
                && v.len() <= 1
            {
                f.value = FieldValue::SFNode(v.first().copied());
            }
        }
    }
}

/// The first `Face` node in document order (top level, or inside a top-level group as in .bt).
fn find_face(doc: &Document) -> Option<ast::NodeId> {
    doc.reachable().into_iter().find(|&id| {
        let n = doc.node(id);
        n.type_name == "Face" && n.template_of.is_none()
    })
}

/// The `# fdt-build:mesh DEF "target"` and `# fdt-build:transform …` lines.
fn mapping_comments(text: &str) -> (BTreeMap<String, String>, BTreeMap<String, String>) {
    let mut mesh = BTreeMap::new();
    let mut transform = BTreeMap::new();
    for line in text.lines() {
        let Some(rest) = line.trim_start().strip_prefix('#') else {
            continue;
        };
        let rest = rest.trim_start();
        let (map, rest) = if let Some(r) = rest.strip_prefix(MAP_MESH) {
            (&mut mesh, r)
        } else if let Some(r) = rest.strip_prefix(MAP_TRANSFORM) {
            (&mut transform, r)
        } else {
            continue;
        };
        let rest = rest.trim();
        if let Some((def, quoted)) = rest.split_once(char::is_whitespace)
            && let Ok(target) = serde_json::from_str::<String>(quoted.trim())
        {
            map.insert(def.to_string(), target);
        }
    }
    (mesh, transform)
}

/// The scene node converted from a document node (matched by the span both carry).
fn scene_node_of(doc: &Document, scene: &Scene, node: ast::NodeId) -> Option<fdt_scene::NodeId> {
    let span = doc.get(node)?.span;
    scene
        .nodes
        .iter()
        .position(|n| n.use_of.is_none() && n.span.is_some_and(|s| s.span == span))
        .map(|i| fdt_scene::NodeId(i as u32))
}

/// The mesh a FaceDefMesh's node holds, in the re-read scene.
fn mesh_of(doc: &Document, scene: &Scene, node: ast::NodeId) -> Result<fdt_scene::MeshId, String> {
    let ast_node = doc.node(node);
    match ast_node.type_name.as_str() {
        "Shape" => {
            let sn = scene_node_of(doc, scene, node)
                .ok_or("the USEd Shape is not part of the Face's faceSceneGraph")?;
            match &scene.node(sn).kind {
                NodeKind::Shape { mesh: Some(m), .. } => Ok(*m),
                _ => Err("the USEd Shape has no IndexedFaceSet".to_string()),
            }
        }
        // Not what GPAC accepts, but what the standard's text describes: take it.
        "IndexedFaceSet" => scene
            .meshes
            .iter()
            .position(|m| m.span.is_some_and(|s| s.span == ast_node.span))
            .map(|i| fdt_scene::MeshId(i as u32))
            .ok_or_else(|| {
                "the USEd IndexedFaceSet is not part of the Face's faceSceneGraph".to_string()
            }),
        other => Err(format!(
            "a FaceDefMesh must USE the Shape holding the deformed IndexedFaceSet, not a `{other}`"
        )),
    }
}

/// The target of a FaceDefMesh. A mapped target (a name that was not a valid identifier, or
/// an unnamed mesh) also becomes the mesh's name, so the tables and the scene agree.
fn mesh_target(
    doc: &Document,
    scene: &mut Scene,
    node: ast::NodeId,
    map: &BTreeMap<String, String>,
) -> Result<String, String> {
    let mesh = mesh_of(doc, scene, node)?;
    if let Some(def) = &doc.node(node).def_name
        && let Some(t) = map.get(def)
    {
        scene.meshes[mesh.0 as usize].name = Some(t.clone());
        return Ok(t.clone());
    }
    Ok(scene.mesh_label(mesh))
}

/// The target of a FaceDefTransform; a mapped target also becomes the Transform's name.
fn transform_target(
    doc: &Document,
    scene: &mut Scene,
    node: ast::NodeId,
    map: &BTreeMap<String, String>,
) -> Result<String, String> {
    let ast_node = doc.node(node);
    if ast_node.type_name != "Transform" {
        return Err(format!(
            "a FaceDefTransform must USE a Transform, not a `{}`",
            ast_node.type_name
        ));
    }
    let def = ast_node
        .def_name
        .as_ref()
        .ok_or("the FaceDefTransform's Transform has no DEF name")?;
    let sn = scene_node_of(doc, scene, node)
        .ok_or("the USEd Transform is not part of the Face's faceSceneGraph")?;
    match map.get(def) {
        Some(t) => {
            scene.nodes[sn.0 as usize].name = Some(t.clone());
            Ok(t.clone())
        }
        None => Ok(def.clone()),
    }
}

struct TableReader<'d> {
    doc: &'d Document,
    file: FileId,
    diags: Diagnostics,
    pending: Vec<Pending>,
}

impl TableReader<'_> {
    fn span_of(&self, node: &ast::Node, field: &str) -> Span {
        node.field(field).map_or(node.type_span, |f| f.value_span)
    }

    fn error(&mut self, span: Span, message: String, help: &str) {
        self.diags.push(
            Diagnostic::error(message)
                .with_code("mpeg4::invalid-table")
                .with_label(self.file, span, "here")
                .with_help(help.to_string()),
        );
    }

    fn feature_points(&mut self, fdp: &ast::Node) -> Vec<[f64; 3]> {
        let coord = self
            .doc
            .field(fdp, "featurePointsCoord")
            .and_then(FieldValue::as_node)
            .and_then(|n| self.doc.get(n.id));
        let Some(coord) = coord else {
            return Vec::new();
        };
        match self.doc.field(coord, "point") {
            Some(v) => numbers(v)
                .chunks_exact(3)
                .map(|c| [c[0], c[1], c[2]])
                .collect(),
            None => Vec::new(),
        }
    }

    fn int_field(&mut self, node: &ast::Node, field: &str, range: (i64, i64)) -> Option<u8> {
        let v = match self.doc.field(node, field) {
            Some(v) => numbers(v),
            None => vec![1.0],
        };
        let ok = v.len() == 1
            && v[0].fract() == 0.0
            && (range.0 as f64..=range.1 as f64).contains(&v[0]);
        if !ok {
            let span = self.span_of(node, field);
            self.error(
                span,
                format!("`{field}` must be one integer in {}..={}", range.0, range.1),
                "fapID is the FAP number 1..68; highLevelSelect the viseme or expression 1..64",
            );
            return None;
        }
        Some(v[0] as u8)
    }

    fn table(&mut self, nr: NodeRef, index: usize) -> Option<FapTable> {
        let doc = self.doc;
        let node = doc.get(nr.id)?;
        if node.type_name != "FaceDefTables" {
            self.error(
                node.type_span,
                format!(
                    "`faceDefTables` holds FaceDefTables nodes, not `{}`",
                    node.type_name
                ),
                "remove this node or wrap its data in `FaceDefTables { … }`",
            );
            return None;
        }
        let fap_id = self.int_field(node, "fapID", (1, 68));
        let hls = self.int_field(node, "highLevelSelect", (1, 64));
        let mut table = FapTable {
            fap_id: fap_id.unwrap_or(1),
            high_level_select: hls.unwrap_or(1),
            meshes: Vec::new(),
            transforms: Vec::new(),
        };
        if let Some(v) = doc.field(node, "faceDefMesh") {
            for m in v.as_nodes() {
                if let Some(fm) = self.mesh(*m, index, table.meshes.len()) {
                    table.meshes.push(fm);
                }
            }
        }
        if let Some(v) = doc.field(node, "faceDefTransform") {
            for t in v.as_nodes() {
                if let Some(ft) = self.transform(*t, index, table.transforms.len()) {
                    table.transforms.push(ft);
                }
            }
        }
        Some(table)
    }

    /// The node a `faceSceneGraphNode` refers to, queued for naming once the scene exists.
    fn scene_graph_node(&mut self, node: &ast::Node) -> Option<ast::NodeId> {
        match self
            .doc
            .field(node, "faceSceneGraphNode")
            .and_then(FieldValue::as_node)
        {
            Some(r) => Some(r.id),
            None => {
                let span = self.span_of(node, "faceSceneGraphNode");
                self.error(
                    span,
                    format!("`{}` has no faceSceneGraphNode", node.type_name),
                    "write `faceSceneGraphNode USE <DEF name>`",
                );
                None
            }
        }
    }

    fn mesh(&mut self, nr: NodeRef, table: usize, item: usize) -> Option<FaceDefMesh> {
        let doc = self.doc;
        let node = doc.get(nr.id)?;
        if node.type_name != "FaceDefMesh" {
            self.error(
                node.type_span,
                format!(
                    "`faceDefMesh` holds FaceDefMesh nodes, not `{}`",
                    node.type_name
                ),
                "remove this node",
            );
            return None;
        }
        let target = self.scene_graph_node(node);
        let borders = self.ints(node, "intervalBorders");
        let indices = self.ints(node, "coordIndex");
        let (Some(target), Some(borders), Some(indices)) = (target, borders, indices) else {
            return None;
        };
        let indices: Option<Vec<u32>> = indices.iter().map(|&i| u32::try_from(i).ok()).collect();
        let Some(indices) = indices else {
            let span = self.span_of(node, "coordIndex");
            self.error(
                span,
                "`coordIndex` has a negative index".into(),
                "indices are vertex numbers of the IndexedFaceSet, from 0",
            );
            return None;
        };
        let flat = doc
            .field(node, "displacements")
            .map(numbers)
            .unwrap_or_default();
        let intervals = borders.len().saturating_sub(1);
        if !flat.len().is_multiple_of(3) || flat.len() / 3 != intervals * indices.len() {
            let span = self.span_of(node, "displacements");
            self.error(
                span,
                format!(
                    "{} in `displacements`; {} intervals × {} vertices need {} vectors",
                    if flat.len().is_multiple_of(3) {
                        format!("{} vectors", flat.len() / 3)
                    } else {
                        format!("{} numbers (not a multiple of 3)", flat.len())
                    },
                    intervals,
                    indices.len(),
                    intervals * indices.len()
                ),
                "displacements are vertex-major: all intervals of the first vertex, then the next",
            );
            return None;
        }
        let displacements = flat
            .chunks_exact(3)
            .map(|c| [c[0] as f32, c[1] as f32, c[2] as f32])
            .collect();
        let span = self.span_of(node, "faceSceneGraphNode");
        self.pending.push(Pending::Mesh {
            table,
            item,
            node: target,
            span,
        });
        Some(FaceDefMesh {
            target: String::new(),
            borders,
            indices,
            displacements,
        })
    }

    fn ints(&mut self, node: &ast::Node, field: &str) -> Option<Vec<i32>> {
        let v = self.doc.field(node, field).map(numbers).unwrap_or_default();
        let out: Option<Vec<i32>> = v
            .iter()
            .map(|&x| {
                (x.fract() == 0.0 && x >= f64::from(i32::MIN) && x <= f64::from(i32::MAX))
                    .then_some(x as i32)
            })
            .collect();
        if out.is_none() {
            let span = self.span_of(node, field);
            self.error(
                span,
                format!("`{field}` must hold integers"),
                "write whole numbers only",
            );
        }
        out
    }

    fn transform(&mut self, nr: NodeRef, table: usize, item: usize) -> Option<FaceDefTransform> {
        let doc = self.doc;
        let node = doc.get(nr.id)?;
        if node.type_name != "FaceDefTransform" {
            self.error(
                node.type_span,
                format!(
                    "`faceDefTransform` holds FaceDefTransform nodes, not `{}`",
                    node.type_name
                ),
                "remove this node",
            );
            return None;
        }
        let target = self.scene_graph_node(node)?;
        let field = match doc.field(node, "fieldId").map(numbers).as_deref() {
            Some([1.0]) | None => TransformField::Rotation,
            Some([2.0]) => TransformField::Scale,
            Some([3.0]) => TransformField::Translation,
            _ => {
                let span = self.span_of(node, "fieldId");
                self.error(
                    span,
                    "`fieldId` must be 1, 2 or 3".into(),
                    "1 = rotation, 2 = scale, 3 = translation of the Transform",
                );
                return None;
            }
        };
        let mut get = |name: &str, default: &[f32]| -> Option<Vec<f32>> {
            let v = match doc.field(node, name) {
                Some(v) => numbers(v).into_iter().map(|x| x as f32).collect(),
                None => default.to_vec(),
            };
            if v.len() != default.len() {
                let span = self.span_of(node, name);
                self.error(
                    span,
                    format!("`{name}` needs {} numbers", default.len()),
                    "see the FaceDefTransform node table in docs/output-formats.md",
                );
                return None;
            }
            Some(v)
        };
        let rotation = get("rotationDef", &[0.0, 0.0, 1.0, 0.0])?;
        let scale = get("scaleDef", &[1.0, 1.0, 1.0])?;
        let translation = get("translationDef", &[0.0, 0.0, 0.0])?;
        let span = self.span_of(node, "faceSceneGraphNode");
        self.pending.push(Pending::Transform {
            table,
            item,
            node: target,
            span,
        });
        Some(FaceDefTransform {
            target: String::new(),
            field,
            rotation: [rotation[0], rotation[1], rotation[2], rotation[3]],
            scale: [scale[0], scale[1], scale[2]],
            translation: [translation[0], translation[1], translation[2]],
        })
    }
}

/// Every number of a value, flattened (typed or, for undeclared nodes, as written).
fn numbers(v: &FieldValue) -> Vec<f64> {
    use FieldValue as V;
    match v {
        V::SFInt32(i) => vec![f64::from(*i)],
        V::SFFloat(x) | V::SFDouble(x) | V::SFTime(x) => vec![*x],
        V::SFVec2f(p) => vec![p.x, p.y],
        V::SFVec3f(p) | V::SFColor(p) => vec![p.x, p.y, p.z],
        V::SFRotation(r) => r.to_vec(),
        V::MFInt32(v) => v.iter().map(|&i| f64::from(i)).collect(),
        V::MFFloat(v) | V::MFDouble(v) | V::MFTime(v) => v.clone(),
        V::MFVec2f(v) => v.iter().flat_map(|p| [p.x, p.y]).collect(),
        V::MFVec3f(v) | V::MFColor(v) => v.iter().flat_map(|p| [p.x, p.y, p.z]).collect(),
        V::MFRotation(v) => v.iter().flatten().copied().collect(),
        V::Generic(atoms) => atoms
            .iter()
            .filter_map(|a| match a {
                Atom::Number(x) => Some(*x),
                _ => None,
            })
            .collect(),
        _ => Vec::new(),
    }
}
