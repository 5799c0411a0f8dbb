//! The binary `.fdt` format: a FaceDefTables a player can load fast and trust.
//!
//! Little-endian throughout. A 96-byte header (magic, version, file size, the caller's 32-byte
//! input hash, checksums) is followed by a section table: for each section its four-letter kind,
//! flags, offset, length and CRC-32. Sections start at 16-byte aligned offsets, so a player can
//! use the border, index and displacement arrays in place. Unknown sections are skipped unless
//! flagged required. The full specification is `docs/fdt-format.md` in the repository.
//!
//! [`write_fdt`] is deterministic: the same tables and meta give the same bytes. [`read_fdt`]
//! checks everything (magic, version, sizes, bounds, checksums, the table rules) and returns a
//! [`FdtError`] with a clear message for any corrupt or hostile file; it never panics and never
//! allocates more than a small multiple of the input's length.
//!
//! ```
//! use fdt_table::{FaceDefTables, FdtMeta, read_fdt, write_fdt};
//! let meta = FdtMeta { input_hash: [7; 32], tool_version: "fdt-build 0.1.0", model_name: "head",
//!                      ..FdtMeta::default() };
//! let bytes = write_fdt(&FaceDefTables::default(), &meta).unwrap();
//! let file = read_fdt(&bytes).unwrap();
//! assert_eq!(file.model_name, "head");
//! assert_eq!(file.header.input_hash, [7; 32]);
//! assert!(read_fdt(&bytes[..bytes.len() - 1]).is_err());
//! ```

mod error;
mod read;
mod write;

pub use error::FdtError;
pub use read::{read_fdt, read_fdt_header};
pub use write::{write_fdt, write_fdt_to};

use crate::ir::FaceDefTables;

/// The first eight bytes of every `.fdt` file: `\x89FDT\r\n\x1a\n` (non-ASCII first byte and a
/// CR LF pair catch text-mode transfers, as in PNG).
pub const MAGIC: [u8; 8] = [0x89, b'F', b'D', b'T', b'\r', b'\n', 0x1a, b'\n'];
/// The major version this crate reads and writes; files with another major version are refused.
pub const VERSION_MAJOR: u16 = 1;
/// The minor version this crate writes. Newer minor versions only add optional sections or
/// trailing record fields, which this reader skips.
pub const VERSION_MINOR: u16 = 1;
/// Size of the fixed header.
pub const HEADER_SIZE: usize = 96;
/// Size of one section table entry.
pub const SECTION_ENTRY_SIZE: usize = 32;
/// Alignment of every section's offset.
pub const ALIGN: usize = 16;
/// Section flag: a reader that does not know this section kind must refuse the file.
pub const FLAG_REQUIRED: u32 = 1;

/// Section kinds of version 1.
pub mod kind {
    /// String table (UTF-8 names).
    pub const STRS: [u8; 4] = *b"STRS";
    /// Model name and tool version.
    pub const META: [u8; 4] = *b"META";
    /// One record per FaceDefTables (fapID, highLevelSelect, its meshes and transforms).
    pub const TABL: [u8; 4] = *b"TABL";
    /// One record per FaceDefMesh.
    pub const MESH: [u8; 4] = *b"MESH";
    /// All interval borders, `i32`.
    pub const BRDR: [u8; 4] = *b"BRDR";
    /// All coordinate indices, `u32`.
    pub const INDX: [u8; 4] = *b"INDX";
    /// All displacements, `f32` x, y, z.
    pub const DISP: [u8; 4] = *b"DISP";
    /// One record per FaceDefTransform.
    pub const XFRM: [u8; 4] = *b"XFRM";
    /// Optional: neutral vertex count of each target mesh.
    pub const NVTX: [u8; 4] = *b"NVTX";
    /// Optional (since 1.1): the pivot Transforms the compiler inserted into the scene.
    pub const PIVT: [u8; 4] = *b"PIVT";
}

