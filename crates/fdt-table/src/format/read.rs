//! The `.fdt` reader: trusts nothing in the file.
//!
//! Every count is checked against the bytes that would hold it before anything is allocated,
//! every range against its section, every name against the string table. Records must use the
//! pooled arrays contiguously and in order, so each byte of the file is decoded at most once and
//! the memory used stays within a small multiple of the file's length.

use std::collections::BTreeMap;

use super::write::{MESH_RECORD, NVTX_RECORD, PIVT_RECORD, TABL_RECORD, XFRM_RECORD};
use super::{
    FLAG_REQUIRED, FdtError, FdtFile, FdtHeader, FdtPivot, HEADER_SIZE, MAGIC, SECTION_ENTRY_SIZE,
    SectionInfo, VERSION_MAJOR, kind,
};
use crate::ir::{FaceDefMesh, FaceDefTables, FaceDefTransform, FapTable, TransformField};

/// Reads and checks only the fixed header: magic, version and header checksum. `bytes` may be
/// just the first [`HEADER_SIZE`] bytes of the file, which is all a build cache needs to compare
/// input hashes.
pub fn read_fdt_header(bytes: &[u8]) -> Result<FdtHeader, FdtError> {
    let head = &bytes[..bytes.len().min(MAGIC.len())];
    if head != &MAGIC[..head.len()] {
        return Err(FdtError::BadMagic {
            found: head.to_vec(),
        });
    }
    if bytes.len() < HEADER_SIZE {
        return Err(FdtError::Truncated {
            what: "header".into(),
            needed: HEADER_SIZE as u64,
            len: bytes.len() as u64,
        });
    }
    let h = &bytes[..HEADER_SIZE];
    let version_major = le16(h, 8);
    let version_minor = le16(h, 10);
    if version_major != VERSION_MAJOR {
        return Err(FdtError::UnsupportedVersion {
            major: version_major,
            minor: version_minor,
        });
    }
    let stored = le32(h, HEADER_SIZE - 4);
    let computed = crc32fast::hash(&h[..HEADER_SIZE - 4]);
    if stored != computed {
        return Err(FdtError::Checksum {
            what: "header".into(),
            stored,
            computed,
        });
    }
    let header_size = le32(h, 12);
    if header_size as usize != HEADER_SIZE {
        return Err(FdtError::corrupt(
            12,
            format!("header size is {header_size}, version 1 headers are {HEADER_SIZE} bytes"),
        ));
    }
    if let Some(i) = h[64..HEADER_SIZE - 4].iter().position(|&b| b != 0) {
        return Err(FdtError::corrupt(
            64 + i as u64,
            "reserved header bytes must be zero",
        ));
    }
    let mut input_hash = [0u8; 32];
    input_hash.copy_from_slice(&h[32..64]);
    Ok(FdtHeader {
        version_major,
        version_minor,
        file_size: le64(h, 16),
        section_count: le32(h, 24),
        input_hash,
    })
}

