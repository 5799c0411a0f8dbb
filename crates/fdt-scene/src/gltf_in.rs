//! The glTF 2.0 front end (`.gltf` with embedded or external buffers, and `.glb`).
//!
//! # What becomes what
//!
//! - The scene shown (the document's default scene, else its first, else every node without
//!   a parent) becomes a root [`GroupKind::Group`] named as the glTF scene.
//! - Every glTF node becomes a [`NodeKind::Transform`] node, children kept. Its name is the
//!   node's name, else its mesh's name, so `semantics.toml` can name either.
//!   - `translation`/`rotation`/`scale` map onto [`TransformFields`] (the rotation quaternion as
//!     an axis-angle).
//!   - A `matrix` is decomposed: a rotation and scale are read off exactly; a matrix with shear
//!     is written exactly as `R·SR·S·SR⁻¹` (polar decomposition `R·P`, and `P`'s eigenvectors
//!     as the VRML `scaleOrientation`). Only a singular or projective matrix cannot be
//!     represented; it is approximated and a warning says so.
//! - Every primitive of a node's mesh becomes an unnamed [`NodeKind::Shape`] child of the
//!   node with its own [`Mesh`] (named as the glTF mesh): local positions, triangles as
//!   polygons, `TEXCOORD_0` (flipped to VRML's bottom-left origin: `t = 1 − v`), normals, and
//!   the morph targets' position offsets ([`Mesh::morph_targets`], named from the mesh's
//!   `extras.targetNames`). Triangle strips and fans are converted to triangles; points and
//!   lines are skipped with a warning. A vertex number in `semantics.toml` is the primitive's
//!   own vertex index (the glTF accessor order).
//! - A mesh used by several nodes gives one [`Mesh`] per primitive; the later Shapes are
//!   marked as uses of the first ([`Node::use_of`]).
//! - The material's base colour → `diffuseColor`, its alpha → `transparency`, the emissive
//!   factor → `emissiveColor`, `doubleSided` → `solid FALSE`; a base colour texture given by
//!   URI → an image texture.
//!
//! Images are not decoded (the compiler does not need their pixels), so a model whose
//! textures are missing still loads.

use crate::ir::{
    Appearance, GroupKind, Material, MaterialId, Mesh, MeshId, MorphTarget, Node, NodeId, NodeKind,
    Polygons, Scene, Texture, TextureId,
};
use crate::transform::{AxisAngle, TransformFields};
use crate::{LoadError, LoadResult};
use fdt_diag::{Diagnostic, Diagnostics, FileId, SourceMap, Span};
use glam::{DMat3, DMat4, DQuat, DVec2, DVec3};
use gltf::accessor::{DataType, Dimensions};
use gltf::mesh::Mode;
use std::collections::BTreeMap;
use std::path::Path;

/// Reads a `.gltf` or `.glb` file (and its external buffers) into a scene.
///
/// The JSON text is added to `sources` (for a `.glb`, its JSON chunk) so that a syntax error
/// points at its line and column. An unreadable file or buffer gives [`LoadError::Io`].
///
/// ```no_run
/// let mut sources = fdt_diag::SourceMap::new();
/// let (scene, _warnings) = fdt_scene::gltf_in::read("head.glb".as_ref(), &mut sources).unwrap();
/// let head = scene.find_node("Head").unwrap();
/// let world = scene.world_matrix(head);
/// # let _ = world;
/// ```
pub fn read(path: &Path, sources: &mut SourceMap) -> LoadResult {
    let bytes = std::fs::read(path).map_err(|e| LoadError::Io {
        path: path.to_path_buf(),
        message: e.to_string(),
    })?;
    let name = path.display().to_string();
    let base = path.parent().unwrap_or(Path::new("."));
    read_bytes(&bytes, &name, Some(base), sources)
}

