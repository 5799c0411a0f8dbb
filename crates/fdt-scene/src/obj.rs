//! The Wavefront OBJ front end.
//!
//! # What becomes what
//!
//! - The file becomes one root [`GroupKind::Group`] node (unnamed).
//! - Every object (`o name`) and group (`g name`) becomes a scene object named as written (the
//!   rest of the line, so `g a b` is the object `a b`). An object with one material is a
//!   [`NodeKind::Shape`] node; an object whose faces use several materials (`usemtl` inside it)
//!   is a [`GroupKind::Group`] node with that name and one unnamed Shape per material. Faces
//!   written before the first `o`/`g` line form an object named after the file stem
//!   (`face.obj` → `face`); a file without any `o`/`g` line therefore has one object named so.
//!   A name used twice (`g a … g b … g a`) adds the later faces to the first object.
//! - Polygons stay as written (no triangulation by the reader); [`Mesh::triangles`] comes from
//!   [`crate::triangulate`]. Points (`p`, one-corner faces) and lines (`l`, two-corner faces)
//!   are ignored with a warning.
//! - Materials come from the `.mtl` libraries named by `mtllib` (relative to the OBJ file):
//!   `Kd` → `diffuseColor`, `Ks` → `specularColor`, `Ke` → `emissiveColor`, `Ns/1000` →
//!   `shininess`, `1 − d` → `transparency`, `map_Kd` → an image texture.
//!
//! # Vertex numbers stay the file's
//!
//! A feature point in `semantics.toml` names an OBJ vertex by the file's own number: the
//! 0-based order of the `v` lines of the whole file (the OBJ face index minus one). `tobj`
//! renumbers the vertices of each object in order of first use, so this module does not take
//! positions from it: **every object's [`Mesh::positions`] is the file's whole position list**,
//! and its polygons index that list with the file's numbers. `Mesh.positions[i]` is therefore
//! the file's vertex `i` in every object. In a file with several objects, an object's mesh
//! also holds the positions of the other objects' vertices, unreferenced by its polygons;
//! per-mesh geometry (bounding boxes, sphere fits) should use the vertices its polygons
//! reference. Texture coordinates and normals likewise keep the file's `vt`/`vn` numbering
//! through [`Mesh::tex_coord_index`] and [`Mesh::normal_index`].
//!
//! # Division of work with `tobj`
//!
//! `tobj` (with `triangulate: false, single_index: false`) splits the file into objects and
//! material runs and reads the `.mtl` files. A scan of our own reads the numbers (at `f64`:
//! `tobj` reads `f32`) and checks every line first, so that an error points at its line and
//! column: a bad number, a face index of 0 or past the last vertex, a malformed corner. The
//! corners `tobj` returns are cross-checked against the scan.

use crate::ir::{
    Appearance, GroupKind, Material, MaterialId, Mesh, MeshId, Node, NodeId, NodeKind, Polygons,
    Scene, SrcSpan, Texture, TextureId,
};
use crate::triangulate::triangulate;
use crate::{LoadError, LoadResult};
use fdt_diag::{Diagnostic, Diagnostics, FileId, SourceMap, Span};
use glam::{DVec2, DVec3};
use std::cell::RefCell;
use std::collections::BTreeMap;
use std::path::{Path, PathBuf};

/// The most errors reported for one file; the rest are counted in a note.
const MAX_ERRORS: usize = 20;

