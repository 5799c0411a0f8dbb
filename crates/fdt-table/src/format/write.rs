//! The `.fdt` writer.

use std::collections::BTreeMap;
use std::io::{Seek, SeekFrom, Write};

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
pub(super) const PIVT_RECORD: usize = 32;

/// Serialises `tables` and `meta` to the bytes of a `.fdt` file (format in `docs/fdt-format.md`).
///
/// The tables are validated first ([`FaceDefTables::validate`]); so are the vertex counts of
/// `meta`. The output depends only on the arguments: writing twice gives the same bytes.
pub fn write_fdt(tables: &FaceDefTables, meta: &FdtMeta<'_>) -> Result<Vec<u8>, FdtError> {
    let mut out = std::io::Cursor::new(Vec::new());
    write_fdt_to(tables, meta, &mut out)?;
    Ok(out.into_inner())
}

/// [`write_fdt`] into a writer, section by section, so that the file is never held in memory
/// whole (a dense face's tables run to gigabytes): the same bytes [`write_fdt`] returns. The
/// writer is left at the end of the file, whose size is returned. It seeks back once, to put the
/// header and the section table (which carry the sections' checksums) at the start; nothing is
/// written when the tables are invalid.
pub fn write_fdt_to<W: Write + Seek>(
    tables: &FaceDefTables,
    meta: &FdtMeta<'_>,
    w: &mut W,
) -> Result<u64, FdtError> {
    tables.validate()?;
    check_vertex_counts(tables, meta)?;
    check_pivots(meta)?;
    let n_pivot_records: usize = meta.pivots.iter().map(|p| p.wraps.len()).sum();

    // Pass 1: names and sizes, so that pass 2 writes every byte once, in order.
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
    for p in meta.pivots {
        strings.id(&p.name)?;
        for w in &p.wraps {
            strings.id(w)?;
        }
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
        ("pivot records", n_pivot_records),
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
    if n_pivot_records > 0 {
        layout.push((kind::PIVT, 0, 8 + PIVT_RECORD * n_pivot_records));
    }
    let table_end = HEADER_SIZE + SECTION_ENTRY_SIZE * layout.len();
    let mut ranges = Vec::with_capacity(layout.len());
    let mut at = align(table_end);
    for &(_, _, len) in &layout {
        ranges.push(at..at + len);
        at = align(at + len);
    }
    let file_size = at;

    // Pass 2: the sections, in file order, each through a checksumming sink.
    let io = FdtError::from;
    let start = w.stream_position().map_err(io)?;
    let mut sink = Sink::new(w);
    let mut crcs = Vec::with_capacity(layout.len());
    let mut section = |sink: &mut Sink<'_, W>, i: usize, bytes: &[u8]| {
        sink.begin(ranges[i].start)?;
        sink.put(bytes)?;
        crcs.push(sink.finish());
        Ok::<(), std::io::Error>(())
    };
    section(&mut sink, 0, &strs).map_err(io)?;
    let mut meta_bytes = [0u8; 8];
    Put::new(&mut meta_bytes).u32(model).u32(tool);
    section(&mut sink, 1, &meta_bytes).map_err(io)?;
    {
        let mut buf = vec![0u8; layout[2].2];
        let mut tabl = Put::new(&mut buf);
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
        section(&mut sink, 2, &buf).map_err(io)?;
    }
    {
        let mut buf = vec![0u8; layout[3].2];
        let mut mesh = Put::new(&mut buf);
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
        section(&mut sink, 3, &buf).map_err(io)?;
    }
    {
        let mut buf = vec![0u8; layout[4].2];
        let mut xfrm = Put::new(&mut buf);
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
        section(&mut sink, 4, &buf).map_err(io)?;
    }
    let mut tail: Vec<Vec<u8>> = Vec::new();
    if !meta.vertex_counts.is_empty() {
        // Built now, written after the arrays (the section order of the layout).
        let mut buf = vec![0u8; 8 + NVTX_RECORD * meta.vertex_counts.len()];
        let mut nvtx = Put::new(&mut buf);
        nvtx.u32(meta.vertex_counts.len() as u32)
            .u32(NVTX_RECORD as u32);
        for (name, count) in meta.vertex_counts {
            nvtx.u32(strings.get(name)).u32(*count);
        }
        tail.push(buf);
    }
    if n_pivot_records > 0 {
        // One record per wrapped node; a pivot's records are consecutive.
        let mut buf = vec![0u8; 8 + PIVT_RECORD * n_pivot_records];
        let mut pivt = Put::new(&mut buf);
        pivt.u32(n_pivot_records as u32).u32(PIVT_RECORD as u32);
        for p in meta.pivots {
            for w in &p.wraps {
                pivt.u32(strings.get(&p.name)).u32(strings.get(w));
                for c in p.center {
                    pivt.u64(c.to_bits());
                }
            }
        }
        tail.push(buf);
    }
    // The arrays, mesh by mesh, through the sink's buffer.
    let meshes = || tables.tables.iter().flat_map(|t| &t.meshes);
    sink.begin(ranges[5].start).map_err(io)?;
    for m in meshes() {
        for v in &m.borders {
            sink.put(&v.to_le_bytes()).map_err(io)?;
        }
    }
    crcs.push(sink.finish());
    sink.begin(ranges[6].start).map_err(io)?;
    for m in meshes() {
        for v in &m.indices {
            sink.put(&v.to_le_bytes()).map_err(io)?;
        }
    }
    crcs.push(sink.finish());
    sink.begin(ranges[7].start).map_err(io)?;
    for m in meshes() {
        for v in &m.displacements {
            let mut slot = [0u8; 12];
            slot[0..4].copy_from_slice(&v[0].to_le_bytes());
            slot[4..8].copy_from_slice(&v[1].to_le_bytes());
            slot[8..12].copy_from_slice(&v[2].to_le_bytes());
            sink.put(&slot).map_err(io)?;
        }
    }
    crcs.push(sink.finish());
    for (i, bytes) in tail.iter().enumerate() {
        sink.begin(ranges[8 + i].start).map_err(io)?;
        sink.put(bytes).map_err(io)?;
        crcs.push(sink.finish());
    }
    sink.end(file_size).map_err(io)?;

    // The section table, then the header that covers it.
    let mut head = vec![0u8; table_end];
    for (i, ((&(k, flags, len), r), crc)) in layout.iter().zip(&ranges).zip(&crcs).enumerate() {
        let e = HEADER_SIZE + i * SECTION_ENTRY_SIZE;
        Put::new(&mut head[e..e + SECTION_ENTRY_SIZE])
            .bytes(&k)
            .u32(flags)
            .u64(r.start as u64)
            .u64(len as u64)
            .u32(*crc)
            .u32(0);
    }
    let table_crc = crc32fast::hash(&head[HEADER_SIZE..table_end]);
    let mut h = Put::new(&mut head[..HEADER_SIZE]);
    h.bytes(&MAGIC)
        .u16(VERSION_MAJOR)
        .u16(VERSION_MINOR)
        .u32(HEADER_SIZE as u32)
        .u64(file_size as u64)
        .u32(layout.len() as u32)
        .u32(table_crc)
        .bytes(&meta.input_hash);
    let header_crc = crc32fast::hash(&head[..HEADER_SIZE - 4]);
    head[HEADER_SIZE - 4..HEADER_SIZE].copy_from_slice(&header_crc.to_le_bytes());
    w.seek(SeekFrom::Start(start)).map_err(io)?;
    w.write_all(&head).map_err(io)?;
    w.seek(SeekFrom::Start(start + file_size as u64))
        .map_err(io)?;
    Ok(file_size as u64)
}