/// Reads glTF from bytes (`.gltf` JSON or `.glb`); `base` is where external buffers are
/// looked up (`None`: only embedded `data:` buffers and the GLB chunk are available).
///
/// ```
/// let json = br#"{"asset":{"version":"2.0"},"scene":0,"scenes":[{"nodes":[0]}],
///   "nodes":[{"name":"Head","translation":[0,1,0]}]}"#;
/// let mut sources = fdt_diag::SourceMap::new();
/// let (scene, _) = fdt_scene::gltf_in::read_bytes(json, "h.gltf", None, &mut sources).unwrap();
/// let head = scene.find_node("Head").unwrap();
/// assert_eq!(scene.world_matrix(head).w_axis.y, 1.0);
/// ```
pub fn read_bytes(
    bytes: &[u8],
    name: &str,
    base: Option<&Path>,
    sources: &mut SourceMap,
) -> LoadResult {
    let mut diags = Diagnostics::new();
    let is_glb = bytes.starts_with(b"glTF");
    let (json_text, bad_utf8) = if is_glb {
        match glb_json_chunk(bytes) {
            Ok(j) => fdt_diag::decode_utf8(j),
            Err(msg) => {
                let file = sources.add(name.to_string(), String::new());
                diags.push(
                    Diagnostic::error(format!("not a valid GLB file: {msg}"))
                        .with_code("gltf::glb")
                        .with_label(file, Span::new(0, 0), "in this file")
                        .with_help("re-export the model as .glb or .gltf"),
                );
                return Err(LoadError::Invalid(diags));
            }
        }
    } else {
        fdt_diag::decode_utf8(bytes)
    };
    let display = if is_glb {
        format!("{name} (JSON chunk)")
    } else {
        name.to_string()
    };
    let file = sources.add(display, json_text.clone());
    // glTF JSON is UTF-8; a JSON error at "line 1 column 1" would not say what is wrong.
    if let Some(bad) = bad_utf8 {
        diags.push(bad.diagnostic(file, "gltf::utf8", "the glTF JSON", "glTF JSON files"));
        return Err(LoadError::Invalid(diags));
    }
    if let Some(d) = position_accessor_out_of_range(&json_text, file) {
        diags.push(d);
        return Err(LoadError::Invalid(diags));
    }
    if let Some(message) = undecodable_buffer_uri(&json_text) {
        diags.push(
            Diagnostic::error(message)
                .with_code("gltf::uri")
                .with_label(file, find_key(&json_text, "uri"), "this URI")
                .with_help("percent-encode the buffer's file name as UTF-8, or embed the buffer"),
        );
        return Err(LoadError::Invalid(diags));
    }
    let gltf = match gltf::Gltf::from_slice(bytes) {
        Ok(g) => g,
        Err(e) => {
            diags.push(gltf_error(&e, file, &json_text));
            return Err(LoadError::Invalid(diags));
        }
    };
    let doc = gltf.document;
    let buffers = match gltf::import_buffers(&doc, base, gltf.blob) {
        Ok(b) => b,
        Err(gltf::Error::Io(e)) => {
            return Err(LoadError::Io {
                path: base.map_or_else(|| name.into(), |b| b.join("<buffer>")),
                message: format!("a buffer of {name} could not be read: {e}"),
            });
        }
        Err(e) => {
            diags.push(
                Diagnostic::error(format!("a buffer could not be loaded: {e}"))
                    .with_code("gltf::buffer")
                    .with_label(file, find_key(&json_text, "buffers"), "buffers")
                    .with_help("check the buffer URIs and lengths"),
            );
            return Err(LoadError::Invalid(diags));
        }
    };
    let data: Vec<&[u8]> = buffers.iter().map(|b| &b.0[..]).collect();
    // The accessor reader subtracts one from the count; refuse empty accessors first.
    for acc in doc.accessors() {
        if acc.count() == 0 {
            diags.push(
                Diagnostic::error(format!("accessor {} has count 0", acc.index()))
                    .with_code("gltf::accessor")
                    .with_label(file, find_key(&json_text, "accessors"), "accessors")
                    .with_help("an accessor needs at least one element"),
            );
            return Err(LoadError::Invalid(diags));
        }
    }

    let mut b = Build {
        scene: Scene::default(),
        file,
        json: &json_text,
        data: &data,
        diags: Diagnostics::new(),
        materials: BTreeMap::new(),
        meshes: BTreeMap::new(),
        visited: std::collections::BTreeSet::new(),
    };
    let roots: Vec<gltf::Node> = match doc.default_scene().or_else(|| doc.scenes().next()) {
        Some(s) => {
            let root = b.push(
                None,
                Node {
                    name: s.name().map(str::to_string),
                    parent: None,
                    children: Vec::new(),
                    kind: NodeKind::Group(GroupKind::Group),
                    use_of: None,
                    span: None,
                },
            );
            b.scene.roots.push(root);
            let nodes: Vec<_> = s.nodes().collect();
            for n in &nodes {
                b.node(root, n, 0);
            }
            nodes
        }
        None => {
            let root = b.push(
                None,
                Node {
                    name: None,
                    parent: None,
                    children: Vec::new(),
                    kind: NodeKind::Group(GroupKind::Group),
                    use_of: None,
                    span: None,
                },
            );
            b.scene.roots.push(root);
            let mut is_child = vec![false; doc.nodes().len()];
            for n in doc.nodes() {
                for c in n.children() {
                    if let Some(f) = is_child.get_mut(c.index()) {
                        *f = true;
                    }
                }
            }
            let nodes: Vec<_> = doc.nodes().filter(|n| !is_child[n.index()]).collect();
            for n in &nodes {
                b.node(root, n, 0);
            }
            nodes
        }
    };
    let _ = roots;
    diags.extend(b.diags);
    let mut scene = b.scene;
    if !is_glb || base.is_some() {
        scene.files_read.push(name.into());
    }
    if diags.has_errors() {
        return Err(LoadError::Invalid(diags));
    }
    Ok((scene, diags))
}

/// The JSON chunk of a GLB, after checking the header lengths ourselves (a length below the
/// header size would underflow inside the `gltf` crate).
fn glb_json_chunk(bytes: &[u8]) -> Result<&[u8], String> {
    let u32_at = |o: usize| -> Option<usize> {
        bytes
            .get(o..o + 4)
            .map(|s| u32::from_le_bytes([s[0], s[1], s[2], s[3]]) as usize)
    };
    let version = u32_at(4).ok_or("the header is cut short")?;
    if version != 2 {
        return Err(format!("version {version}; only glTF 2.0 is read"));
    }
    let length = u32_at(8).ok_or("the header is cut short")?;
    if length < 20 || length > bytes.len() {
        return Err(format!(
            "the header gives a length of {length} bytes, the file has {}",
            bytes.len()
        ));
    }
    let chunk_len = u32_at(12).ok_or("the JSON chunk header is cut short")?;
    if bytes.get(16..20) != Some(b"JSON") {
        return Err("the first chunk is not JSON".into());
    }
    bytes
        .get(20..20usize.saturating_add(chunk_len))
        .ok_or_else(|| "the JSON chunk runs past the end of the file".to_string())
}

