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
//! One pass of our own over the text (`Scan`) reads the geometry: every `v`/`vt`/`vn` number
//! at `f64` (the file's whole lists, in the file's numbering, which `tobj` cannot give: it
//! renumbers per object and drops unreferenced vertices) and every face corner into flat
//! index arrays, the polygons of the meshes to be. It checks each line as it goes, so that an
//! error points at its line and column (a bad number, an index of 0, a malformed corner); it
//! keeps no span per line. Indices past the end of a list are only known at the end of the
//! file (OBJ allows forward references): the few shown are located afterwards by scanning
//! the text again, on the error path only.
//!
//! `tobj` (with `triangulate: false, single_index: false`) reads the *structure*: the
//! objects and groups, the material runs (`usemtl`, which persists across `g`) and the `.mtl`
//! libraries. It is given the structure lines of the file (`o`, `g`, `usemtl`, `mtllib`, in
//! file order, comments removed) with one stand-in triangle for each run of faces between
//! them; each model it returns therefore covers as many runs as it has triangles, and the
//! meshes are cut from the scan's arrays along those runs. The numbers and corners are parsed
//! once, by the scan, and no corner is hashed or mapped.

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
use std::ops::Range;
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
    // The text is kept once, in `sources`; only invalid UTF-8 costs a second copy.
    let (text, valid_utf8) = match String::from_utf8(bytes) {
        Ok(text) => (text, true),
        Err(e) => (String::from_utf8_lossy(e.as_bytes()).into_owned(), false),
    };
    let file = sources.add(path.display().to_string(), text);
    let text = sources.text(file);
    let stem = path
        .file_stem()
        .map_or_else(|| "obj".to_string(), |s| s.to_string_lossy().into_owned());
    let dir = path.parent().map(Path::to_path_buf).unwrap_or_default();
    let mut warnings = Diagnostics::new();
    if !valid_utf8 {
        warnings.push(
            Diagnostic::warning("the file is not valid UTF-8")
                .with_code("obj::encoding")
                .with_label(file, Span::new(0, 0), "in this file")
                .with_note("invalid bytes were replaced by U+FFFD; names may differ"),
        );
    }
    let (mut scene, diags) = parse(text, file, &stem, Some(&dir)).map_err(|mut e| {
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
    if u32::try_from(text.len()).is_err() {
        let mut diags = Diagnostics::new();
        diags.push(
            Diagnostic::error("the file is larger than 4 GiB")
                .with_code("obj::too-large")
                .with_label(file, Span::new(0, 0), "in this file")
                .with_help("split the model into several files, or convert it to glTF"),
        );
        return Err(diags);
    }
    let mut scan = Scan::run(text, file, &[]);
    scan.finish(text, file);
    let mut diags = std::mem::take(&mut scan.diags);
    if diags.has_errors() {
        return Err(diags);
    }

    let mtl_warnings = RefCell::new(Vec::<(PathBuf, Result<(), String>)>::new());
    let options = tobj::LoadOptions {
        triangulate: false,
        single_index: false,
        ignore_points: true,
        ignore_lines: true,
    };
    let loaded = tobj::load_obj_buf(&mut scan.structure.as_bytes(), &options, |p| {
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

    // Each model covers as many runs of faces as it has stand-in triangles, in file order.
    let mut run_at = 0usize;
    let mut parts: Vec<Part> = Vec::new();
    for model in &models {
        let n_indices = model.mesh.indices.len();
        if n_indices == 0 {
            continue;
        }
        let n_runs = n_indices / 3;
        let runs = run_at..run_at + n_runs;
        if n_indices % 3 != 0 || runs.end > scan.runs.len() {
            diags.push(internal_error(file, scan.runs.get(run_at).map(|r| r.first)));
            return Err(diags);
        }
        run_at = runs.end;
        let first = &scan.runs[runs.start];
        let last = &scan.runs[runs.end - 1];
        parts.push(Part {
            // `tobj` calls the faces before any `o`/`g` line `unnamed_object`.
            name: if first.object_span.is_none() {
                stem.to_string()
            } else {
                model.name.clone()
            },
            material: model.mesh.material_id,
            faces: first.faces.start..last.faces.end,
            span: first.first.join(last.last),
            object_span: first.object_span,
        });
    }
    if run_at != scan.runs.len() {
        diags.push(internal_error(file, scan.runs.get(run_at).map(|r| r.first)));
        return Err(diags);
    }

    let mut b = Builder {
        scene: Scene::default(),
        text_len: text.len(),
        file,
    };
    b.scene.files_read = files_read;
    let root = b.push_node(None, None, NodeKind::Group(GroupKind::Group), None);
    b.scene.roots.push(root);

    // Materials, each once, in the order of their first use.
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
    let mut geometry = Geometry::from_scan(scan, objects.iter().map(|(_, r)| r.len()).sum());
    if objects.is_empty() {
        diags.push(
            Diagnostic::warning("the file has no faces")
                .with_code("obj::no-faces")
                .with_label(file, Span::new(0, 0), "in this file")
                .with_help("an OBJ face line looks like `f 1 2 3`"),
        );
        // Keep the vertices as one object, so a point-only file still names its points.
        let node = b.push_node(Some(root), Some(stem.to_string()), shape(None), None);
        let mesh = b.push_mesh(stem, node, &mut geometry, &[], &mut diags);
        b.set_shape(node, mesh, Appearance::default());
    }
    for (name, runs) in objects {
        let name_span = parts
            .iter()
            .find(|p| p.name == name)
            .and_then(|p| p.object_span)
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
            let pieces: Vec<&Part> = part_ids.iter().map(|&pi| &parts[pi]).collect();
            let node = match owner {
                None => b.push_node(Some(root), Some(name.clone()), shape(None), name_span),
                Some(g) => b.push_node(Some(g), None, shape(None), None),
            };
            let mesh = b.push_mesh(&name, node, &mut geometry, &pieces, &mut diags);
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

/// The error of `tobj`'s models not matching the scan's runs (a bug, never the file's fault).
fn internal_error(file: FileId, at: Option<Span>) -> Diagnostic {
    Diagnostic::error("the OBJ reader and the line check disagree about the faces")
        .with_code("obj::internal")
        .with_label(file, at.unwrap_or_default(), "from here")
        .with_note("this is a bug in fdt-build; please report it with the file")
}

/// The parts (indices into the part list) of one object that share a material.
type MaterialRun = (Option<usize>, Vec<usize>);

/// The faces `tobj` returned as one model: a name, a material and consecutive faces.
struct Part {
    name: String,
    material: Option<usize>,
    /// Face numbers (the scan's kept faces).
    faces: Range<usize>,
    /// From the first face line to the last.
    span: Span,
    /// The `o`/`g` line in effect.
    object_span: Option<Span>,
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

    /// A mesh of these parts' faces over the file's whole position list.
    fn push_mesh(
        &mut self,
        name: &str,
        node: NodeId,
        geo: &mut Geometry,
        parts: &[&Part],
        diags: &mut Diagnostics,
    ) -> MeshId {
        let faces: Vec<Range<usize>> = parts.iter().map(|p| p.faces.clone()).collect();
        let span = match (parts.first(), parts.last()) {
            (Some(a), Some(b)) => Some(a.span.join(b.span)),
            _ => None,
        };
        let last = geo.meshes_left <= 1;
        geo.meshes_left = geo.meshes_left.saturating_sub(1);
        // The common case, one object of one material, takes the scan's arrays as they are.
        let whole = last && faces.len() == 1 && faces[0] == (0..geo.corners.face_count());
        let c = &mut geo.corners;
        let (vt_present, vn_present, total) = (
            present(&c.vt, &c.starts, &faces),
            present(&c.vn, &c.starts, &faces),
            corner_count(&c.starts, &faces),
        );
        for (present, what) in [(vt_present, "texture coordinates"), (vn_present, "normals")] {
            if present > 0 && present < total {
                let mut d = Diagnostic::warning(format!(
                    "object `{name}`: some corners have {what} and some do not; {what} dropped"
                ))
                .with_code("obj::partial-attributes");
                if let Some(span) = span {
                    d = d.with_label(self.file, span, "these faces");
                }
                diags.push(d.with_help(format!("give every corner of the object {what}")));
            }
        }
        let has_tex = total > 0 && vt_present == total;
        let has_nor = total > 0 && vn_present == total;
        let starts = if faces.is_empty() {
            Vec::new()
        } else if whole {
            std::mem::take(&mut c.starts)
        } else {
            gather_starts(&c.starts, &faces)
        };
        let pick = |src: &mut Vec<u32>, starts_src: &[u32]| {
            if whole {
                std::mem::take(src)
            } else {
                gather(src, starts_src, &faces)
            }
        };
        let polygons = Polygons {
            indices: pick(&mut c.v, &c.starts),
            starts: starts.clone(),
        };
        let tex_coord_index = has_tex.then(|| Polygons {
            indices: pick(&mut c.vt, &c.starts),
            starts: starts.clone(),
        });
        let normal_index = has_nor.then(|| Polygons {
            indices: pick(&mut c.vn, &c.starts),
            starts,
        });
        let positions = take_or_clone(&mut geo.positions, last);
        let (triangles, triangle_polygon) = triangulate(&positions, &polygons);
        let span = span.map(|mut span| {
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
            positions,
            polygons,
            triangles,
            triangle_polygon,
            tex_coords: if has_tex {
                take_or_clone(&mut geo.tex_coords, last)
            } else {
                Vec::new()
            },
            tex_coord_index,
            normals: if has_nor {
                take_or_clone(&mut geo.normals, last)
            } else {
                Vec::new()
            },
            normal_index,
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

/// The last user takes the list, the others get a copy.
fn take_or_clone<T: Clone>(v: &mut Vec<T>, last: bool) -> Vec<T> {
    if last { std::mem::take(v) } else { v.clone() }
}

/// The scan's lists, handed out to the meshes.
struct Geometry {
    positions: Vec<DVec3>,
    tex_coords: Vec<DVec2>,
    normals: Vec<DVec3>,
    corners: Corners,
    /// Meshes still to be made: the last one takes the lists instead of copying them.
    meshes_left: usize,
}

impl Geometry {
    fn from_scan(scan: Scan, meshes: usize) -> Geometry {
        Geometry {
            positions: scan.positions,
            tex_coords: scan.tex_coords,
            normals: scan.normals,
            corners: scan.corners,
            meshes_left: meshes,
        }
    }
}

/// The corners of `faces` (ranges of face numbers) of one index array, concatenated.
fn gather(src: &[u32], starts: &[u32], faces: &[Range<usize>]) -> Vec<u32> {
    let mut out = Vec::with_capacity(corner_count(starts, faces));
    for r in faces {
        out.extend_from_slice(&src[starts[r.start] as usize..starts[r.end] as usize]);
    }
    out
}

/// The polygon starts of `faces` concatenated, from 0, with the final entry.
fn gather_starts(starts: &[u32], faces: &[Range<usize>]) -> Vec<u32> {
    let mut out = Vec::with_capacity(faces.iter().map(|r| r.len()).sum::<usize>() + 1);
    out.push(0u32);
    for r in faces {
        let base = out[out.len() - 1];
        let from = starts[r.start];
        out.extend(
            starts[r.start + 1..=r.end]
                .iter()
                .map(|&s| base + (s - from)),
        );
    }
    out
}

/// The number of corners of `faces`.
fn corner_count(starts: &[u32], faces: &[Range<usize>]) -> usize {
    faces
        .iter()
        .map(|r| (starts[r.end] - starts[r.start]) as usize)
        .sum()
}

/// How many corners of `faces` have an index in `src` (an attribute array, empty when no
/// corner of the file has the attribute).
fn present(src: &[u32], starts: &[u32], faces: &[Range<usize>]) -> usize {
    if src.is_empty() {
        return 0;
    }
    faces
        .iter()
        .map(|r| {
            src[starts[r.start] as usize..starts[r.end] as usize]
                .iter()
                .filter(|&&i| i != MISSING)
                .count()
        })
        .sum()
}

/// No texture coordinate or normal at this corner.
const MISSING: u32 = u32::MAX;
/// An index too large for `u32`: always out of range; its value is read again from the text
/// when the error is reported.
const HUGE: u32 = u32::MAX - 1;

/// Every kept face's corners, in file order, as the file's 0-based numbers: the polygons of
/// the meshes to be, before they are cut into objects.
struct Corners {
    v: Vec<u32>,
    /// Texture coordinate numbers: empty while no corner has one, then one per corner
    /// ([`MISSING`] where a corner has none).
    vt: Vec<u32>,
    /// Normal numbers, kept like `vt`.
    vn: Vec<u32>,
    /// Where each face starts in the arrays, plus a final entry: the end.
    starts: Vec<u32>,
}

impl Default for Corners {
    fn default() -> Corners {
        Corners {
            v: Vec::new(),
            vt: Vec::new(),
            vn: Vec::new(),
            starts: vec![0],
        }
    }
}

impl Corners {
    fn face_count(&self) -> usize {
        self.starts.len().saturating_sub(1)
    }

    fn lens(&self) -> [usize; 3] {
        [self.v.len(), self.vt.len(), self.vn.len()]
    }

    /// Appends one corner: position, texture coordinate and normal numbers.
    fn push(&mut self, [v, vt, vn]: [u32; 3]) {
        self.v.push(v);
        let n = self.v.len();
        for (list, i) in [(&mut self.vt, vt), (&mut self.vn, vn)] {
            if i != MISSING {
                // The first corner with the attribute: the earlier ones had none.
                list.resize(n - 1, MISSING);
                list.push(i);
            } else if !list.is_empty() {
                list.push(MISSING);
            }
        }
    }

    /// Drops the corners pushed since `lens` was taken (a face that turned out bad).
    fn truncate(&mut self, [v, vt, vn]: [usize; 3]) {
        self.v.truncate(v);
        self.vt.truncate(vt);
        self.vn.truncate(vn);
    }

    /// The face a corner belongs to, and the corner's place in it.
    fn locate(&self, corner: usize) -> (usize, usize) {
        let face = self
            .starts
            .partition_point(|&s| s as usize <= corner)
            .saturating_sub(1);
        (face, corner - self.starts[face] as usize)
    }
}

/// Consecutive faces with no structure line (`o`, `g`, `usemtl`, `mtllib`) between them.
struct Run {
    /// Face numbers.
    faces: Range<usize>,
    /// The first and the last face line.
    first: Span,
    last: Span,
    /// The `o`/`g` line in effect.
    object_span: Option<Span>,
}

/// An index past the end of its list, found when the file has been read.
struct OutOfRange {
    face: usize,
    corner: usize,
    slot: usize,
    index: u32,
}

/// One line of the text, without its comment and line end, for spans.
struct Line<'a> {
    start: usize,
    text: &'a str,
}

impl Line<'_> {
    /// The line without trailing blanks.
    fn span(&self) -> Span {
        Span::new(self.start, self.start + self.text.trim_end().len())
    }

    /// `len` bytes from `offset` in the line.
    fn at(&self, offset: usize, len: usize) -> Span {
        Span::new(self.start + offset, self.start + offset + len)
    }
}

/// The whitespace-separated words of a line (ASCII whitespace, as `split_ascii_whitespace`),
/// with their byte offsets in the line.
#[derive(Clone)]
struct Words<'a> {
    line: &'a str,
    at: usize,
}

impl<'a> Words<'a> {
    fn new(line: &'a str) -> Words<'a> {
        Words { line, at: 0 }
    }
}

impl<'a> Iterator for Words<'a> {
    type Item = (usize, &'a str);

    fn next(&mut self) -> Option<(usize, &'a str)> {
        let b = self.line.as_bytes();
        let mut i = self.at;
        while i < b.len() && b[i].is_ascii_whitespace() {
            i += 1;
        }
        let start = i;
        while i < b.len() && !b[i].is_ascii_whitespace() {
            i += 1;
        }
        self.at = i;
        // Both ends sit next to ASCII bytes (or the line's ends): char boundaries.
        (start < i).then(|| (start, &self.line[start..i]))
    }
}

/// A finite number, as `f64` reads it (so the bits are those of the text's decimal).
fn parse_number(w: &str) -> Option<f64> {
    w.parse::<f64>().ok().filter(|x| x.is_finite())
}

/// A whole number as `i64` reads it; plain digits take a short way.
fn parse_index(w: &str) -> Option<i64> {
    let b = w.as_bytes();
    if !b.is_empty() && b.len() <= 18 && b.iter().all(u8::is_ascii_digit) {
        Some(b.iter().fold(0i64, |a, &d| a * 10 + i64::from(d - b'0')))
    } else {
        w.parse::<i64>().ok()
    }
}

/// A corner word's `/`-separated parts: the ends of the first two (the word's length where
/// there is no such part) and how many parts there are. Plain numbers keep this off the
/// stack: the parts are cut from these offsets where they are used.
fn split_corner(w: &str) -> (usize, usize, usize) {
    let mut ends = [w.len(); 2];
    let mut slashes = 0usize;
    for (i, b) in w.bytes().enumerate() {
        if b == b'/' {
            if slashes < 2 {
                ends[slashes] = i;
            }
            slashes += 1;
        }
    }
    (ends[0], ends[1], slashes + 1)
}

/// What the numbers of the three index slots of a corner name.
const SLOTS: [(&str, &str); 3] = [
    ("vertex", "v"),
    ("texture coordinate", "vt"),
    ("normal", "vn"),
];

/// Our own line-by-line reading of the geometry and checks of the file.
#[derive(Default)]
struct Scan {
    positions: Vec<DVec3>,
    tex_coords: Vec<DVec2>,
    normals: Vec<DVec3>,
    corners: Corners,
    runs: Vec<Run>,
    /// The text `tobj` reads: the structure lines and a stand-in face per run.
    structure: String,
    mtllib_span: Option<Span>,
    diags: Diagnostics,
    errors: usize,
    ignored_points: usize,
    ignored_lines: usize,
    first_ignored: Option<Span>,
    /// The `o`/`g` line in effect.
    object_span: Option<Span>,
    /// Whether the last face line kept is the last structure-relevant line.
    in_run: bool,
    /// Face numbers whose lines are wanted (sorted), the next one to look for, and the lines
    /// found: the second scan of the error path.
    locate: Vec<usize>,
    locate_at: usize,
    located: Vec<(usize, Span)>,
}

impl Scan {
    /// Reads the text; `locate` lists (sorted) the face numbers whose lines to keep.
    fn run(text: &str, file: FileId, locate: &[usize]) -> Scan {
        let mut s = Scan {
            structure: String::from("v 0 0 0\n"),
            locate: locate.to_vec(),
            ..Scan::default()
        };
        let mut offset = 0usize;
        for raw in text.split_inclusive('\n') {
            let start = offset;
            offset += raw.len();
            // Lines are short: a plain loop beats a `memchr` set-up here.
            let line = raw
                .bytes()
                .position(|b| b == b'#')
                .map_or(raw, |i| &raw[..i]);
            let line = Line {
                start,
                text: line.trim_end_matches(['\r', '\n']),
            };
            let mut ws = Words::new(line.text);
            let Some((key_at, key)) = ws.next() else {
                continue;
            };
            match key {
                "v" => s.vertex(file, &line, ws),
                "vt" => {
                    if let Some(n) = s.numbers::<3>(file, &line, ws, 2, "vt", "u v [w]") {
                        s.tex_coords.push(DVec2::new(n[0], n[1]));
                    }
                }
                "vn" => {
                    if let Some(n) = s.numbers::<3>(file, &line, ws, 3, "vn", "x y z") {
                        s.normals.push(DVec3::new(n[0], n[1], n[2]));
                    }
                }
                "f" => s.face(file, &line, ws),
                "l" | "p" => {
                    if key == "l" {
                        s.ignored_lines += 1;
                    } else {
                        s.ignored_points += 1;
                    }
                    s.first_ignored.get_or_insert(line.span());
                }
                "o" | "g" | "mtllib" | "usemtl" => {
                    let rest = line.text[key_at + key.len()..].trim();
                    match key {
                        "o" | "g" => s.object_span = Some(line.span()),
                        "mtllib" => {
                            s.mtllib_span.get_or_insert(line.span());
                        }
                        _ if rest.is_empty() => {
                            s.error(
                                Diagnostic::error("a `usemtl` line without a material name")
                                    .with_code("obj::bad-usemtl")
                                    .with_label(file, line.span(), "no name")
                                    .with_help(
                                        "write `usemtl NAME`, NAME a material of the `mtllib` file",
                                    ),
                            );
                            continue;
                        }
                        _ => {}
                    }
                    // One space after the keyword: `tobj` splits `usemtl` and `mtllib` there.
                    s.structure.push_str(key);
                    s.structure.push(' ');
                    s.structure.push_str(rest);
                    s.structure.push('\n');
                    s.in_run = false;
                }
                _ => {}
            }
        }
        s
    }

    /// The checks that need the whole file: indices past the end of their lists, located by a
    /// second scan (on this error path only); then the notes.
    fn finish(&mut self, text: &str, file: FileId) {
        let counts = [
            self.positions.len(),
            self.tex_coords.len(),
            self.normals.len(),
        ];
        let c = &self.corners;
        let lists = [&c.v, &c.vt, &c.vn];
        let in_range = |slot: usize, i: u32| i == MISSING || (i as usize) < counts[slot];
        let all_fine = (0..3).all(|slot| lists[slot].iter().all(|&i| in_range(slot, i)));
        if !all_fine {
            let room = MAX_ERRORS.saturating_sub(self.errors);
            let mut shown: Vec<OutOfRange> = Vec::new();
            let mut count = 0usize;
            for k in 0..c.v.len() {
                for (slot, list) in lists.iter().enumerate() {
                    if let Some(&i) = list.get(k)
                        && !in_range(slot, i)
                    {
                        count += 1;
                        if shown.len() < room {
                            let (face, corner) = c.locate(k);
                            shown.push(OutOfRange {
                                face,
                                corner,
                                slot,
                                index: i,
                            });
                        }
                    }
                }
            }
            // The file is in error: its geometry is not needed any more.
            self.corners = Corners::default();
            self.positions = Vec::new();
            self.tex_coords = Vec::new();
            self.normals = Vec::new();
            let mut faces: Vec<usize> = shown.iter().map(|e| e.face).collect();
            faces.dedup();
            let again = Scan::run(text, file, &faces);
            for e in &shown {
                let line = again
                    .located
                    .iter()
                    .find(|(f, _)| *f == e.face)
                    .map(|&(_, l)| l);
                let d = out_of_range(file, text, line, e, counts[e.slot]);
                self.error(d);
            }
            self.errors += count - shown.len();
        }
        if self.errors > MAX_ERRORS {
            let more = self.errors - MAX_ERRORS;
            self.diags.push(Diagnostic::note(format!(
                "{more} more error(s) in this file not shown"
            )));
        }
        if self.ignored_points + self.ignored_lines > 0 {
            let mut d = Diagnostic::warning(format!(
                "{} point(s) and {} line(s) ignored: only faces are modelled",
                self.ignored_points, self.ignored_lines
            ))
            .with_code("obj::not-a-face");
            if let Some(sp) = self.first_ignored {
                d = d.with_label(file, sp, "the first one");
            }
            self.diags.push(d);
        }
    }

    fn error(&mut self, d: Diagnostic) {
        self.errors += 1;
        if self.errors <= MAX_ERRORS {
            self.diags.push(d);
        }
    }

    /// Parses `min..=MAX` numbers after a keyword (words past `MAX` are ignored); reports the
    /// first bad one.
    fn numbers<const MAX: usize>(
        &mut self,
        file: FileId,
        line: &Line,
        words: Words,
        min: usize,
        key: &str,
        form: &str,
    ) -> Option<[f64; MAX]> {
        let mut out = [0.0; MAX];
        let mut n = 0;
        for (offset, w) in words.take(MAX) {
            let Some(x) = parse_number(w) else {
                self.error(
                    Diagnostic::error(format!("`{w}` is not a number"))
                        .with_code("obj::bad-number")
                        .with_label(file, line.at(offset, w.len()), "expected a number")
                        .with_help(format!("a `{key}` line is `{key} {form}`")),
                );
                return None;
            };
            out[n] = x;
            n += 1;
        }
        if n < min {
            self.error(
                Diagnostic::error(format!(
                    "a `{key}` line needs {min} numbers, this one has {n}"
                ))
                .with_code("obj::missing-number")
                .with_label(file, line.span(), "too few numbers")
                .with_help(format!("a `{key}` line is `{key} {form}`")),
            );
            return None;
        }
        Some(out)
    }

    fn vertex(&mut self, file: FileId, line: &Line, words: Words) {
        // x y z, x y z w, or x y z r g b (a vertex colour, ignored).
        let n = words.clone().count();
        if n == 5 || n > 6 {
            self.error(
                Diagnostic::error(format!(
                    "a `v` line has 3, 4 or 6 numbers, this one has {n}"
                ))
                .with_code("obj::bad-vertex")
                .with_label(file, line.span(), "here")
                .with_help("write `v x y z`, `v x y z w` or `v x y z r g b`"),
            );
            // Keep the numbering of later vertices right.
            self.positions.push(DVec3::ZERO);
            return;
        }
        let Some(x) = self.numbers::<6>(file, line, words.clone(), 3, "v", "x y z [w]") else {
            self.positions.push(DVec3::ZERO);
            return;
        };
        let mut p = DVec3::new(x[0], x[1], x[2]);
        if n == 4 {
            if x[3] == 0.0 {
                let weight_span = words
                    .clone()
                    .nth(3)
                    .map_or_else(|| line.span(), |(o, w)| line.at(o, w.len()));
                self.error(
                    Diagnostic::error("the vertex weight `w` is 0")
                        .with_code("obj::bad-vertex")
                        .with_label(file, weight_span, "divides x, y and z")
                        .with_help("remove the fourth number or make it 1"),
                );
            } else {
                p /= x[3];
            }
        }
        self.positions.push(p);
    }

    fn face(&mut self, file: FileId, line: &Line, words: Words) {
        let counts = [
            self.positions.len(),
            self.tex_coords.len(),
            self.normals.len(),
        ];
        let before = self.corners.lens();
        let mut ok = true;
        let mut n = 0usize;
        for (offset, w) in words {
            n += 1;
            let span = line.at(offset, w.len());
            let (end0, end1, n_parts) = split_corner(w);
            if n_parts > 3 || end0 == 0 {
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
            let mut corner = [MISSING; 3];
            for slot in 0..n_parts {
                let (from, to) = match slot {
                    0 => (0, end0),
                    1 => (end0 + 1, end1),
                    _ => (end1 + 1, w.len()),
                };
                let part = &w[from..to];
                let pspan = line.at(offset + from, part.len());
                if part.is_empty() {
                    continue;
                }
                let Some(x) = parse_index(part) else {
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
                let what = SLOTS[slot].0;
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
                corner[slot] = u32::try_from(resolved).map_or(HUGE, |r| r.min(HUGE));
            }
            if ok {
                self.corners.push(corner);
            }
        }
        if !ok {
            self.corners.truncate(before);
            return;
        }
        match n {
            0 => self.error(
                Diagnostic::error("a face without corners")
                    .with_code("obj::bad-corner")
                    .with_label(file, line.span(), "here")
                    .with_help("a face is `f v1 v2 v3 …`"),
            ),
            1 | 2 => {
                self.corners.truncate(before);
                if n == 1 {
                    self.ignored_points += 1;
                } else {
                    self.ignored_lines += 1;
                }
                self.first_ignored.get_or_insert(line.span());
            }
            _ => {
                let face = self.corners.face_count();
                self.corners.starts.push(self.corners.v.len() as u32);
                let span = line.span();
                match self.runs.last_mut() {
                    Some(run) if self.in_run => {
                        run.faces.end = face + 1;
                        run.last = span;
                    }
                    _ => {
                        self.structure.push_str("f 1 1 1\n");
                        self.runs.push(Run {
                            faces: face..face + 1,
                            first: span,
                            last: span,
                            object_span: self.object_span,
                        });
                        self.in_run = true;
                    }
                }
                if self.locate.get(self.locate_at) == Some(&face) {
                    let whole = Span::new(line.start, line.start + line.text.len());
                    self.located.push((face, whole));
                    self.locate_at += 1;
                }
            }
        }
    }
}

/// The error of an index past the end of its list, at its place in the face's line (`line`,
/// found by the second scan).
fn out_of_range(
    file: FileId,
    text: &str,
    line: Option<Span>,
    e: &OutOfRange,
    count: usize,
) -> Diagnostic {
    let (what, key) = SLOTS[e.slot];
    // The corner's word, then the slot's part of it.
    let part = line.and_then(|l| {
        let line = Line {
            start: l.start as usize,
            text: text.get(l.range())?,
        };
        let (offset, word) = Words::new(line.text).nth(e.corner + 1)?;
        let mut at = offset;
        for (slot, part) in word.split('/').enumerate() {
            if slot == e.slot {
                return Some((line.at(at, part.len()), part));
            }
            at += part.len() + 1;
        }
        None
    });
    // One past the 0-based number, as written (a huge one is read again from the text).
    let number = match part {
        Some((_, written)) if e.index == HUGE => parse_index(written).unwrap_or(i64::MAX),
        _ => i64::from(e.index) + 1,
    };
    Diagnostic::error(format!(
        "{what} index {number} is out of range: the file has {count} `{key}` line(s)"
    ))
    .with_code("obj::index-out-of-range")
    .with_label(
        file,
        part.map_or_else(Span::default, |(span, _)| span),
        format!("no {what} {number}"),
    )
    .with_help(format!("{what} indices go from 1 to {count}"))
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
