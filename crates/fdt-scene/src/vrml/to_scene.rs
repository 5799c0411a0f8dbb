//! From the generic [`Document`] to the scene IR ([`Scene`]).
//!
//! Grouping nodes become [`NodeKind::Group`] / [`NodeKind::Transform`] nodes, `Shape`s with an
//! `IndexedFaceSet` become [`NodeKind::Shape`] with a [`Mesh`] in local coordinates, and nodes
//! that carry no geometry (lights, viewpoints, sensors …) become [`NodeKind::Other`]. A `USE`
//! becomes a node with [`Node::use_of`] set, the same kind as the DEF'd node and no children
//! of its own. An MPEG-4 `Face { fdp FDP { faceSceneGraph [ … ] } }` is replaced by the contents
//! of its `faceSceneGraph`.

use super::ast::{self, Document, FieldValue, NodeRef};
use super::input::Loader;
use super::lexer::Lexer;
use crate::ir::*;
use crate::transform::{AxisAngle, TransformFields};
use crate::triangulate::triangulate;
use fdt_diag::{Diagnostic, Diagnostics, Span};
use glam::{DVec2, DVec3};
use std::collections::BTreeMap;

/// Deepest scene-graph recursion (PROTO expansions and Inlines included).
const MAX_SCENE_DEPTH: usize = 2 * super::parser::MAX_DEPTH;

/// Converts a parsed document to a scene. `text` is the source the document was parsed from
/// (used to point diagnostics at single array elements).
///
/// `Inline` nodes are kept as empty [`GroupKind::Inline`] groups with a warning: resolving them
/// needs the file system, which [`super::read`] does.
///
/// ```
/// use fdt_diag::FileId;
/// let text = "#VRML V2.0 utf8\nTransform { translation 1 0 0 children Shape { geometry \
///     IndexedFaceSet { coord Coordinate { point [0 0 0, 1 0 0, 0 1 0] } coordIndex [0 1 2] } } }";
/// let (doc, diags) = fdt_scene::vrml::parse(text, FileId(0));
/// assert!(diags.is_empty());
/// let (scene, diags) = fdt_scene::vrml::to_scene(&doc, text);
/// assert!(diags.is_empty());
/// let mesh = fdt_scene::MeshId(0);
/// assert_eq!(scene.world_positions(mesh)[1], glam::DVec3::new(2.0, 0.0, 0.0));
/// ```
pub fn to_scene(doc: &Document, text: &str) -> (Scene, Diagnostics) {
    let mut b = Builder {
        scene: Scene::default(),
        diags: Diagnostics::new(),
        loader: None,
        depth: 0,
        too_deep: false,
    };
    let roots = b.convert_document(doc, text, None);
    b.scene.roots = roots;
    (b.scene, b.diags)
}

/// Like [`to_scene`], resolving Inlines through `loader`.
pub(super) fn to_scene_with(
    doc: &Document,
    text: &str,
    loader: &mut Loader<'_>,
    scene: Scene,
) -> (Scene, Diagnostics) {
    let mut b = Builder {
        scene,
        diags: Diagnostics::new(),
        loader: Some(loader),
        depth: 0,
        too_deep: false,
    };
    let roots = b.convert_document(doc, text, None);
    b.scene.roots = roots;
    (b.scene, b.diags)
}

struct Builder<'l, 's> {
    scene: Scene,
    diags: Diagnostics,
    loader: Option<&'l mut Loader<'s>>,
    depth: usize,
    /// Set once the depth limit has been reported (it is reported once).
    too_deep: bool,
}

/// Per-document memo tables: AST node → what it became.
struct DocCtx<'d> {
    doc: &'d Document,
    text: &'d str,
    nodes: BTreeMap<ast::NodeId, NodeId>,
    meshes: BTreeMap<ast::NodeId, MeshId>,
    materials: BTreeMap<ast::NodeId, MaterialId>,
    textures: BTreeMap<ast::NodeId, TextureId>,
    /// Guards against Face inside Face and similar re-entry.
    in_face: bool,
}

impl DocCtx<'_> {
    fn src(&self, span: Span) -> SrcSpan {
        SrcSpan {
            file: self.doc.file,
            span,
        }
    }
}

