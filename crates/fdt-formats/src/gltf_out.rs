//! The glTF 2.0 writer: the model with its node hierarchy and one morph target per FAP
//! interval, as `.glb` or as `.gltf` JSON with an embedded buffer.
//!
//! # What is written
//!
//! - Every scene node becomes a glTF node, hierarchy kept. A VRML Transform
//!   `T·C·R·SR·S·SR⁻¹·C⁻¹` becomes up to three nested nodes, so that the node named as the
//!   Transform carries exactly the `rotation` and `scale` a FaceDefTransform drives, about the
//!   right pivot: the named node `(T + C, R, S)`, when the scale orientation matters a child
//!   `"{name}.scaleOrientation"` with `SR` and the scale moved into it, then a child
//!   `"{name}.center"` that translates by `−C`. A Transform with `center` 0 and no scale
//!   orientation is a single node. The eye and head nodes where FaceDefTransforms act are thus
//!   named nodes whose `rotation` an engine can animate.
//! - Every mesh becomes a glTF mesh with one triangle primitive: f32 positions in the mesh's
//!   local coordinates, normals (as written, else computed as area-weighted vertex normals),
//!   `TEXCOORD_0` (VRML's bottom-left `t` flipped to glTF's `v = 1 − t`), and its material's
//!   diffuse colour as the base colour. glTF has one index per vertex, so a vertex whose
//!   corners carry different texture coordinates or normals is written several times; every
//!   copy gets the vertex's morph offsets. Vertices no triangle uses are not written.
//! - For every FaceDefMesh interval `k` of a FAP, one morph target on that mesh whose
//!   POSITION offsets are `(I_{k+1} − I_k)·D_k` for the table's vertices and zero elsewhere
//!   (a sparse accessor). Its name, in the mesh's `extras.targetNames`, is
//!   `fap{N}.{name}[{I_k},{I_k+1}]` (`fap3.open_jaw[0,1080]`); for the viseme and expression
//!   FAPs the selected viseme or expression follows the name (`fap1.viseme3[0,63]`).
//!   [`interval_weights`] gives the target weights that reproduce a FAP value.
//! - So that the tables can be read back ([`crate::gltf_tables`]), a mesh with morph targets
//!   also gets `extras.fdtIntervals` (`[fapID, highLevelSelect, I_k, I_k+1]` per target, in
//!   target order) and a vertex attribute `_FDT_VERTEX` (each written vertex's number in the
//!   source mesh, as `f32`, exact below 2²⁴), and the root gets `extras.faceDefTransforms`
//!   (the FaceDefTransforms, which glTF has no place for). Engines ignore all three.
//!
//! - With [`write_glb_model`], the pivots the modelers add ([`AddedPivot`]) become a named node
//!   at the pivot (translation `C`) holding a `"{name}.center"` node (translation `−C`) that
//!   holds the wrapped nodes.
//!
//! Texture images are not written (the IR keeps only their URLs); the texture coordinates are.

use crate::model::{AddedPivot, OutputModel};
use fdt_scene::{Mesh, MeshId, NodeId, NodeKind, Scene, TransformFields};
use fdt_table::{FaceDefMesh, FaceDefTables};
use glam::{DQuat, DVec3};
use gltf_json as json;
use json::validation::{Checked, USize64};
use json::{Index, Root};
use std::collections::{BTreeMap, HashMap};

/// Why a glTF file could not be written.
#[derive(Debug, thiserror::Error, PartialEq)]
pub enum GltfError {
    /// A FaceDefMesh names a mesh the scene does not have.
    #[error("FAP {fap}: a table targets mesh `{target}`, which the scene does not have")]
    UnknownMesh {
        /// FAP number.
        fap: u8,
        /// The mesh name in the table.
        target: String,
    },
    /// A FaceDefMesh names a vertex past the end of its mesh.
    #[error("FAP {fap}: mesh `{target}` has {count} vertices, the table moves vertex {index}")]
    VertexOutOfRange {
        /// FAP number.
        fap: u8,
        /// The mesh.
        target: String,
        /// The vertex index in the table.
        index: u32,
        /// The mesh's vertex count.
        count: usize,
    },
    /// A FaceDefMesh breaks the table rules (borders, displacement count).
    #[error("FAP {fap}: the table for mesh `{target}` is invalid: {reason}")]
    BadTable {
        /// FAP number.
        fap: u8,
        /// The mesh.
        target: String,
        /// What is wrong.
        reason: String,
    },
    /// The binary data would exceed what glTF's 32-bit lengths allow.
    #[error("the glTF output would be larger than 4 GiB")]
    TooLarge,
    /// The JSON could not be serialised.
    #[error("the glTF JSON could not be written: {0}")]
    Json(String),
}