/// A diagnostic for an error of the `gltf` crate, at the JSON position where it has one.
/// A primitive whose POSITION names an accessor that does not exist. gltf-json's validation
/// indexes the accessors with it before checking it (a panic), so this is checked first.
fn position_accessor_out_of_range(json_text: &str, file: FileId) -> Option<Diagnostic> {
    let message = missing_position_accessor(json_text)?;
    Some(
        Diagnostic::error(message)
            .with_code("gltf::validation")
            .with_label(file, find_key(json_text, "POSITION"), "this accessor index")
            .with_help("re-export the model; the file's accessor indices are broken"),
    )
}

/// The first primitive whose POSITION names an accessor the file does not have, in words.
fn missing_position_accessor(json_text: &str) -> Option<String> {
    use gltf::json::mesh::Semantic;
    use gltf::json::validation::Checked;
    let root: gltf::json::Root = gltf::json::deserialize::from_str(json_text).ok()?;
    let n = root.accessors.len();
    for (m, mesh) in root.meshes.iter().enumerate() {
        for (p, prim) in mesh.primitives.iter().enumerate() {
            let Some(i) = prim.attributes.get(&Checked::Valid(Semantic::Positions)) else {
                continue;
            };
            if i.value() >= n {
                return Some(format!(
                    "mesh {m}, primitive {p}: POSITION names accessor {}, but the file has {n}",
                    i.value()
                ));
            }
        }
    }
    None
}

/// The first buffer URI that the `gltf` crate would percent-decode into bytes that are not
/// UTF-8 (it unwraps that decoding), in words. URIs with a scheme (`data:`, `file:`) are not
/// decoded that way.
fn undecodable_buffer_uri(json_text: &str) -> Option<String> {
    let root: gltf::json::Root = gltf::json::deserialize::from_str(json_text).ok()?;
    for (i, b) in root.buffers.iter().enumerate() {
        let Some(uri) = b.uri.as_deref() else {
            continue;
        };
        if uri.contains(':') {
            continue;
        }
        let raw = uri.as_bytes();
        let mut decoded = Vec::with_capacity(raw.len());
        let mut k = 0;
        while k < raw.len() {
            let hex = |c: u8| char::from(c).to_digit(16);
            match (
                raw[k],
                raw.get(k + 1).and_then(|c| hex(*c)),
                raw.get(k + 2).and_then(|c| hex(*c)),
            ) {
                (b'%', Some(hi), Some(lo)) => {
                    decoded.push((hi * 16 + lo) as u8);
                    k += 3;
                }
                (c, _, _) => {
                    decoded.push(c);
                    k += 1;
                }
            }
        }
        if std::str::from_utf8(&decoded).is_err() {
            return Some(format!(
                "buffer {i}: its URI {uri:?} percent-decodes to bytes that are not UTF-8"
            ));
        }
    }
    None
}

/// What in `bytes` would make the `gltf` crate panic instead of returning an error: a GLB
/// header or JSON chunk that does not fit the file (its length arithmetic overflows), a
/// POSITION that names a missing accessor (its validation indexes with it), or a buffer URI that
/// percent-decodes to bytes that are not UTF-8 (its import unwraps the decoding). Every reader of
/// untrusted glTF checks this before `gltf::Gltf::from_slice`: the scene front end does, and
/// so does `fdt_formats::gltf_tables`.
pub fn gltf_crate_hazard(bytes: &[u8]) -> Option<String> {
    let json = if bytes.starts_with(b"glTF") {
        match glb_json_chunk(bytes) {
            Ok(j) => j,
            Err(m) => return Some(format!("not a valid GLB file: {m}")),
        }
    } else {
        bytes
    };
    // The gltf crate reads some text that is not UTF-8 (inside strings) and validates it, so
    // the check reads it too, with the bad bytes replaced.
    let text = String::from_utf8_lossy(json);
    missing_position_accessor(&text).or_else(|| undecodable_buffer_uri(&text))
}

/// Whether an accessor has the dimensions and one of the component types a gltf reader expects.
fn readable(dims: Dimensions, ty: DataType, want: Dimensions, types: &[DataType]) -> bool {
    dims == want && types.contains(&ty)
}

fn gltf_error(e: &gltf::Error, file: FileId, text: &str) -> Diagnostic {
    match e {
        gltf::Error::Deserialize(j) => {
            let off = offset_of(text, j.line(), j.column());
            Diagnostic::error(format!("invalid glTF JSON: {j}"))
                .with_code("gltf::json")
                .with_label(file, Span::new(off, off + 1), "here")
                .with_help("the file must be glTF 2.0 JSON (see the Khronos specification)")
        }
        gltf::Error::Validation(list) => {
            let mut d = Diagnostic::error(format!(
                "the glTF document is not valid ({} problem(s))",
                list.len()
            ))
            .with_code("gltf::validation");
            let first = list.first().map(|(p, _)| p.to_string()).unwrap_or_default();
            let key = first.split(['.', '[']).next().unwrap_or("");
            d = d.with_label(file, find_key(text, key), format!("at `{first}`"));
            for (path, err) in list.iter().take(20) {
                d = d.with_note(format!("`{path}`: {err}"));
            }
            d.with_help("run the Khronos glTF validator on the file for details")
        }
        other => Diagnostic::error(format!("cannot read the glTF file: {other}"))
            .with_code("gltf::read")
            .with_label(file, Span::new(0, 0), "in this file"),
    }
}

/// The byte offset of a 1-based line and column (serde_json's position).
fn offset_of(text: &str, line: usize, col: usize) -> usize {
    let mut off = 0usize;
    for (i, l) in text.split_inclusive('\n').enumerate() {
        if i + 1 == line {
            return (off + col.saturating_sub(1)).min(text.len());
        }
        off += l.len();
    }
    text.len()
}