/// A Transform the compiler inserted into the scene (the input had none with the right
/// `center` for an eyeball or head rotation), which the tables' FaceDefTransforms drive.
///
/// A player that animates the *input* scene with a `.fdt` inserts these first, in list order,
/// each directly above the nodes it wraps (a later pivot that wraps the same nodes as an earlier
/// one ends up inside it); a scene written by fdt-build already has them.
#[derive(Debug, Clone, PartialEq)]
pub struct FdtPivot {
    /// DEF name of the Transform: the name the tables' transform targets use.
    pub name: String,
    /// Its `center`, in the coordinates of the wrapped nodes' parent.
    pub center: [f64; 3],
    /// Names of the nodes it wraps: siblings, in their order under their parent.
    pub wraps: Vec<String>,
}

/// What the caller stores in a `.fdt` besides the tables.
#[derive(Debug, Clone, Copy, Default, PartialEq)]
pub struct FdtMeta<'a> {
    /// Content hash of the build's inputs (for build caches); written verbatim into the header.
    pub input_hash: [u8; 32],
    /// The program that wrote the file, e.g. `"fdt-build 0.1.0"`.
    pub tool_version: &'a str,
    /// The model's name (`[model] name` of `semantics.toml`).
    pub model_name: &'a str,
    /// Optional: the neutral vertex count of target meshes, so a player can check that its
    /// mesh matches. Targets must be distinct; every table index on a listed target must be
    /// below its count. Empty: no `NVTX` section.
    pub vertex_counts: &'a [(&'a str, u32)],
    /// Optional: the pivot Transforms the compiler inserted (see [`FdtPivot`]). Names must be
    /// distinct and non-empty, each pivot wraps at least one named node, centres are finite.
    /// Empty: no `PIVT` section.
    pub pivots: &'a [FdtPivot],
}

/// The fixed header of a `.fdt` file, as [`read_fdt_header`] returns it.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct FdtHeader {
    /// Major format version (always [`VERSION_MAJOR`] once read).
    pub version_major: u16,
    /// Minor format version.
    pub version_minor: u16,
    /// Total file length in bytes, as the header states it.
    pub file_size: u64,
    /// Number of sections.
    pub section_count: u32,
    /// The input hash the writer stored.
    pub input_hash: [u8; 32],
}

/// One entry of the section table.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct SectionInfo {
    /// Four ASCII letters, e.g. `*b"MESH"`.
    pub kind: [u8; 4],
    /// [`FLAG_REQUIRED`] or 0.
    pub flags: u32,
    /// Byte offset from the start of the file (a multiple of [`ALIGN`]).
    pub offset: u64,
    /// Length in bytes.
    pub length: u64,
    /// CRC-32 (IEEE) of the section's bytes.
    pub crc32: u32,
}

/// A decoded `.fdt` file.
#[derive(Debug, Clone, PartialEq)]
pub struct FdtFile {
    /// The header.
    pub header: FdtHeader,
    /// The section table, in file order (including sections this reader skipped).
    pub sections: Vec<SectionInfo>,
    /// The model's name.
    pub model_name: String,
    /// The program that wrote the file.
    pub tool_version: String,
    /// Neutral vertex counts of target meshes, if the file has them.
    pub vertex_counts: Vec<(String, u32)>,
    /// Pivot Transforms the compiler inserted into the scene, if the file lists them.
    pub pivots: Vec<FdtPivot>,
    /// The tables.
    pub tables: FaceDefTables,
}

impl FdtFile {
    /// Writes the file back: the same tables, name, tool, input hash, vertex counts and pivots.
    /// For a file this crate wrote, the bytes are those read ([`write_fdt`] is canonical).
    pub fn write_back(&self) -> Result<Vec<u8>, FdtError> {
        let counts: Vec<(&str, u32)> = self
            .vertex_counts
            .iter()
            .map(|(n, c)| (n.as_str(), *c))
            .collect();
        let meta = FdtMeta {
            input_hash: self.header.input_hash,
            tool_version: &self.tool_version,
            model_name: &self.model_name,
            vertex_counts: &counts,
            pivots: &self.pivots,
        };
        write_fdt(&self.tables, &meta)
    }
}
