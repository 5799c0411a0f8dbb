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

    // Pass 1: names and sizes, so that pass 2 writes every byte once, in place.
    let mut strings = Strings::default();
    let model = strings.id(meta.model_name)?;
    let tool = strings.id(meta.tool_version)?;
    let (mut n_meshes, mut n_xfrms) = (0usize, 0usize);
    let (mut n_borders, mut n_indices, mut n_disp) = (0usize, 0usize, 0usize);
    for t in &tables.tables {
        for m in &t.meshes {
            strings.id(&m.target)?;
            n_borders += m.borders.len();
            n_indices += m.indices.len();
            n_disp += m.displacements.len();
        }
        for x in &t.transforms {
            strings.id(&x.target)?;
        }
        n_meshes += t.meshes.len();
        n_xfrms += t.transforms.len();
    }
    for (name, _) in meta.vertex_counts {
        strings.id(name)?;
    }
    // Every count and element offset is a u32 in the file.
    for (what, n) in [
        ("tables", tables.tables.len()),
        ("meshes", n_meshes),
        ("transforms", n_xfrms),
        ("interval borders", n_borders),
        ("coordinate indices", n_indices),
        ("displacements", n_disp),
        ("vertex counts", meta.vertex_counts.len()),
    ] {
        to_u32(n, what)?;
    }
    let strs = strings.encode()?;

    let mut layout = vec![
        (kind::STRS, FLAG_REQUIRED, strs.len()),
        (kind::META, FLAG_REQUIRED, 8),
        (
            kind::TABL,
            FLAG_REQUIRED,
            8 + TABL_RECORD * tables.tables.len(),
        ),
        (kind::MESH, FLAG_REQUIRED, 8 + MESH_RECORD * n_meshes),
        (kind::XFRM, FLAG_REQUIRED, 8 + XFRM_RECORD * n_xfrms),
        (kind::BRDR, FLAG_REQUIRED, 4 * n_borders),
        (kind::INDX, FLAG_REQUIRED, 4 * n_indices),
        (kind::DISP, FLAG_REQUIRED, 12 * n_disp),
    ];
    if !meta.vertex_counts.is_empty() {
        layout.push((kind::NVTX, 0, 8 + NVTX_RECORD * meta.vertex_counts.len()));
    }
    let table_end = HEADER_SIZE + SECTION_ENTRY_SIZE * layout.len();
    let mut ranges = Vec::with_capacity(layout.len());
    let mut at = align(table_end);
    for &(_, _, len) in &layout {
        ranges.push(at..at + len);
        at = align(at + len);
    }
    let mut out = vec![0u8; at];

    // Pass 2: the sections.
    let r = |i: usize| ranges[i].clone();
    Put::new(&mut out[r(0)]).bytes(&strs);
    Put::new(&mut out[r(1)]).u32(model).u32(tool);
    {
        let mut tabl = Put::new(&mut out[r(2)]);
        tabl.u32(tables.tables.len() as u32).u32(TABL_RECORD as u32);
        let (mut mesh_i, mut xfrm_i) = (0u32, 0u32);
        for t in &tables.tables {
            tabl.bytes(&[t.fap_id, t.high_level_select, 0, 0])
                .u32(mesh_i)
                .u32(t.meshes.len() as u32)
                .u32(xfrm_i)
                .u32(t.transforms.len() as u32)
                .u32(0);
            mesh_i += t.meshes.len() as u32;
            xfrm_i += t.transforms.len() as u32;
        }
    }
    {
        let mut mesh = Put::new(&mut out[r(3)]);
        mesh.u32(n_meshes as u32).u32(MESH_RECORD as u32);
        let (mut b, mut x, mut d) = (0u32, 0u32, 0u32);
        for m in tables.tables.iter().flat_map(|t| &t.meshes) {
            let (nb, nx, nd) = (
                m.borders.len() as u32,
                m.indices.len() as u32,
                m.displacements.len() as u32,
            );
            mesh.u32(strings.get(&m.target))
                .u32(b)
                .u32(nb)
                .u32(x)
                .u32(nx)
                .u32(d)
                .u32(nd)
                .u32(0);
            (b, x, d) = (b + nb, x + nx, d + nd);
        }
    }
    {
        let mut xfrm = Put::new(&mut out[r(4)]);
        xfrm.u32(n_xfrms as u32).u32(XFRM_RECORD as u32);
        for x in tables.tables.iter().flat_map(|t| &t.transforms) {
            xfrm.u32(strings.get(&x.target)).u32(match x.field {
                TransformField::Rotation => 1,
                TransformField::Scale => 2,
                TransformField::Translation => 3,
            });
            for c in x.rotation.iter().chain(&x.scale).chain(&x.translation) {
                xfrm.u32(c.to_bits());
            }
        }
    }
    // The arrays, mesh by mesh (plain slices keep these loops simple stores).
    let (mut b, mut x, mut d) = (r(5).start, r(6).start, r(7).start);
    for m in tables.tables.iter().flat_map(|t| &t.meshes) {
        let dst = &mut out[b..b + 4 * m.borders.len()];
        for (slot, v) in dst.chunks_exact_mut(4).zip(&m.borders) {
            slot.copy_from_slice(&v.to_le_bytes());
        }
        let dst = &mut out[x..x + 4 * m.indices.len()];
        for (slot, v) in dst.chunks_exact_mut(4).zip(&m.indices) {
            slot.copy_from_slice(&v.to_le_bytes());
        }
        let dst = &mut out[d..d + 12 * m.displacements.len()];
        for (slot, v) in dst.chunks_exact_mut(12).zip(&m.displacements) {
            slot[0..4].copy_from_slice(&v[0].to_le_bytes());
            slot[4..8].copy_from_slice(&v[1].to_le_bytes());
            slot[8..12].copy_from_slice(&v[2].to_le_bytes());
        }
        b += 4 * m.borders.len();
        x += 4 * m.indices.len();
        d += 12 * m.displacements.len();
    }
    if !meta.vertex_counts.is_empty() {
        let mut nvtx = Put::new(&mut out[r(8)]);
        nvtx.u32(meta.vertex_counts.len() as u32)
            .u32(NVTX_RECORD as u32);
        for (name, count) in meta.vertex_counts {
            nvtx.u32(strings.get(name)).u32(*count);
        }
    }

    // The section table, then the header that covers it.
    for (i, (&(k, flags, len), r)) in layout.iter().zip(&ranges).enumerate() {
        let crc = crc32fast::hash(&out[r.clone()]);
        let e = HEADER_SIZE + i * SECTION_ENTRY_SIZE;
        Put::new(&mut out[e..e + SECTION_ENTRY_SIZE])
            .bytes(&k)
            .u32(flags)
            .u64(r.start as u64)
            .u64(len as u64)
            .u32(crc)
            .u32(0);
    }
    let table_crc = crc32fast::hash(&out[HEADER_SIZE..table_end]);
    let file_size = out.len() as u64;
    let mut h = Put::new(&mut out[..HEADER_SIZE]);
    h.bytes(&MAGIC)
        .u16(VERSION_MAJOR)
        .u16(VERSION_MINOR)
        .u32(HEADER_SIZE as u32)
        .u64(file_size)
        .u32(layout.len() as u32)
        .u32(table_crc)
        .bytes(&meta.input_hash);
    let header_crc = crc32fast::hash(&out[..HEADER_SIZE - 4]);
    out[HEADER_SIZE - 4..HEADER_SIZE].copy_from_slice(&header_crc.to_le_bytes());
    Ok(out)
}