/// The span of the first `"key"` in the JSON text (for pointing at a section), else 0..0.
fn find_key(text: &str, key: &str) -> Span {
    if key.is_empty() {
        return Span::new(0, 0);
    }
    let quoted = format!("\"{key}\"");
    text.find(&quoted)
        .map_or(Span::new(0, 0), |i| Span::new(i, i + quoted.len()))
}

struct Build<'a> {
    scene: Scene,
    file: FileId,
    json: &'a str,
    data: &'a [&'a [u8]],
    diags: Diagnostics,
    /// glTF material index → IR material and texture.
    materials: BTreeMap<usize, (MaterialId, Option<TextureId>)>,
    /// glTF mesh index → the IR meshes of its primitives (with their first Shape node).
    meshes: BTreeMap<usize, Vec<(Option<MeshId>, NodeId)>>,
    /// glTF node indices already read: glTF nodes form a strict tree, so a node reached twice is
    /// a cycle or a second parent. Without this, a cycle with two children per node would be
    /// walked 2^256 times before the depth limit stops it.
    visited: std::collections::BTreeSet<usize>,
}

/// Deeper than this is a cycle the validator missed, or a file built to exhaust the stack.
const MAX_DEPTH: usize = 256;

impl Build<'_> {
    fn push(&mut self, parent: Option<NodeId>, mut node: Node) -> NodeId {
        let id = NodeId(self.scene.nodes.len() as u32);
        node.parent = parent;
        self.scene.nodes.push(node);
        if let Some(p) = parent {
            self.scene.nodes[p.0 as usize].children.push(id);
        }
        id
    }

    fn warn(&mut self, msg: String, key: &str, help: &str) {
        let span = find_key(self.json, key);
        self.diags.push(
            Diagnostic::warning(msg)
                .with_code("gltf::unsupported")
                .with_label(self.file, span, "here")
                .with_help(help.to_string()),
        );
    }

    fn node(&mut self, parent: NodeId, n: &gltf::Node, depth: usize) {
        if !self.visited.insert(n.index()) {
            // Reported once: the first repeat names the problem.
            if !self
                .diags
                .iter()
                .any(|d| d.code.as_deref() == Some("gltf::node-cycle"))
            {
                self.diags.push(
                    Diagnostic::error(format!(
                        "node {} is reached twice: the node hierarchy has a cycle or a node with two parents",
                        n.index()
                    ))
                    .with_code("gltf::node-cycle")
                    .with_label(self.file, find_key(self.json, "nodes"), "nodes")
                    .with_help("glTF nodes form a strict tree: check the `children` lists"),
                );
            }
            return;
        }
        if depth > MAX_DEPTH {
            self.diags.push(
                Diagnostic::error(format!("node hierarchy deeper than {MAX_DEPTH} levels"))
                    .with_code("gltf::depth")
                    .with_label(self.file, find_key(self.json, "nodes"), "nodes")
                    .with_help("check the `children` lists for cycles"),
            );
            return;
        }
        let label = n
            .name()
            .map(str::to_string)
            .unwrap_or_else(|| format!("node {}", n.index()));
        let fields = match n.transform() {
            gltf::scene::Transform::Decomposed {
                translation,
                rotation,
                scale,
            } => TransformFields {
                translation: v3(translation),
                rotation: axis_angle(DQuat::from_xyzw(
                    rotation[0] as f64,
                    rotation[1] as f64,
                    rotation[2] as f64,
                    rotation[3] as f64,
                )),
                scale: v3(scale),
                ..TransformFields::default()
            },
            gltf::scene::Transform::Matrix { matrix } => {
                let m = DMat4::from_cols_array_2d(&matrix.map(|c| c.map(|x| x as f64)));
                let (fields, exact) = decompose(&m);
                if !exact {
                    self.warn(
                        format!(
                            "node `{label}`: its matrix is singular or projective and is approximated"
                        ),
                        "matrix",
                        "give the node translation/rotation/scale instead of a matrix",
                    );
                }
                fields
            }
        };
        let name = n
            .name()
            .map(str::to_string)
            .or_else(|| n.mesh().and_then(|m| m.name().map(str::to_string)));
        let id = self.push(
            Some(parent),
            Node {
                name,
                parent: None,
                children: Vec::new(),
                kind: NodeKind::Transform(fields),
                use_of: None,
                span: None,
            },
        );
        if n.skin().is_some() {
            self.warn(
                format!("node `{label}`: its skin is ignored; the mesh is read in its bind pose"),
                "skins",
                "skinning is not used by MPEG-4 face animation",
            );
        }
        if let Some(mesh) = n.mesh() {
            self.mesh(id, &mesh);
        }
        for c in n.children() {
            self.node(id, &c, depth + 1);
        }
    }

    /// Shapes for every primitive of `mesh` under `node`.
    fn mesh(&mut self, node: NodeId, mesh: &gltf::Mesh) {
        if let Some(prims) = self.meshes.get(&mesh.index()).cloned() {
            for (m, first) in prims {
                let appearance = match &self.scene.nodes[first.0 as usize].kind {
                    NodeKind::Shape { appearance, .. } => appearance.clone(),
                    _ => Appearance::default(),
                };
                let s = self.push(
                    Some(node),
                    Node {
                        name: None,
                        parent: None,
                        children: Vec::new(),
                        kind: NodeKind::Shape {
                            mesh: m,
                            appearance,
                        },
                        use_of: Some(first),
                        span: None,
                    },
                );
                let _ = s;
            }
            return;
        }
        let target_names = target_names(mesh);
        let mut prims = Vec::new();
        for p in mesh.primitives() {
            let shape = self.push(
                Some(node),
                Node {
                    name: None,
                    parent: None,
                    children: Vec::new(),
                    kind: NodeKind::Shape {
                        mesh: None,
                        appearance: Appearance::default(),
                    },
                    use_of: None,
                    span: None,
                },
            );
            let m = self.primitive(mesh, &p, shape, &target_names);
            let appearance = Appearance {
                name: None,
                material: None,
                texture: None,
            };
            let appearance = match p.material().index() {
                Some(mi) => {
                    let (mat, tex) = self.material(mi, &p.material());
                    Appearance {
                        material: Some(mat),
                        texture: tex,
                        ..appearance
                    }
                }
                None => appearance,
            };
            self.scene.nodes[shape.0 as usize].kind = NodeKind::Shape {
                mesh: m,
                appearance,
            };
            prims.push((m, shape));
        }
        self.meshes.insert(mesh.index(), prims);
    }

    fn material(&mut self, index: usize, m: &gltf::Material) -> (MaterialId, Option<TextureId>) {
        if let Some(ids) = self.materials.get(&index) {
            return *ids;
        }
        let pbr = m.pbr_metallic_roughness();
        let c = pbr.base_color_factor();
        let e = m.emissive_factor();
        let defaults = Material::default();
        let mat = Material {
            name: m.name().map(str::to_string),
            diffuse_color: DVec3::new(c[0] as f64, c[1] as f64, c[2] as f64),
            emissive_color: v3(e),
            specular_color: defaults.specular_color,
            ambient_intensity: defaults.ambient_intensity,
            // Smooth surfaces shine more.
            shininess: (1.0 - pbr.roughness_factor() as f64).clamp(0.0, 1.0),
            transparency: (1.0 - c[3] as f64).clamp(0.0, 1.0),
        };
        let mid = MaterialId(self.scene.materials.len() as u32);
        self.scene.materials.push(mat);
        let tid =
            pbr.base_color_texture()
                .and_then(|info| match info.texture().source().source() {
                    gltf::image::Source::Uri { uri, .. } => {
                        let t = TextureId(self.scene.textures.len() as u32);
                        self.scene.textures.push(Texture {
                            name: info.texture().name().map(str::to_string),
                            url: vec![uri.to_string()],
                            repeat_s: true,
                            repeat_t: true,
                        });
                        Some(t)
                    }
                    gltf::image::Source::View { .. } => None,
                });
        self.materials.insert(index, (mid, tid));
        (mid, tid)
    }

    fn primitive(
        &mut self,
        mesh: &gltf::Mesh,
        p: &gltf::Primitive,
        shape: NodeId,
        target_names: &[Option<String>],
    ) -> Option<MeshId> {
        let label = mesh
            .name()
            .map(str::to_string)
            .unwrap_or_else(|| format!("mesh {}", mesh.index()));
        let data = self.data;
        // gltf's position reader assumes VEC3 of f32 (it only debug-asserts the size).
        if let Some(a) = p.get(&gltf::Semantic::Positions)
            && (a.dimensions() != gltf::accessor::Dimensions::Vec3
                || a.data_type() != gltf::accessor::DataType::F32)
        {
            self.diags.push(
                Diagnostic::error(format!(
                    "`{label}` primitive {}: POSITION is {:?} of {:?}, not VEC3 of FLOAT",
                    p.index(),
                    a.dimensions(),
                    a.data_type()
                ))
                .with_code("gltf::bad-accessor")
                .with_label(self.file, find_key(self.json, "POSITION"), "POSITION")
                .with_help("POSITION must be an accessor of type VEC3, componentType 5126 (FLOAT)"),
            );
            return None;
        }
        let reader = p.reader(|b| data.get(b.index()).copied());
        let Some(pos) = reader.read_positions() else {
            self.warn(
                format!("`{label}` primitive {}: no POSITION; skipped", p.index()),
                "primitives",
                "every primitive needs a POSITION attribute",
            );
            return None;
        };
        let positions: Vec<DVec3> = pos.map(v3).collect();
        let n = positions.len();
        if let Some(bad) = positions.iter().position(|v| !v.is_finite()) {
            self.diags.push(
                Diagnostic::error(format!(
                    "`{label}` primitive {}: vertex {bad} has a position that is not a finite number",
                    p.index()
                ))
                .with_code("gltf::bad-number")
                .with_label(self.file, find_key(self.json, "POSITION"), "POSITION")
                .with_help("the POSITION data must hold finite numbers (no NaN, no infinity)"),
            );
            return None;
        }
        // gltf's index reader hits `unreachable!` for a component type other than u8/u16/u32.
        // It also asserts the element size: the indices must be SCALAR.
        if let Some(a) = p.indices()
            && (a.dimensions() != Dimensions::Scalar
                || !matches!(
                    a.data_type(),
                    gltf::accessor::DataType::U8
                        | gltf::accessor::DataType::U16
                        | gltf::accessor::DataType::U32
                ))
        {
            self.diags.push(
                Diagnostic::error(format!(
                    "`{label}` primitive {}: the indices are {:?} of {:?}, not SCALAR unsigned integers",
                    p.index(),
                    a.dimensions(),
                    a.data_type()
                ))
                .with_code("gltf::bad-accessor")
                .with_label(self.file, find_key(self.json, "indices"), "indices")
                .with_help("indices must use componentType 5121, 5123 or 5125"),
            );
            return None;
        }
        let indices: Vec<u32> = match reader.read_indices() {
            Some(i) => i.into_u32().collect(),
            None => (0..n as u32).collect(),
        };
        if let Some(&bad) = indices.iter().find(|&&i| i as usize >= n) {
            self.diags.push(
                Diagnostic::error(format!(
                    "`{label}` primitive {}: index {bad} is out of range (the primitive has {n} vertices)",
                    p.index()
                ))
                .with_code("gltf::index-out-of-range")
                .with_label(self.file, find_key(self.json, "indices"), "indices")
                .with_help("the indices accessor must only name existing vertices"),
            );
            return None;
        }
        let triangles: Vec<[u32; 3]> = match p.mode() {
            Mode::Triangles => indices
                .chunks_exact(3)
                .map(|c| [c[0], c[1], c[2]])
                .collect(),
            Mode::TriangleStrip => (2..indices.len())
                .map(|k| {
                    // Every other triangle is flipped to keep the winding.
                    if k % 2 == 0 {
                        [indices[k - 2], indices[k - 1], indices[k]]
                    } else {
                        [indices[k - 1], indices[k - 2], indices[k]]
                    }
                })
                .collect(),
            Mode::TriangleFan => (2..indices.len())
                .map(|k| [indices[0], indices[k - 1], indices[k]])
                .collect(),
            other => {
                self.warn(
                    format!(
                        "`{label}` primitive {}: mode {other:?} is not a surface; skipped",
                        p.index()
                    ),
                    "mode",
                    "only triangle primitives are modelled",
                );
                return None;
            }
        };
        let mut polygons = Polygons::default();
        for t in &triangles {
            polygons.push(t);
        }
        // gltf's attribute readers assume the accessor types the specification allows (they
        // only assert the element size): check them first, and drop what is not readable.
        let tex_ok = p.get(&gltf::Semantic::TexCoords(0)).is_none_or(|a| {
            readable(
                a.dimensions(),
                a.data_type(),
                Dimensions::Vec2,
                &[DataType::F32, DataType::U8, DataType::U16],
            )
        });
        let normals_ok = p.get(&gltf::Semantic::Normals).is_none_or(|a| {
            readable(
                a.dimensions(),
                a.data_type(),
                Dimensions::Vec3,
                &[DataType::F32],
            )
        });
        let targets_ok = p.morph_targets().all(|t| {
            [t.positions(), t.normals(), t.tangents()]
                .into_iter()
                .flatten()
                .all(|a| {
                    readable(
                        a.dimensions(),
                        a.data_type(),
                        Dimensions::Vec3,
                        &[DataType::F32],
                    )
                })
        });
        for (ok, what, key) in [
            (
                tex_ok,
                "TEXCOORD_0 is not VEC2 of FLOAT, UNSIGNED_BYTE or UNSIGNED_SHORT",
                "TEXCOORD_0",
            ),
            (normals_ok, "NORMAL is not VEC3 of FLOAT", "NORMAL"),
            (
                targets_ok,
                "a morph target attribute is not VEC3 of FLOAT",
                "targets",
            ),
        ] {
            if !ok {
                self.warn(
                    format!("`{label}` primitive {}: {what}; ignored", p.index()),
                    key,
                    "re-export the model; the glTF specification fixes the accessor type of each attribute",
                );
            }
        }
        // The readers are made only for accessors that passed: making one checks the size.
        let tex_coords: Vec<DVec2> = tex_ok
            .then(|| reader.read_tex_coords(0))
            .flatten()
            .map(|t| {
                t.into_f32()
                    .map(|[u, v]| DVec2::new(u as f64, 1.0 - v as f64))
                    .collect()
            })
            .unwrap_or_default();
        let normals: Vec<DVec3> = normals_ok
            .then(|| reader.read_normals())
            .flatten()
            .map(|it| it.map(v3).collect())
            .unwrap_or_default();
        let mut morph_targets = Vec::new();
        let targets = reader
            .read_morph_targets()
            .take(if targets_ok { usize::MAX } else { 0 });
        for (k, (offsets, _, _)) in targets.enumerate() {
            let position_offsets: Vec<DVec3> = match offsets {
                Some(o) => o.map(v3).collect(),
                None => vec![DVec3::ZERO; n],
            };
            if position_offsets.len() != n {
                self.warn(
                    format!(
                        "`{label}` morph target {k}: {} offsets for {n} vertices; skipped",
                        position_offsets.len()
                    ),
                    "targets",
                    "a morph target has one offset per vertex",
                );
                continue;
            }
            morph_targets.push(MorphTarget {
                name: target_names.get(k).cloned().flatten(),
                position_offsets,
            });
        }
        let triangle_polygon = (0..triangles.len() as u32).collect();
        let id = MeshId(self.scene.meshes.len() as u32);
        self.scene.meshes.push(Mesh {
            name: mesh.name().map(str::to_string),
            coord_name: None,
            node: Some(shape),
            tex_coords: if tex_coords.len() == n {
                tex_coords
            } else {
                Vec::new()
            },
            tex_coord_index: None,
            normals: if normals.len() == n {
                normals
            } else {
                Vec::new()
            },
            normal_index: None,
            normal_per_vertex: true,
            ccw: true,
            solid: !p.material().double_sided(),
            convex: true,
            crease_angle: 0.0,
            positions,
            polygons,
            triangles,
            triangle_polygon,
            morph_targets,
            span: None,
        });
        Some(id)
    }
}