/// The MPEG-4 FAP names by number (1..=68), ISO/IEC 14496-2 Annex C, as in
/// `semantics/mpeg4/faps.toml` (`fdt-formats` does not depend on the semantics crate).
pub const FAP_NAMES: [&str; 68] = [
    "viseme",
    "expression",
    "open_jaw",
    "lower_t_midlip",
    "raise_b_midlip",
    "stretch_l_cornerlip",
    "stretch_r_cornerlip",
    "lower_t_lip_lm",
    "lower_t_lip_rm",
    "raise_b_lip_lm",
    "raise_b_lip_rm",
    "raise_l_cornerlip",
    "raise_r_cornerlip",
    "thrust_jaw",
    "shift_jaw",
    "push_b_lip",
    "push_t_lip",
    "depress_chin",
    "close_t_l_eyelid",
    "close_t_r_eyelid",
    "close_b_l_eyelid",
    "close_b_r_eyelid",
    "yaw_l_eyeball",
    "yaw_r_eyeball",
    "pitch_l_eyeball",
    "pitch_r_eyeball",
    "thrust_l_eyeball",
    "thrust_r_eyeball",
    "dilate_l_pupil",
    "dilate_r_pupil",
    "raise_l_i_eyebrow",
    "raise_r_i_eyebrow",
    "raise_l_m_eyebrow",
    "raise_r_m_eyebrow",
    "raise_l_o_eyebrow",
    "raise_r_o_eyebrow",
    "squeeze_l_eyebrow",
    "squeeze_r_eyebrow",
    "puff_l_cheek",
    "puff_r_cheek",
    "lift_l_cheek",
    "lift_r_cheek",
    "shift_tongue_tip",
    "raise_tongue_tip",
    "thrust_tongue_tip",
    "raise_tongue",
    "tongue_roll",
    "head_pitch",
    "head_yaw",
    "head_roll",
    "lower_t_midlip_o",
    "raise_b_midlip_o",
    "stretch_l_cornerlip_o",
    "stretch_r_cornerlip_o",
    "lower_t_lip_lm_o",
    "lower_t_lip_rm_o",
    "raise_b_lip_lm_o",
    "raise_b_lip_rm_o",
    "raise_l_cornerlip_o",
    "raise_r_cornerlip_o",
    "stretch_l_nose",
    "stretch_r_nose",
    "raise_nose",
    "bend_nose",
    "raise_l_ear",
    "raise_r_ear",
    "pull_l_ear",
    "pull_r_ear",
];

/// The name of the morph target of interval `[lo, hi]` of a FAP table.
///
/// ```
/// use fdt_formats::gltf_out::target_name;
/// assert_eq!(target_name(3, 1, 0, 1080), "fap3.open_jaw[0,1080]");
/// assert_eq!(target_name(19, 1, -1000, 0), "fap19.close_t_l_eyelid[-1000,0]");
/// assert_eq!(target_name(2, 4, 0, 63), "fap2.expression4[0,63]");
/// ```
pub fn target_name(fap: u8, high_level_select: u8, lo: i32, hi: i32) -> String {
    let name = FAP_NAMES
        .get(usize::from(fap).wrapping_sub(1))
        .copied()
        .unwrap_or("unknown");
    if fap == 1 || fap == 2 {
        format!("fap{fap}.{name}{high_level_select}[{lo},{hi}]")
    } else {
        format!("fap{fap}.{name}[{lo},{hi}]")
    }
}

/// The weights of a table's interval targets (in interval order) that reproduce FAP value
/// `f` under the MPEG-4 piecewise-linear rule, since target `k` holds `(I_{k+1} − I_k)·D_k`.
///
/// Intervals between 0 and `f` get weight 1 (−1 on the negative side), the interval holding
/// `f` the covered fraction, the others 0; beyond the first or last border the outer interval
/// is extrapolated (its weight grows past 1).
///
/// ```
/// use fdt_formats::gltf_out::interval_weights;
/// let b = [-1000, 0, 500, 1000];
/// assert_eq!(interval_weights(&b, 600.0), vec![0.0, 1.0, 0.2]);
/// assert_eq!(interval_weights(&b, -250.0), vec![-0.25, 0.0, 0.0]);
/// assert_eq!(interval_weights(&b, 1500.0), vec![0.0, 1.0, 2.0]);
/// // A unidirectional table extrapolates its first interval below 0.
/// assert_eq!(interval_weights(&[0, 500, 1080], -300.0), vec![-0.6, 0.0]);
/// ```
pub fn interval_weights(borders: &[i32], f: f64) -> Vec<f64> {
    let n = borders.len().saturating_sub(1);
    let mut w = vec![0.0; n];
    for (k, wk) in w.iter_mut().enumerate() {
        let (lo, hi) = (f64::from(borders[k]), f64::from(borders[k + 1]));
        let width = hi - lo;
        if width <= 0.0 {
            continue;
        }
        let (first, last) = (k == 0, k + 1 == n);
        // The covered fraction, measured from the border nearer to 0; the outer intervals
        // are not clamped on their outer side (extrapolation).
        *wk = if lo >= 0.0 {
            let c = (f - lo) / width;
            let c = if first { c } else { c.max(0.0) };
            if last { c } else { c.min(1.0) }
        } else {
            let c = (f - hi) / width;
            let c = if first { c } else { c.max(-1.0) };
            if last { c } else { c.min(0.0) }
        };
    }
    w
}

/// Writes the scene and its tables as binary glTF (`.glb`).
///
/// ```
/// let scene = fdt_scene::Scene::default();
/// let glb = fdt_formats::gltf_out::write_glb(&scene, &fdt_table::FaceDefTables::default()).unwrap();
/// assert_eq!(&glb[..4], b"glTF");
/// ```
pub fn write_glb(scene: &Scene, tables: &FaceDefTables) -> Result<Vec<u8>, GltfError> {
    glb(build(scene, tables, &[], None, false)?)
}

/// Like [`write_glb`], for a compiled model: also inserts the model's added pivots
/// ([`OutputModel::pivots`]) as named nodes, so FaceDefTransforms that target them have a node.
///
/// ```
/// let scene = fdt_scene::Scene::default();
/// let tables = fdt_table::FaceDefTables::default();
/// let model = fdt_formats::OutputModel::new("head", &scene, &tables);
/// assert_eq!(&fdt_formats::gltf_out::write_glb_model(&model).unwrap()[..4], b"glTF");
/// ```
pub fn write_glb_model(model: &OutputModel) -> Result<Vec<u8>, GltfError> {
    glb(build(
        model.scene,
        model.tables,
        &model.pivots,
        Some(&model.name),
        false,
    )?)
}