/// The node a reference finally stands for, following PROTO expansions (but not for MPEG-4
/// face nodes declared as PROTOs, which are read by their own fields).
fn resolve(doc: &Document, r: NodeRef) -> Option<&ast::Node> {
    let mut node = doc.get(r.id)?;
    for _ in 0..64 {
        if super::fields::MPEG4_FACE_NODES.contains(&node.type_name.as_str()) {
            return Some(node);
        }
        match node.proto {
            Some(ast::ProtoInstance {
                expansion: Some(e), ..
            }) => node = doc.get(e.id)?,
            Some(_) => return Some(node),
            None => return Some(node),
        }
    }
    Some(node)
}

/// The span of the `k`-th number inside `span` of `text` (for pointing at one array element).
fn nth_number(text: &str, span: Span, k: usize) -> Span {
    let Some(sub) = text.get(span.range()) else {
        return span;
    };
    let mut lx = Lexer::new(sub);
    let mut i = 0;
    // A `[` first, then numbers.
    while let Some(b) = lx.peek_byte() {
        if b == b'[' {
            lx.next_token();
            continue;
        }
        match lx.scan_number() {
            Some((s, e)) => {
                if i == k {
                    return Span::new(span.start as usize + s, span.start as usize + e);
                }
                i += 1;
            }
            None => break,
        }
    }
    span
}

const GEOMETRY_PRIMITIVES: [&str; 6] = [
    "Box",
    "Sphere",
    "Cylinder",
    "Cone",
    "ElevationGrid",
    "Extrusion",
];

impl Builder<'_, '_> {
    fn add_node(&mut self, node: Node) -> NodeId {
        let id = NodeId(self.scene.nodes.len() as u32);
        self.scene.nodes.push(node);
        id
    }

    /// Converts every root of `doc`; returns the top-level scene nodes (attached to `parent`).
    pub(super) fn convert_document(
        &mut self,
        doc: &Document,
        text: &str,
        parent: Option<NodeId>,
    ) -> Vec<NodeId> {
        let mut ctx = DocCtx {
            doc,
            text,
            nodes: BTreeMap::new(),
            meshes: BTreeMap::new(),
            materials: BTreeMap::new(),
            textures: BTreeMap::new(),
            in_face: false,
        };
        let mut out = Vec::new();
        for r in &doc.roots {
            self.convert(&mut ctx, *r, parent, &mut out);
        }
        out
    }

    fn children_of(
        &mut self,
        ctx: &mut DocCtx,
        node: &ast::Node,
        field: &str,
        parent: NodeId,
    ) -> Vec<NodeId> {
        let mut out = Vec::new();
        if let Some(v) = ctx.doc.field(node, field) {
            for r in v.as_nodes().to_vec() {
                self.convert(ctx, r, Some(parent), &mut out);
            }
        }
        out
    }

