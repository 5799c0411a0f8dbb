//! The `.fdt` writer.

use std::collections::BTreeMap;

use super::{
    ALIGN, FLAG_REQUIRED, FdtError, FdtMeta, HEADER_SIZE, MAGIC, SECTION_ENTRY_SIZE, VERSION_MAJOR,
    VERSION_MINOR, kind,
};
use crate::ir::{FaceDefTables, TransformField};

/// Record sizes of version 1 (each directory section starts with `count, record_size`).
pub(super) const TABL_RECORD: usize = 24;
pub(super) const MESH_RECORD: usize = 32;
pub(super) const XFRM_RECORD: usize = 48;
pub(super) const NVTX_RECORD: usize = 8;

/// Serialises `tables` and `meta` to the bytes of a `.fdt` file (format in `docs/fdt-format.md`).
///
/// The tables are validated first ([`FaceDefTables::validate`]); so are the vertex counts of
/// `meta`. The output depends only on the arguments: writing twice gives the same bytes.
pub fn write_fdt(tables: &FaceDefTables, meta: &FdtMeta<'_>) -> Result<Vec<u8>, FdtError> {
    tables.validate()?;
    check_vertex_counts(tables, meta)?;

    let mut strings = Strings::default();
    let model = strings.id(meta.model_name)?;
    let tool = strings.id(meta.tool_version)?;

    let mut meta_sec = Vec::with_capacity(8);
    put_u32(&mut meta_sec, model);
    put_u32(&mut meta_sec, tool);

    let mesh_count: usize = tables.tables.iter().map(|t| t.meshes.len()).sum();
    let xfrm_count: usize = tables.tables.iter().map(|t| t.transforms.len()).sum();
    let (mut n_borders, mut n_indices, mut n_disp) = (0usize, 0usize, 0usize);
    for m in tables.tables.iter().flat_map(|t| &t.meshes) {
        n_borders += m.borders.len();
        n_indices += m.indices.len();
        n_disp += m.displacements.len();
    }
    // Every count and element offset is a u32 in the file.
    for (what, n) in [
        ("tables", tables.tables.len()),
        ("meshes", mesh_count),
        ("transforms", xfrm_count),
        ("interval borders", n_borders),
        ("coordinate indices", n_indices),
        ("displacements", n_disp),
    ] {
        to_u32(n, what)?;
    }

    let mut tabl = directory(tables.tables.len(), TABL_RECORD);
    let mut mesh = directory(mesh_count, MESH_RECORD);
    let mut xfrm = directory(xfrm_count, XFRM_RECORD);
    let mut brdr = Vec::with_capacity(n_borders * 4);
    let mut indx = Vec::with_capacity(n_indices * 4);
    let mut disp = Vec::with_capacity(n_disp * 12);
    let (mut mesh_i, mut xfrm_i) = (0u32, 0u32);
    for t in &tables.tables {
        tabl.extend_from_slice(&[t.fap_id, t.high_level_select, 0, 0]);
        put_u32(&mut tabl, mesh_i);
        put_u32(&mut tabl, to_u32(t.meshes.len(), "meshes")?);
        put_u32(&mut tabl, xfrm_i);
        put_u32(&mut tabl, to_u32(t.transforms.len(), "transforms")?);
        put_u32(&mut tabl, 0);
        mesh_i += to_u32(t.meshes.len(), "meshes")?;
        xfrm_i += to_u32(t.transforms.len(), "transforms")?;
        for m in &t.meshes {
            put_u32(&mut mesh, strings.id(&m.target)?);
            put_u32(&mut mesh, to_u32(brdr.len() / 4, "interval borders")?);
            put_u32(&mut mesh, to_u32(m.borders.len(), "interval borders")?);
            put_u32(&mut mesh, to_u32(indx.len() / 4, "coordinate indices")?);
            put_u32(&mut mesh, to_u32(m.indices.len(), "coordinate indices")?);
            put_u32(&mut mesh, to_u32(disp.len() / 12, "displacements")?);
            put_u32(&mut mesh, to_u32(m.displacements.len(), "displacements")?);
            put_u32(&mut mesh, 0);
            for b in &m.borders {
                brdr.extend_from_slice(&b.to_le_bytes());
            }
            for i in &m.indices {
                indx.extend_from_slice(&i.to_le_bytes());
            }
            for d in &m.displacements {
                for c in d {
                    disp.extend_from_slice(&c.to_le_bytes());
                }
            }
        }
        for x in &t.transforms {
            put_u32(&mut xfrm, strings.id(&x.target)?);
            put_u32(
                &mut xfrm,
                match x.field {
                    TransformField::Rotation => 1,
                    TransformField::Scale => 2,
                    TransformField::Translation => 3,
                },
            );
            for c in x.rotation.iter().chain(&x.scale).chain(&x.translation) {
                xfrm.extend_from_slice(&c.to_le_bytes());
            }
        }
    }

    let nvtx = if meta.vertex_counts.is_empty() {
        None
    } else {
        let mut s = directory(meta.vertex_counts.len(), NVTX_RECORD);
        for (name, count) in meta.vertex_counts {
            put_u32(&mut s, strings.id(name)?);
            put_u32(&mut s, *count);
        }
        Some(s)
    };

    let mut sections: Vec<([u8; 4], u32, Vec<u8>)> = vec![
        (kind::STRS, FLAG_REQUIRED, strings.encode()?),
        (kind::META, FLAG_REQUIRED, meta_sec),
        (kind::TABL, FLAG_REQUIRED, tabl),
        (kind::MESH, FLAG_REQUIRED, mesh),
        (kind::XFRM, FLAG_REQUIRED, xfrm),
        (kind::BRDR, FLAG_REQUIRED, brdr),
        (kind::INDX, FLAG_REQUIRED, indx),
        (kind::DISP, FLAG_REQUIRED, disp),
    ];
    if let Some(s) = nvtx {
        sections.push((kind::NVTX, 0, s));
    }
    Ok(assemble(&sections, &meta.input_hash))
}