/// Reads an OBJ file (and the `.mtl` libraries it names) into a scene.
///
/// The file's text is added to `sources` so that diagnostics can point into it. An unreadable
/// file gives [`LoadError::Io`]; any error in the text gives [`LoadError::Invalid`] with every
/// error found (up to twenty) and their lines.
///
/// ```no_run
/// let mut sources = fdt_diag::SourceMap::new();
/// let (scene, warnings) = fdt_scene::obj::read("face.obj".as_ref(), &mut sources).unwrap();
/// let face = scene.find_node("face").unwrap();
/// assert_eq!(scene.meshes_under(face).len(), 1);
/// # let _ = warnings;
/// ```
pub fn read(path: &Path, sources: &mut SourceMap) -> LoadResult {
    let bytes = std::fs::read(path).map_err(|e| LoadError::Io {
        path: path.to_path_buf(),
        message: e.to_string(),
    })?;
    let text = String::from_utf8_lossy(&bytes).into_owned();
    let file = sources.add(path.display().to_string(), text.clone());
    let stem = path
        .file_stem()
        .map_or_else(|| "obj".to_string(), |s| s.to_string_lossy().into_owned());
    let dir = path.parent().map(Path::to_path_buf).unwrap_or_default();
    let mut warnings = Diagnostics::new();
    if std::str::from_utf8(&bytes).is_err() {
        warnings.push(
            Diagnostic::warning("the file is not valid UTF-8")
                .with_code("obj::encoding")
                .with_label(file, Span::new(0, 0), "in this file")
                .with_note("invalid bytes were replaced by U+FFFD; names may differ"),
        );
    }
    let (mut scene, diags) = parse(&text, file, &stem, Some(&dir)).map_err(|mut e| {
        warnings.extend(std::mem::take(&mut e));
        LoadError::Invalid(std::mem::take(&mut warnings))
    })?;
    scene.files_read.insert(0, path.to_path_buf());
    warnings.extend(diags);
    Ok((scene, warnings))
}

