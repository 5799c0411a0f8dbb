//! Reads the FaceDefTables back from a glTF file that fdt-build wrote ([`crate::gltf_out`]).
//!
//! glTF stores a table as morph targets: target `k` of a FaceDefMesh holds the offsets
//! `(I_{k+1} − I_k)·D_k` of the table's vertices, on the written copies of each vertex. The
//! writer records what a reader needs to undo that: `extras.fdtIntervals` names each target's
//! `[fapID, highLevelSelect, I_k, I_k+1]`, the `_FDT_VERTEX` attribute maps each written vertex
//! to its vertex in the source mesh, and the root's `extras.faceDefTransforms` keeps the
//! FaceDefTransforms. From these the reader rebuilds:
//!
//! - one FaceDefMesh per run of consecutive targets of one `(fapID, highLevelSelect)` whose
//!   intervals join (`I_{k+1}` of one is `I_k` of the next), target = the glTF mesh's name;
//! - its vertices: every source vertex that some interval moves, in increasing order, with
//!   `D_k` = offset / interval width (rounded once to `f32`, so a displacement reads back within
//!   one unit in the last place of the written one);
//! - the tables sorted by `(fapID, highLevelSelect)`, meshes in glTF mesh order, transforms in
//!   written order.
//!
//! What glTF cannot carry is normalised away: a table vertex that moves in no interval, or that
//! no triangle uses (glTF writes only used vertices), is not read back, and a vertex listed twice
//! in one FaceDefMesh reads back once with the sum of its displacements. Evaluating the read
//! tables gives the same deformation as evaluating the written ones.
//!
//! Every count, offset and index comes from the file and is checked; a malformed file is an
//! error, never a panic.
//!
//! ```
//! use fdt_table::{FaceDefMesh, FaceDefTables, FapTable};
//! let scene = fdt_scene::Scene::default();
//! let glb = fdt_formats::gltf_out::write_glb(&scene, &FaceDefTables::default()).unwrap();
//! assert_eq!(fdt_formats::gltf_tables::read_tables(&glb).unwrap(), FaceDefTables::default());
//! ```

use crate::gltf_out::SOURCE_VERTEX_ATTRIBUTE;
use fdt_table::{FaceDefMesh, FaceDefTables, FaceDefTransform, FapTable, TransformField};
use gltf::accessor::{DataType, Dimensions};
use serde::Deserialize;
use std::collections::BTreeMap;

/// Why the tables of a glTF file could not be read.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum GltfTablesError {
    /// The bytes are not a glTF document the `gltf` crate accepts, or a buffer is missing.
    #[error("not a readable glTF file: {0}")]
    Gltf(String),
    /// A mesh has morph targets but no `extras.fdtIntervals`: not written by fdt-build.
    #[error(
        "mesh `{0}` has morph targets but no extras.fdtIntervals: the file was not written by fdt-build, so its morph targets are not FaceDefTables"
    )]
    NotFdt(String),
    /// The file claims to hold tables but something in it is inconsistent.
    #[error("mesh `{mesh}`: {reason}")]
    Invalid {
        /// The glTF mesh (or `root` for the transforms).
        mesh: String,
        /// What is wrong.
        reason: String,
    },
}

#[derive(Deserialize)]
struct MeshExtras {
    #[serde(rename = "fdtIntervals")]
    fdt_intervals: Option<Vec<[i64; 4]>>,
}

#[derive(Deserialize)]
struct RootExtras {
    #[serde(rename = "faceDefTransforms", default)]
    face_def_transforms: Vec<TransformEntry>,
}

#[derive(Deserialize)]
struct TransformEntry {
    fap: u8,
    #[serde(rename = "highLevelSelect")]
    high_level_select: u8,
    target: String,
    field: TransformField,
    rotation: [f32; 4],
    scale: [f32; 3],
    translation: [f32; 3],
}

/// Reads the tables of a `.glb` or `.gltf` (embedded buffers only) written by fdt-build.
///
/// A glTF with no morph targets and no transforms reads as empty tables; one whose morph
/// targets were not written by fdt-build is [`GltfTablesError::NotFdt`].
pub fn read_tables(bytes: &[u8]) -> Result<FaceDefTables, GltfTablesError> {
    read(bytes, Numbering::Source)
}

/// [`read_tables`] with each table vertex given as the glTF vertices written for it (a source
/// vertex that the writer copied at a texture seam becomes every one of its copies, each with
/// its displacements): the numbering the scene front end ([`fdt_scene::gltf_in`]) reads from
/// the same file, so that the file alone can be animated.
pub fn read_tables_by_written_vertex(bytes: &[u8]) -> Result<FaceDefTables, GltfTablesError> {
    read(bytes, Numbering::Written)
}