/// Lays out header, section table and 16-byte aligned sections.
fn assemble(sections: &[([u8; 4], u32, Vec<u8>)], input_hash: &[u8; 32]) -> Vec<u8> {
    let table_end = HEADER_SIZE + SECTION_ENTRY_SIZE * sections.len();
    let mut offsets = Vec::with_capacity(sections.len());
    let mut at = align(table_end);
    for (_, _, data) in sections {
        offsets.push(at);
        at = align(at + data.len());
    }
    let file_size = at;

    let mut out = Vec::with_capacity(file_size);
    out.resize(HEADER_SIZE, 0);
    for ((k, flags, data), &off) in sections.iter().zip(&offsets) {
        out.extend_from_slice(k);
        put_u32(&mut out, *flags);
        out.extend_from_slice(&(off as u64).to_le_bytes());
        out.extend_from_slice(&(data.len() as u64).to_le_bytes());
        put_u32(&mut out, crc32fast::hash(data));
        put_u32(&mut out, 0);
    }
    for ((_, _, data), &off) in sections.iter().zip(&offsets) {
        out.resize(off, 0);
        out.extend_from_slice(data);
    }
    out.resize(file_size, 0);

    let table_crc = crc32fast::hash(&out[HEADER_SIZE..table_end]);
    let mut h = Vec::with_capacity(HEADER_SIZE);
    h.extend_from_slice(&MAGIC);
    h.extend_from_slice(&VERSION_MAJOR.to_le_bytes());
    h.extend_from_slice(&VERSION_MINOR.to_le_bytes());
    put_u32(&mut h, HEADER_SIZE as u32);
    h.extend_from_slice(&(file_size as u64).to_le_bytes());
    put_u32(&mut h, sections.len() as u32);
    put_u32(&mut h, table_crc);
    h.extend_from_slice(input_hash);
    h.resize(HEADER_SIZE - 4, 0);
    let header_crc = crc32fast::hash(&h);
    put_u32(&mut h, header_crc);
    out[..HEADER_SIZE].copy_from_slice(&h);
    out
}

fn check_vertex_counts(tables: &FaceDefTables, meta: &FdtMeta<'_>) -> Result<(), FdtError> {
    let mut counts = BTreeMap::new();
    for &(name, count) in meta.vertex_counts {
        if counts.insert(name, count).is_some() {
            return Err(FdtError::Unwritable(format!(
                "target {name:?} is listed twice in the vertex counts"
            )));
        }
    }
    for (t, table) in tables.tables.iter().enumerate() {
        for m in &table.meshes {
            let Some(&count) = counts.get(m.target.as_str()) else {
                continue;
            };
            if let Some(&bad) = m.indices.iter().find(|&&i| i >= count) {
                return Err(FdtError::Unwritable(format!(
                    "table {t} (FAP {}) moves vertex {bad} of {:?}, which has only {count} vertices",
                    table.fap_id, m.target
                )));
            }
        }
    }
    Ok(())
}

/// The string table under construction: each distinct string once, in order of first use.
#[derive(Default)]
struct Strings<'a> {
    list: Vec<&'a str>,
    ids: BTreeMap<&'a str, u32>,
}

impl<'a> Strings<'a> {
    fn id(&mut self, s: &'a str) -> Result<u32, FdtError> {
        if let Some(&id) = self.ids.get(s) {
            return Ok(id);
        }
        let id = to_u32(self.list.len(), "strings")?;
        self.list.push(s);
        self.ids.insert(s, id);
        Ok(id)
    }

    fn encode(&self) -> Result<Vec<u8>, FdtError> {
        let mut out = Vec::new();
        put_u32(&mut out, to_u32(self.list.len(), "strings")?);
        let mut at = 0usize;
        for s in &self.list {
            put_u32(&mut out, to_u32(at, "string bytes")?);
            put_u32(&mut out, to_u32(s.len(), "string bytes")?);
            at += s.len();
        }
        to_u32(at, "string bytes")?;
        for s in &self.list {
            out.extend_from_slice(s.as_bytes());
        }
        Ok(out)
    }
}

fn directory(count: usize, record: usize) -> Vec<u8> {
    let mut v = Vec::with_capacity(8 + count * record);
    put_u32(&mut v, count as u32);
    put_u32(&mut v, record as u32);
    v
}

fn put_u32(v: &mut Vec<u8>, x: u32) {
    v.extend_from_slice(&x.to_le_bytes());
}

fn to_u32(n: usize, what: &str) -> Result<u32, FdtError> {
    u32::try_from(n).map_err(|_| {
        FdtError::Unwritable(format!("{n} {what} do not fit the format's 32-bit counts"))
    })
}

fn align(n: usize) -> usize {
    n.div_ceil(ALIGN) * ALIGN
}
