//! The floors each stage is compared with.
//!
//! * **I/O floor** of a stage: reading its input file's bytes and writing its output's bytes
//!   (to a file in the same folder): what no implementation can avoid. [`io_floor`] does
//!   exactly that, with the same system calls the tool uses (`std::fs::read`, `std::fs::write`).
//! * **Memory floor** of an evaluation: copying the bytes that the evaluation touches
//!   ([`touched_bytes`]): for every table entry its vertex index (4 bytes) and the 24 bytes of
//!   its interval's offset and velocity, plus one read and one write of the 24-byte offset of
//!   every vertex of the output. [`MemoryFloor::copy`] copies a buffer of that size.

use fdt_table::{FaceDefTables, FapValues};
use std::path::Path;

/// Reads `input` and writes `output_bytes` to `output`; returns the bytes read.
pub fn io_floor(input: &Path, output: &Path, output_bytes: &[u8]) -> std::io::Result<usize> {
    let bytes = std::fs::read(input)?;
    std::fs::write(output, output_bytes)?;
    Ok(bytes.len())
}

/// Bytes an evaluation of `target` (of `vertices` vertices) at `faps` must touch at least:
/// 28 per active table entry, plus 24 read and 24 written per output vertex.
pub fn touched_bytes(
    tables: &FaceDefTables,
    target: &str,
    vertices: usize,
    faps: &FapValues,
) -> usize {
    let entries: usize = tables
        .tables
        .iter()
        .filter(|t| faps.amplitude(t.fap_id, t.high_level_select).is_some())
        .flat_map(|t| &t.meshes)
        .filter(|m| m.target == target)
        .map(|m| m.indices.len())
        .sum();
    entries * 28 + vertices * 48
}

/// A source and destination buffer of one size, for the memory floor.
#[derive(Debug, Clone)]
pub struct MemoryFloor {
    src: Vec<u64>,
    dst: Vec<u64>,
}

impl MemoryFloor {
    /// Buffers of at least `bytes` bytes each.
    pub fn new(bytes: usize) -> MemoryFloor {
        let words = bytes.div_ceil(8);
        MemoryFloor {
            src: (0..words as u64).collect(),
            dst: vec![0; words],
        }
    }

    /// The buffer size in bytes.
    pub fn bytes(&self) -> usize {
        self.src.len() * 8
    }

    /// Copies the source into the destination (one `memcpy`); returns a word of the result so
    /// the copy cannot be optimised away.
    pub fn copy(&mut self) -> u64 {
        self.dst.copy_from_slice(&self.src);
        self.dst.last().copied().unwrap_or(0)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn io_floor_reads_and_writes_the_bytes() {
        let dir = tempfile::tempdir().unwrap();
        let input = dir.path().join("in.obj");
        std::fs::write(&input, b"v 0 0 0\n").unwrap();
        let out = dir.path().join("out.fdt");
        assert_eq!(io_floor(&input, &out, &[7; 100]).unwrap(), 8);
        assert_eq!(std::fs::read(&out).unwrap(), vec![7; 100]);
        assert!(io_floor(&dir.path().join("missing"), &out, &[]).is_err());
    }

    #[test]
    fn touched_bytes_counts_active_entries_only() {
        use fdt_table::{FaceDefMesh, FapTable};
        let mesh = |target: &str| FaceDefMesh {
            target: target.into(),
            borders: vec![0, 100],
            indices: vec![0, 1, 2],
            displacements: vec![[0.0; 3]; 3],
        };
        let table = |fap_id| FapTable {
            fap_id,
            high_level_select: 1,
            meshes: vec![mesh("face"), mesh("eye")],
            transforms: vec![],
        };
        let tables = FaceDefTables {
            tables: vec![table(3), table(4)],
        };
        let mut faps = FapValues::new();
        faps.set(3, 50.0);
        assert_eq!(touched_bytes(&tables, "face", 10, &faps), 3 * 28 + 480);
        faps.set(4, -5.0);
        assert_eq!(touched_bytes(&tables, "face", 10, &faps), 6 * 28 + 480);
        let mut floor = MemoryFloor::new(17);
        assert_eq!(floor.bytes(), 24);
        assert_eq!(floor.copy(), 2);
    }
}
