//! Hostile and corrupt `.fdt` files: every one gives an `Err` with a message, never a panic.

mod common;

use common::{sample_bytes, with_section};
use fdt_table::{FdtError, read_fdt, read_fdt_header};
use fdt_testkit::fdt_layout::{Raw, assemble, fix_header_crc, fix_table_crc, put_u32, split};
use proptest::prelude::*;

/// Reads `bytes`, which must fail; returns the message.
fn fails(bytes: &[u8]) -> String {
    match read_fdt(bytes) {
        Ok(_) => panic!("a corrupt file was accepted"),
        Err(e) => {
            let m = e.to_string();
            assert!(m.len() > 20, "message too terse: {m:?}");
            m
        }
    }
}

fn assert_fails_with(bytes: &[u8], words: &str) {
    let m = fails(bytes);
    assert!(m.contains(words), "expected {words:?} in: {m}");
}

#[test]
fn truncated_at_every_byte() {
    let bytes = sample_bytes();
    for len in 0..bytes.len() {
        let m = fails(&bytes[..len]);
        assert!(
            m.contains("truncated") || m.contains("not an .fdt"),
            "length {len}: {m}"
        );
    }
    assert!(read_fdt(&bytes).is_ok());
}

#[test]
fn every_flipped_bit_is_detected() {
    let bytes = sample_bytes();
    for bit in 0..bytes.len() * 8 {
        let mut b = bytes.clone();
        b[bit / 8] ^= 1 << (bit % 8);
        fails(&b);
    }
}

#[test]
fn trailing_bytes_are_refused() {
    let mut b = sample_bytes();
    b.push(0);
    assert_fails_with(&b, "follow the end");
}

#[test]
fn not_an_fdt_file() {
    assert_fails_with(b"#VRML V2.0 utf8\n", "not an .fdt file");
    assert_fails_with(b"", "truncated");
    assert!(matches!(
        read_fdt(b"\x89FDX"),
        Err(FdtError::BadMagic { .. })
    ));
}

#[test]
fn wrong_major_version_is_refused_and_newer_minor_is_read() {
    let mut b = sample_bytes();
    b[8] = 2;
    fix_header_crc(&mut b);
    assert_fails_with(&b, "version 2.1 is not supported");
    assert!(matches!(
        read_fdt_header(&b),
        Err(FdtError::UnsupportedVersion { major: 2, minor: 1 })
    ));

    let (_, hash, secs) = split(&sample_bytes());
    let newer = assemble(7, &hash, &secs);
    assert_eq!(read_fdt(&newer).unwrap().header.version_minor, 7);
}

#[test]
fn longer_records_and_meta_of_a_later_minor_version_are_read() {
    let (_, hash, mut secs) = split(&sample_bytes());
    for s in &mut secs {
        let grow = match &s.kind {
            b"TABL" | b"MESH" | b"XFRM" | b"NVTX" | b"PIVT" => true,
            b"META" => {
                s.data.extend_from_slice(&[9; 12]);
                false
            }
            _ => false,
        };
        if grow {
            // record_size += 8, with 8 unknown bytes after each record's known fields.
            let count = u32::from_le_bytes(s.data[0..4].try_into().unwrap()) as usize;
            let size = u32::from_le_bytes(s.data[4..8].try_into().unwrap()) as usize;
            let mut d = s.data[..8].to_vec();
            put_u32(&mut d, 4, size as u32 + 8);
            for r in s.data[8..].chunks_exact(size).take(count) {
                d.extend_from_slice(r);
                d.extend_from_slice(&[0xee; 8]);
            }
            s.data = d;
        }
    }
    let file = read_fdt(&assemble(1, &hash, &secs)).unwrap();
    assert_eq!(file.tables, common::sample_tables());
    assert_eq!(file.model_name, "sample-head");
    assert_eq!(file.vertex_counts.len(), 2);
}

#[test]
fn unknown_sections_are_skipped_unless_required() {
    let (minor, hash, mut secs) = split(&sample_bytes());
    secs.insert(
        2,
        Raw {
            kind: *b"PRVW",
            flags: 0,
            data: vec![1, 2, 3],
        },
    );
    let file = read_fdt(&assemble(minor, &hash, &secs)).unwrap();
    assert_eq!(file.tables, common::sample_tables());
    assert_eq!(file.sections.len(), 11);
    secs[2].flags = 1;
    assert_fails_with(
        &assemble(minor, &hash, &secs),
        "unknown kind PRVW and is marked required",
    );
}

