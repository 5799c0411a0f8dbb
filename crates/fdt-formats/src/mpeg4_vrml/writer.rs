//! Writes the model and its tables as an MPEG-4 `Face` node (BIFS-text / VRML syntax).

use super::{Flavour, MAP_MESH, MAP_TRANSFORM, WriteError, protos};
use crate::model::OutputModel;
use crate::names::{Names, TransformTarget, find_mesh_target, find_transform_target};
use crate::number::{push_f32, push_f64};
use fdt_scene::{
    Appearance, AxisAngle, GroupKind, Material, Mesh, MeshId, NodeId, NodeKind, Polygons, Scene,
    TransformFields,
};
use fdt_table::{FaceDefMesh, FaceDefTransform, FapTable, TransformField};
use glam::{DVec2, DVec3};
use std::collections::{BTreeMap, BTreeSet};
use std::fmt::Write;

/// What the writer resolved before writing: where each table target lives in the output.
struct Plan {
    names: Names,
    /// FaceDefMesh target → DEF name of the Shape holding the mesh.
    mesh_shape: BTreeMap<String, String>,
    /// FaceDefTransform target → DEF name of the Transform.
    transform_def: BTreeMap<String, String>,
    /// The tree as written, with the added pivots.
    tree: Tree,
    /// Mapping comments for targets a reader could not infer from the DEF names alone.
    mesh_map: Vec<(String, String)>,
    transform_map: Vec<(String, String)>,
}

/// A child in the written tree: a scene node or an added pivot.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
enum Item {
    Node(NodeId),
    Pivot(usize),
}

/// Who holds a list of children in the written tree.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
enum Holder {
    Root,
    Node(NodeId),
    Pivot(usize),
}

/// The scene's tree with the added pivots inserted, in list order, each directly above the
/// nodes it wraps (so a later pivot wrapping the same nodes as an earlier one ends up inside
/// it) — the same rule as the modelers' own `insert_pivots`.
#[derive(Debug, Default)]
struct Tree {
    roots: Vec<Item>,
    nodes: Vec<Vec<Item>>,
    pivots: Vec<Vec<Item>>,
}

impl Tree {
    fn list(&self, h: Holder) -> &Vec<Item> {
        match h {
            Holder::Root => &self.roots,
            Holder::Node(n) => &self.nodes[n.0 as usize],
            Holder::Pivot(p) => &self.pivots[p],
        }
    }

    fn list_mut(&mut self, h: Holder) -> &mut Vec<Item> {
        match h {
            Holder::Root => &mut self.roots,
            Holder::Node(n) => &mut self.nodes[n.0 as usize],
            Holder::Pivot(p) => &mut self.pivots[p],
        }
    }

    fn build(model: &OutputModel) -> Result<Tree, WriteError> {
        let scene = model.scene;
        let mut tree = Tree {
            roots: scene.roots.iter().map(|&n| Item::Node(n)).collect(),
            nodes: scene
                .nodes
                .iter()
                .map(|n| n.children.iter().map(|&c| Item::Node(c)).collect())
                .collect(),
            pivots: Vec::with_capacity(model.pivots.len()),
        };
        let mut holder: Vec<Holder> = scene
            .nodes
            .iter()
            .map(|n| n.parent.map_or(Holder::Root, Holder::Node))
            .collect();
        for (i, p) in model.pivots.iter().enumerate() {
            let Some(first) = p.wraps.first() else {
                return Err(WriteError::EmptyPivot {
                    pivot: p.name.clone(),
                });
            };
            let not_siblings = || WriteError::PivotNotSiblings {
                pivot: p.name.clone(),
            };
            let at = *holder.get(first.0 as usize).ok_or_else(not_siblings)?;
            if p.wraps
                .iter()
                .any(|n| holder.get(n.0 as usize) != Some(&at))
            {
                return Err(not_siblings());
            }
            let siblings = tree.list(at);
            let wrapped = |it: &Item| matches!(it, Item::Node(n) if p.wraps.contains(n));
            let pos = siblings.iter().position(wrapped).ok_or_else(not_siblings)?;
            let inner: Vec<Item> = siblings.iter().copied().filter(wrapped).collect();
            let mut outer: Vec<Item> = Vec::with_capacity(siblings.len());
            for (k, it) in siblings.iter().enumerate() {
                if k == pos {
                    outer.push(Item::Pivot(i));
                }
                if !wrapped(it) {
                    outer.push(*it);
                }
            }
            *tree.list_mut(at) = outer;
            for n in &p.wraps {
                holder[n.0 as usize] = Holder::Pivot(i);
            }
            tree.pivots.push(inner);
        }
        Ok(tree)
    }
}