/// Reads a whole `.fdt` file, checking magic, version, sizes, every checksum, every bound and
/// the table rules ([`FaceDefTables::validate`]). Unknown sections without the required flag
/// are skipped.
pub fn read_fdt(bytes: &[u8]) -> Result<FdtFile, FdtError> {
    let header = read_fdt_header(bytes)?;
    let len = bytes.len() as u64;
    if header.file_size > len {
        return Err(FdtError::Truncated {
            what: "file (its header states its length)".into(),
            needed: header.file_size,
            len,
        });
    }
    if header.file_size < len {
        return Err(FdtError::corrupt(
            header.file_size,
            format!(
                "{} byte{} follow the end of the file that the header states ({} bytes)",
                len - header.file_size,
                if len - header.file_size == 1 { "" } else { "s" },
                header.file_size
            ),
        ));
    }
    let sections = section_table(bytes, &header)?;
    let known = find_sections(bytes, &sections)?;
    let mut budget = Budget::new(bytes.len());

    let strings = strings(&known.strs, &mut budget)?;
    let meta = &known.meta;
    if meta.data.len() < 8 {
        return Err(meta.err(
            0,
            "the META section needs 8 bytes (model name, tool version)",
        ));
    }
    let model_name = strings.get(meta, 0, le32(meta.data, 0), &mut budget)?;
    let tool_version = strings.get(meta, 4, le32(meta.data, 4), &mut budget)?;

    let borders = Array::new(&known.brdr, 4)?;
    let indices = Array::new(&known.indx, 4)?;
    let disps = Array::new(&known.disp, 12)?;
    let meshes = meshes(&known.mesh, &strings, borders, indices, disps, &mut budget)?;
    let transforms = transforms(&known.xfrm, &strings, &mut budget)?;
    let tables = tables(&known.tabl, meshes, transforms)?;
    let vertex_counts = match &known.nvtx {
        Some(s) => vertex_counts(s, &strings, &tables, &mut budget)?,
        None => Vec::new(),
    };
    let pivots = match &known.pivt {
        Some(s) => pivots(s, &strings, &mut budget)?,
        None => Vec::new(),
    };
    Ok(FdtFile {
        header,
        sections,
        model_name,
        tool_version,
        vertex_counts,
        pivots,
        tables,
    })
}

/// One section's bytes and where they sit, for error messages.
struct Sec<'a> {
    kind: [u8; 4],
    offset: u64,
    data: &'a [u8],
}

impl Sec<'_> {
    fn name(&self) -> String {
        self.kind.escape_ascii().to_string()
    }

    /// An error about byte `at` of this section.
    fn err(&self, at: usize, message: impl AsRef<str>) -> FdtError {
        FdtError::corrupt(
            self.offset + at as u64,
            format!("{} section: {}", self.name(), message.as_ref()),
        )
    }

    /// Splits a directory section (`count`, `record_size`, records) into its records, each at
    /// least `min_record` bytes long.
    fn records(
        &self,
        min_record: usize,
    ) -> Result<(usize, std::slice::ChunksExact<'_, u8>), FdtError> {
        if self.data.len() < 8 {
            return Err(self.err(
                0,
                "too short for its record count and record size (8 bytes)",
            ));
        }
        let count = le32(self.data, 0) as usize;
        let size = le32(self.data, 4) as usize;
        if size < min_record || !size.is_multiple_of(4) {
            return Err(self.err(
                4,
                format!("record size {size} (must be a multiple of 4 and at least {min_record})"),
            ));
        }
        let body = &self.data[8..];
        if count.checked_mul(size) != Some(body.len()) {
            return Err(self.err(
                0,
                format!(
                    "{count} records of {size} bytes do not fit the section's {} bytes of records",
                    body.len()
                ),
            ));
        }
        Ok((size, body.chunks_exact(size)))
    }
}