#[test]
fn missing_and_duplicate_sections() {
    let (minor, hash, secs) = split(&sample_bytes());
    for k in [
        b"STRS", b"META", b"TABL", b"MESH", b"XFRM", b"BRDR", b"INDX", b"DISP",
    ] {
        let without: Vec<Raw> = secs.iter().filter(|s| &s.kind != k).cloned().collect();
        let m = fails(&assemble(minor, &hash, &without));
        assert!(
            m.contains("no ") && m.contains(std::str::from_utf8(k).unwrap()),
            "{m}"
        );
    }
    // NVTX is optional.
    let without: Vec<Raw> = secs
        .iter()
        .filter(|s| &s.kind != b"NVTX")
        .cloned()
        .collect();
    assert!(
        read_fdt(&assemble(minor, &hash, &without))
            .unwrap()
            .vertex_counts
            .is_empty()
    );
    let mut twice = secs.clone();
    twice.push(secs[1].clone());
    assert_fails_with(&assemble(minor, &hash, &twice), "two META sections");
}

#[test]
fn absurd_section_count() {
    let mut b = sample_bytes();
    put_u32(&mut b, 24, u32::MAX);
    fix_header_crc(&mut b);
    assert_fails_with(&b, "section table of 4294967295 entries");
}

#[test]
fn section_placement_is_checked() {
    let bytes = sample_bytes();
    let entry = |i: usize| 96 + 32 * i;
    // Offset past the end, length past the end, misaligned, overlapping, inside the table.
    let cases: Vec<(usize, usize, u64, &str)> = vec![
        (0, 8, 1 << 40, "runs past the end"),
        (0, 16, u64::MAX, "runs past the end"),
        (1, 8, 0x1e8, "16-byte aligned"),
        (1, 8, 0x1a0, "overlaps"),
        (0, 8, 0x40, "16-byte aligned offset after the section table"),
    ];
    for (i, field, value, words) in cases {
        let mut b = bytes.clone();
        let at = entry(i) + field;
        b[at..at + 8].copy_from_slice(&value.to_le_bytes());
        fix_table_crc(&mut b, 10);
        assert_fails_with(&b, words);
    }
    // Non-zero padding and unknown flag bits.
    let mut b = bytes.clone();
    b[0x21f] = 1;
    assert_fails_with(&b, "padding");
    let mut b = bytes.clone();
    b[entry(3) + 4] = 4;
    fix_table_crc(&mut b, 10);
    assert_fails_with(&b, "unknown flag bits");
}

#[test]
fn absurd_counts_in_every_directory() {
    for k in [b"TABL", b"MESH", b"XFRM", b"NVTX", b"PIVT"] {
        for count in [u32::MAX, 1 << 28, 1000] {
            let b = with_section(k, |d| put_u32(d, 0, count));
            assert_fails_with(&b, "do not fit");
        }
        let b = with_section(k, |d| put_u32(d, 4, 0));
        assert_fails_with(&b, "record size 0");
        let b = with_section(k, |d| d.truncate(5));
        assert_fails_with(&b, "too short");
    }
    let b = with_section(b"STRS", |d| put_u32(d, 0, u32::MAX));
    assert_fails_with(&b, "4294967295 strings do not fit");
}

#[test]
fn pivot_records_that_contradict_each_other_are_refused() {
    // The sample's PIVT: records 0 and 1 are Head_yaw (around "face", "LeftEye"), record 2 is
    // LeftEye_yaw (around "LeftEye"); 32 bytes each after the 8-byte count and size.
    let rec = |i: usize| 8 + 32 * i;
    let nan = f64::NAN.to_bits();
    let put_f64 = |d: &mut Vec<u8>, at: usize, bits: u64| {
        d[at..at + 8].copy_from_slice(&bits.to_le_bytes());
    };
    let cases: Vec<(Vec<u8>, &str)> = vec![
        (
            with_section(b"PIVT", |d| put_f64(d, rec(2) + 16, nan)),
            "not finite",
        ),
        (
            with_section(b"PIVT", |d| put_f64(d, rec(1) + 8, 1.5f64.to_bits())),
            "two different centres",
        ),
        (
            // Record 0 wraps "LeftEye" in place of "face": Head_yaw wraps it twice.
            with_section(b"PIVT", |d| {
                let left = u32::from_le_bytes(d[rec(1) + 4..rec(1) + 8].try_into().unwrap());
                put_u32(d, rec(0) + 4, left);
            }),
            "twice",
        ),
        (
            // Names Head_yaw, LeftEye_yaw, Head_yaw (with Head_yaw's centre each time).
            with_section(b"PIVT", |d| {
                let head = u32::from_le_bytes(d[rec(0)..rec(0) + 4].try_into().unwrap());
                let eye = u32::from_le_bytes(d[rec(2)..rec(2) + 4].try_into().unwrap());
                put_u32(d, rec(1), eye);
                put_u32(d, rec(2), head);
                let c: Vec<u8> = d[rec(0) + 8..rec(0) + 32].to_vec();
                d[rec(2) + 8..rec(2) + 32].copy_from_slice(&c);
            }),
            "not consecutive",
        ),
        (
            with_section(b"PIVT", |d| put_u32(d, rec(0), 999)),
            "string 999",
        ),
    ];
    for (bytes, words) in cases {
        assert_fails_with(&bytes, words);
    }
    // The optional section is skipped by omission: no pivots.
    let (minor, hash, secs) = split(&sample_bytes());
    let without: Vec<Raw> = secs.into_iter().filter(|s| &s.kind != b"PIVT").collect();
    assert!(
        read_fdt(&assemble(minor, &hash, &without))
            .unwrap()
            .pivots
            .is_empty()
    );
}