/// Parses OBJ text already in a [`SourceMap`] (as `file`).
///
/// `stem` names the object of faces written before any `o`/`g` line; `mtl_dir` is where
/// `mtllib` files are looked up (`None`: materials are not read, a warning says so).
/// Returns the scene and its warnings, or every diagnostic when there is an error.
/// [`Scene::files_read`] lists the `.mtl` files read.
///
/// ```
/// let mut sources = fdt_diag::SourceMap::new();
/// let text = "v 0 0 0\nv 1 0 0\nv 1 1 0\nv 0 1 0\nf 1 2 3 4\n";
/// let file = sources.add("quad.obj", text);
/// let (scene, _) = fdt_scene::obj::parse(text, file, "quad", None).unwrap();
/// let mesh = &scene.meshes[0];
/// assert_eq!(mesh.name.as_deref(), Some("quad"));
/// assert_eq!(mesh.polygons.polygon(0), &[0, 1, 2, 3]);
/// assert_eq!(mesh.triangles.len(), 2);
/// ```
pub fn parse(
    text: &str,
    file: FileId,
    stem: &str,
    mtl_dir: Option<&Path>,
) -> Result<(Scene, Diagnostics), Diagnostics> {
    let mut scan = Scan::run(text, file);
    let mut diags = std::mem::take(&mut scan.diags);
    if diags.has_errors() {
        return Err(diags);
    }

    // tobj reads a copy without comments, lines and points, so that its corners are exactly
    // the polygons the scan kept (it takes `l` lines of three corners as faces, and rejects
    // comments after data).
    let filtered = filtered_text(text);
    let mtl_warnings = RefCell::new(Vec::<(PathBuf, Result<(), String>)>::new());
    let options = tobj::LoadOptions {
        triangulate: false,
        single_index: false,
        ignore_points: true,
        ignore_lines: true,
    };
    let loaded = tobj::load_obj_buf(&mut filtered.as_bytes(), &options, |p| {
        load_mtl(mtl_dir, p, &mtl_warnings)
    });
    let (models, materials) = match loaded {
        Ok(v) => v,
        Err(e) => {
            diags.push(
                Diagnostic::error(format!("the OBJ reader failed: {e}"))
                    .with_code("obj::reader")
                    .with_label(file, Span::new(0, 0), "in this file")
                    .with_note(
                        "the reader gave no line number; the line-by-line check found nothing",
                    )
                    .with_help("check the file with a mesh viewer or re-export it"),
            );
            return Err(diags);
        }
    };
    let mut files_read = Vec::new();
    for (path, res) in mtl_warnings.into_inner() {
        match res {
            Ok(()) => files_read.push(path),
            Err(msg) => diags.push(
                Diagnostic::warning(format!(
                    "material library `{}` not used: {msg}",
                    path.display()
                ))
                .with_code("obj::mtl")
                .with_label(file, scan.mtllib_span.unwrap_or_default(), "named here")
                .with_help("the objects get the default material"),
            ),
        }
    }
    let materials = materials.unwrap_or_default();

    let mut b = Builder {
        scene: Scene::default(),
        text_len: text.len(),
        file,
    };
    b.scene.files_read = files_read;
    let root = b.push_node(None, None, NodeKind::Group(GroupKind::Group), None);
    b.scene.roots.push(root);

    // Walk tobj's models over the scan's faces: models come in file order and cover the
    // kept faces one after another.
    let mut face_at = 0usize;
    let mut parts: Vec<Part> = Vec::new();
    for (mi, model) in models.iter().enumerate() {
        let n_corners = model.mesh.indices.len();
        if n_corners == 0 {
            continue;
        }
        let first = face_at;
        let mut corners = 0usize;
        while corners < n_corners && face_at < scan.faces.len() {
            corners += scan.faces[face_at].corners.len();
            face_at += 1;
        }
        let local: Vec<u32> = model.mesh.indices.clone();
        let global: Vec<u32> = scan.faces[first..face_at]
            .iter()
            .flat_map(|f| f.corners.iter().map(|c| c.v))
            .collect();
        if corners != n_corners || !consistent_renumbering(&local, &global) {
            diags.push(
                Diagnostic::error("the OBJ reader and the line check disagree about the faces")
                    .with_code("obj::internal")
                    .with_label(
                        file,
                        scan.faces.get(first).map_or_else(Span::default, |f| f.span),
                        "from here",
                    )
                    .with_note("this is a bug in fdt-build; please report it with the file"),
            );
            return Err(diags);
        }
        let name = if mi == 0 && scan.faces_before_first_name {
            stem.to_string()
        } else {
            model.name.clone()
        };
        parts.push(Part {
            name,
            material: model.mesh.material_id,
            faces: first..face_at,
        });
    }
    if face_at != scan.faces.len() {
        diags.push(
            Diagnostic::error("the OBJ reader and the line check disagree about the faces")
                .with_code("obj::internal")
                .with_label(file, scan.faces[face_at].span, "this face was not read")
                .with_note("this is a bug in fdt-build; please report it with the file"),
        );
        return Err(diags);
    }

    // Materials, each once, in the order of the libraries.
    let mut material_ids: BTreeMap<usize, (MaterialId, Option<TextureId>)> = BTreeMap::new();
    for p in &parts {
        if let Some(mi) = p.material
            && let Some(m) = materials.get(mi)
            && !material_ids.contains_key(&mi)
        {
            let ids = b.add_material(m);
            material_ids.insert(mi, ids);
        }
    }

    // Objects by name in order of first appearance; within an object, one mesh per material.
    let mut objects: Vec<(String, Vec<MaterialRun>)> = Vec::new();
    for (pi, p) in parts.iter().enumerate() {
        let obj = match objects.iter().position(|(n, _)| *n == p.name) {
            Some(i) => i,
            None => {
                objects.push((p.name.clone(), Vec::new()));
                objects.len() - 1
            }
        };
        let runs = &mut objects[obj].1;
        match runs.iter_mut().find(|(m, _)| *m == p.material) {
            Some((_, list)) => list.push(pi),
            None => runs.push((p.material, vec![pi])),
        }
    }
    if objects.is_empty() {
        diags.push(
            Diagnostic::warning("the file has no faces")
                .with_code("obj::no-faces")
                .with_label(file, Span::new(0, 0), "in this file")
                .with_help("an OBJ face line looks like `f 1 2 3`"),
        );
        // Keep the vertices as one object, so a point-only file still names its points.
        let node = b.push_node(Some(root), Some(stem.to_string()), shape(None), None);
        let mesh = b.push_mesh(stem, node, &scan, &[], &mut diags);
        b.set_shape(node, mesh, Appearance::default());
    }
    for (name, runs) in objects {
        let name_span = parts
            .iter()
            .find(|p| p.name == name)
            .and_then(|p| scan.faces.get(p.faces.start))
            .and_then(|f| f.object_span)
            .map(|span| SrcSpan { file, span });
        let owner = if runs.len() == 1 {
            None
        } else {
            let g = b.push_node(
                Some(root),
                Some(name.clone()),
                NodeKind::Group(GroupKind::Group),
                name_span,
            );
            Some(g)
        };
        for (material, part_ids) in runs {
            let faces: Vec<&Face> = part_ids
                .iter()
                .flat_map(|&pi| &scan.faces[parts[pi].faces.clone()])
                .collect();
            let node = match owner {
                None => b.push_node(Some(root), Some(name.clone()), shape(None), name_span),
                Some(g) => b.push_node(Some(g), None, shape(None), None),
            };
            let mesh = b.push_mesh(&name, node, &scan, &faces, &mut diags);
            let (mat, tex) = material
                .and_then(|m| material_ids.get(&m).copied())
                .map_or((None, None), |(m, t)| (Some(m), t));
            b.set_shape(
                node,
                mesh,
                Appearance {
                    name: None,
                    material: mat,
                    texture: tex,
                },
            );
        }
    }
    Ok((b.scene, diags))
}