/// Like [`write_gltf_json`], for a compiled model with its added pivots.
pub fn write_gltf_json_model(model: &OutputModel) -> Result<String, GltfError> {
    gltf_text(build(
        model.scene,
        model.tables,
        &model.pivots,
        Some(&model.name),
        true,
    )?)
}

/// The GLB container of a serialised model.
fn glb((root, bin): (Root, Vec<u8>)) -> Result<Vec<u8>, GltfError> {
    let js = json::serialize::to_vec(&root).map_err(|e| GltfError::Json(e.to_string()))?;
    glb_container(js, bin)
}

/// Packs a glTF JSON document and its binary buffer into a GLB container (header, JSON chunk
/// padded with spaces, BIN chunk padded with zeros; no BIN chunk when `bin` is empty).
///
/// ```
/// let glb = fdt_formats::gltf_out::glb_container(b"{}".to_vec(), vec![1]).unwrap();
/// assert_eq!(&glb[..4], b"glTF");
/// assert_eq!(glb.len(), 12 + 8 + 4 + 8 + 4);
/// ```
pub fn glb_container(mut js: Vec<u8>, mut bin: Vec<u8>) -> Result<Vec<u8>, GltfError> {
    while !js.len().is_multiple_of(4) {
        js.push(b' ');
    }
    while !bin.len().is_multiple_of(4) {
        bin.push(0);
    }
    let total = 12 + 8 + js.len() + if bin.is_empty() { 0 } else { 8 + bin.len() };
    let total = u32::try_from(total).map_err(|_| GltfError::TooLarge)?;
    let mut out = Vec::with_capacity(total as usize);
    out.extend_from_slice(b"glTF");
    out.extend_from_slice(&2u32.to_le_bytes());
    out.extend_from_slice(&total.to_le_bytes());
    out.extend_from_slice(&(js.len() as u32).to_le_bytes());
    out.extend_from_slice(b"JSON");
    out.extend_from_slice(&js);
    if !bin.is_empty() {
        out.extend_from_slice(&(bin.len() as u32).to_le_bytes());
        out.extend_from_slice(b"BIN\0");
        out.extend_from_slice(&bin);
    }
    Ok(out)
}

/// Writes the scene and its tables as glTF JSON with the buffer embedded as a base64 `data:`
/// URI (`.gltf`), pretty-printed.
///
/// ```
/// let scene = fdt_scene::Scene::default();
/// let text = fdt_formats::gltf_out::write_gltf_json(&scene, &Default::default()).unwrap();
/// assert!(text.contains("\"version\": \"2.0\""));
/// ```
pub fn write_gltf_json(scene: &Scene, tables: &FaceDefTables) -> Result<String, GltfError> {
    gltf_text(build(scene, tables, &[], None, true)?)
}

fn gltf_text((root, _): (Root, Vec<u8>)) -> Result<String, GltfError> {
    let mut s =
        json::serialize::to_string_pretty(&root).map_err(|e| GltfError::Json(e.to_string()))?;
    s.push('\n');
    Ok(s)
}

/// The glTF document and its binary buffer; the scene is named after the model; with `embed`,
/// the buffer is also written into the document as a `data:` URI.
fn build(
    scene: &Scene,
    tables: &FaceDefTables,
    pivots: &[AddedPivot],
    model_name: Option<&str>,
    embed: bool,
) -> Result<(Root, Vec<u8>), GltfError> {
    let targets = morph_tables(scene, tables)?;
    let mut w = Writer {
        root: Root {
            asset: json::Asset {
                generator: Some(format!("fdt-build {}", env!("CARGO_PKG_VERSION"))),
                version: "2.0".into(),
                copyright: None,
                extensions: None,
                extras: None,
                min_version: None,
            },
            ..Default::default()
        },
        bin: Vec::new(),
        materials: BTreeMap::new(),
        meshes: Vec::new(),
        pivots: pivots.to_vec(),
        pivot_done: vec![false; pivots.len()],
    };
    for (i, mesh) in scene.meshes.iter().enumerate() {
        let id = MeshId(i as u32);
        let idx = w.mesh(
            scene,
            id,
            mesh,
            targets.get(&id).map_or(&[][..], Vec::as_slice),
        )?;
        w.meshes.push(idx);
    }
    w.root.extras = transform_extras(tables);
    let roots = w.nodes(scene, &scene.roots, 0);
    // A scene without nodes is valid glTF, but readers (the `gltf` crate among them) refuse it.
    if !roots.is_empty() {
        let scene_idx = w.root.push(json::Scene {
            extensions: None,
            extras: None,
            name: model_name.map(str::to_string),
            nodes: roots,
        });
        w.root.scene = Some(scene_idx);
    }
    if !w.bin.is_empty() {
        let len = w.bin.len();
        if u32::try_from(len).is_err() {
            return Err(GltfError::TooLarge);
        }
        w.root.push(json::Buffer {
            byte_length: USize64::from(len),
            name: None,
            uri: embed.then(|| format!("data:application/octet-stream;base64,{}", base64(&w.bin))),
            extensions: None,
            extras: None,
        });
    }
    Ok((w.root, w.bin))
}

/// One morph target before it is written: its name, the table interval it comes from and its
/// offsets by source vertex.
struct Target {
    name: String,
    /// `[fapID, highLevelSelect, I_k, I_k+1]`, written to `extras.fdtIntervals`.
    interval: [i32; 4],
    offsets: Vec<(u32, [f32; 3])>,
}

