//! Shared by the `.fdt` tests: sample tables and an independent, minimal implementation of the
//! container layout of `docs/fdt-format.md` (to build files the writer would never produce).
#![allow(dead_code)]

use fdt_table::{FaceDefMesh, FaceDefTables, FaceDefTransform, FapTable, FdtMeta, TransformField};

/// The worked example, a transform, a viseme table and a non-ASCII target name.
pub fn sample_tables() -> FaceDefTables {
    FaceDefTables {
        tables: vec![
            FapTable {
                fap_id: 1,
                high_level_select: 3,
                meshes: vec![FaceDefMesh {
                    target: "face".into(),
                    borders: vec![0, 63],
                    indices: vec![1, 2],
                    displacements: vec![[0.1, 0.0, 0.0], [0.0, -0.2, 0.0]],
                }],
                transforms: vec![],
            },
            FapTable {
                fap_id: 4,
                high_level_select: 1,
                meshes: vec![
                    FaceDefMesh {
                        target: "face".into(),
                        borders: vec![-1000, 0, 500, 1000],
                        indices: vec![50, 51],
                        displacements: vec![
                            [1.0, 0.0, 0.0],
                            [0.9, 0.0, 0.0],
                            [1.5, 0.0, 4.0],
                            [0.8, 0.0, 0.0],
                            [0.7, 0.0, 0.0],
                            [2.0, 0.0, 0.0],
                        ],
                    },
                    FaceDefMesh {
                        target: "Zähne".into(),
                        borders: vec![-10, 0],
                        indices: vec![0],
                        displacements: vec![[0.0, 0.5, 0.0]],
                    },
                ],
                transforms: vec![],
            },
            FapTable {
                fap_id: 23,
                high_level_select: 1,
                meshes: vec![],
                transforms: vec![FaceDefTransform {
                    target: "LeftEye".into(),
                    field: TransformField::Rotation,
                    rotation: [0.0, 1.0, 0.0, 1e-5],
                    scale: [1.0, 1.0, 1.0],
                    translation: [0.0, 0.0, 0.0],
                }],
            },
        ],
    }
}

pub const SAMPLE_COUNTS: &[(&str, u32)] = &[("face", 468), ("Zähne", 12)];

pub fn sample_meta() -> FdtMeta<'static> {
    FdtMeta {
        input_hash: core::array::from_fn(|i| i as u8),
        tool_version: "fdt-build 0.1.0",
        model_name: "sample-head",
        vertex_counts: SAMPLE_COUNTS,
    }
}

pub fn sample_bytes() -> Vec<u8> {
    fdt_table::write_fdt(&sample_tables(), &sample_meta()).expect("sample tables are valid")
}

/// One section as stored.
#[derive(Debug, Clone, PartialEq)]
pub struct Raw {
    pub kind: [u8; 4],
    pub flags: u32,
    pub data: Vec<u8>,
}

fn u32_at(b: &[u8], at: usize) -> u32 {
    u32::from_le_bytes(b[at..at + 4].try_into().unwrap())
}

fn u64_at(b: &[u8], at: usize) -> u64 {
    u64::from_le_bytes(b[at..at + 8].try_into().unwrap())
}

/// Splits a well-formed file into (minor version, input hash, sections in table order).
pub fn split(bytes: &[u8]) -> (u16, [u8; 32], Vec<Raw>) {
    let minor = u16::from_le_bytes([bytes[10], bytes[11]]);
    let hash: [u8; 32] = bytes[32..64].try_into().unwrap();
    let n = u32_at(bytes, 24) as usize;
    let sections = (0..n)
        .map(|i| {
            let e = 96 + 32 * i;
            let off = u64_at(bytes, e + 8) as usize;
            let len = u64_at(bytes, e + 16) as usize;
            Raw {
                kind: bytes[e..e + 4].try_into().unwrap(),
                flags: u32_at(bytes, e + 4),
                data: bytes[off..off + len].to_vec(),
            }
        })
        .collect();
    (minor, hash, sections)
}

/// Lays sections out as the spec says (16-byte aligned, in order, zero padding) and computes
/// every checksum.
pub fn assemble(minor: u16, hash: &[u8; 32], sections: &[Raw]) -> Vec<u8> {
    let align = |n: usize| n.div_ceil(16) * 16;
    let table_end = 96 + 32 * sections.len();
    let mut out = vec![0u8; table_end];
    let mut at = align(table_end);
    for (i, s) in sections.iter().enumerate() {
        let e = 96 + 32 * i;
        out[e..e + 4].copy_from_slice(&s.kind);
        out[e + 4..e + 8].copy_from_slice(&s.flags.to_le_bytes());
        out[e + 8..e + 16].copy_from_slice(&(at as u64).to_le_bytes());
        out[e + 16..e + 24].copy_from_slice(&(s.data.len() as u64).to_le_bytes());
        out[e + 24..e + 28].copy_from_slice(&crc32fast::hash(&s.data).to_le_bytes());
        out.resize(at, 0);
        out.extend_from_slice(&s.data);
        at = align(at + s.data.len());
    }
    out.resize(at, 0);
    out[0..8].copy_from_slice(&fdt_table::format::MAGIC);
    out[8..10].copy_from_slice(&1u16.to_le_bytes());
    out[10..12].copy_from_slice(&minor.to_le_bytes());
    out[12..16].copy_from_slice(&96u32.to_le_bytes());
    out[16..24].copy_from_slice(&(at as u64).to_le_bytes());
    out[24..28].copy_from_slice(&(sections.len() as u32).to_le_bytes());
    let tcrc = crc32fast::hash(&out[96..table_end]);
    out[28..32].copy_from_slice(&tcrc.to_le_bytes());
    out[32..64].copy_from_slice(hash);
    fix_header_crc(&mut out);
    out
}

/// Recomputes the header checksum after a header edit.
pub fn fix_header_crc(bytes: &mut [u8]) {
    let c = crc32fast::hash(&bytes[..92]);
    bytes[92..96].copy_from_slice(&c.to_le_bytes());
}

/// Recomputes the section-table checksum (for `n` entries) and then the header checksum.
pub fn fix_table_crc(bytes: &mut [u8], n: usize) {
    let c = crc32fast::hash(&bytes[96..96 + 32 * n]);
    bytes[28..32].copy_from_slice(&c.to_le_bytes());
    fix_header_crc(bytes);
}

/// Rebuilds the sample with one section's bytes edited by `edit`.
pub fn with_section(kind: &[u8; 4], edit: impl FnOnce(&mut Vec<u8>)) -> Vec<u8> {
    let (minor, hash, mut secs) = split(&sample_bytes());
    let s = secs
        .iter_mut()
        .find(|s| &s.kind == kind)
        .expect("section present");
    edit(&mut s.data);
    assemble(minor, &hash, &secs)
}

pub fn put_u32(data: &mut [u8], at: usize, v: u32) {
    data[at..at + 4].copy_from_slice(&v.to_le_bytes());
}