/// Writes little-endian values into a slice sized beforehand (pass 1 computed every size).
struct Put<'a> {
    buf: &'a mut [u8],
    at: usize,
}

impl<'a> Put<'a> {
    fn new(buf: &'a mut [u8]) -> Put<'a> {
        Put { buf, at: 0 }
    }

    fn bytes(&mut self, b: &[u8]) -> &mut Put<'a> {
        self.buf[self.at..self.at + b.len()].copy_from_slice(b);
        self.at += b.len();
        self
    }

    fn u16(&mut self, v: u16) -> &mut Put<'a> {
        self.bytes(&v.to_le_bytes())
    }

    fn u32(&mut self, v: u32) -> &mut Put<'a> {
        self.bytes(&v.to_le_bytes())
    }

    fn u64(&mut self, v: u64) -> &mut Put<'a> {
        self.bytes(&v.to_le_bytes())
    }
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

    /// The id of a string that pass 1 registered.
    fn get(&self, s: &str) -> u32 {
        self.ids.get(s).copied().unwrap_or(0)
    }

    fn encode(&self) -> Result<Vec<u8>, FdtError> {
        let mut out = Vec::new();
        out.extend_from_slice(&to_u32(self.list.len(), "strings")?.to_le_bytes());
        let mut at = 0usize;
        for s in &self.list {
            out.extend_from_slice(&to_u32(at, "string bytes")?.to_le_bytes());
            out.extend_from_slice(&to_u32(s.len(), "string bytes")?.to_le_bytes());
            at += s.len();
        }
        to_u32(at, "string bytes")?;
        for s in &self.list {
            out.extend_from_slice(s.as_bytes());
        }
        Ok(out)
    }
}

fn to_u32(n: usize, what: &str) -> Result<u32, FdtError> {
    u32::try_from(n).map_err(|_| {
        FdtError::Unwritable(format!("{n} {what} do not fit the format's 32-bit counts"))
    })
}

fn align(n: usize) -> usize {
    n.div_ceil(ALIGN) * ALIGN
}