/// The parts (indices into the part list) of one object that share a material.
type MaterialRun = (Option<usize>, Vec<usize>);

/// A run of faces `tobj` returned as one model.
struct Part {
    name: String,
    material: Option<usize>,
    faces: std::ops::Range<usize>,
}

/// True when `local` is a first-use renumbering of `global` (same corner pattern).
fn consistent_renumbering(local: &[u32], global: &[u32]) -> bool {
    if local.len() != global.len() {
        return false;
    }
    let mut to_global: BTreeMap<u32, u32> = BTreeMap::new();
    let mut to_local: BTreeMap<u32, u32> = BTreeMap::new();
    local.iter().zip(global).all(|(&l, &g)| {
        *to_global.entry(l).or_insert(g) == g && *to_local.entry(g).or_insert(l) == l
    })
}

fn shape(mesh: Option<MeshId>) -> NodeKind {
    NodeKind::Shape {
        mesh,
        appearance: Appearance::default(),
    }
}

/// Builds the scene arena.
struct Builder {
    scene: Scene,
    text_len: usize,
    file: FileId,
}

impl Builder {
    fn push_node(
        &mut self,
        parent: Option<NodeId>,
        name: Option<String>,
        kind: NodeKind,
        span: Option<SrcSpan>,
    ) -> NodeId {
        let id = NodeId(self.scene.nodes.len() as u32);
        self.scene.nodes.push(Node {
            name,
            parent,
            children: Vec::new(),
            kind,
            use_of: None,
            span,
        });
        if let Some(p) = parent {
            self.scene.nodes[p.0 as usize].children.push(id);
        }
        id
    }

    fn set_shape(&mut self, node: NodeId, mesh: MeshId, appearance: Appearance) {
        self.scene.nodes[node.0 as usize].kind = NodeKind::Shape {
            mesh: Some(mesh),
            appearance,
        };
    }

    fn add_material(&mut self, m: &tobj::Material) -> (MaterialId, Option<TextureId>) {
        let v3 = |c: Option<[f32; 3]>, d: DVec3| {
            c.map_or(d, |c| {
                DVec3::new(c[0] as f64, c[1] as f64, c[2] as f64).clamp(DVec3::ZERO, DVec3::ONE)
            })
        };
        let defaults = Material::default();
        let diffuse = v3(m.diffuse, defaults.diffuse_color);
        // VRML has one ambient intensity, relative to the diffuse colour.
        let ambient_intensity = match m.ambient {
            Some(a) if diffuse.element_sum() > 0.0 => {
                let a = v3(Some(a), DVec3::ZERO);
                (a.element_sum() / diffuse.element_sum()).clamp(0.0, 1.0)
            }
            _ => defaults.ambient_intensity,
        };
        let mat = Material {
            name: Some(m.name.clone()),
            diffuse_color: diffuse,
            emissive_color: v3(m.emissive, defaults.emissive_color),
            specular_color: v3(m.specular, defaults.specular_color),
            ambient_intensity,
            shininess: m
                .shininess
                .map_or(defaults.shininess, |s| (s as f64 / 1000.0).clamp(0.0, 1.0)),
            transparency: m.dissolve.map_or(0.0, |d| (1.0 - d as f64).clamp(0.0, 1.0)),
        };
        let mid = MaterialId(self.scene.materials.len() as u32);
        self.scene.materials.push(mat);
        let tid = m.diffuse_texture.as_ref().map(|url| {
            let t = TextureId(self.scene.textures.len() as u32);
            self.scene.textures.push(Texture {
                name: None,
                url: vec![url.clone()],
                repeat_s: true,
                repeat_t: true,
            });
            t
        });
        (mid, tid)
    }

