//! Any bytes as a `.fdt`: the reader returns Ok or Err, never panics; what it accepts writes
//! back and reads to the same tables. Seed: `tests/fdt/sample.fdt`.
//!
//! Random mutations almost never keep the CRC-32s right, so most inputs would stop at the
//! checksum. Each input is therefore read twice: as it is, and with its file size and every
//! checksum (sections, section table, header) recomputed, which lets the fuzzer reach the
//! decoding of the sections themselves.
#![no_main]

use fdt_table::{read_fdt, read_fdt_header};
use libfuzzer_sys::fuzz_target;

fn u32_at(b: &[u8], at: usize) -> Option<u32> {
    Some(u32::from_le_bytes(b.get(at..at + 4)?.try_into().ok()?))
}

fn u64_at(b: &[u8], at: usize) -> Option<u64> {
    Some(u64::from_le_bytes(b.get(at..at + 8)?.try_into().ok()?))
}

fn put_u32(b: &mut [u8], at: usize, v: u32) {
    if let Some(s) = b.get_mut(at..at + 4) {
        s.copy_from_slice(&v.to_le_bytes());
    }
}

/// Recomputes the file size and the CRC-32s of the layout of `docs/fdt-format.md`, as far as
/// the header and section table can be read.
fn fix_checksums(data: &[u8]) -> Option<Vec<u8>> {
    let mut b = data.to_vec();
    if b.len() < 96 {
        return None;
    }
    let size = (b.len() as u64).to_le_bytes();
    b[16..24].copy_from_slice(&size);
    let n = u32_at(&b, 24)? as usize;
    let table_end = 96usize.checked_add(n.checked_mul(32)?)?;
    if table_end > b.len() {
        return None;
    }
    for i in 0..n {
        let e = 96 + 32 * i;
        let (off, len) = (u64_at(&b, e + 8)?, u64_at(&b, e + 16)?);
        let end = off.checked_add(len)?;
        if end <= b.len() as u64 {
            let crc = crc32fast::hash(&b[off as usize..end as usize]);
            put_u32(&mut b, e + 24, crc);
        }
    }
    let table_crc = crc32fast::hash(&b[96..table_end]);
    put_u32(&mut b, 28, table_crc);
    let header_crc = crc32fast::hash(&b[..92]);
    put_u32(&mut b, 92, header_crc);
    Some(b)
}

fn check(data: &[u8]) {
    let _ = read_fdt_header(data);
    if let Ok(file) = read_fdt(data) {
        if let Ok(bytes) = file.write_back() {
            let again = read_fdt(&bytes).expect("written bytes read back");
            assert_eq!(again.tables, file.tables);
            assert_eq!(again.pivots, file.pivots);
        }
    }
}

fuzz_target!(|data: &[u8]| {
    check(data);
    if let Some(fixed) = fix_checksums(data) {
        check(&fixed);
    }
});