fn plan(model: &OutputModel) -> Result<Plan, WriteError> {
    let scene = model.scene;
    let names = Names::plan(model);
    let tree = Tree::build(model)?;
    let reachable = reachable_nodes(scene);
    let mut mesh_shape = BTreeMap::new();
    let mut transform_def = BTreeMap::new();
    let mut mesh_map = Vec::new();
    let mut transform_map = Vec::new();
    for t in &model.tables.tables {
        for fm in &t.meshes {
            if mesh_shape.contains_key(&fm.target) {
                continue;
            }
            let mesh = find_mesh_target(model, &fm.target).ok_or_else(|| {
                WriteError::UnknownMeshTarget {
                    target: fm.target.clone(),
                    fap_id: t.fap_id,
                }
            })?;
            let shape = scene.meshes[mesh.0 as usize]
                .node
                .filter(|s| reachable.contains(s))
                .ok_or_else(|| WriteError::MeshWithoutShape {
                    target: fm.target.clone(),
                })?;
            let def = names
                .node
                .get(shape.0 as usize)
                .cloned()
                .flatten()
                .ok_or_else(|| WriteError::MeshWithoutShape {
                    target: fm.target.clone(),
                })?;
            // A reader names the mesh by its IndexedFaceSet's DEF, else its Shape's.
            let inferred = names.mesh[mesh.0 as usize].as_ref().unwrap_or(&def);
            if *inferred != fm.target {
                mesh_map.push((def.clone(), fm.target.clone()));
            }
            mesh_shape.insert(fm.target.clone(), def);
        }
        for ft in &t.transforms {
            if transform_def.contains_key(&ft.target) {
                continue;
            }
            let def = match find_transform_target(model, &ft.target) {
                Some(TransformTarget::Pivot(i)) => names.pivot[i].clone(),
                Some(TransformTarget::Node(n)) if reachable.contains(&n) => names.node
                    [n.0 as usize]
                    .clone()
                    .unwrap_or_else(|| ft.target.clone()),
                _ => {
                    return Err(WriteError::UnknownTransformTarget {
                        target: ft.target.clone(),
                        fap_id: t.fap_id,
                    });
                }
            };
            if def != ft.target {
                transform_map.push((def.clone(), ft.target.clone()));
            }
            transform_def.insert(ft.target.clone(), def);
        }
    }
    Ok(Plan {
        names,
        mesh_shape,
        transform_def,
        tree,
        mesh_map,
        transform_map,
    })
}

/// The nodes written in `faceSceneGraph`: those reachable from the roots, not counting the
/// children of `USE` copies (a USE is written as a reference).
fn reachable_nodes(scene: &Scene) -> BTreeSet<NodeId> {
    let mut seen = BTreeSet::new();
    let mut stack: Vec<NodeId> = scene.roots.clone();
    while let Some(n) = stack.pop() {
        let Some(node) = scene.nodes.get(n.0 as usize) else {
            continue;
        };
        if !seen.insert(n) || node.use_of.is_some() {
            continue;
        }
        stack.extend(node.children.iter().copied());
    }
    seen
}

/// Writes the whole document.
pub(super) fn write(model: &OutputModel, flavour: Flavour) -> Result<String, WriteError> {
    let plan = plan(model)?;
    let mut w = Writer {
        out: String::with_capacity(1 << 16),
        indent: 0,
        model,
        scene: model.scene,
        plan: &plan,
        written_meshes: BTreeSet::new(),
        written_materials: BTreeSet::new(),
        written_textures: BTreeSet::new(),
        written_appearances: BTreeSet::new(),
    };
    w.document(flavour);
    Ok(w.out)
}

struct Writer<'m, 'a> {
    out: String,
    indent: usize,
    model: &'m OutputModel<'a>,
    scene: &'a Scene,
    plan: &'m Plan,
    written_meshes: BTreeSet<MeshId>,
    written_materials: BTreeSet<u32>,
    written_textures: BTreeSet<u32>,
    written_appearances: BTreeSet<String>,
}