    /// A mesh of these faces over the file's whole position list.
    fn push_mesh(
        &mut self,
        name: &str,
        node: NodeId,
        scan: &Scan,
        faces: &[&Face],
        diags: &mut Diagnostics,
    ) -> MeshId {
        let mut polygons = Polygons::default();
        let mut tex = Polygons::default();
        let mut nor = Polygons::default();
        let (mut all_vt, mut all_vn) = (true, true);
        for f in faces {
            let v: Vec<u32> = f.corners.iter().map(|c| c.v).collect();
            polygons.push(&v);
            let vt: Option<Vec<u32>> = f.corners.iter().map(|c| c.vt).collect();
            let vn: Option<Vec<u32>> = f.corners.iter().map(|c| c.vn).collect();
            match vt {
                Some(vt) => tex.push(&vt),
                None => all_vt = false,
            }
            match vn {
                Some(vn) => nor.push(&vn),
                None => all_vn = false,
            }
        }
        let any_vt = faces
            .iter()
            .any(|f| f.corners.iter().any(|c| c.vt.is_some()));
        let any_vn = faces
            .iter()
            .any(|f| f.corners.iter().any(|c| c.vn.is_some()));
        let span_of = |faces: &[&Face]| match (faces.first(), faces.last()) {
            (Some(a), Some(b)) => Some(a.span.join(b.span)),
            _ => None,
        };
        for (any, all, what) in [
            (any_vt, all_vt, "texture coordinates"),
            (any_vn, all_vn, "normals"),
        ] {
            if any && !all {
                let mut d = Diagnostic::warning(format!(
                    "object `{name}`: some corners have {what} and some do not; {what} dropped"
                ))
                .with_code("obj::partial-attributes");
                if let Some(span) = span_of(faces) {
                    d = d.with_label(self.file, span, "these faces");
                }
                diags.push(d.with_help(format!("give every corner of the object {what}")));
            }
        }
        let (triangles, triangle_polygon) = triangulate(&scan.positions, &polygons);
        let has_tex = any_vt && all_vt;
        let has_nor = any_vn && all_vn;
        let span = span_of(faces).map(|mut span| {
            span.end = span.end.min(self.text_len as u32);
            SrcSpan {
                file: self.file,
                span,
            }
        });
        let mesh = Mesh {
            name: Some(name.to_string()),
            coord_name: None,
            node: Some(node),
            positions: scan.positions.clone(),
            polygons,
            triangles,
            triangle_polygon,
            tex_coords: if has_tex {
                scan.tex_coords.clone()
            } else {
                Vec::new()
            },
            tex_coord_index: has_tex.then_some(tex),
            normals: if has_nor {
                scan.normals.clone()
            } else {
                Vec::new()
            },
            normal_index: has_nor.then_some(nor),
            normal_per_vertex: true,
            ccw: true,
            // OBJ says nothing about back faces: show both sides.
            solid: false,
            convex: false,
            // Without written normals, viewers shade OBJ meshes smoothly.
            crease_angle: if has_nor { 0.0 } else { std::f64::consts::PI },
            morph_targets: Vec::new(),
            span,
        };
        let id = MeshId(self.scene.meshes.len() as u32);
        self.scene.meshes.push(mesh);
        id
    }
}

/// One corner of a face: the file's 0-based position, texture coordinate and normal numbers.
#[derive(Debug, Clone, Copy)]
struct Corner {
    v: u32,
    vt: Option<u32>,
    vn: Option<u32>,
}

/// A kept face (three corners or more).
#[derive(Debug)]
struct Face {
    corners: Vec<Corner>,
    /// The `f` line.
    span: Span,
    /// The `o`/`g` line in effect, if any.
    object_span: Option<Span>,
}

/// A corner index waiting for the range check at the end of the file (OBJ allows forward
/// references to vertices written later).
struct Pending {
    face: usize,
    slot: usize,
    index: i64,
    span: Span,
}

/// Our own line-by-line reading of the numbers and checks of the file.
#[derive(Default)]
struct Scan {
    positions: Vec<DVec3>,
    tex_coords: Vec<DVec2>,
    normals: Vec<DVec3>,
    faces: Vec<Face>,
    faces_before_first_name: bool,
    mtllib_span: Option<Span>,
    diags: Diagnostics,
    errors: usize,
    pending: Vec<Pending>,
    ignored_points: usize,
    ignored_lines: usize,
    first_ignored: Option<Span>,
}