/// The morph targets of every mesh, in table order (fapID, highLevelSelect), then interval.
fn morph_tables(
    scene: &Scene,
    tables: &FaceDefTables,
) -> Result<BTreeMap<MeshId, Vec<Target>>, GltfError> {
    let mut by_label: BTreeMap<String, MeshId> = BTreeMap::new();
    for i in (0..scene.meshes.len()).rev() {
        // Reverse, so the first mesh of a label wins.
        let id = MeshId(i as u32);
        by_label.insert(scene.mesh_label(id), id);
    }
    let mut out: BTreeMap<MeshId, Vec<Target>> = BTreeMap::new();
    for t in &tables.tables {
        for fm in &t.meshes {
            let Some(&id) = by_label.get(&fm.target) else {
                return Err(GltfError::UnknownMesh {
                    fap: t.fap_id,
                    target: fm.target.clone(),
                });
            };
            let count = scene.mesh(id).positions.len();
            check_table(t.fap_id, fm, count)?;
            let list = out.entry(id).or_default();
            let n = fm.borders.len() - 1;
            for k in 0..n {
                let width = (i64::from(fm.borders[k + 1]) - i64::from(fm.borders[k])) as f32;
                let offsets = fm
                    .indices
                    .iter()
                    .enumerate()
                    .map(|(m, &v)| {
                        let d = fm.displacements[m * n + k];
                        (v, [d[0] * width, d[1] * width, d[2] * width])
                    })
                    .collect();
                list.push(Target {
                    name: target_name(
                        t.fap_id,
                        t.high_level_select,
                        fm.borders[k],
                        fm.borders[k + 1],
                    ),
                    interval: [
                        i32::from(t.fap_id),
                        i32::from(t.high_level_select),
                        fm.borders[k],
                        fm.borders[k + 1],
                    ],
                    offsets,
                });
            }
        }
    }
    Ok(out)
}

/// The FaceDefTransforms, in table order, as the root's `extras.faceDefTransforms`: glTF has no
/// place for them, and [`crate::gltf_tables`] reads them back from there.
fn transform_extras(tables: &FaceDefTables) -> json::Extras {
    let list: Vec<serde_json::Value> = tables
        .tables
        .iter()
        .flat_map(|t| {
            t.transforms.iter().map(|tr| {
                serde_json::json!({
                    "fap": t.fap_id,
                    "highLevelSelect": t.high_level_select,
                    "target": tr.target,
                    "field": tr.field,
                    "rotation": tr.rotation,
                    "scale": tr.scale,
                    "translation": tr.translation,
                })
            })
        })
        .collect();
    if list.is_empty() {
        return None;
    }
    let text = serde_json::json!({ "faceDefTransforms": list }).to_string();
    serde_json::value::RawValue::from_string(text).ok()
}

/// Source vertex numbers are written as `f32`, exact up to 2²⁴ (glTF forbids unsigned integer
/// components in application-specific attributes).
pub const MAX_SOURCE_VERTICES: usize = 1 << 24;

/// The application-specific vertex attribute that holds each written vertex's number in the
/// source mesh (written as `_FDT_VERTEX`).
pub const SOURCE_VERTEX_ATTRIBUTE: &str = "FDT_VERTEX";

fn check_table(fap: u8, fm: &FaceDefMesh, count: usize) -> Result<(), GltfError> {
    let bad = |reason: String| GltfError::BadTable {
        fap,
        target: fm.target.clone(),
        reason,
    };
    if fm.borders.len() < 2 {
        return Err(bad("fewer than two borders".into()));
    }
    if fm.borders.windows(2).any(|w| w[0] >= w[1]) {
        return Err(bad("the borders are not strictly increasing".into()));
    }
    if fm.borders.iter().filter(|&&b| b == 0).count() != 1 {
        return Err(bad("the borders must contain 0 exactly once".into()));
    }
    let n = fm.borders.len() - 1;
    if fm.displacements.len() != n * fm.indices.len() {
        return Err(bad(format!(
            "{} displacements for {} vertices × {n} intervals",
            fm.displacements.len(),
            fm.indices.len()
        )));
    }
    if let Some(&index) = fm.indices.iter().find(|&&i| i as usize >= count) {
        return Err(GltfError::VertexOutOfRange {
            fap,
            target: fm.target.clone(),
            index,
            count,
        });
    }
    Ok(())
}

struct Writer {
    root: Root,
    bin: Vec<u8>,
    /// IR material index → glTF material.
    materials: BTreeMap<u32, Index<json::Material>>,
    /// IR mesh index → glTF mesh.
    meshes: Vec<Index<json::Mesh>>,
    /// Transforms to insert around some nodes.
    pivots: Vec<AddedPivot>,
    /// Whether each pivot was written (at its first wrapped node).
    pivot_done: Vec<bool>,
}

/// Deeper than this is a `USE` cycle or an input built to exhaust the stack.
const MAX_DEPTH: usize = 512;

fn vec3(v: DVec3) -> [f32; 3] {
    [v.x as f32, v.y as f32, v.z as f32]
}

fn quat(q: DQuat) -> json::scene::UnitQuaternion {
    let q = q.normalize();
    json::scene::UnitQuaternion([q.x as f32, q.y as f32, q.z as f32, q.w as f32])
}

fn empty_node(name: Option<String>) -> json::Node {
    json::Node {
        camera: None,
        children: None,
        extensions: None,
        extras: None,
        matrix: None,
        mesh: None,
        name,
        rotation: None,
        scale: None,
        translation: None,
        skin: None,
        weights: None,
    }
}