/// The mesh's `extras.targetNames`, one entry per target (`None` where missing).
fn target_names(mesh: &gltf::Mesh) -> Vec<Option<String>> {
    let Some(raw) = mesh.extras() else {
        return Vec::new();
    };
    let Ok(v) = gltf::json::deserialize::from_str::<gltf::json::Value>(raw.get()) else {
        return Vec::new();
    };
    v.get("targetNames")
        .and_then(|t| t.as_array())
        .map(|a| a.iter().map(|s| s.as_str().map(str::to_string)).collect())
        .unwrap_or_default()
}

fn v3(a: [f32; 3]) -> DVec3 {
    DVec3::new(a[0] as f64, a[1] as f64, a[2] as f64)
}

/// A quaternion as an axis-angle; the identity as the VRML default (0 0 1, 0).
fn axis_angle(q: DQuat) -> AxisAngle {
    let q = if q.length_squared() > 0.0 && q.is_finite() {
        q.normalize()
    } else {
        DQuat::IDENTITY
    };
    let (axis, angle) = q.to_axis_angle();
    if angle.abs() < 1e-15 || !axis.is_finite() {
        AxisAngle::default()
    } else {
        AxisAngle { axis, angle }
    }
}

/// Decomposes an affine matrix into VRML Transform fields (centre 0):
/// `M = T·R·SR·S·SR⁻¹`. Returns the fields and whether they reproduce `M` (false for a
/// singular or projective matrix, which no Transform can express).
pub fn decompose(m: &DMat4) -> (TransformFields, bool) {
    let translation = m.w_axis.truncate();
    let projective =
        m.x_axis.w != 0.0 || m.y_axis.w != 0.0 || m.z_axis.w != 0.0 || m.w_axis.w != 1.0;
    let a = DMat3::from_mat4(*m);
    let det = a.determinant();
    let scale_of = a.x_axis.length() + a.y_axis.length() + a.z_axis.length();
    if !det.is_finite() || det.abs() <= 1e-12 * scale_of.powi(3).max(f64::MIN_POSITIVE) {
        // Singular: keep what glam can read off, say it is approximate.
        let (s, r, _) = m.to_scale_rotation_translation();
        let fields = TransformFields {
            translation,
            rotation: axis_angle(r),
            scale: if s.is_finite() { s } else { DVec3::ONE },
            ..TransformFields::default()
        };
        return (fields, false);
    }
    // Polar decomposition A = R·P (R a rotation or reflection, P symmetric positive definite).
    let (mut r, p) = polar(a);
    let mut p = p;
    if r.determinant() < 0.0 {
        // A reflection: move the −1 into the scale so that R is a rotation.
        r = -r;
        p = -p;
    }
    // P = V·diag(s)·Vᵀ: the scale orientation is V (made a rotation), the scale s.
    let (mut v, s) = jacobi_eigen(p);
    if v.determinant() < 0.0 {
        v.z_axis = -v.z_axis;
    }
    let (scale, scale_orientation) = if (s.x - s.y).abs() <= 1e-12 * s.abs().max_element()
        && (s.y - s.z).abs() <= 1e-12 * s.abs().max_element()
    {
        (s, AxisAngle::default())
    } else {
        (s, axis_angle(DQuat::from_mat3(&v)))
    };
    let fields = TransformFields {
        translation,
        rotation: axis_angle(DQuat::from_mat3(&r)),
        scale,
        scale_orientation,
        center: DVec3::ZERO,
    };
    let back = fields.matrix();
    let tol = 1e-9 * (scale_of + translation.length()).max(1.0);
    let exact = !projective && (0..4).all(|c| (back.col(c) - m.col(c)).abs().max_element() <= tol);
    (fields, exact)
}