    /// Converts one children-field entry, appending what it becomes to `out`.
    fn convert(
        &mut self,
        ctx: &mut DocCtx,
        r: NodeRef,
        parent: Option<NodeId>,
        out: &mut Vec<NodeId>,
    ) {
        if self.depth >= MAX_SCENE_DEPTH {
            if !std::mem::replace(&mut self.too_deep, true)
                && let Some(n) = ctx.doc.get(r.id)
            {
                self.diags.push(
                    Diagnostic::error(format!(
                        "the scene graph is nested more than {MAX_SCENE_DEPTH} deep"
                    ))
                    .with_code("vrml::too-deep")
                    .with_label(ctx.doc.file, n.type_span, "too deep")
                    .with_help("flatten the scene graph (deep PROTO or Inline nesting?)"),
                );
            }
            return;
        }
        let Some(inst) = ctx.doc.get(r.id) else {
            return;
        };
        // A USE of something already converted: a reference node.
        if let Some(use_span) = r.use_span
            && let Some(&orig) = ctx.nodes.get(&r.id)
        {
            let kind = self.scene.nodes[orig.0 as usize].kind.clone();
            let id = self.add_node(Node {
                name: inst.def_name.clone(),
                parent,
                children: Vec::new(),
                kind,
                use_of: Some(orig),
                span: Some(ctx.src(use_span)),
            });
            out.push(id);
            return;
        }
        let Some(node) = resolve(ctx.doc, r) else {
            return;
        };
        let name = inst.def_name.clone().or_else(|| node.def_name.clone());
        let span = Some(ctx.src(inst.span));
        let mk = |kind: NodeKind| Node {
            name: name.clone(),
            parent,
            children: Vec::new(),
            kind,
            use_of: None,
            span,
        };
        self.depth += 1;
        let group_field = match node.type_name.as_str() {
            "Group" => Some((GroupKind::Group, "children")),
            "Switch" => {
                let which = ctx
                    .doc
                    .field(node, "whichChoice")
                    .and_then(FieldValue::as_i32)
                    .unwrap_or(-1);
                Some((
                    GroupKind::Switch {
                        which_choice: which,
                    },
                    "choice",
                ))
            }
            "LOD" => Some((GroupKind::Lod, "level")),
            "Billboard" => Some((GroupKind::Billboard, "children")),
            "Collision" => Some((GroupKind::Collision, "children")),
            "Anchor" => Some((GroupKind::Anchor, "children")),
            _ => None,
        };
        let produced = if let Some((kind, field)) = group_field {
            let id = self.add_node(mk(NodeKind::Group(kind)));
            ctx.nodes.insert(r.id, id);
            let ch = self.children_of(ctx, node, field, id);
            self.scene.nodes[id.0 as usize].children = ch;
            Some(id)
        } else {
            match node.type_name.as_str() {
                "Transform" => {
                    let t = transform_fields(ctx.doc, node);
                    let id = self.add_node(mk(NodeKind::Transform(t)));
                    ctx.nodes.insert(r.id, id);
                    let ch = self.children_of(ctx, node, "children", id);
                    self.scene.nodes[id.0 as usize].children = ch;
                    Some(id)
                }
                "Shape" => {
                    let id = self.add_node(mk(NodeKind::Shape {
                        mesh: None,
                        appearance: Appearance::default(),
                    }));
                    ctx.nodes.insert(r.id, id);
                    let appearance = self.appearance(ctx, node);
                    let mesh = self.shape_geometry(ctx, node, id);
                    self.scene.nodes[id.0 as usize].kind = NodeKind::Shape { mesh, appearance };
                    Some(id)
                }
                "Inline" => {
                    let urls: Vec<String> = ctx
                        .doc
                        .field(node, "url")
                        .and_then(FieldValue::as_strings)
                        .map(|v| v.into_iter().map(str::to_string).collect())
                        .unwrap_or_default();
                    let id = self.add_node(mk(NodeKind::Group(GroupKind::Inline {
                        url: urls.first().cloned().unwrap_or_default(),
                    })));
                    ctx.nodes.insert(r.id, id);
                    let url_span = node.field("url").map_or(node.span, |f| f.value_span);
                    let ch = self.inline(ctx, &urls, url_span, id);
                    self.scene.nodes[id.0 as usize].children = ch;
                    Some(id)
                }
                "Face" | "FDP" => {
                    self.face(ctx, node, parent, out);
                    None
                }
                t if GEOMETRY_PRIMITIVES.contains(&t)
                    || matches!(t, "IndexedFaceSet" | "IndexedLineSet" | "PointSet" | "Text") =>
                {
                    self.diags.push(
                        Diagnostic::warning(format!(
                            "`{t}` must be the geometry of a Shape; it is ignored here"
                        ))
                        .with_code("vrml::misplaced-node")
                        .with_label(ctx.doc.file, node.type_span, "not a children node")
                        .with_help(format!("write `Shape {{ geometry {t} {{ … }} }}`")),
                    );
                    None
                }
                t if matches!(
                    t,
                    "Appearance"
                        | "Material"
                        | "ImageTexture"
                        | "PixelTexture"
                        | "MovieTexture"
                        | "Coordinate"
                        | "Normal"
                        | "TextureCoordinate"
                        | "Color"
                        | "TextureTransform"
                        | "FontStyle"
                        | "FaceDefTables"
                        | "FaceDefMesh"
                        | "FaceDefTransform"
                ) =>
                {
                    self.diags.push(
                        Diagnostic::warning(format!(
                            "`{t}` is not a children node; it is ignored here"
                        ))
                        .with_code("vrml::misplaced-node")
                        .with_label(
                            ctx.doc.file,
                            node.type_span,
                            "not a children node",
                        ),
                    );
                    None
                }
                t => {
                    if let Some(p) = ctx.doc.proto_of(node)
                        && p.external
                    {
                        self.diags.push(
                            Diagnostic::warning(format!(
                                "EXTERNPROTO `{t}` is not resolved; its instance adds no geometry"
                            ))
                            .with_code("vrml::externproto")
                            .with_label(ctx.doc.file, node.type_span, "kept as an unmodelled node")
                            .with_help("declare it with PROTO in this file to expand it"),
                        );
                    }
                    let id = self.add_node(mk(NodeKind::Other {
                        type_name: t.to_string(),
                    }));
                    ctx.nodes.insert(r.id, id);
                    Some(id)
                }
            }
        };
        self.depth -= 1;
        if let Some(id) = produced {
            out.push(id);
        }
    }