fn section_table(bytes: &[u8], header: &FdtHeader) -> Result<Vec<SectionInfo>, FdtError> {
    let count = header.section_count as u64;
    let table_end = HEADER_SIZE as u64 + count * SECTION_ENTRY_SIZE as u64;
    if table_end > bytes.len() as u64 {
        return Err(FdtError::Truncated {
            what: format!("section table of {count} entries"),
            needed: table_end,
            len: bytes.len() as u64,
        });
    }
    let table = &bytes[HEADER_SIZE..table_end as usize];
    let stored = le32(bytes, 28);
    let computed = crc32fast::hash(table);
    if stored != computed {
        return Err(FdtError::Checksum {
            what: "section table".into(),
            stored,
            computed,
        });
    }
    let mut sections = Vec::with_capacity(count as usize);
    for (i, e) in table.chunks_exact(SECTION_ENTRY_SIZE).enumerate() {
        let at = (HEADER_SIZE + i * SECTION_ENTRY_SIZE) as u64;
        let info = SectionInfo {
            kind: [e[0], e[1], e[2], e[3]],
            flags: le32(e, 4),
            offset: le64(e, 8),
            length: le64(e, 16),
            crc32: le32(e, 24),
        };
        let name = info.kind.escape_ascii().to_string();
        if info.flags & !FLAG_REQUIRED != 0 || le32(e, 28) != 0 {
            return Err(FdtError::corrupt(
                at + 4,
                format!("section {i} ({name}) has unknown flag bits or a non-zero reserved field"),
            ));
        }
        if !info.offset.is_multiple_of(super::ALIGN as u64) || info.offset < table_end {
            return Err(FdtError::corrupt(
                at + 8,
                format!(
                    "section {i} ({name}) starts at byte {}, which is not a 16-byte aligned offset after the section table",
                    info.offset
                ),
            ));
        }
        let end = info.offset.checked_add(info.length);
        if end.is_none_or(|end| end > bytes.len() as u64) {
            return Err(FdtError::corrupt(
                at + 16,
                format!(
                    "section {i} ({name}) of {} bytes at byte {} runs past the end of the file ({} bytes)",
                    info.length,
                    info.offset,
                    bytes.len()
                ),
            ));
        }
        sections.push(info);
    }

    // No overlaps, and every byte outside the sections is zero padding.
    let mut order: Vec<&SectionInfo> = sections.iter().collect();
    order.sort_by_key(|s| (s.offset, s.length));
    let mut cursor = table_end;
    for s in order {
        if s.offset < cursor {
            return Err(FdtError::corrupt(
                s.offset,
                format!(
                    "section {} overlaps the one before it",
                    s.kind.escape_ascii()
                ),
            ));
        }
        check_zero(bytes, cursor, s.offset)?;
        cursor = s.offset + s.length;
    }
    check_zero(bytes, cursor, bytes.len() as u64)?;
    Ok(sections)
}

fn check_zero(bytes: &[u8], from: u64, to: u64) -> Result<(), FdtError> {
    let gap = bytes.get(from as usize..to as usize).unwrap_or(&[]);
    match gap.iter().position(|&b| b != 0) {
        Some(i) => Err(FdtError::corrupt(
            from + i as u64,
            "padding between sections must be zero bytes",
        )),
        None => Ok(()),
    }
}

/// The sections this reader understands.
struct Known<'a> {
    strs: Sec<'a>,
    meta: Sec<'a>,
    tabl: Sec<'a>,
    mesh: Sec<'a>,
    xfrm: Sec<'a>,
    brdr: Sec<'a>,
    indx: Sec<'a>,
    disp: Sec<'a>,
    nvtx: Option<Sec<'a>>,
    pivt: Option<Sec<'a>>,
}