impl Writer<'_, '_> {
    /// Starts a new line at the current indentation.
    fn line(&mut self, text: &str) {
        for _ in 0..self.indent {
            self.out.push_str("  ");
        }
        self.out.push_str(text);
        self.out.push('\n');
    }

    /// Starts a line and leaves it open for more text.
    fn start(&mut self) {
        for _ in 0..self.indent {
            self.out.push_str("  ");
        }
    }

    fn open(&mut self, text: &str) {
        self.line(text);
        self.indent += 1;
    }

    fn close(&mut self, text: &str) {
        self.indent = self.indent.saturating_sub(1);
        self.line(text);
    }

    fn document(&mut self, flavour: Flavour) {
        if flavour != Flavour::Bt {
            self.line("#VRML V2.0 utf8");
        }
        let name = serde_json::to_string(&self.model.name).unwrap_or_default();
        self.line(&format!("# MPEG-4 face model {name}, written by fdt-build"));
        for (def, target) in &self.plan.mesh_map {
            let t = serde_json::to_string(target).unwrap_or_default();
            self.line(&format!("# {MAP_MESH} {def} {t}"));
        }
        for (def, target) in &self.plan.transform_map {
            let t = serde_json::to_string(target).unwrap_or_default();
            self.line(&format!("# {MAP_TRANSFORM} {def} {t}"));
        }
        if flavour == Flavour::Vrml97 {
            self.out.push_str(protos::VRML97_PROTOS);
        }
        if flavour == Flavour::Bt {
            // BIFS needs an SFTopNode at the root; Face is an SF3DNode.
            self.open("Group {");
            self.open("children [");
        }
        self.open("Face {");
        self.open("fdp FDP {");
        self.feature_points();
        self.open("faceSceneGraph [");
        self.children(Holder::Root);
        self.close("]");
        self.open("faceDefTables [");
        for t in &self.model.tables.tables {
            self.table(t);
        }
        self.close("]");
        self.close("}");
        self.close("}");
        if flavour == Flavour::Bt {
            self.close("]");
            self.close("}");
        }
    }

    fn feature_points(&mut self) {
        let fps = self.model.feature_points_in_label_order();
        if fps.is_empty() {
            return;
        }
        self.open("featurePointsCoord Coordinate {");
        self.open("point [");
        for (label, p) in fps {
            // Comments on lines of their own: GPAC's BT parser skips them there for sure.
            self.line(&format!("# {label}"));
            self.start();
            push_vec3(&mut self.out, DVec3::from_array(p));
            self.out.push('\n');
        }
        self.close("]");
        self.close("}");
    }

    /// Writes the children a holder has in the written tree.
    fn children(&mut self, holder: Holder) {
        let plan = self.plan;
        for &it in plan.tree.list(holder) {
            match it {
                Item::Node(n) => self.node(n),
                Item::Pivot(p) => self.pivot(p),
            }
        }
    }

    fn pivot(&mut self, p: usize) {
        let pivot = &self.model.pivots[p];
        let def = self.plan.names.pivot[p].clone();
        self.open(&format!("DEF {def} Transform {{"));
        self.start();
        self.out.push_str("center ");
        push_vec3(&mut self.out, DVec3::from_array(pivot.center));
        self.out.push('\n');
        self.open("children [");
        self.children(Holder::Pivot(p));
        self.close("]");
        self.close("}");
    }

    fn def_prefix(&self, id: NodeId) -> String {
        match self.plan.names.node.get(id.0 as usize).cloned().flatten() {
            Some(n) => format!("DEF {n} "),
            None => String::new(),
        }
    }

    fn node(&mut self, id: NodeId) {
        let Some(node) = self.scene.nodes.get(id.0 as usize) else {
            return;
        };
        if let Some(orig) = node.use_of {
            if let Some(n) = self.plan.names.node.get(orig.0 as usize).cloned().flatten() {
                self.line(&format!("USE {n}"));
            }
            return;
        }
        let def = self.def_prefix(id);
        match &node.kind {
            NodeKind::Group(kind) => self.group(&def, kind, id),
            NodeKind::Transform(t) => {
                self.open(&format!("{def}Transform {{"));
                self.transform_fields(t);
                self.child_list("children", id);
                self.close("}");
            }
            NodeKind::Shape { mesh, appearance } => self.shape(id, &def, *mesh, appearance),
            NodeKind::Other { type_name } => {
                let t = type_name.replace(['\n', '\r'], " ");
                self.line(&format!("# {t} node not kept by fdt-build"));
            }
        }
    }