/// glTF omits identity parts of a TRS.
fn set_trs(n: &mut json::Node, t: DVec3, r: DQuat, s: DVec3) {
    if t != DVec3::ZERO {
        n.translation = Some(vec3(t));
    }
    if r.normalize() != DQuat::IDENTITY && r.is_finite() && r.length_squared() > 0.0 {
        n.rotation = Some(quat(r));
    }
    if s != DVec3::ONE {
        n.scale = Some(vec3(s));
    }
}

impl Writer {
    /// Appends bytes as a buffer view (4-byte aligned).
    fn view(
        &mut self,
        bytes: &[u8],
        target: Option<json::buffer::Target>,
    ) -> Index<json::buffer::View> {
        while !self.bin.len().is_multiple_of(4) {
            self.bin.push(0);
        }
        let offset = self.bin.len();
        self.bin.extend_from_slice(bytes);
        self.root.push(json::buffer::View {
            buffer: Index::new(0),
            byte_length: USize64::from(bytes.len()),
            byte_offset: Some(USize64::from(offset)),
            byte_stride: None,
            name: None,
            target: target.map(Checked::Valid),
            extensions: None,
            extras: None,
        })
    }

    fn accessor(
        &mut self,
        view: Option<Index<json::buffer::View>>,
        count: usize,
        component: json::accessor::ComponentType,
        type_: json::accessor::Type,
        min_max: Option<(Vec<f32>, Vec<f32>)>,
    ) -> Index<json::Accessor> {
        let (min, max) = match min_max {
            Some((a, b)) => (Some(floats(&a)), Some(floats(&b))),
            None => (None, None),
        };
        self.root.push(json::Accessor {
            buffer_view: view,
            byte_offset: view.map(|_| USize64(0)),
            count: USize64::from(count),
            component_type: Checked::Valid(json::accessor::GenericComponentType(component)),
            extensions: None,
            extras: None,
            type_: Checked::Valid(type_),
            min,
            max,
            name: None,
            normalized: false,
            sparse: None,
        })
    }

    fn vec3_accessor(
        &mut self,
        data: &[[f32; 3]],
        target: bool,
        bounds: bool,
    ) -> Index<json::Accessor> {
        let bytes: Vec<u8> = data
            .iter()
            .flatten()
            .flat_map(|x| x.to_le_bytes())
            .collect();
        let view = self.view(&bytes, target.then_some(json::buffer::Target::ArrayBuffer));
        let mm = bounds.then(|| min_max(data.iter().copied()));
        self.accessor(
            Some(view),
            data.len(),
            json::accessor::ComponentType::F32,
            json::accessor::Type::Vec3,
            mm,
        )
    }

    fn material(&mut self, scene: &Scene, mesh: &Mesh) -> Option<Index<json::Material>> {
        let node = mesh.node?;
        let NodeKind::Shape { appearance, .. } = &scene.nodes.get(node.0 as usize)?.kind else {
            return None;
        };
        let mid = appearance.material?;
        if let Some(&i) = self.materials.get(&mid.0) {
            return Some(i);
        }
        let m = scene.materials.get(mid.0 as usize)?;
        let c = m.diffuse_color.clamp(DVec3::ZERO, DVec3::ONE);
        let alpha = (1.0 - m.transparency).clamp(0.0, 1.0) as f32;
        let e = m.emissive_color.clamp(DVec3::ZERO, DVec3::ONE);
        let idx = self.root.push(json::Material {
            alpha_cutoff: None,
            alpha_mode: Checked::Valid(if alpha < 1.0 {
                json::material::AlphaMode::Blend
            } else {
                json::material::AlphaMode::Opaque
            }),
            double_sided: !mesh.solid,
            name: m.name.clone(),
            pbr_metallic_roughness: json::material::PbrMetallicRoughness {
                base_color_factor: json::material::PbrBaseColorFactor([
                    c.x as f32, c.y as f32, c.z as f32, alpha,
                ]),
                base_color_texture: None,
                metallic_factor: json::material::StrengthFactor(0.0),
                roughness_factor: json::material::StrengthFactor(
                    (1.0 - m.shininess).clamp(0.0, 1.0) as f32,
                ),
                metallic_roughness_texture: None,
                extensions: None,
                extras: None,
            },
            normal_texture: None,
            occlusion_texture: None,
            emissive_texture: None,
            emissive_factor: json::material::EmissiveFactor(vec3(e)),
            extensions: None,
            extras: None,
        });
        self.materials.insert(mid.0, idx);
        Some(idx)
    }