    /// `Face { fdp FDP { faceSceneGraph [...] } }` (or a bare FDP): its scene graph in place.
    fn face(
        &mut self,
        ctx: &mut DocCtx,
        node: &ast::Node,
        parent: Option<NodeId>,
        out: &mut Vec<NodeId>,
    ) {
        if ctx.in_face {
            self.diags.push(
                Diagnostic::warning("a Face inside a Face's scene graph is ignored")
                    .with_code("vrml::nested-face")
                    .with_label(ctx.doc.file, node.type_span, "nested face"),
            );
            return;
        }
        let fdp = if node.type_name == "Face" {
            // SFNode in MPEG-4; the plain-VRML97 flavour may declare it MFNode so that
            // browsers render the FDP's PROTO body.
            ctx.doc
                .field(node, "fdp")
                .and_then(|v| v.as_nodes().first().copied())
                .and_then(|r| resolve(ctx.doc, r))
        } else {
            Some(node)
        };
        let graph = fdp
            .filter(|n| n.type_name == "FDP")
            .and_then(|f| ctx.doc.field(f, "faceSceneGraph"))
            .map(|v| v.as_nodes().to_vec())
            .unwrap_or_default();
        if graph.is_empty() {
            self.diags.push(
                Diagnostic::warning(format!(
                    "`{}` has no faceSceneGraph: it adds no geometry",
                    node.type_name
                ))
                .with_code("vrml::empty-face")
                .with_label(ctx.doc.file, node.type_span, "no geometry"),
            );
            return;
        }
        ctx.in_face = true;
        for r in graph {
            self.convert(ctx, r, parent, out);
        }
        ctx.in_face = false;
    }

    fn inline(
        &mut self,
        ctx: &mut DocCtx,
        urls: &[String],
        span: Span,
        group: NodeId,
    ) -> Vec<NodeId> {
        let Some(loader) = self.loader.as_deref_mut() else {
            self.diags.push(
                Diagnostic::warning("Inline is not resolved here")
                    .with_code("vrml::inline-unresolved")
                    .with_label(ctx.doc.file, span, "not loaded")
                    .with_help("load the file with `fdt_scene::vrml::read` to resolve Inlines"),
            );
            return Vec::new();
        };
        let loaded = loader.load(ctx.doc.file, urls, span, &mut self.diags);
        let Some(inl) = loaded else {
            return Vec::new();
        };
        let ch = self.convert_document(&inl.doc, &inl.text, Some(group));
        if let Some(l) = self.loader.as_deref_mut() {
            l.done(&inl);
        }
        ch
    }