/// Who wrote a glTF and what it calls its model: `asset.generator` and the default scene's
/// name (fdt-build writes its version and the model's name there). `None` if the bytes are
/// not a readable glTF.
pub fn written_by(bytes: &[u8]) -> Option<(Option<String>, Option<String>)> {
    if fdt_scene::gltf_in::gltf_crate_hazard(bytes).is_some() {
        return None;
    }
    let g = gltf::Gltf::from_slice(bytes).ok()?;
    let generator = g.document.as_json().asset.generator.clone();
    let name = g
        .document
        .default_scene()
        .and_then(|sc| sc.name().map(str::to_string));
    Some((generator, name))
}

/// Which vertex numbers the read tables use.
#[derive(Clone, Copy, PartialEq)]
enum Numbering {
    /// The source mesh's (the `_FDT_VERTEX` attribute's values).
    Source,
    /// The glTF primitive's.
    Written,
}

fn read(bytes: &[u8], numbering: Numbering) -> Result<FaceDefTables, GltfTablesError> {
    if let Some(hazard) = fdt_scene::gltf_in::gltf_crate_hazard(bytes) {
        return Err(GltfTablesError::Gltf(hazard));
    }
    let g = gltf::Gltf::from_slice(bytes).map_err(|e| GltfTablesError::Gltf(e.to_string()))?;
    let doc = g.document;
    let buffers = gltf::import_buffers(&doc, None, g.blob)
        .map_err(|e| GltfTablesError::Gltf(format!("a buffer could not be loaded: {e}")))?;
    let data: Vec<&[u8]> = buffers.iter().map(|b| &b.0[..]).collect();

    let mut tables: BTreeMap<(u8, u8), FapTable> = BTreeMap::new();
    for mesh in doc.meshes() {
        let name = mesh
            .name()
            .map_or_else(|| format!("mesh#{}", mesh.index()), str::to_string);
        for m in read_mesh(&mesh, &name, &data, numbering)? {
            table(&mut tables, m.0, m.1).meshes.push(m.2);
        }
    }
    if let Some(raw) = doc.as_json().extras.as_ref() {
        let root: RootExtras =
            serde_json::from_str(raw.get()).map_err(|e| GltfTablesError::Invalid {
                mesh: "root".into(),
                reason: format!("extras.faceDefTransforms: {e}"),
            })?;
        for t in root.face_def_transforms {
            check_key(t.fap, t.high_level_select, "root")?;
            table(&mut tables, t.fap, t.high_level_select)
                .transforms
                .push(FaceDefTransform {
                    target: t.target,
                    field: t.field,
                    rotation: t.rotation,
                    scale: t.scale,
                    translation: t.translation,
                });
        }
    }
    Ok(FaceDefTables {
        tables: tables.into_values().collect(),
    })
}

fn table(tables: &mut BTreeMap<(u8, u8), FapTable>, fap: u8, select: u8) -> &mut FapTable {
    tables.entry((fap, select)).or_insert_with(|| FapTable {
        fap_id: fap,
        high_level_select: select,
        meshes: Vec::new(),
        transforms: Vec::new(),
    })
}

fn check_key(fap: u8, select: u8, mesh: &str) -> Result<(), GltfTablesError> {
    if (1..=68).contains(&fap) && select >= 1 {
        Ok(())
    } else {
        Err(GltfTablesError::Invalid {
            mesh: mesh.to_string(),
            reason: format!("fapID {fap} / highLevelSelect {select} is not a FAP table"),
        })
    }
}