    fn child_list(&mut self, field: &str, id: NodeId) {
        if self.plan.tree.list(Holder::Node(id)).is_empty() {
            return;
        }
        self.open(&format!("{field} ["));
        self.children(Holder::Node(id));
        self.close("]");
    }

    fn group(&mut self, def: &str, kind: &GroupKind, id: NodeId) {
        match kind {
            GroupKind::Group | GroupKind::Inline { .. } => {
                if let GroupKind::Inline { url } = kind {
                    let u = url.replace(['\n', '\r'], " ");
                    self.line(&format!("# contents of Inline {u}"));
                }
                self.open(&format!("{def}Group {{"));
                self.child_list("children", id);
            }
            GroupKind::Switch { which_choice } => {
                self.open(&format!("{def}Switch {{"));
                if *which_choice != -1 {
                    self.line(&format!("whichChoice {which_choice}"));
                }
                self.child_list("choice", id);
            }
            GroupKind::Lod => {
                self.open(&format!("{def}LOD {{"));
                self.child_list("level", id);
            }
            GroupKind::Billboard => {
                self.open(&format!("{def}Billboard {{"));
                self.child_list("children", id);
            }
            GroupKind::Collision => {
                self.open(&format!("{def}Collision {{"));
                self.child_list("children", id);
            }
            GroupKind::Anchor => {
                self.open(&format!("{def}Anchor {{"));
                self.child_list("children", id);
            }
        }
        self.close("}");
    }

    fn transform_fields(&mut self, t: &TransformFields) {
        let d = TransformFields::default();
        if t.translation != d.translation {
            self.vec3_field("translation", t.translation);
        }
        if t.rotation != d.rotation {
            self.rotation_field("rotation", t.rotation);
        }
        if t.scale != d.scale {
            self.vec3_field("scale", t.scale);
        }
        if t.scale_orientation != d.scale_orientation {
            self.rotation_field("scaleOrientation", t.scale_orientation);
        }
        if t.center != d.center {
            self.vec3_field("center", t.center);
        }
    }

    fn vec3_field(&mut self, name: &str, v: DVec3) {
        self.start();
        self.out.push_str(name);
        self.out.push(' ');
        push_vec3(&mut self.out, v);
        self.out.push('\n');
    }

    fn rotation_field(&mut self, name: &str, r: AxisAngle) {
        self.start();
        self.out.push_str(name);
        self.out.push(' ');
        push_vec3(&mut self.out, r.axis);
        self.out.push(' ');
        push_f64(&mut self.out, r.angle);
        self.out.push('\n');
    }

    fn scalar_field(&mut self, name: &str, v: f64) {
        self.start();
        self.out.push_str(name);
        self.out.push(' ');
        push_f64(&mut self.out, v);
        self.out.push('\n');
    }

    fn shape(&mut self, id: NodeId, def: &str, mesh: Option<MeshId>, app: &Appearance) {
        self.open(&format!("{def}Shape {{"));
        self.appearance(id, app);
        match mesh {
            Some(m) if (m.0 as usize) < self.scene.meshes.len() => {
                if self.written_meshes.contains(&m) {
                    if let Some(n) = self.plan.names.mesh[m.0 as usize].clone() {
                        self.line(&format!("geometry USE {n}"));
                    }
                } else {
                    self.written_meshes.insert(m);
                    self.mesh(m);
                }
            }
            _ => self.line("# geometry not kept by fdt-build"),
        }
        self.close("}");
    }