    fn mesh(
        &mut self,
        scene: &Scene,
        id: MeshId,
        mesh: &Mesh,
        targets: &[Target],
    ) -> Result<Index<json::Mesh>, GltfError> {
        let v = expand(mesh);
        let material = self.material(scene, mesh);
        let mut attributes = BTreeMap::new();
        let mut primitive_targets = Vec::new();
        let mut indices = None;
        if !v.positions.is_empty() {
            let pos = self.vec3_accessor(&v.positions, true, true);
            attributes.insert(Checked::Valid(json::mesh::Semantic::Positions), pos);
            let nor = self.vec3_accessor(&v.normals, true, false);
            attributes.insert(Checked::Valid(json::mesh::Semantic::Normals), nor);
            if let Some(uv) = &v.uvs {
                let bytes: Vec<u8> = uv.iter().flatten().flat_map(|x| x.to_le_bytes()).collect();
                let view = self.view(&bytes, Some(json::buffer::Target::ArrayBuffer));
                let acc = self.accessor(
                    Some(view),
                    uv.len(),
                    json::accessor::ComponentType::F32,
                    json::accessor::Type::Vec2,
                    None,
                );
                attributes.insert(Checked::Valid(json::mesh::Semantic::TexCoords(0)), acc);
            }
            let bytes: Vec<u8> = v.indices.iter().flat_map(|i| i.to_le_bytes()).collect();
            let view = self.view(&bytes, Some(json::buffer::Target::ElementArrayBuffer));
            indices = Some(self.accessor(
                Some(view),
                v.indices.len(),
                json::accessor::ComponentType::U32,
                json::accessor::Type::Scalar,
                None,
            ));
            if !targets.is_empty() && mesh.positions.len() <= MAX_SOURCE_VERTICES {
                let src: Vec<u8> = v
                    .source
                    .iter()
                    .flat_map(|&i| (i as f32).to_le_bytes())
                    .collect();
                let view = self.view(&src, Some(json::buffer::Target::ArrayBuffer));
                let acc = self.accessor(
                    Some(view),
                    v.source.len(),
                    json::accessor::ComponentType::F32,
                    json::accessor::Type::Scalar,
                    None,
                );
                attributes.insert(
                    Checked::Valid(json::mesh::Semantic::Extras(
                        SOURCE_VERTEX_ATTRIBUTE.to_string(),
                    )),
                    acc,
                );
            }
            for t in targets {
                let acc = self.target_accessor(&v, t);
                primitive_targets.push(json::mesh::MorphTarget {
                    positions: Some(acc),
                    normals: None,
                    tangents: None,
                });
            }
        }
        let name = Some(scene.mesh_label(id));
        let extras = if primitive_targets.is_empty() {
            None
        } else {
            let names: Vec<&str> = targets.iter().map(|t| t.name.as_str()).collect();
            let intervals: Vec<[i32; 4]> = targets.iter().map(|t| t.interval).collect();
            let text =
                serde_json::json!({ "targetNames": names, "fdtIntervals": intervals }).to_string();
            serde_json::value::RawValue::from_string(text).ok()
        };
        let weights = (!primitive_targets.is_empty()).then(|| vec![0.0; primitive_targets.len()]);
        let primitives = if attributes.is_empty() {
            Vec::new()
        } else {
            vec![json::mesh::Primitive {
                attributes,
                extensions: None,
                extras: None,
                indices,
                material,
                mode: Checked::Valid(json::mesh::Mode::Triangles),
                targets: (!primitive_targets.is_empty()).then_some(primitive_targets),
            }]
        };
        Ok(self.root.push(json::Mesh {
            extensions: None,
            extras,
            name,
            primitives,
            weights,
        }))
    }

    /// A morph target's POSITION accessor: sparse over the written copies of its vertices.
    fn target_accessor(&mut self, v: &Expanded, t: &Target) -> Index<json::Accessor> {
        // A vertex listed twice in a table moves by the sum of its entries (displacements add).
        let mut by_source: BTreeMap<u32, [f32; 3]> = BTreeMap::new();
        for &(src, off) in &t.offsets {
            let sum = by_source.entry(src).or_insert([0.0; 3]);
            for c in 0..3 {
                sum[c] += off[c];
            }
        }
        let mut entries: Vec<(u32, [f32; 3])> = Vec::new();
        for (src, off) in by_source {
            if off == [0.0; 3] {
                continue;
            }
            if let Some(copies) = v.copies.get(src as usize) {
                entries.extend(copies.iter().map(|&c| (c, off)));
            }
        }
        entries.sort_by_key(|e| e.0);
        let count = v.positions.len();
        // An interval that moves no written vertex still needs its target (one per interval). An
        // accessor with neither a buffer view nor a sparse part is valid glTF, but several
        // readers (the `gltf` crate among them) refuse it; one explicit zero keeps them happy.
        if entries.is_empty() && count > 0 {
            entries.push((0, [0.0; 3]));
        }
        // Bounds over every element, the implicit zeros included.
        let mut all: Vec<[f32; 3]> = entries.iter().map(|e| e.1).collect();
        if entries.len() < count {
            all.push([0.0; 3]);
        }
        let mm = Some(min_max(all.into_iter()));
        let acc = self.accessor(
            None,
            count,
            json::accessor::ComponentType::F32,
            json::accessor::Type::Vec3,
            mm,
        );
        if !entries.is_empty() {
            let idx: Vec<u8> = entries.iter().flat_map(|e| e.0.to_le_bytes()).collect();
            let vals: Vec<u8> = entries
                .iter()
                .flat_map(|e| e.1)
                .flat_map(|x| x.to_le_bytes())
                .collect();
            let iv = self.view(&idx, None);
            let vv = self.view(&vals, None);
            self.root.accessors[acc.value()].sparse = Some(json::accessor::sparse::Sparse {
                count: USize64::from(entries.len()),
                indices: json::accessor::sparse::Indices {
                    buffer_view: iv,
                    byte_offset: USize64(0),
                    component_type: Checked::Valid(json::accessor::IndexComponentType(
                        json::accessor::ComponentType::U32,
                    )),
                    extensions: None,
                    extras: None,
                },
                values: json::accessor::sparse::Values {
                    buffer_view: vv,
                    byte_offset: USize64(0),
                    extensions: None,
                    extras: None,
                },
                extensions: None,
                extras: None,
            });
        }
        acc
    }