fn find_sections<'a>(bytes: &'a [u8], sections: &[SectionInfo]) -> Result<Known<'a>, FdtError> {
    const REQUIRED: [[u8; 4]; 8] = [
        kind::STRS,
        kind::META,
        kind::TABL,
        kind::MESH,
        kind::XFRM,
        kind::BRDR,
        kind::INDX,
        kind::DISP,
    ];
    let mut found: BTreeMap<[u8; 4], Sec<'a>> = BTreeMap::new();
    for (i, s) in sections.iter().enumerate() {
        // Bounds were checked by `section_table`.
        let data = bytes
            .get(s.offset as usize..(s.offset + s.length) as usize)
            .unwrap_or(&[]);
        let name = s.kind.escape_ascii().to_string();
        let computed = crc32fast::hash(data);
        if computed != s.crc32 {
            return Err(FdtError::Checksum {
                what: format!("{name} section (section {i}, at byte {})", s.offset),
                stored: s.crc32,
                computed,
            });
        }
        let is_known = REQUIRED.contains(&s.kind) || [kind::NVTX, kind::PIVT].contains(&s.kind);
        if !is_known {
            if s.flags & FLAG_REQUIRED != 0 {
                return Err(FdtError::corrupt(
                    (HEADER_SIZE + i * SECTION_ENTRY_SIZE) as u64,
                    format!(
                        "section {i} has the unknown kind {name} and is marked required: the file needs a newer reader"
                    ),
                ));
            }
            continue;
        }
        let sec = Sec {
            kind: s.kind,
            offset: s.offset,
            data,
        };
        if found.insert(s.kind, sec).is_some() {
            return Err(FdtError::corrupt(
                (HEADER_SIZE + i * SECTION_ENTRY_SIZE) as u64,
                format!("the file has two {name} sections"),
            ));
        }
    }
    let mut take = |k: [u8; 4]| {
        found.remove(&k).ok_or_else(|| {
            FdtError::corrupt(
                HEADER_SIZE as u64,
                format!("the section table has no {} section", k.escape_ascii()),
            )
        })
    };
    Ok(Known {
        strs: take(kind::STRS)?,
        meta: take(kind::META)?,
        tabl: take(kind::TABL)?,
        mesh: take(kind::MESH)?,
        xfrm: take(kind::XFRM)?,
        brdr: take(kind::BRDR)?,
        indx: take(kind::INDX)?,
        disp: take(kind::DISP)?,
        nvtx: found.remove(&kind::NVTX),
        pivt: found.remove(&kind::PIVT),
    })
}

/// Caps the bytes of names the reader copies out: records may name the same string many
/// times, so without a cap a small file could demand huge allocations.
struct Budget {
    left: usize,
}

impl Budget {
    fn new(file_len: usize) -> Budget {
        Budget {
            left: file_len.saturating_mul(4).saturating_add(1 << 20),
        }
    }

    fn spend(&mut self, n: usize) -> bool {
        match self.left.checked_sub(n) {
            Some(l) => {
                self.left = l;
                true
            }
            None => false,
        }
    }
}

/// The decoded string table.
struct Strings<'a> {
    list: Vec<&'a str>,
}

impl Strings<'_> {
    /// String `id`, referenced from byte `at` of section `from`.
    fn get(
        &self,
        from: &Sec<'_>,
        at: usize,
        id: u32,
        budget: &mut Budget,
    ) -> Result<String, FdtError> {
        let s = self.list.get(id as usize).ok_or_else(|| {
            from.err(
                at,
                format!(
                    "string {id} does not exist (the string table has {})",
                    self.list.len()
                ),
            )
        })?;
        if !budget.spend(s.len()) {
            return Err(from.err(
                at,
                "the names the records repeat add up to far more bytes than the file holds (hostile file?)",
            ));
        }
        Ok((*s).to_owned())
    }
}

fn strings<'a>(sec: &Sec<'a>, budget: &mut Budget) -> Result<Strings<'a>, FdtError> {
    let d = sec.data;
    if d.len() < 4 {
        return Err(sec.err(0, "too short for the string count"));
    }
    let count = le32(d, 0) as usize;
    let blob_start = count
        .checked_mul(8)
        .and_then(|n| n.checked_add(4))
        .filter(|&n| n <= d.len())
        .ok_or_else(|| {
            sec.err(
                0,
                format!("{count} strings do not fit the section's {} bytes", d.len()),
            )
        })?;
    let blob = &d[blob_start..];
    if !budget.spend(count.saturating_mul(std::mem::size_of::<&str>())) {
        return Err(sec.err(0, "string count exceeds the memory budget"));
    }
    let mut list = Vec::with_capacity(count);
    let mut expect = 0usize;
    for i in 0..count {
        let at = 4 + i * 8;
        let off = le32(d, at) as usize;
        let n = le32(d, at + 4) as usize;
        if off != expect {
            return Err(sec.err(
                at,
                format!("string {i} starts at {off}, expected {expect} (strings are stored back to back)"),
            ));
        }
        let bytes = expect
            .checked_add(n)
            .and_then(|end| blob.get(off..end))
            .ok_or_else(|| {
                sec.err(
                    at + 4,
                    format!("string {i} of {n} bytes runs past the section's end"),
                )
            })?;
        let s = std::str::from_utf8(bytes).map_err(|e| {
            sec.err(
                blob_start + off + e.valid_up_to(),
                format!("string {i} is not valid UTF-8"),
            )
        })?;
        list.push(s);
        expect += n;
    }
    if expect != blob.len() {
        return Err(sec.err(
            blob_start + expect,
            format!(
                "{} bytes after the last string belong to no string",
                blob.len() - expect
            ),
        ));
    }
    Ok(Strings { list })
}