/// Splits a line into whitespace-separated words with their byte offsets in the line.
fn words(line: &str) -> impl Iterator<Item = (usize, &str)> {
    line.split_ascii_whitespace()
        .map(move |w| (w.as_ptr() as usize - line.as_ptr() as usize, w))
}

impl Scan {
    fn run(text: &str, file: FileId) -> Scan {
        let mut s = Scan::default();
        let mut seen_name = false;
        let mut object_span = None;
        let mut offset = 0usize;
        for raw in text.split_inclusive('\n') {
            let start = offset;
            offset += raw.len();
            let line = raw.split('#').next().unwrap_or("");
            let line = line.trim_end_matches(['\r', '\n']);
            let mut ws = words(line);
            let Some((_, key)) = ws.next() else {
                continue;
            };
            let line_span = Span::new(start, start + line.trim_end().len());
            let args: Vec<(Span, &str)> = ws
                .map(|(o, w)| (Span::new(start + o, start + o + w.len()), w))
                .collect();
            match key {
                "v" => s.vertex(file, line_span, &args),
                "vt" => {
                    if let Some(n) = s.numbers(file, line_span, &args, 2, 3, "vt", "u v [w]") {
                        s.tex_coords.push(DVec2::new(n[0], n[1]));
                    }
                }
                "vn" => {
                    if let Some(n) = s.numbers(file, line_span, &args, 3, 3, "vn", "x y z") {
                        s.normals.push(DVec3::new(n[0], n[1], n[2]));
                    }
                }
                "f" => s.face(file, line_span, &args, object_span, seen_name),
                "l" | "p" => {
                    if key == "l" {
                        s.ignored_lines += 1;
                    } else {
                        s.ignored_points += 1;
                    }
                    s.first_ignored.get_or_insert(line_span);
                }
                "o" | "g" => {
                    seen_name = true;
                    object_span = Some(line_span);
                }
                "mtllib" => {
                    s.mtllib_span.get_or_insert(line_span);
                }
                _ => {}
            }
        }
        s.check_pending(file);
        if s.errors > MAX_ERRORS {
            let more = s.errors - MAX_ERRORS;
            s.diags.push(Diagnostic::note(format!(
                "{more} more error(s) in this file not shown"
            )));
        }
        if s.ignored_points + s.ignored_lines > 0 {
            let mut d = Diagnostic::warning(format!(
                "{} point(s) and {} line(s) ignored: only faces are modelled",
                s.ignored_points, s.ignored_lines
            ))
            .with_code("obj::not-a-face");
            if let Some(sp) = s.first_ignored {
                d = d.with_label(file, sp, "the first one");
            }
            s.diags.push(d);
        }
        s
    }

    fn error(&mut self, d: Diagnostic) {
        self.errors += 1;
        if self.errors <= MAX_ERRORS {
            self.diags.push(d);
        }
    }

    /// Parses `min..=max` numbers after a keyword; reports the first bad one.
    #[allow(clippy::too_many_arguments)]
    fn numbers(
        &mut self,
        file: FileId,
        line: Span,
        args: &[(Span, &str)],
        min: usize,
        max: usize,
        key: &str,
        form: &str,
    ) -> Option<Vec<f64>> {
        let mut out = Vec::with_capacity(args.len());
        for &(span, w) in args.iter().take(max) {
            match w.parse::<f64>() {
                Ok(x) if x.is_finite() => out.push(x),
                _ => {
                    self.error(
                        Diagnostic::error(format!("`{w}` is not a number"))
                            .with_code("obj::bad-number")
                            .with_label(file, span, "expected a number")
                            .with_help(format!("a `{key}` line is `{key} {form}`")),
                    );
                    return None;
                }
            }
        }
        if out.len() < min {
            self.error(
                Diagnostic::error(format!(
                    "a `{key}` line needs {min} numbers, this one has {}",
                    out.len()
                ))
                .with_code("obj::missing-number")
                .with_label(file, line, "too few numbers")
                .with_help(format!("a `{key}` line is `{key} {form}`")),
            );
            return None;
        }
        Some(out)
    }