    /// Writes sibling nodes; nodes an added pivot wraps go into the pivot, written where the
    /// first of them stands: `pivot (translation C) → "{pivot}.center" (−C) → wrapped nodes`.
    fn nodes(&mut self, scene: &Scene, ids: &[NodeId], depth: usize) -> Vec<Index<json::Node>> {
        let mut out = Vec::new();
        for &id in ids {
            let Some(pi) = self.pivots.iter().position(|p| p.wraps.contains(&id)) else {
                out.extend(self.node(scene, id, depth));
                continue;
            };
            if self.pivot_done[pi] {
                continue;
            }
            self.pivot_done[pi] = true;
            let p = self.pivots[pi].clone();
            let inner: Vec<_> = p
                .wraps
                .iter()
                .filter_map(|&c| self.node(scene, c, depth + 1))
                .collect();
            let c = DVec3::from_array(p.center);
            let mut back = empty_node(Some(format!("{}.center", p.name)));
            set_trs(&mut back, -c, DQuat::IDENTITY, DVec3::ONE);
            back.children = (!inner.is_empty()).then_some(inner);
            let back = self.root.push(back);
            let mut pivot = empty_node(Some(p.name.clone()));
            set_trs(&mut pivot, c, DQuat::IDENTITY, DVec3::ONE);
            pivot.children = Some(vec![back]);
            out.push(self.root.push(pivot));
        }
        out
    }

    /// Writes a scene node (and its subtree); `None` for nodes glTF has nothing for.
    fn node(&mut self, scene: &Scene, id: NodeId, depth: usize) -> Option<Index<json::Node>> {
        if depth > MAX_DEPTH {
            return None;
        }
        let n = scene.nodes.get(id.0 as usize)?;
        // A USE is written as a copy of what it uses (a glTF node has one parent).
        let (kind, children) = match n.use_of.and_then(|u| scene.nodes.get(u.0 as usize)) {
            Some(orig) if orig.use_of.is_none() || depth < MAX_DEPTH => {
                (&orig.kind, &orig.children)
            }
            _ => (&n.kind, &n.children),
        };
        let name = n.name.clone().or_else(|| {
            n.use_of
                .and_then(|u| scene.nodes.get(u.0 as usize)?.name.clone())
        });
        let child_ids = self.nodes(scene, children, depth + 1);
        match kind {
            NodeKind::Group(_) => {
                let mut g = empty_node(name);
                g.children = (!child_ids.is_empty()).then_some(child_ids);
                Some(self.root.push(g))
            }
            NodeKind::Transform(t) => Some(self.transform(name, t, child_ids)),
            NodeKind::Shape { mesh, .. } => {
                let m = mesh.and_then(|m| self.meshes.get(m.0 as usize).copied())?;
                let mut s = empty_node(name);
                s.mesh = Some(m);
                s.children = (!child_ids.is_empty()).then_some(child_ids);
                Some(self.root.push(s))
            }
            NodeKind::Other { .. } => {
                if child_ids.is_empty() {
                    None
                } else {
                    let mut g = empty_node(name);
                    g.children = Some(child_ids);
                    Some(self.root.push(g))
                }
            }
        }
    }

    /// `T·C·R·SR·S·SR⁻¹·C⁻¹` as nested TRS nodes; the outer one carries the name, `R` and
    /// (without a scale orientation) `S`.
    fn transform(
        &mut self,
        name: Option<String>,
        t: &TransformFields,
        children: Vec<Index<json::Node>>,
    ) -> Index<json::Node> {
        let r = t.rotation.quat();
        let sr = t.scale_orientation.quat();
        let uniform = t.scale.x == t.scale.y && t.scale.y == t.scale.z;
        let needs_sr = !uniform && sr.normalize() != DQuat::IDENTITY;
        let base = name.clone().unwrap_or_else(|| "Transform".into());
        let mut inner_children = children;
        if t.center != DVec3::ZERO {
            // Innermost: C⁻¹, under SR⁻¹ when the scale orientation is kept.
            let mut c = empty_node(Some(format!("{base}.center")));
            if needs_sr {
                let inv = sr.inverse();
                set_trs(&mut c, inv * -t.center, inv, DVec3::ONE);
            } else {
                set_trs(&mut c, -t.center, DQuat::IDENTITY, DVec3::ONE);
            }
            c.children = (!inner_children.is_empty()).then_some(inner_children);
            inner_children = vec![self.root.push(c)];
        } else if needs_sr {
            let mut c = empty_node(Some(format!("{base}.center")));
            set_trs(&mut c, DVec3::ZERO, sr.inverse(), DVec3::ONE);
            c.children = (!inner_children.is_empty()).then_some(inner_children);
            inner_children = vec![self.root.push(c)];
        }
        if needs_sr {
            let mut so = empty_node(Some(format!("{base}.scaleOrientation")));
            set_trs(&mut so, DVec3::ZERO, sr, t.scale);
            so.children = (!inner_children.is_empty()).then_some(inner_children);
            inner_children = vec![self.root.push(so)];
        }
        let mut outer = empty_node(name);
        let scale = if needs_sr { DVec3::ONE } else { t.scale };
        set_trs(&mut outer, t.translation + t.center, r, scale);
        outer.children = (!inner_children.is_empty()).then_some(inner_children);
        self.root.push(outer)
    }
}

fn floats(v: &[f32]) -> json::Value {
    json::Value::Array(
        v.iter()
            .map(|&x| {
                serde_json::Number::from_f64(f64::from(x))
                    .map_or(json::Value::Null, json::Value::Number)
            })
            .collect(),
    )
}