/// Polar decomposition `A = R·P` by Higham's iteration `R ← (R + R⁻ᵀ)/2`.
fn polar(a: DMat3) -> (DMat3, DMat3) {
    let mut r = a;
    for _ in 0..100 {
        let inv_t = r.inverse().transpose();
        let next = (r + inv_t) * 0.5;
        let diff = (next - r)
            .to_cols_array()
            .iter()
            .map(|x| x.abs())
            .fold(0.0, f64::max);
        r = next;
        if diff <= 1e-15 {
            break;
        }
    }
    let p = r.transpose() * a;
    // Symmetrise away rounding.
    let p = (p + p.transpose()) * 0.5;
    (r, p)
}

/// Eigenvectors (columns) and eigenvalues of a symmetric 3×3 matrix by cyclic Jacobi.
// Index loops read as the textbook rotation formulas.
#[allow(clippy::needless_range_loop)]
fn jacobi_eigen(m: DMat3) -> (DMat3, DVec3) {
    let mut a = m.to_cols_array_2d();
    let mut v = [[1.0, 0.0, 0.0], [0.0, 1.0, 0.0], [0.0, 0.0, 1.0]];
    for _ in 0..64 {
        let off = a[1][0].abs() + a[2][0].abs() + a[2][1].abs();
        if off <= 1e-300 {
            break;
        }
        for (p, q) in [(0usize, 1usize), (0, 2), (1, 2)] {
            // a[col][row]; symmetric, so a[q][p] == a[p][q].
            let apq = a[q][p];
            if apq.abs() <= 1e-300 {
                continue;
            }
            let theta = (a[q][q] - a[p][p]) / (2.0 * apq);
            let t = theta.signum() / (theta.abs() + (theta * theta + 1.0).sqrt());
            let t = if theta == 0.0 { 1.0 } else { t };
            let c = 1.0 / (t * t + 1.0).sqrt();
            let s = t * c;
            // A ← Jᵀ·A·J with J the rotation in the (p, q) plane.
            for k in 0..3 {
                let akp = a[p][k];
                let akq = a[q][k];
                a[p][k] = c * akp - s * akq;
                a[q][k] = s * akp + c * akq;
            }
            for k in 0..3 {
                let apk = a[k][p];
                let aqk = a[k][q];
                a[k][p] = c * apk - s * aqk;
                a[k][q] = s * apk + c * aqk;
            }
            for row in &mut v {
                let vp = row[p];
                let vq = row[q];
                row[p] = c * vp - s * vq;
                row[q] = s * vp + c * vq;
            }
        }
    }
    // v[row][col] as built: column j is eigenvector j.
    let vecs = DMat3::from_cols(
        DVec3::new(v[0][0], v[1][0], v[2][0]),
        DVec3::new(v[0][1], v[1][1], v[2][1]),
        DVec3::new(v[0][2], v[1][2], v[2][2]),
    );
    (vecs, DVec3::new(a[0][0], a[1][1], a[2][2]))
}