/// Bytes on their way to the writer: buffered, counted, and checksummed per section (the
/// checksum runs over whole buffers, not value by value).
struct Sink<'a, W: Write> {
    w: &'a mut W,
    buf: Vec<u8>,
    written: usize,
    crc: crc32fast::Hasher,
    /// Where in `buf` the open section's bytes not yet checksummed begin.
    mark: Option<usize>,
}

impl<'a, W: Write> Sink<'a, W> {
    const CAPACITY: usize = 1 << 16;

    fn new(w: &'a mut W) -> Self {
        Sink {
            w,
            buf: Vec::with_capacity(Self::CAPACITY),
            written: 0,
            crc: crc32fast::Hasher::new(),
            mark: None,
        }
    }

    /// Pads with zeros up to file offset `at`, then opens a section there.
    fn begin(&mut self, at: usize) -> std::io::Result<()> {
        while self.written < at {
            let n = (at - self.written).min(Self::CAPACITY);
            self.put(&[0u8; 256][..n.min(256)])?;
        }
        self.crc = crc32fast::Hasher::new();
        self.mark = Some(self.buf.len());
        Ok(())
    }

    fn put(&mut self, b: &[u8]) -> std::io::Result<()> {
        if self.buf.len() + b.len() > Self::CAPACITY {
            self.drain()?;
        }
        self.buf.extend_from_slice(b);
        self.written += b.len();
        Ok(())
    }

    /// Closes the open section: its checksum.
    fn finish(&mut self) -> u32 {
        if let Some(m) = self.mark.take() {
            self.crc.update(&self.buf[m..]);
        }
        std::mem::take(&mut self.crc).finalize()
    }

    fn drain(&mut self) -> std::io::Result<()> {
        if let Some(m) = self.mark.as_mut() {
            self.crc.update(&self.buf[*m..]);
            *m = 0;
        }
        self.w.write_all(&self.buf)?;
        self.buf.clear();
        Ok(())
    }

    /// Pads with zeros up to file offset `at` and writes everything out.
    fn end(&mut self, at: usize) -> std::io::Result<()> {
        self.begin(at)?;
        self.mark = None;
        self.drain()?;
        self.w.flush()
    }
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

fn check_pivots(meta: &FdtMeta<'_>) -> Result<(), FdtError> {
    let bad = |m: String| Err(FdtError::Unwritable(m));
    let mut names = BTreeMap::new();
    for p in meta.pivots {
        if p.name.is_empty() {
            return bad("a pivot Transform has an empty name".into());
        }
        if names.insert(p.name.as_str(), ()).is_some() {
            return bad(format!("pivot {:?} is listed twice", p.name));
        }
        if p.wraps.is_empty() || p.wraps.iter().any(String::is_empty) {
            return bad(format!(
                "pivot {:?} must wrap at least one node, each with a name",
                p.name
            ));
        }
        if p.center.iter().any(|c| !c.is_finite()) {
            return bad(format!(
                "pivot {:?} has a centre that is not finite",
                p.name
            ));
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