    fn appearance(&mut self, ctx: &mut DocCtx, shape: &ast::Node) -> Appearance {
        let mut out = Appearance::default();
        let Some(ar) = ctx
            .doc
            .field(shape, "appearance")
            .and_then(FieldValue::as_node)
        else {
            return out;
        };
        let Some(app) = resolve(ctx.doc, ar) else {
            return out;
        };
        if app.type_name != "Appearance" {
            self.wrong_node(ctx, app, "appearance", "an Appearance");
            return out;
        }
        out.name = ctx.doc.get(ar.id).and_then(|n| n.def_name.clone());
        if let Some(mr) = ctx.doc.field(app, "material").and_then(FieldValue::as_node)
            && let Some(m) = resolve(ctx.doc, mr)
        {
            if m.type_name == "Material" {
                out.material = Some(match ctx.materials.get(&mr.id) {
                    Some(&id) => id,
                    None => {
                        let mat = material(
                            ctx.doc,
                            m,
                            ctx.doc.get(mr.id).and_then(|n| n.def_name.clone()),
                        );
                        let id = MaterialId(self.scene.materials.len() as u32);
                        self.scene.materials.push(mat);
                        ctx.materials.insert(mr.id, id);
                        id
                    }
                });
            } else {
                self.wrong_node(ctx, m, "material", "a Material");
            }
        }
        if let Some(tr) = ctx.doc.field(app, "texture").and_then(FieldValue::as_node)
            && let Some(t) = resolve(ctx.doc, tr)
        {
            if t.type_name == "ImageTexture" {
                out.texture = Some(match ctx.textures.get(&tr.id) {
                    Some(&id) => id,
                    None => {
                        let d = ctx.doc;
                        let tex = Texture {
                            name: d.get(tr.id).and_then(|n| n.def_name.clone()),
                            url: d
                                .field(t, "url")
                                .and_then(FieldValue::as_strings)
                                .map(|v| v.into_iter().map(str::to_string).collect())
                                .unwrap_or_default(),
                            repeat_s: d
                                .field(t, "repeatS")
                                .and_then(FieldValue::as_bool)
                                .unwrap_or(true),
                            repeat_t: d
                                .field(t, "repeatT")
                                .and_then(FieldValue::as_bool)
                                .unwrap_or(true),
                        };
                        let id = TextureId(self.scene.textures.len() as u32);
                        self.scene.textures.push(tex);
                        ctx.textures.insert(tr.id, id);
                        id
                    }
                });
            } else {
                self.diags.push(
                    Diagnostic::warning(format!(
                        "`{}` textures are not kept; only ImageTexture is",
                        t.type_name
                    ))
                    .with_code("vrml::texture-unsupported")
                    .with_label(ctx.doc.file, t.type_span, "texture dropped"),
                );
            }
        }
        out
    }

    fn wrong_node(&mut self, ctx: &DocCtx, n: &ast::Node, field: &str, want: &str) {
        self.diags.push(
            Diagnostic::error(format!(
                "`{field}` holds a `{}`; it must be {want} node",
                n.type_name
            ))
            .with_code("vrml::node-type")
            .with_label(ctx.doc.file, n.type_span, format!("expected {want}"))
            .with_help(format!("put {want} node in `{field}`")),
        );
    }

    fn shape_geometry(
        &mut self,
        ctx: &mut DocCtx,
        shape: &ast::Node,
        shape_id: NodeId,
    ) -> Option<MeshId> {
        let gr = ctx
            .doc
            .field(shape, "geometry")
            .and_then(FieldValue::as_node)?;
        let g = resolve(ctx.doc, gr)?;
        match g.type_name.as_str() {
            "IndexedFaceSet" => {
                if let Some(&m) = ctx.meshes.get(&gr.id) {
                    return Some(m);
                }
                let name = ctx.doc.get(gr.id).and_then(|n| n.def_name.clone());
                let mesh = self.mesh(ctx, g, name, shape_id)?;
                let id = MeshId(self.scene.meshes.len() as u32);
                self.scene.meshes.push(mesh);
                ctx.meshes.insert(gr.id, id);
                Some(id)
            }
            t if GEOMETRY_PRIMITIVES.contains(&t) || t == "Text" => {
                self.diags.push(
                    Diagnostic::warning(format!(
                        "`{t}` geometry is not modelled; this Shape has no mesh"
                    ))
                    .with_code("vrml::primitive-geometry")
                    .with_label(ctx.doc.file, g.type_span, "primitive geometry dropped")
                    .with_help("export the object as an IndexedFaceSet if it should be animated"),
                );
                None
            }
            "IndexedLineSet" | "PointSet" => {
                self.diags.push(
                    Diagnostic::warning(format!(
                        "`{}` has no faces; this Shape has no mesh",
                        g.type_name
                    ))
                    .with_code("vrml::primitive-geometry")
                    .with_label(
                        ctx.doc.file,
                        g.type_span,
                        "lines and points are dropped",
                    ),
                );
                None
            }
            _ => {
                self.wrong_node(ctx, g, "geometry", "a geometry");
                None
            }
        }
    }

