//! A minimal implementation of the `.fdt` container layout (docs/fdt-format.md), written apart
//! from the real writer so that tests can build files the writer would never produce: bad
//! checksums, sections dropped or reordered, unknown kinds, future minor versions.
//!
//! The layout: a 96-byte header (magic, version, table offset, file length, section count,
//! table CRC, input hash, header CRC over bytes 0..92), then a table of 32-byte entries (kind,
//! flags, offset, length, CRC), then the sections, each 16-byte aligned, zero padded.
//!
//! These helpers take well-formed input (they index the bytes directly and panic otherwise):
//! they are for making test files, not for reading untrusted ones.
//!
//! ```
//! use fdt_testkit::fdt_layout::{Raw, assemble, split};
//! let secs = vec![Raw { kind: *b"TEST", flags: 0, data: vec![1, 2, 3] }];
//! let bytes = assemble(0, &[7; 32], &secs);
//! assert_eq!(bytes.len() % 16, 0);
//! assert_eq!(split(&bytes), (0, [7; 32], secs));
//! ```

/// The eight magic bytes that open every `.fdt` file (PNG style: a high byte, the name, CR LF,
/// ^Z, LF, so that text-mode transfers are caught).
pub const MAGIC: [u8; 8] = [0x89, b'F', b'D', b'T', b'\r', b'\n', 0x1a, b'\n'];

/// The size of the header, where the section table starts.
pub const HEADER_LEN: usize = 96;

/// The size of one section-table entry.
pub const ENTRY_LEN: usize = 32;

/// One section as stored: its four-byte kind, flags and bytes.
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct Raw {
    /// The section kind, as `*b"MESH"`.
    pub kind: [u8; 4],
    /// The entry's flags word.
    pub flags: u32,
    /// The section's bytes (without padding).
    pub data: Vec<u8>,
}

fn u32_at(b: &[u8], at: usize) -> u32 {
    u32::from_le_bytes(b[at..at + 4].try_into().expect("4 bytes"))
}

fn u64_at(b: &[u8], at: usize) -> u64 {
    u64::from_le_bytes(b[at..at + 8].try_into().expect("8 bytes"))
}

/// Splits a well-formed file into (minor version, input hash, sections in table order).
pub fn split(bytes: &[u8]) -> (u16, [u8; 32], Vec<Raw>) {
    let minor = u16::from_le_bytes([bytes[10], bytes[11]]);
    let hash: [u8; 32] = bytes[32..64].try_into().expect("32 bytes");
    let n = u32_at(bytes, 24) as usize;
    let sections = (0..n)
        .map(|i| {
            let e = HEADER_LEN + ENTRY_LEN * i;
            let off = u64_at(bytes, e + 8) as usize;
            let len = u64_at(bytes, e + 16) as usize;
            Raw {
                kind: bytes[e..e + 4].try_into().expect("4 bytes"),
                flags: u32_at(bytes, e + 4),
                data: bytes[off..off + len].to_vec(),
            }
        })
        .collect();
    (minor, hash, sections)
}

/// Lays sections out as the spec says (16-byte aligned, in order, zero padding), major
/// version 1 and `minor`, and computes every checksum.
pub fn assemble(minor: u16, hash: &[u8; 32], sections: &[Raw]) -> Vec<u8> {
    let align = |n: usize| n.div_ceil(16) * 16;
    let table_end = HEADER_LEN + ENTRY_LEN * sections.len();
    let mut out = vec![0u8; table_end];
    let mut at = align(table_end);
    for (i, s) in sections.iter().enumerate() {
        let e = HEADER_LEN + ENTRY_LEN * i;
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
    out[0..8].copy_from_slice(&MAGIC);
    out[8..10].copy_from_slice(&1u16.to_le_bytes());
    out[10..12].copy_from_slice(&minor.to_le_bytes());
    out[12..16].copy_from_slice(&(HEADER_LEN as u32).to_le_bytes());
    out[16..24].copy_from_slice(&(at as u64).to_le_bytes());
    out[24..28].copy_from_slice(&(sections.len() as u32).to_le_bytes());
    let tcrc = crc32fast::hash(&out[HEADER_LEN..table_end]);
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
    let c = crc32fast::hash(&bytes[HEADER_LEN..HEADER_LEN + ENTRY_LEN * n]);
    bytes[28..32].copy_from_slice(&c.to_le_bytes());
    fix_header_crc(bytes);
}

/// Writes `v` little-endian at `data[at..at + 4]`.
pub fn put_u32(data: &mut [u8], at: usize, v: u32) {
    data[at..at + 4].copy_from_slice(&v.to_le_bytes());
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_magic_is_the_readers() {
        assert_eq!(MAGIC, fdt_table::format::MAGIC);
    }

    #[test]
    fn sections_are_aligned_and_padded_with_zeros() {
        let secs = vec![
            Raw {
                kind: *b"AAAA",
                flags: 1,
                data: vec![9; 5],
            },
            Raw {
                kind: *b"BBBB",
                flags: 0,
                data: vec![8; 17],
            },
        ];
        let b = assemble(3, &[0; 32], &secs);
        let off = |i: usize| u64_at(&b, HEADER_LEN + ENTRY_LEN * i + 8) as usize;
        assert_eq!(off(0), 160); // 96 + 64 = 160, already aligned
        assert_eq!(off(1), 176);
        assert_eq!(&b[165..176], &[0; 11]);
        assert_eq!(b.len(), 208);
        assert_eq!(u64_at(&b, 16) as usize, b.len());
        assert_eq!(split(&b), (3, [0; 32], secs));
    }

    #[test]
    fn an_assembled_file_of_the_writers_sections_reads_back() {
        let tables = fdt_table::FaceDefTables {
            tables: vec![crate::tables::rotation_table(23, "LeftEye")],
        };
        let bytes = fdt_table::write_fdt(&tables, &fdt_table::FdtMeta::default()).expect("valid");
        let (minor, hash, secs) = split(&bytes);
        let again = assemble(minor, &hash, &secs);
        assert_eq!(fdt_table::read_fdt(&again).expect("reads").tables, tables);
    }

    #[test]
    fn fixing_the_checksums_after_an_edit_makes_the_header_valid_again() {
        let mut b = assemble(0, &[0; 32], &[]);
        b[10] = 9; // a newer minor version
        fix_header_crc(&mut b);
        assert_eq!(
            u32_at(&b, 92),
            crc32fast::hash(&b[..92]),
            "header CRC recomputed"
        );
        let mut v = b.clone();
        put_u32(&mut v, 24, 0);
        fix_table_crc(&mut v, 0);
        assert_eq!(u32_at(&v, 28), crc32fast::hash(&[]));
    }
}