/// A pooled array section (`BRDR`, `INDX`, `DISP`) and how far the records have used it.
struct Array<'s, 'a> {
    sec: &'s Sec<'a>,
    elem: usize,
    len: usize,
    used: usize,
}

impl<'s, 'a> Array<'s, 'a> {
    fn new(sec: &'s Sec<'a>, elem: usize) -> Result<Array<'s, 'a>, FdtError> {
        if !sec.data.len().is_multiple_of(elem) {
            return Err(sec.err(
                0,
                format!(
                    "length {} is not a multiple of the element size {elem}",
                    sec.data.len()
                ),
            ));
        }
        Ok(Array {
            sec,
            elem,
            len: sec.data.len() / elem,
            used: 0,
        })
    }

    /// The next `count` elements, which a record says start at element `first`.
    fn take(
        &mut self,
        rec: &Sec<'_>,
        at: usize,
        first: u32,
        count: u32,
    ) -> Result<&'a [u8], FdtError> {
        let (first, count) = (first as usize, count as usize);
        let name = self.sec.name();
        if first != self.used {
            return Err(rec.err(
                at,
                format!(
                    "the {name} range starts at element {first}, expected {} (ranges are stored back to back)",
                    self.used
                ),
            ));
        }
        let end = first.checked_add(count).filter(|&e| e <= self.len).ok_or_else(|| {
            rec.err(
                at,
                format!(
                    "{count} elements from element {first} run past the end of the {name} section ({} elements)",
                    self.len
                ),
            )
        })?;
        self.used = end;
        Ok(&self.sec.data[first * self.elem..end * self.elem])
    }

    fn finish(&self) -> Result<(), FdtError> {
        if self.used != self.len {
            return Err(self.sec.err(
                self.used * self.elem,
                format!("{} elements belong to no record", self.len - self.used),
            ));
        }
        Ok(())
    }
}

fn meshes(
    sec: &Sec<'_>,
    strings: &Strings<'_>,
    mut borders: Array<'_, '_>,
    mut indices: Array<'_, '_>,
    mut disps: Array<'_, '_>,
    budget: &mut Budget,
) -> Result<Vec<FaceDefMesh>, FdtError> {
    let (size, records) = sec.records(MESH_RECORD)?;
    let mut out = Vec::with_capacity(records.len());
    for (i, r) in records.enumerate() {
        let at = 8 + i * size;
        if le32(r, 28) != 0 {
            return Err(sec.err(at + 28, format!("mesh {i}: reserved field is not zero")));
        }
        let target = strings.get(sec, at, le32(r, 0), budget)?;
        let b = borders.take(sec, at + 4, le32(r, 4), le32(r, 8))?;
        let x = indices.take(sec, at + 12, le32(r, 12), le32(r, 16))?;
        let d = disps.take(sec, at + 20, le32(r, 20), le32(r, 24))?;
        let mesh = FaceDefMesh {
            target,
            borders: b
                .chunks_exact(4)
                .map(|c| i32::from_le_bytes([c[0], c[1], c[2], c[3]]))
                .collect(),
            indices: x.chunks_exact(4).map(|c| le32(c, 0)).collect(),
            displacements: d
                .chunks_exact(12)
                .map(|c| [lef32(c, 0), lef32(c, 4), lef32(c, 8)])
                .collect(),
        };
        mesh.validate()
            .map_err(|e| sec.err(at, format!("mesh {i} ({}): {}", e.location, e.message)))?;
        out.push(mesh);
    }
    borders.finish()?;
    indices.finish()?;
    disps.finish()?;
    Ok(out)
}