    /// Reads an index field (`coordIndex` …) into polygons, checking every index against `n`.
    fn polygons(
        &mut self,
        ctx: &DocCtx,
        ifs: &ast::Node,
        field: &str,
        n: usize,
        what: &str,
    ) -> Polygons {
        let mut polys = Polygons::default();
        let Some(f) = ifs.field(field) else {
            return polys;
        };
        let Some(idx) = f.value.as_i32s() else {
            return polys;
        };
        let mut cur: Vec<u32> = Vec::new();
        let mut bad = 0usize;
        for (k, &i) in idx.iter().enumerate() {
            if i == -1 {
                // Repeated -1 would make empty polygons; they are dropped.
                if !cur.is_empty() {
                    polys.push(&cur);
                    cur.clear();
                }
                continue;
            }
            if i < 0 || i as usize >= n {
                bad += 1;
                if bad <= 5 {
                    let span = nth_number(ctx.text, f.value_span, k);
                    let help = if n == 0 {
                        format!("the {what} list is empty")
                    } else {
                        format!(
                            "indices run from 0 to {} ({} {what}); -1 ends a polygon",
                            n - 1,
                            n
                        )
                    };
                    self.diags.push(
                        Diagnostic::error(format!("`{field}` index {i} is out of range"))
                            .with_code("vrml::index-range")
                            .with_label(ctx.doc.file, span, format!("there are {n} {what}"))
                            .with_help(help),
                    );
                }
                continue;
            }
            cur.push(i as u32);
        }
        if !cur.is_empty() {
            polys.push(&cur); // a last polygon without the closing -1 is accepted
        }
        if bad > 5 {
            self.diags.push(
                Diagnostic::error(format!(
                    "{} more `{field}` indices are out of range",
                    bad - 5
                ))
                .with_code("vrml::index-range")
                .with_label(ctx.doc.file, f.name_span, "in this field"),
            );
        }
        polys
    }