#[cfg(test)]
mod tests {
    use super::*;

    /// A triangle whose attribute `attr` is an accessor of type `ty` (FLOAT, 3 elements).
    fn triangle_with(attr: &str, ty: &str, target: bool) -> Vec<u8> {
        // 3 × VEC3 positions, then 3 × 4 floats for the odd accessor (room for any type).
        let mut buf = Vec::new();
        for v in [[0f32, 0.0, 0.0], [1.0, 0.0, 0.0], [0.0, 1.0, 0.0]] {
            buf.extend(v.iter().flat_map(|f| f.to_le_bytes()));
        }
        buf.extend([0u8; 48]);
        let b64 = base64_encode(&buf);
        let attrs = if target {
            format!("\"attributes\":{{\"POSITION\":0}},\"targets\":[{{\"{attr}\":1}}]")
        } else {
            format!("\"attributes\":{{\"POSITION\":0,\"{attr}\":1}}")
        };
        format!(
            "{{\"asset\":{{\"version\":\"2.0\"}},\"scene\":0,\"scenes\":[{{\"nodes\":[0]}}],\"nodes\":[{{\"name\":\"Skin\",\"mesh\":0}}],\"buffers\":[{{\"byteLength\":{},\"uri\":\"data:application/octet-stream;base64,{b64}\"}}],\"bufferViews\":[{{\"buffer\":0,\"byteOffset\":0,\"byteLength\":36}},{{\"buffer\":0,\"byteOffset\":36,\"byteLength\":48}}],\"accessors\":[{{\"bufferView\":0,\"componentType\":5126,\"count\":3,\"type\":\"VEC3\",\"min\":[0,0,0],\"max\":[1,1,0]}},{{\"bufferView\":1,\"componentType\":5126,\"count\":3,\"type\":\"{ty}\"}}],\"meshes\":[{{\"primitives\":[{{{attrs}}}]}}]}}",
            buf.len()
        )
        .into_bytes()
    }