fn transforms(
    sec: &Sec<'_>,
    strings: &Strings<'_>,
    budget: &mut Budget,
) -> Result<Vec<FaceDefTransform>, FdtError> {
    let (size, records) = sec.records(XFRM_RECORD)?;
    let mut out = Vec::with_capacity(records.len());
    for (i, r) in records.enumerate() {
        let at = 8 + i * size;
        let target = strings.get(sec, at, le32(r, 0), budget)?;
        let field = match le32(r, 4) {
            1 => TransformField::Rotation,
            2 => TransformField::Scale,
            3 => TransformField::Translation,
            other => {
                return Err(sec.err(
                    at + 4,
                    format!("transform {i}: fieldId {other} (must be 1 rotation, 2 scale or 3 translation)"),
                ));
            }
        };
        let f = |k: usize| lef32(r, 8 + 4 * k);
        let tr = FaceDefTransform {
            target,
            field,
            rotation: [f(0), f(1), f(2), f(3)],
            scale: [f(4), f(5), f(6)],
            translation: [f(7), f(8), f(9)],
        };
        tr.validate().map_err(|e| {
            sec.err(
                at + 8,
                format!("transform {i} ({}): {}", e.location, e.message),
            )
        })?;
        out.push(tr);
    }
    Ok(out)
}

fn tables(
    sec: &Sec<'_>,
    meshes: Vec<FaceDefMesh>,
    transforms: Vec<FaceDefTransform>,
) -> Result<FaceDefTables, FdtError> {
    let (size, records) = sec.records(TABL_RECORD)?;
    let (n_meshes, n_transforms) = (meshes.len(), transforms.len());
    let mut meshes = meshes.into_iter();
    let mut transforms = transforms.into_iter();
    let (mut mesh_at, mut xfrm_at) = (0usize, 0usize);
    let mut out = Vec::with_capacity(records.len());
    for (i, r) in records.enumerate() {
        let at = 8 + i * size;
        if r[2] != 0 || r[3] != 0 || le32(r, 20) != 0 {
            return Err(sec.err(at, format!("table {i}: reserved fields are not zero")));
        }
        let ranged = |field: usize, used: &mut usize, total: usize, what: &str| {
            let (first, count) = (le32(r, field) as usize, le32(r, field + 4) as usize);
            if first != *used {
                return Err(sec.err(
                    at + field,
                    format!("table {i}: its {what} start at {first}, expected {used} (stored back to back)"),
                ));
            }
            match first.checked_add(count).filter(|&e| e <= total) {
                Some(e) => {
                    *used = e;
                    Ok(count)
                }
                None => Err(sec.err(
                    at + field + 4,
                    format!("table {i}: {count} {what} from {first}, but the file has {total}"),
                )),
            }
        };
        let mc = ranged(4, &mut mesh_at, n_meshes, "meshes")?;
        let xc = ranged(12, &mut xfrm_at, n_transforms, "transforms")?;
        let table = FapTable {
            fap_id: r[0],
            high_level_select: r[1],
            meshes: meshes.by_ref().take(mc).collect(),
            transforms: transforms.by_ref().take(xc).collect(),
        };
        table
            .validate_ids(&format!("table {i}"))
            .map_err(|e| sec.err(at, e.to_string()))?;
        out.push(table);
    }
    if mesh_at != n_meshes || xfrm_at != n_transforms {
        return Err(sec.err(
            0,
            format!(
                "the tables use {mesh_at} of {n_meshes} meshes and {xfrm_at} of {n_transforms} transforms"
            ),
        ));
    }
    Ok(FaceDefTables { tables: out })
}