#[test]
fn bad_ranges_and_references() {
    // MESH record 1 (the worked example: borders from element 2) is at 8 + 32.
    let m1 = 8 + 32;
    let cases: Vec<(&[u8; 4], usize, u32, &str)> = vec![
        (b"MESH", m1, 99, "string 99 does not exist"),
        (b"MESH", m1 + 4, 0, "expected 2"),
        (b"MESH", m1 + 8, u32::MAX, "run past the end of the BRDR"),
        (b"MESH", m1 + 16, 7, "run past the end of the INDX"),
        (b"MESH", m1 + 24, 2, "intervals"),
        (b"MESH", m1 + 28, 1, "reserved"),
        (b"TABL", 8 + 24 + 8, 5, "5 meshes from 1"),
        (b"TABL", 8 + 24 + 4, 0, "expected 1"),
        (
            b"TABL",
            8 + 48 + 16,
            0,
            "use 3 of 3 meshes and 0 of 1 transforms",
        ),
        (b"XFRM", 8 + 4, 9, "fieldId 9"),
        (b"XFRM", 8, 1000, "string 1000"),
        (b"META", 4, 77, "string 77"),
        (
            b"NVTX",
            8 + 4,
            50,
            "moves vertex 50 of \"face\", which has 50 vertices",
        ),
        (b"NVTX", 8 + 8, 2, "listed twice"),
        (b"STRS", 4 + 8, 3, "expected 11"),
        (b"STRS", 4 + 12, 1000, "runs past"),
    ];
    for (k, at, v, words) in cases {
        let b = with_section(k, |d| put_u32(d, at, v));
        assert_fails_with(&b, words);
    }
    // Elements nobody uses, and array sections of a wrong length.
    assert_fails_with(
        &with_section(b"INDX", |d| d.extend_from_slice(&[0; 4])),
        "belong to no record",
    );
    assert_fails_with(
        &with_section(b"DISP", |d| d.extend_from_slice(&[0; 4])),
        "not a multiple of the element size 12",
    );
    assert_fails_with(
        &with_section(b"STRS", |d| d.push(b'x')),
        "belong to no string",
    );
}

#[test]
fn table_rules_are_checked_on_read() {
    // BRDR holds [0 63 | -1000 0 500 1000 | -10 0].
    let b = with_section(b"BRDR", |d| put_u32(d, 8, 600));
    assert_fails_with(&b, "not strictly increasing");
    let b = with_section(b"BRDR", |d| put_u32(d, 12, 5));
    assert_fails_with(&b, "do not contain 0");
    let b = with_section(b"DISP", |d| put_u32(d, 16, f32::NAN.to_bits()));
    assert_fails_with(&b, "not finite");
    let b = with_section(b"XFRM", |d| put_u32(d, 8 + 20, f32::INFINITY.to_bits()));
    assert_fails_with(&b, "non-finite");
    let b = with_section(b"TABL", |d| d[8] = 0);
    assert_fails_with(&b, "fapID 0 is outside");
    let b = with_section(b"TABL", |d| d[9] = 65);
    assert_fails_with(&b, "highLevelSelect 65");
    let b = with_section(b"STRS", |d| {
        let last = d.len() - 1;
        d[last] = 0xff;
    });
    assert_fails_with(&b, "not valid UTF-8");
}

