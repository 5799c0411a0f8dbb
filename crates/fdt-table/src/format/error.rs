//! Errors of the `.fdt` reader and writer.

use crate::validate::TableError;

/// Why a `.fdt` file could not be read or written. Every message says what is wrong and, for a
/// corrupt file, where (a byte offset).
#[derive(Debug, Clone, PartialEq, Eq, thiserror::Error)]
pub enum FdtError {
    /// The file does not start with the `.fdt` magic.
    #[error(
        "not an .fdt file: it starts with {} ({:?}), an .fdt file starts with 89 46 44 54 0d 0a 1a 0a",
        hex(found),
        String::from_utf8_lossy(found)
    )]
    BadMagic {
        /// The first bytes found (up to 8).
        found: Vec<u8>,
    },
    /// The file ends before a part that must be there.
    #[error("truncated .fdt file: the {what} needs {needed} bytes but the file has {len}")]
    Truncated {
        /// Which part.
        what: String,
        /// Bytes needed.
        needed: u64,
        /// Bytes present.
        len: u64,
    },
    /// A major version this reader does not know.
    #[error(
        ".fdt version {major}.{minor} is not supported: this reader reads version 1.x (rebuild the file with a matching fdt-build)"
    )]
    UnsupportedVersion {
        /// Major version in the file.
        major: u16,
        /// Minor version in the file.
        minor: u16,
    },
    /// A stored CRC-32 does not match the bytes.
    #[error(
        "corrupt .fdt file: checksum of the {what} is {computed:08x}, the file says {stored:08x}"
    )]
    Checksum {
        /// Which part (header, section table, `MESH` section …).
        what: String,
        /// CRC-32 stored in the file.
        stored: u32,
        /// CRC-32 of the bytes.
        computed: u32,
    },
    /// Any other inconsistency of a file being read.
    #[error("corrupt .fdt file at byte {offset}: {message}")]
    Corrupt {
        /// Byte offset of the offending field or record.
        offset: u64,
        /// What is wrong.
        message: String,
    },
    /// The tables given to the writer break a rule of the IR.
    #[error("cannot write .fdt: {0}")]
    InvalidTables(#[from] TableError),
    /// The writer's input is not representable (too many items, bad meta).
    #[error("cannot write .fdt: {0}")]
    Unwritable(String),
    /// The stream [`crate::write_fdt_to`] writes into failed.
    #[error("cannot write .fdt: {0}")]
    Io(String),
}

impl From<std::io::Error> for FdtError {
    fn from(e: std::io::Error) -> FdtError {
        FdtError::Io(e.to_string())
    }
}

/// Bytes as `89 46 44 …`.
fn hex(bytes: &[u8]) -> String {
    let parts: Vec<String> = bytes.iter().map(|b| format!("{b:02x}")).collect();
    parts.join(" ")
}

impl FdtError {
    pub(crate) fn corrupt(offset: u64, message: impl Into<String>) -> FdtError {
        FdtError::Corrupt {
            offset,
            message: message.into(),
        }
    }
}