    fn mesh(
        &mut self,
        ctx: &DocCtx,
        ifs: &ast::Node,
        name: Option<String>,
        shape: NodeId,
    ) -> Option<Mesh> {
        let d = ctx.doc;
        let sub = |field: &str, ty: &str| -> Option<(&ast::Node, Option<String>)> {
            let r = d.field(ifs, field).and_then(FieldValue::as_node)?;
            let n = resolve(d, r)?;
            (n.type_name == ty).then(|| (n, d.get(r.id).and_then(|x| x.def_name.clone())))
        };
        for (field, ty) in [
            ("coord", "Coordinate"),
            ("texCoord", "TextureCoordinate"),
            ("normal", "Normal"),
        ] {
            if let Some(r) = d.field(ifs, field).and_then(FieldValue::as_node)
                && let Some(n) = resolve(d, r)
                && n.type_name != ty
            {
                self.wrong_node(ctx, n, field, &format!("a {ty}"));
            }
        }
        let (positions, coord_name) = match sub("coord", "Coordinate") {
            // Its error is reported; checking `coordIndex` against the half-read points would
            // only add knock-on "out of range" errors.
            Some((c, _)) if c.field_failed("point") => return None,
            Some((c, name)) => (
                d.field(c, "point")
                    .and_then(FieldValue::as_vec3s)
                    .map(<[DVec3]>::to_vec)
                    .unwrap_or_default(),
                name,
            ),
            None => {
                self.diags.push(
                    Diagnostic::warning("IndexedFaceSet without `coord`: the Shape has no mesh")
                        .with_code("vrml::no-coord")
                        .with_label(d.file, ifs.type_span, "no Coordinate")
                        .with_help("add `coord Coordinate { point [ … ] }`"),
                );
                return None;
            }
        };
        let errors_before = self.diags.error_count();
        let polygons = self.polygons(ctx, ifs, "coordIndex", positions.len(), "points");
        let small = polygons.iter().filter(|p| p.len() < 3).count();
        // After out-of-range errors the short polygons are a consequence, not news.
        if small > 0
            && self.diags.error_count() == errors_before
            && let Some(f) = ifs.field("coordIndex")
        {
            self.diags.push(
                Diagnostic::warning(format!("{small} polygon(s) with fewer than 3 vertices"))
                    .with_code("vrml::degenerate-polygon")
                    .with_label(d.file, f.value_span, "in this coordIndex")
                    .with_note("they are kept as written but give no triangles"),
            );
        }
        let tex_failed =
            sub("texCoord", "TextureCoordinate").is_some_and(|(n, _)| n.field_failed("point"));
        let normals_failed = sub("normal", "Normal").is_some_and(|(n, _)| n.field_failed("vector"));
        let tex_coords: Vec<DVec2> = sub("texCoord", "TextureCoordinate")
            .and_then(|(n, _)| {
                d.field(n, "point")
                    .and_then(FieldValue::as_vec2s)
                    .map(<[DVec2]>::to_vec)
            })
            .unwrap_or_default();
        let normals: Vec<DVec3> = sub("normal", "Normal")
            .and_then(|(n, _)| {
                d.field(n, "vector")
                    .and_then(FieldValue::as_vec3s)
                    .map(<[DVec3]>::to_vec)
            })
            .unwrap_or_default();
        // Indices into a list that failed to parse are not checked (see `point` above).
        let tex_coord_index = if tex_failed {
            None
        } else {
            self.corner_index(
                ctx,
                ifs,
                "texCoordIndex",
                tex_coords.len(),
                "texture coordinates",
                &polygons,
            )
        };
        let normal_per_vertex = d
            .field(ifs, "normalPerVertex")
            .and_then(FieldValue::as_bool)
            .unwrap_or(true);
        let normal_index = if normal_per_vertex && !normals_failed {
            self.corner_index(ctx, ifs, "normalIndex", normals.len(), "normals", &polygons)
        } else {
            None
        };
        if tex_coord_index.is_none() && !tex_coords.is_empty() && tex_coords.len() < positions.len()
        {
            self.diags.push(
                Diagnostic::error(format!(
                    "{} texture coordinates for {} points and no texCoordIndex",
                    tex_coords.len(),
                    positions.len()
                ))
                .with_code("vrml::texcoord-count")
                .with_label(d.file, ifs.type_span, "in this IndexedFaceSet")
                .with_help("without texCoordIndex, coordIndex indexes the texture coordinates too: give one per point"),
            );
        }
        let (triangles, triangle_polygon) = triangulate(&positions, &polygons);
        let b = |f: &str, def: bool| d.field(ifs, f).and_then(FieldValue::as_bool).unwrap_or(def);
        Some(Mesh {
            name,
            coord_name,
            node: Some(shape),
            positions,
            polygons,
            triangles,
            triangle_polygon,
            tex_coords,
            tex_coord_index,
            normals,
            normal_index,
            normal_per_vertex,
            ccw: b("ccw", true),
            solid: b("solid", true),
            convex: b("convex", true),
            crease_angle: d
                .field(ifs, "creaseAngle")
                .and_then(FieldValue::as_f64)
                .unwrap_or(0.0),
            morph_targets: Vec::new(),
            span: Some(ctx.src(ifs.span)),
        })
    }

    /// A per-corner index (`texCoordIndex`, `normalIndex`): `None` when absent or empty; checked
    /// to have the same polygon structure as `coordIndex`.
    fn corner_index(
        &mut self,
        ctx: &DocCtx,
        ifs: &ast::Node,
        field: &str,
        n: usize,
        what: &str,
        coords: &Polygons,
    ) -> Option<Polygons> {
        let f = ifs.field(field)?;
        if f.value.as_i32s().is_none_or(<[i32]>::is_empty) {
            return None;
        }
        let p = self.polygons(ctx, ifs, field, n, what);
        let same =
            p.len() == coords.len() && p.iter().zip(coords.iter()).all(|(a, b)| a.len() == b.len());
        if !same {
            self.diags.push(
                Diagnostic::error(format!("`{field}` does not match `coordIndex` polygon for polygon"))
                    .with_code("vrml::index-shape")
                    .with_label(ctx.doc.file, f.value_span, format!("{} polygons here", p.len()))
                    .with_help(format!(
                        "`coordIndex` has {} polygons; `{field}` needs the same number, with the same vertex counts",
                        coords.len()
                    )),
            );
        }
        Some(p)
    }
}