    fn vertex(&mut self, file: FileId, line: Span, args: &[(Span, &str)]) {
        // x y z, x y z w, or x y z r g b (a vertex colour, ignored).
        if args.len() == 5 || args.len() > 6 {
            self.error(
                Diagnostic::error(format!(
                    "a `v` line has 3, 4 or 6 numbers, this one has {}",
                    args.len()
                ))
                .with_code("obj::bad-vertex")
                .with_label(file, line, "here")
                .with_help("write `v x y z`, `v x y z w` or `v x y z r g b`"),
            );
            // Keep the numbering of later vertices right.
            self.positions.push(DVec3::ZERO);
            return;
        }
        let Some(n) = self.numbers(file, line, args, 3, args.len().max(3), "v", "x y z [w]") else {
            self.positions.push(DVec3::ZERO);
            return;
        };
        let mut p = DVec3::new(n[0], n[1], n[2]);
        if n.len() == 4 {
            if n[3] == 0.0 {
                self.error(
                    Diagnostic::error("the vertex weight `w` is 0")
                        .with_code("obj::bad-vertex")
                        .with_label(file, args[3].0, "divides x, y and z")
                        .with_help("remove the fourth number or make it 1"),
                );
            } else {
                p /= n[3];
            }
        }
        self.positions.push(p);
    }

    fn face(
        &mut self,
        file: FileId,
        line: Span,
        args: &[(Span, &str)],
        object_span: Option<Span>,
        seen_name: bool,
    ) {
        let mut corners = Vec::with_capacity(args.len());
        let face_no = self.faces.len();
        let mut ok = true;
        for &(span, w) in args {
            let parts: Vec<&str> = w.split('/').collect();
            if parts.len() > 3 || parts[0].is_empty() {
                self.error(
                    Diagnostic::error(format!("`{w}` is not a face corner"))
                        .with_code("obj::bad-corner")
                        .with_label(file, span, "expected v, v/vt, v//vn or v/vt/vn")
                        .with_help(
                            "each corner of an `f` line is `v`, `v/vt`, `v//vn` or `v/vt/vn`",
                        ),
                );
                ok = false;
                continue;
            }
            let mut c = Corner {
                v: 0,
                vt: None,
                vn: None,
            };
            let counts = [
                self.positions.len(),
                self.tex_coords.len(),
                self.normals.len(),
            ];
            let mut part_off = 0usize;
            for (slot, part) in parts.iter().enumerate() {
                let pspan = Span::new(
                    span.start as usize + part_off,
                    span.start as usize + part_off + part.len(),
                );
                part_off += part.len() + 1;
                if part.is_empty() {
                    continue;
                }
                let Ok(x) = part.parse::<i64>() else {
                    self.error(
                        Diagnostic::error(format!("`{part}` is not an index"))
                            .with_code("obj::bad-corner")
                            .with_label(file, pspan, "expected a whole number")
                            .with_help(
                                "OBJ indices are whole numbers from 1 (or negative, counting back)",
                            ),
                    );
                    ok = false;
                    continue;
                };
                let what = ["vertex", "texture coordinate", "normal"][slot];
                if x == 0 {
                    self.error(
                        Diagnostic::error(format!("{what} index 0"))
                            .with_code("obj::index-out-of-range")
                            .with_label(file, pspan, "OBJ counts from 1")
                            .with_help("the first `v` line is vertex 1"),
                    );
                    ok = false;
                    continue;
                }
                let resolved = if x < 0 {
                    // Relative: -1 is the last one written so far.
                    let r = counts[slot] as i64 + x;
                    if r < 0 {
                        self.error(
                            Diagnostic::error(format!(
                                "relative {what} index {x} reaches before the first one"
                            ))
                            .with_code("obj::index-out-of-range")
                            .with_label(
                                file,
                                pspan,
                                format!("only {} written so far", counts[slot]),
                            )
                            .with_help("-1 is the last one written before this line"),
                        );
                        ok = false;
                        continue;
                    }
                    r
                } else {
                    x - 1
                };
                self.pending.push(Pending {
                    face: face_no,
                    slot,
                    index: resolved,
                    span: pspan,
                });
                let r = u32::try_from(resolved).unwrap_or(u32::MAX);
                match slot {
                    0 => c.v = r,
                    1 => c.vt = Some(r),
                    _ => c.vn = Some(r),
                }
            }
            corners.push(c);
        }
        if !ok {
            // Keep pending checks pointing at real faces only.
            self.pending.retain(|p| p.face != face_no);
            return;
        }
        match corners.len() {
            0 => self.error(
                Diagnostic::error("a face without corners")
                    .with_code("obj::bad-corner")
                    .with_label(file, line, "here")
                    .with_help("a face is `f v1 v2 v3 …`"),
            ),
            1 | 2 => {
                self.pending.retain(|p| p.face != face_no);
                if corners.len() == 1 {
                    self.ignored_points += 1;
                } else {
                    self.ignored_lines += 1;
                }
                self.first_ignored.get_or_insert(line);
            }
            _ => {
                if !seen_name && self.faces.is_empty() {
                    self.faces_before_first_name = true;
                }
                self.faces.push(Face {
                    corners,
                    span: line,
                    object_span,
                });
            }
        }
    }