fn vertex_counts(
    sec: &Sec<'_>,
    strings: &Strings<'_>,
    tables: &FaceDefTables,
    budget: &mut Budget,
) -> Result<Vec<(String, u32)>, FdtError> {
    let (size, records) = sec.records(NVTX_RECORD)?;
    let mut out: Vec<(String, u32)> = Vec::with_capacity(records.len());
    let mut seen = BTreeMap::new();
    for (i, r) in records.enumerate() {
        let at = 8 + i * size;
        let name = strings.get(sec, at, le32(r, 0), budget)?;
        let count = le32(r, 4);
        if seen.insert(name.clone(), count).is_some() {
            return Err(sec.err(at, format!("target {name:?} is listed twice")));
        }
        out.push((name, count));
    }
    for (t, table) in tables.tables.iter().enumerate() {
        for (m, mesh) in table.meshes.iter().enumerate() {
            if let Some(&count) = seen.get(&mesh.target)
                && let Some(&bad) = mesh.indices.iter().find(|&&x| x >= count)
            {
                return Err(sec.err(
                    0,
                    format!(
                        "table {t} (FAP {}) mesh {m} moves vertex {bad} of {:?}, which has {count} vertices",
                        table.fap_id, mesh.target
                    ),
                ));
            }
        }
    }
    Ok(out)
}

/// The `PIVT` section: one record per (pivot, wrapped node), a pivot's records consecutive and
/// sharing its centre.
fn pivots(
    sec: &Sec<'_>,
    strings: &Strings<'_>,
    budget: &mut Budget,
) -> Result<Vec<FdtPivot>, FdtError> {
    let (size, records) = sec.records(PIVT_RECORD)?;
    let mut out: Vec<FdtPivot> = Vec::new();
    for (i, r) in records.enumerate() {
        let at = 8 + i * size;
        let name = strings.get(sec, at, le32(r, 0), budget)?;
        let wraps = strings.get(sec, at + 4, le32(r, 4), budget)?;
        let center = [0, 1, 2].map(|k| f64::from_bits(le64(r, 8 + 8 * k)));
        if name.is_empty() || wraps.is_empty() {
            return Err(sec.err(at, "a pivot or the node it wraps has an empty name"));
        }
        if center.iter().any(|c| !c.is_finite()) {
            return Err(sec.err(
                at + 8,
                format!("pivot {name:?} has a centre that is not finite"),
            ));
        }
        match out.last_mut() {
            Some(last) if last.name == name => {
                if last.center != center {
                    return Err(sec.err(
                        at + 8,
                        format!("the records of pivot {name:?} give it two different centres"),
                    ));
                }
                if last.wraps.contains(&wraps) {
                    return Err(sec.err(at + 4, format!("pivot {name:?} wraps {wraps:?} twice")));
                }
                last.wraps.push(wraps);
            }
            _ => {
                if out.iter().any(|p| p.name == name) {
                    return Err(sec.err(
                        at,
                        format!("the records of pivot {name:?} are not consecutive"),
                    ));
                }
                out.push(FdtPivot {
                    name,
                    center,
                    wraps: vec![wraps],
                });
            }
        }
    }
    Ok(out)
}

// Fixed-offset little-endian reads. Callers only pass offsets inside slices whose length they
// have checked (header, section entries, records of at least the version-1 size).
fn le16(b: &[u8], at: usize) -> u16 {
    u16::from_le_bytes([b[at], b[at + 1]])
}

fn le32(b: &[u8], at: usize) -> u32 {
    u32::from_le_bytes([b[at], b[at + 1], b[at + 2], b[at + 3]])
}

fn le64(b: &[u8], at: usize) -> u64 {
    u64::from(le32(b, at)) | (u64::from(le32(b, at + 4)) << 32)
}

fn lef32(b: &[u8], at: usize) -> f32 {
    f32::from_bits(le32(b, at))
}