fn min_max(it: impl Iterator<Item = [f32; 3]>) -> (Vec<f32>, Vec<f32>) {
    let mut lo = [f32::INFINITY; 3];
    let mut hi = [f32::NEG_INFINITY; 3];
    for p in it {
        for c in 0..3 {
            lo[c] = lo[c].min(p[c]);
            hi[c] = hi[c].max(p[c]);
        }
    }
    if lo[0] > hi[0] {
        return (vec![0.0; 3], vec![0.0; 3]);
    }
    (lo.to_vec(), hi.to_vec())
}

/// A mesh as glTF vertices: one per distinct (position, texture coordinate, normal).
struct Expanded {
    positions: Vec<[f32; 3]>,
    normals: Vec<[f32; 3]>,
    uvs: Option<Vec<[f32; 2]>>,
    indices: Vec<u32>,
    /// For each source vertex, its written copies.
    copies: Vec<Vec<u32>>,
    /// For each written vertex, its source vertex.
    source: Vec<u32>,
}

/// The attribute indices of one triangle corner: position, texture coordinate, written normal.
type CornerKey = (u32, Option<u32>, Option<u32>);

fn expand(mesh: &Mesh) -> Expanded {
    let np = mesh.positions.len();
    // Triangles whose corners exist; the front ends' triangulation, else our own.
    let (tris, owner) =
        if mesh.triangles.len() == mesh.triangle_polygon.len() && !mesh.triangles.is_empty() {
            (mesh.triangles.clone(), mesh.triangle_polygon.clone())
        } else {
            fdt_scene::triangulate::triangulate(&mesh.positions, &mesh.polygons)
        };
    let tris: Vec<([u32; 3], u32)> = tris
        .into_iter()
        .zip(owner)
        .filter(|(t, _)| t.iter().all(|&i| (i as usize) < np))
        .collect();

    // Per-corner attribute lookups, by the corner's place in its polygon.
    let corner_in = |p: u32, v: u32| -> Option<(usize, usize)> {
        let p = p as usize;
        if p >= mesh.polygons.len() {
            return None;
        }
        let poly = mesh.polygons.polygon(p);
        poly.iter().position(|&x| x == v).map(|k| (p, k))
    };
    let tex_of = |p: u32, v: u32| -> Option<u32> {
        let i = match &mesh.tex_coord_index {
            None => v,
            Some(tci) => {
                let (p, k) = corner_in(p, v)?;
                if p >= tci.len() {
                    return None;
                }
                *tci.polygon(p).get(k)?
            }
        };
        ((i as usize) < mesh.tex_coords.len()).then_some(i)
    };
    let nor_of = |p: u32, v: u32| -> Option<u32> {
        let i = if mesh.normal_per_vertex {
            match &mesh.normal_index {
                None => v,
                Some(ni) => {
                    let (p, k) = corner_in(p, v)?;
                    if p >= ni.len() {
                        return None;
                    }
                    *ni.polygon(p).get(k)?
                }
            }
        } else {
            match &mesh.normal_index {
                None => p,
                Some(ni) => *ni.indices.get(p as usize)?,
            }
        };
        let n = mesh.normals.get(i as usize)?;
        (n.length() > 1e-12 && n.is_finite()).then_some(i)
    };
    let use_tex = !mesh.tex_coords.is_empty()
        && tris
            .iter()
            .all(|(t, p)| t.iter().all(|&v| tex_of(*p, v).is_some()));
    let use_nor = !mesh.normals.is_empty()
        && tris
            .iter()
            .all(|(t, p)| t.iter().all(|&v| nor_of(*p, v).is_some()));

    // Computed normals: area-weighted, in the written winding.
    let computed: Vec<DVec3> = if use_nor {
        Vec::new()
    } else {
        let mut acc = vec![DVec3::ZERO; np];
        for (t, _) in &tris {
            let [a, b, c] = t.map(|i| mesh.positions[i as usize]);
            let mut n = (b - a).cross(c - a);
            if !mesh.ccw {
                n = -n;
            }
            for &i in t {
                acc[i as usize] += n;
            }
        }
        acc.into_iter()
            .map(|n| n.try_normalize().unwrap_or(DVec3::Z))
            .collect()
    };

    let mut map: HashMap<CornerKey, u32> = HashMap::new();
    let mut out = Expanded {
        positions: Vec::new(),
        normals: Vec::new(),
        uvs: use_tex.then(Vec::new),
        indices: Vec::with_capacity(tris.len() * 3),
        copies: vec![Vec::new(); np],
        source: Vec::new(),
    };
    for (t, p) in &tris {
        // glTF's front faces are counter-clockwise.
        let order = if mesh.ccw {
            [t[0], t[1], t[2]]
        } else {
            [t[0], t[2], t[1]]
        };
        for v in order {
            let key = (
                v,
                if use_tex { tex_of(*p, v) } else { None },
                if use_nor { nor_of(*p, v) } else { None },
            );
            let next = out.positions.len() as u32;
            let idx = *map.entry(key).or_insert_with(|| {
                out.positions.push(vec3(mesh.positions[v as usize]));
                let n = match key.2 {
                    Some(ni) => mesh.normals[ni as usize].normalize(),
                    None => computed[v as usize],
                };
                out.normals.push(vec3(n));
                if let (Some(uvs), Some(ti)) = (out.uvs.as_mut(), key.1) {
                    let tc = mesh.tex_coords[ti as usize];
                    uvs.push([tc.x as f32, (1.0 - tc.y) as f32]);
                }
                out.copies[v as usize].push(next);
                out.source.push(v);
                next
            });
            out.indices.push(idx);
        }
    }
    out
}

/// Standard base64 (RFC 4648, with padding) for the `data:` URI.
fn base64(data: &[u8]) -> String {
    use base64::Engine as _;
    base64::engine::general_purpose::STANDARD.encode(data)
}