    fn appearance(&mut self, shape: NodeId, app: &Appearance) {
        if app.material.is_none() && app.texture.is_none() && app.name.is_none() {
            return;
        }
        let def = self.plan.names.appearance.get(&shape).cloned();
        if let Some(d) = &def
            && self.written_appearances.contains(d)
        {
            self.line(&format!("appearance USE {d}"));
            return;
        }
        match &def {
            Some(d) => {
                self.written_appearances.insert(d.clone());
                self.open(&format!("appearance DEF {d} Appearance {{"));
            }
            None => self.open("appearance Appearance {"),
        }
        if let Some(m) = app.material
            && let Some(mat) = self.scene.materials.get(m.0 as usize)
        {
            let name = self.plan.names.material[m.0 as usize].clone();
            match name {
                Some(n) if self.written_materials.contains(&m.0) => {
                    self.line(&format!("material USE {n}"));
                }
                _ => {
                    self.written_materials.insert(m.0);
                    let def = name.map(|n| format!("DEF {n} ")).unwrap_or_default();
                    self.open(&format!("material {def}Material {{"));
                    self.material_fields(mat);
                    self.close("}");
                }
            }
        }
        if let Some(t) = app.texture
            && let Some(tex) = self.scene.textures.get(t.0 as usize)
        {
            let name = self.plan.names.texture[t.0 as usize].clone();
            match name {
                Some(n) if self.written_textures.contains(&t.0) => {
                    self.line(&format!("texture USE {n}"));
                }
                _ => {
                    self.written_textures.insert(t.0);
                    let def = name.map(|n| format!("DEF {n} ")).unwrap_or_default();
                    self.open(&format!("texture {def}ImageTexture {{"));
                    self.start();
                    self.out.push_str("url [");
                    for u in &tex.url {
                        self.out.push(' ');
                        push_string(&mut self.out, u);
                    }
                    self.out.push_str(" ]\n");
                    if !tex.repeat_s {
                        self.line("repeatS FALSE");
                    }
                    if !tex.repeat_t {
                        self.line("repeatT FALSE");
                    }
                    self.close("}");
                }
            }
        }
        self.close("}");
    }

    fn material_fields(&mut self, m: &Material) {
        let d = Material::default();
        if m.ambient_intensity != d.ambient_intensity {
            self.scalar_field("ambientIntensity", m.ambient_intensity);
        }
        if m.diffuse_color != d.diffuse_color {
            self.vec3_field("diffuseColor", m.diffuse_color);
        }
        if m.emissive_color != d.emissive_color {
            self.vec3_field("emissiveColor", m.emissive_color);
        }
        if m.shininess != d.shininess {
            self.scalar_field("shininess", m.shininess);
        }
        if m.specular_color != d.specular_color {
            self.vec3_field("specularColor", m.specular_color);
        }
        if m.transparency != d.transparency {
            self.scalar_field("transparency", m.transparency);
        }
    }

    fn mesh(&mut self, id: MeshId) {
        let scene = self.scene;
        let m: &Mesh = &scene.meshes[id.0 as usize];
        let def = self.plan.names.mesh[id.0 as usize]
            .as_ref()
            .map(|n| format!("DEF {n} "))
            .unwrap_or_default();
        self.open(&format!("geometry {def}IndexedFaceSet {{"));
        let cdef = self.plan.names.coord[id.0 as usize]
            .as_ref()
            .map(|n| format!("DEF {n} "))
            .unwrap_or_default();
        self.open(&format!("coord {cdef}Coordinate {{"));
        self.vec3_list("point", &m.positions);
        self.close("}");
        self.index_list("coordIndex", &m.polygons);
        if !m.tex_coords.is_empty() {
            self.open("texCoord TextureCoordinate {");
            self.vec2_list("point", &m.tex_coords);
            self.close("}");
        }
        if let Some(ti) = &m.tex_coord_index {
            self.index_list("texCoordIndex", ti);
        }
        if !m.normals.is_empty() {
            self.open("normal Normal {");
            self.vec3_list("vector", &m.normals);
            self.close("}");
        }
        if let Some(ni) = &m.normal_index {
            self.index_list("normalIndex", ni);
        }
        if !m.normal_per_vertex {
            self.line("normalPerVertex FALSE");
        }
        if !m.ccw {
            self.line("ccw FALSE");
        }
        if !m.solid {
            self.line("solid FALSE");
        }
        if !m.convex {
            self.line("convex FALSE");
        }
        if m.crease_angle != 0.0 {
            self.scalar_field("creaseAngle", m.crease_angle);
        }
        self.close("}");
    }

    fn vec3_list(&mut self, field: &str, v: &[DVec3]) {
        self.open(&format!("{field} ["));
        for p in v {
            self.start();
            push_vec3(&mut self.out, *p);
            self.out.push('\n');
        }
        self.close("]");
    }

    fn vec2_list(&mut self, field: &str, v: &[DVec2]) {
        self.open(&format!("{field} ["));
        for p in v {
            self.start();
            push_f64(&mut self.out, p.x);
            self.out.push(' ');
            push_f64(&mut self.out, p.y);
            self.out.push('\n');
        }
        self.close("]");
    }