    fn base64_encode(bytes: &[u8]) -> String {
        const A: &[u8; 64] = b"ABCDEFGHIJKLMNOPQRSTUVWXYZabcdefghijklmnopqrstuvwxyz0123456789+/";
        let mut out = String::new();
        for c in bytes.chunks(3) {
            let n = (u32::from(c[0]) << 16)
                | (u32::from(*c.get(1).unwrap_or(&0)) << 8)
                | u32::from(*c.get(2).unwrap_or(&0));
            for k in 0..4 {
                if k <= c.len() {
                    out.push(A[(n >> (18 - 6 * k) & 63) as usize] as char);
                } else {
                    out.push('=');
                }
            }
        }
        out
    }

    #[test]
    fn attributes_of_the_wrong_type_are_ignored_not_a_panic() {
        // Each of these made the gltf crate's reader assert (found by the `gltf_read` fuzzer).
        for (attr, ty, target) in [
            ("TEXCOORD_0", "VEC3", false),
            ("TEXCOORD_0", "SCALAR", false),
            ("NORMAL", "VEC2", false),
            ("NORMAL", "VEC4", true),
            ("POSITION", "VEC2", true),
        ] {
            let bytes = triangle_with(attr, ty, target);
            let mut sources = SourceMap::new();
            let (scene, diags) = read_bytes(&bytes, "t.gltf", None, &mut sources)
                .unwrap_or_else(|e| panic!("{attr} {ty}: {e:?}"));
            assert_eq!(scene.meshes.len(), 1, "{attr} {ty}");
            let m = &scene.meshes[0];
            assert!(
                m.tex_coords.is_empty() && m.normals.is_empty(),
                "{attr} {ty}"
            );
            assert!(
                diags
                    .iter()
                    .any(|d| d.code.as_deref() == Some("gltf::unsupported")),
                "{attr} {ty}: {}",
                sources.render_all(&diags)
            );
        }
    }

    #[test]
    fn the_fuzzer_case_reads() {
        let path = Path::new(env!("CARGO_MANIFEST_DIR"))
            .join("../../tests/bad-inputs/gltf-texcoord-vec3/model.gltf");
        let bytes = std::fs::read(path).unwrap();
        let mut sources = SourceMap::new();
        let (scene, _) = read_bytes(&bytes, "model.gltf", None, &mut sources).unwrap();
        assert_eq!(scene.meshes[0].positions.len(), 3);
    }
}