/// The FaceDefMeshes of one glTF mesh, with their `(fapID, highLevelSelect)`.
fn read_mesh(
    mesh: &gltf::Mesh,
    name: &str,
    data: &[&[u8]],
    numbering: Numbering,
) -> Result<Vec<(u8, u8, FaceDefMesh)>, GltfTablesError> {
    let bad = |reason: String| GltfTablesError::Invalid {
        mesh: name.to_string(),
        reason,
    };
    let Some(p) = mesh
        .primitives()
        .find(|p| p.morph_targets().next().is_some())
    else {
        return Ok(Vec::new());
    };
    let intervals = mesh
        .extras()
        .as_ref()
        .and_then(|raw| serde_json::from_str::<MeshExtras>(raw.get()).ok())
        .and_then(|e| e.fdt_intervals)
        .ok_or_else(|| GltfTablesError::NotFdt(name.to_string()))?;
    let targets: Vec<gltf::mesh::MorphTarget> = p.morph_targets().collect();
    if intervals.len() != targets.len() {
        return Err(bad(format!(
            "{} morph targets but {} entries in extras.fdtIntervals",
            targets.len(),
            intervals.len()
        )));
    }
    let source_acc = p
        .get(&gltf::Semantic::Extras(SOURCE_VERTEX_ATTRIBUTE.to_string()))
        .ok_or_else(|| bad(format!("no _{SOURCE_VERTEX_ATTRIBUTE} attribute")))?;
    let source: Vec<u32> = read_dense(&source_acc, Dimensions::Scalar, data)
        .map_err(&bad)?
        .into_iter()
        .map(|x| {
            (x >= 0.0 && x < crate::gltf_out::MAX_SOURCE_VERTICES as f32 && x.fract() == 0.0)
                .then_some(x as u32)
                .ok_or_else(|| {
                    bad(format!(
                        "_{SOURCE_VERTEX_ATTRIBUTE} value {x} is not a vertex number"
                    ))
                })
        })
        .collect::<Result<_, _>>()?;

    let mut out: Vec<(u8, u8, FaceDefMesh)> = Vec::new();
    let mut cur: Option<Run> = None;
    for (k, (t, iv)) in targets.iter().zip(&intervals).enumerate() {
        let [fap, select, lo, hi] = *iv;
        let (Ok(fap), Ok(select), Ok(lo), Ok(hi)) = (
            u8::try_from(fap),
            u8::try_from(select),
            i32::try_from(lo),
            i32::try_from(hi),
        ) else {
            return Err(bad(format!(
                "extras.fdtIntervals[{k}] = {iv:?} is out of range"
            )));
        };
        check_key(fap, select, name)?;
        if lo >= hi {
            return Err(bad(format!(
                "extras.fdtIntervals[{k}]: interval [{lo}, {hi}] is empty"
            )));
        }
        let acc = t
            .positions()
            .ok_or_else(|| bad(format!("morph target {k} has no POSITION")))?;
        let offsets =
            read_target(&acc, &source, data).map_err(|e| bad(format!("morph target {k}: {e}")))?;
        let joins = cur
            .as_ref()
            .is_some_and(|(key, b, _)| *key == (fap, select) && b.last() == Some(&lo));
        if joins {
            if let Some((_, b, o)) = cur.as_mut() {
                b.push(hi);
                o.push(offsets);
            }
        } else {
            if let Some(done) = cur.take() {
                out.push(finish(done).map_err(&bad)?);
            }
            cur = Some(((fap, select), vec![lo, hi], vec![offsets]));
        }
    }
    if let Some(done) = cur.take() {
        out.push(finish(done).map_err(&bad)?);
    }
    for m in &mut out {
        m.2.target = name.to_string();
        if numbering == Numbering::Written {
            to_written(&mut m.2, &source);
        }
    }
    Ok(out)
}

/// Renumbers a FaceDefMesh read by source vertex to the written vertices: each written vertex
/// takes its source vertex's displacements, in written order.
fn to_written(m: &mut FaceDefMesh, source: &[u32]) {
    let n = m.borders.len().saturating_sub(1);
    let row: BTreeMap<u32, usize> = m.indices.iter().enumerate().map(|(i, &v)| (v, i)).collect();
    let mut indices = Vec::new();
    let mut displacements = Vec::new();
    for (w, s) in source.iter().enumerate() {
        if let Some(&r) = row.get(s) {
            indices.push(w as u32);
            displacements.extend_from_slice(&m.displacements[r * n..(r + 1) * n]);
        }
    }
    m.indices = indices;
    m.displacements = displacements;
}

/// A FaceDefMesh being read: its `(fapID, highLevelSelect)`, borders, and per interval the
/// offsets by source vertex.
type Run = ((u8, u8), Vec<i32>, Vec<BTreeMap<u32, [f32; 3]>>);

/// Divides a run's offsets by the interval widths.
fn finish((key, borders, offsets): Run) -> Result<(u8, u8, FaceDefMesh), String> {
    if borders.iter().filter(|&&b| b == 0).count() != 1 {
        return Err(format!(
            "FAP {} table's borders {borders:?} do not contain 0 exactly once",
            key.0
        ));
    }
    let mut vertices: Vec<u32> = offsets.iter().flat_map(|o| o.keys().copied()).collect();
    vertices.sort_unstable();
    vertices.dedup();
    let n = offsets.len();
    let mut displacements = Vec::with_capacity(vertices.len() * n);
    for v in &vertices {
        for (k, o) in offsets.iter().enumerate() {
            let width = f64::from(borders[k + 1]) - f64::from(borders[k]);
            let d = o.get(v).copied().unwrap_or([0.0; 3]);
            displacements.push(d.map(|c| (f64::from(c) / width) as f32));
        }
    }
    Ok((
        key.0,
        key.1,
        FaceDefMesh {
            target: String::new(),
            borders,
            indices: vertices,
            displacements,
        },
    ))
}