    /// Checks every corner against the final counts (forward references are allowed).
    fn check_pending(&mut self, file: FileId) {
        let counts = [
            self.positions.len(),
            self.tex_coords.len(),
            self.normals.len(),
        ];
        let pending = std::mem::take(&mut self.pending);
        for p in pending {
            let n = counts[p.slot];
            if p.index >= 0 && (p.index as u64) < n as u64 {
                continue;
            }
            let (what, key) = [
                ("vertex", "v"),
                ("texture coordinate", "vt"),
                ("normal", "vn"),
            ][p.slot];
            self.error(
                Diagnostic::error(format!(
                    "{what} index {} is out of range: the file has {n} `{key}` line(s)",
                    p.index + 1
                ))
                .with_code("obj::index-out-of-range")
                .with_label(file, p.span, format!("no {what} {}", p.index + 1))
                .with_help(format!("{what} indices go from 1 to {n}")),
            );
        }
    }
}

/// The text `tobj` reads: comments removed, `l` and `p` lines blanked, line count kept.
fn filtered_text(text: &str) -> String {
    let mut out = String::with_capacity(text.len());
    for raw in text.split_inclusive('\n') {
        let line = raw.split('#').next().unwrap_or("");
        let line = line.trim_end_matches(['\r', '\n']);
        let key = line.split_ascii_whitespace().next();
        if !matches!(key, Some("l") | Some("p")) {
            out.push_str(line);
        }
        out.push('\n');
    }
    out
}

/// Reads one `.mtl` library for `tobj`, after repairing the colour lines that `tobj` cannot
/// read (it needs exactly three numbers; MTL allows one for a grey).
fn load_mtl(
    dir: Option<&Path>,
    name: &Path,
    log: &RefCell<Vec<(PathBuf, Result<(), String>)>>,
) -> tobj::MTLLoadResult {
    let Some(dir) = dir else {
        log.borrow_mut().push((
            name.to_path_buf(),
            Err("materials are not read for text given without a file".into()),
        ));
        return Err(tobj::LoadError::OpenFileFailed);
    };
    let path = dir.join(name);
    let text = match std::fs::read(&path) {
        Ok(b) => String::from_utf8_lossy(&b).into_owned(),
        Err(e) => {
            log.borrow_mut().push((path, Err(e.to_string())));
            return Err(tobj::LoadError::OpenFileFailed);
        }
    };
    let mut fixed = String::with_capacity(text.len());
    for raw in text.lines() {
        let line = raw.split('#').next().unwrap_or("").trim();
        let mut ws = line.split_ascii_whitespace();
        let key = ws.next();
        if matches!(key, Some("Ka" | "Kd" | "Ks" | "Ke")) {
            let nums: Option<Vec<f32>> = ws.map(|w| w.parse::<f32>().ok()).collect();
            match nums.as_deref() {
                Some([g]) => fixed.push_str(&format!("{} {g} {g} {g}", key.unwrap_or(""))),
                Some([r, g, b, ..]) => {
                    fixed.push_str(&format!("{} {r} {g} {b}", key.unwrap_or("")))
                }
                // Spectral or XYZ colours, or garbage: keep the default colour.
                _ => {}
            }
        } else {
            fixed.push_str(line);
        }
        fixed.push('\n');
    }
    let res = tobj::load_mtl_buf(&mut fixed.as_bytes());
    log.borrow_mut()
        .push((path, res.as_ref().map(|_| ()).map_err(|e| format!("{e}"))));
    res
}