fn rotation(v: Option<&FieldValue>) -> AxisAngle {
    match v.and_then(FieldValue::as_rotation) {
        Some([x, y, z, a]) => AxisAngle {
            axis: DVec3::new(x, y, z),
            angle: a,
        },
        None => AxisAngle::default(),
    }
}

fn transform_fields(doc: &Document, n: &ast::Node) -> TransformFields {
    let v3 = |f: &str, d: DVec3| doc.field(n, f).and_then(FieldValue::as_vec3).unwrap_or(d);
    TransformFields {
        translation: v3("translation", DVec3::ZERO),
        rotation: rotation(doc.field(n, "rotation")),
        scale: v3("scale", DVec3::ONE),
        scale_orientation: rotation(doc.field(n, "scaleOrientation")),
        center: v3("center", DVec3::ZERO),
    }
}

fn material(doc: &Document, n: &ast::Node, name: Option<String>) -> Material {
    let d = Material::default();
    let v3 = |f: &str, def: DVec3| doc.field(n, f).and_then(FieldValue::as_vec3).unwrap_or(def);
    let f1 = |f: &str, def: f64| doc.field(n, f).and_then(FieldValue::as_f64).unwrap_or(def);
    Material {
        name,
        diffuse_color: v3("diffuseColor", d.diffuse_color),
        emissive_color: v3("emissiveColor", d.emissive_color),
        specular_color: v3("specularColor", d.specular_color),
        ambient_intensity: f1("ambientIntensity", d.ambient_intensity),
        shininess: f1("shininess", d.shininess),
        transparency: f1("transparency", d.transparency),
    }
}

#[cfg(test)]
mod tests {
    use fdt_diag::SourceMap;

    /// Parses and converts `text`; returns the codes of every diagnostic, in order.
    fn codes(text: &str) -> Vec<String> {
        let mut sources = SourceMap::new();
        let file = sources.add("t.wrl", text);
        let (doc, mut diags) = crate::vrml::parse(text, file);
        let (_, more) = crate::vrml::to_scene(&doc, text);
        diags.extend(more);
        diags.iter().filter_map(|d| d.code.clone()).collect()
    }

    #[test]
    fn a_failed_point_field_gives_one_error_not_index_errors() {
        let text = "#VRML V2.0 utf8\nShape { geometry IndexedFaceSet {\n  coord Coordinate { point [ 0 0 0, 1 0 0, 1 1 oops, 0 1 0 ] }\n  coordIndex [ 0 1 2 -1, 0 2 3 -1 ]\n} }\n";
        assert_eq!(codes(text), ["vrml::type"]);
    }

    #[test]
    fn a_failed_texture_point_field_does_not_cascade() {
        let text = "#VRML V2.0 utf8\nShape { geometry IndexedFaceSet {\n  coord Coordinate { point [ 0 0 0, 1 0 0, 0 1 0 ] }\n  coordIndex [ 0 1 2 -1 ]\n  texCoord TextureCoordinate { point [ 0 0, 1 x ] }\n  texCoordIndex [ 0 1 1 -1 ]\n} }\n";
        assert_eq!(codes(text), ["vrml::type"]);
    }

    #[test]
    fn indices_past_a_good_point_list_are_still_errors() {
        let text = "#VRML V2.0 utf8\nShape { geometry IndexedFaceSet {\n  coord Coordinate { point [ 0 0 0, 1 0 0, 0 1 0 ] }\n  coordIndex [ 0 1 7 -1 ]\n} }\n";
        assert_eq!(codes(text), ["vrml::index-range"]);
    }

    #[test]
    fn a_failed_value_replaces_an_earlier_good_one() {
        // The file meant the second `point`: the first must not be used silently.
        let text = "#VRML V2.0 utf8\nShape { geometry IndexedFaceSet {\n  coord Coordinate { point [ 0 0 0, 1 0 0, 0 1 0 ] point [ 0 0 bad ] }\n  coordIndex [ 0 1 2 -1 ]\n} }\n";
        let mut sources = SourceMap::new();
        let file = sources.add("t.wrl", text);
        let (doc, _) = crate::vrml::parse(text, file);
        let (scene, _) = crate::vrml::to_scene(&doc, text);
        assert!(scene.meshes.is_empty());
    }
}