/// A morph target's nonzero offsets by source vertex (copies of a vertex must agree).
fn read_target(
    acc: &gltf::Accessor,
    source: &[u32],
    data: &[&[u8]],
) -> Result<BTreeMap<u32, [f32; 3]>, String> {
    if acc.dimensions() != Dimensions::Vec3 || acc.data_type() != DataType::F32 {
        return Err("POSITION offsets are not VEC3 of FLOAT".into());
    }
    if acc.count() != source.len() {
        return Err(format!(
            "{} offsets for {} vertices",
            acc.count(),
            source.len()
        ));
    }
    let mut entries: Vec<(usize, [f32; 3])> = Vec::new();
    if acc.view().is_some() {
        let dense = read_dense(acc, Dimensions::Vec3, data)?;
        entries.extend(
            dense
                .chunks_exact(3)
                .enumerate()
                .map(|(i, c)| (i, [c[0], c[1], c[2]])),
        );
    }
    if let Some(sp) = acc.sparse() {
        let idx = sp.indices();
        let size = match idx.index_type() {
            gltf::accessor::sparse::IndexType::U8 => 1,
            gltf::accessor::sparse::IndexType::U16 => 2,
            gltf::accessor::sparse::IndexType::U32 => 4,
        };
        let ib = view_bytes(&idx.view(), idx.offset(), sp.count(), size, size, data)?;
        let vals = sp.values();
        let vb = view_bytes(&vals.view(), vals.offset(), sp.count(), 12, 12, data)?;
        for (i, v) in ib.chunks_exact(size).zip(vb.chunks_exact(12)) {
            let mut le = [0u8; 4];
            le[..size].copy_from_slice(i);
            let at = u32::from_le_bytes(le) as usize;
            if at >= source.len() {
                return Err(format!(
                    "sparse index {at} is past the {} vertices",
                    source.len()
                ));
            }
            let f = |o: usize| f32::from_le_bytes([v[o], v[o + 1], v[o + 2], v[o + 3]]);
            entries.push((at, [f(0), f(4), f(8)]));
        }
    }
    let mut out: BTreeMap<u32, [f32; 3]> = BTreeMap::new();
    // Later entries replace earlier ones (sparse values override the dense data).
    let mut last: BTreeMap<usize, [f32; 3]> = BTreeMap::new();
    for (i, d) in entries {
        last.insert(i, d);
    }
    for (i, d) in last {
        if !d.iter().all(|c| c.is_finite()) {
            return Err(format!("vertex {i} has an offset that is not finite"));
        }
        if d == [0.0; 3] {
            continue;
        }
        let src = source[i];
        match out.get(&src) {
            Some(prev) if *prev != d => {
                return Err(format!(
                    "the copies of source vertex {src} have different offsets"
                ));
            }
            _ => {
                out.insert(src, d);
            }
        }
    }
    Ok(out)
}

/// A dense FLOAT accessor of `dims` as a flat list.
fn read_dense(acc: &gltf::Accessor, dims: Dimensions, data: &[&[u8]]) -> Result<Vec<f32>, String> {
    if acc.dimensions() != dims || acc.data_type() != DataType::F32 {
        return Err(format!("accessor {} is not {dims:?} of FLOAT", acc.index()));
    }
    let Some(view) = acc.view() else {
        return Err(format!("accessor {} has no data", acc.index()));
    };
    let elem = dims.multiplicity() * 4;
    let stride = view.stride().unwrap_or(elem);
    let bytes = view_bytes(&view, acc.offset(), acc.count(), elem, stride, data)?;
    let mut out = Vec::with_capacity(acc.count() * dims.multiplicity());
    for i in 0..acc.count() {
        let e = &bytes[i * stride..i * stride + elem];
        out.extend(
            e.chunks_exact(4)
                .map(|c| f32::from_le_bytes([c[0], c[1], c[2], c[3]])),
        );
    }
    Ok(out)
}

/// The bytes of `count` elements of `elem` bytes, `stride` apart, from `offset` in a view,
/// checked against the view and its buffer.
fn view_bytes<'a>(
    view: &gltf::buffer::View,
    offset: usize,
    count: usize,
    elem: usize,
    stride: usize,
    data: &[&'a [u8]],
) -> Result<&'a [u8], String> {
    let buf = data
        .get(view.buffer().index())
        .ok_or_else(|| format!("buffer {} is missing", view.buffer().index()))?;
    let need = match count {
        0 => 0,
        n => (n - 1)
            .checked_mul(stride)
            .and_then(|x| x.checked_add(elem))
            .ok_or("the accessor is too large")?,
    };
    let start = view
        .offset()
        .checked_add(offset)
        .ok_or("the accessor offset is too large")?;
    let end = start.checked_add(need).ok_or("the accessor is too large")?;
    if offset.checked_add(need).is_none_or(|x| x > view.length()) || end > buf.len() {
        return Err(format!(
            "buffer view {} is too short for its accessor",
            view.index()
        ));
    }
    Ok(&buf[start..end])
}