#[test]
fn many_repeated_long_names_exceed_the_budget() {
    // 20 000 meshes all naming one 64 KiB string: 1.3 GB of names from a ~0.7 MB file.
    let name = "n".repeat(65_536);
    let mut strs = Vec::new();
    strs.extend_from_slice(&3u32.to_le_bytes());
    for (off, len) in [(0u32, 0u32), (0, 0), (0, 65_536)] {
        strs.extend_from_slice(&off.to_le_bytes());
        strs.extend_from_slice(&len.to_le_bytes());
    }
    strs.extend_from_slice(name.as_bytes());
    let n = 20_000u32;
    let mut mesh = Vec::new();
    mesh.extend_from_slice(&n.to_le_bytes());
    mesh.extend_from_slice(&32u32.to_le_bytes());
    let mut brdr = Vec::new();
    for i in 0..n {
        for v in [2, i, 1, 0, 0, 0, 0, 0] {
            mesh.extend_from_slice(&v.to_le_bytes());
        }
        brdr.extend_from_slice(&0i32.to_le_bytes());
    }
    // One table (FAP 3, highLevelSelect 1) owning all meshes.
    let mut tabl = Vec::new();
    for v in [1u32, 24, u32::from_le_bytes([3, 1, 0, 0]), 0, n, 0, 0, 0] {
        tabl.extend_from_slice(&v.to_le_bytes());
    }
    let dir0 = |size: u32| [0u32.to_le_bytes(), size.to_le_bytes()].concat();
    let secs = vec![
        Raw {
            kind: *b"STRS",
            flags: 1,
            data: strs,
        },
        Raw {
            kind: *b"META",
            flags: 1,
            data: [0u32.to_le_bytes(), 1u32.to_le_bytes()].concat(),
        },
        Raw {
            kind: *b"TABL",
            flags: 1,
            data: tabl,
        },
        Raw {
            kind: *b"MESH",
            flags: 1,
            data: mesh,
        },
        Raw {
            kind: *b"XFRM",
            flags: 1,
            data: dir0(48),
        },
        Raw {
            kind: *b"BRDR",
            flags: 1,
            data: brdr,
        },
        Raw {
            kind: *b"INDX",
            flags: 1,
            data: vec![],
        },
        Raw {
            kind: *b"DISP",
            flags: 1,
            data: vec![],
        },
    ];
    let b = assemble(0, &[0; 32], &secs);
    assert_fails_with(&b, "far more bytes than the file holds");
}

proptest! {
    #![proptest_config(ProptestConfig::with_cases(2000))]

    /// Random edits of section bytes with the checksums made right again reach the deep
    /// checks: whatever they do, the reader returns (Ok or Err) without panicking.
    #[test]
    fn random_section_edits_never_panic(which in 0usize..9, edits in proptest::collection::vec((any::<prop::sample::Index>(), any::<u8>()), 1..6),
                                        cut in proptest::option::of(any::<prop::sample::Index>())) {
        let (minor, hash, mut secs) = split(&sample_bytes());
        let d = &mut secs[which].data;
        if !d.is_empty() {
            for (i, v) in &edits {
                let at = i.index(d.len());
                d[at] = *v;
            }
        }
        if let Some(c) = cut {
            let len = d.len();
            d.truncate(c.index(len + 1));
        }
        match read_fdt(&assemble(minor, &hash, &secs)) {
            Err(e) => prop_assert!(!e.to_string().is_empty()),
            // What the reader accepts is valid: it writes back and reads to the same tables.
            Ok(file) => {
                let again = read_fdt(&file.write_back().unwrap()).unwrap();
                prop_assert_eq!(again.tables, file.tables);
                prop_assert_eq!(again.pivots, file.pivots);
            }
        }
    }

    #[test]
    fn random_bytes_never_panic(bytes in proptest::collection::vec(any::<u8>(), 0..600)) {
        let _ = read_fdt(&bytes);
        let _ = read_fdt_header(&bytes);
    }
}

/// The messages people see, one per kind of damage, reviewed as a snapshot.
#[test]
fn error_messages_snapshot() {
    let bytes = sample_bytes();
    let mut cases: Vec<(&str, Vec<u8>)> = vec![
        ("empty file", vec![]),
        ("a VRML file", b"#VRML V2.0 utf8\n".to_vec()),
        ("cut inside the header", bytes[..40].to_vec()),
        ("cut after the header", bytes[..500].to_vec()),
        ("one byte too many", [bytes.as_slice(), &[0]].concat()),
    ];
    let mut flip = |name, at: usize| {
        let mut b = bytes.clone();
        b[at] ^= 0x10;
        cases.push((name, b));
    };
    flip("bit flip in the header", 20);
    flip("bit flip in the section table", 100);
    flip("bit flip in the MESH section", 0x290);
    let mut v2 = bytes.clone();
    v2[8] = 2;
    fix_header_crc(&mut v2);
    cases.push(("major version 2", v2));
    cases.push((
        "absurd MESH count",
        with_section(b"MESH", |d| put_u32(d, 0, u32::MAX)),
    ));
    cases.push((
        "borders not increasing",
        with_section(b"BRDR", |d| put_u32(d, 8, 600)),
    ));
    cases.push((
        "NaN displacement",
        with_section(b"DISP", |d| put_u32(d, 16, f32::NAN.to_bits())),
    ));
    cases.push((
        "index beyond the vertex count",
        with_section(b"NVTX", |d| put_u32(d, 12, 50)),
    ));
    let text: String = cases
        .iter()
        .map(|(name, b)| format!("{name}:\n  {}\n", read_fdt(b).unwrap_err()))
        .collect();
    insta::assert_snapshot!(text);
}