    /// Polygons as VRML writes them: one polygon a line, each closed by `-1`.
    fn index_list(&mut self, field: &str, polys: &Polygons) {
        self.open(&format!("{field} ["));
        let n = polys.starts.len().saturating_sub(1);
        for i in 0..n {
            let (a, b) = (polys.starts[i] as usize, polys.starts[i + 1] as usize);
            let Some(poly) = polys.indices.get(a..b) else {
                continue;
            };
            self.start();
            for v in poly {
                let _ = write!(self.out, "{v} ");
            }
            self.out.push_str("-1\n");
        }
        self.close("]");
    }

    fn table(&mut self, t: &FapTable) {
        self.open("FaceDefTables {");
        self.line(&format!("fapID {}", t.fap_id));
        self.line(&format!("highLevelSelect {}", t.high_level_select));
        if !t.meshes.is_empty() {
            self.open("faceDefMesh [");
            for fm in &t.meshes {
                self.face_def_mesh(fm);
            }
            self.close("]");
        }
        if !t.transforms.is_empty() {
            self.open("faceDefTransform [");
            for ft in &t.transforms {
                self.face_def_transform(ft);
            }
            self.close("]");
        }
        self.close("}");
    }

    fn face_def_mesh(&mut self, fm: &FaceDefMesh) {
        self.open("FaceDefMesh {");
        let shape = self
            .plan
            .mesh_shape
            .get(&fm.target)
            .cloned()
            .unwrap_or_default();
        self.line(&format!("faceSceneGraphNode USE {shape}"));
        self.start();
        self.out.push_str("intervalBorders [");
        for b in &fm.borders {
            let _ = write!(self.out, " {b}");
        }
        self.out.push_str(" ]\n");
        self.open("coordIndex [");
        for chunk in fm.indices.chunks(16) {
            self.start();
            let mut first = true;
            for i in chunk {
                if !first {
                    self.out.push(' ');
                }
                first = false;
                let _ = write!(self.out, "{i}");
            }
            self.out.push('\n');
        }
        self.close("]");
        // One line per vertex: its displacement for every interval (vertex-major order).
        self.open("displacements [");
        let per_vertex = fm.borders.len().saturating_sub(1).max(1);
        for chunk in fm.displacements.chunks(per_vertex) {
            self.start();
            let mut first = true;
            for d in chunk {
                if !first {
                    self.out.push_str("  ");
                }
                first = false;
                push_f32x3(&mut self.out, *d);
            }
            self.out.push('\n');
        }
        self.close("]");
        self.close("}");
    }

    fn face_def_transform(&mut self, ft: &FaceDefTransform) {
        self.open("FaceDefTransform {");
        let def = self
            .plan
            .transform_def
            .get(&ft.target)
            .cloned()
            .unwrap_or_default();
        self.line(&format!("faceSceneGraphNode USE {def}"));
        let field_id = match ft.field {
            TransformField::Rotation => 1,
            TransformField::Scale => 2,
            TransformField::Translation => 3,
        };
        self.line(&format!("fieldId {field_id}"));
        self.start();
        self.out.push_str("rotationDef ");
        push_f32x3(
            &mut self.out,
            [ft.rotation[0], ft.rotation[1], ft.rotation[2]],
        );
        self.out.push(' ');
        push_f32(&mut self.out, ft.rotation[3]);
        self.out.push('\n');
        self.start();
        self.out.push_str("scaleDef ");
        push_f32x3(&mut self.out, ft.scale);
        self.out.push('\n');
        self.start();
        self.out.push_str("translationDef ");
        push_f32x3(&mut self.out, ft.translation);
        self.out.push('\n');
        self.close("}");
    }
}

fn push_vec3(out: &mut String, v: DVec3) {
    push_f64(out, v.x);
    out.push(' ');
    push_f64(out, v.y);
    out.push(' ');
    push_f64(out, v.z);
}

fn push_f32x3(out: &mut String, v: [f32; 3]) {
    push_f32(out, v[0]);
    out.push(' ');
    push_f32(out, v[1]);
    out.push(' ');
    push_f32(out, v[2]);
}

/// A VRML SFString: `"` and `\` escaped.
fn push_string(out: &mut String, s: &str) {
    out.push('"');
    for c in s.chars() {
        if c == '"' || c == '\\' {
            out.push('\\');
        }
        out.push(c);
    }
    out.push('"');
}
