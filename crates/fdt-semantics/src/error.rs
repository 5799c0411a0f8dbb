//! Why a semantics file could not be used.

use fdt_diag::Diagnostics;
use std::path::PathBuf;

/// Why [`crate::load_semantics`] failed: an unreadable file (exit code 2) or invalid input (exit
/// code 1).
#[derive(Debug, thiserror::Error)]
pub enum SemanticsError {
    /// The semantics file or the feature point list it names could not be read.
    #[error("cannot read {}: {message}", path.display())]
    Io {
        /// The path as it was opened.
        path: PathBuf,
        /// The operating system's message.
        message: String,
    },
    /// The file has errors (at least one in the list); warnings found before them are included.
    #[error("the semantics file has {} error(s)", .0.error_count())]
    Invalid(Diagnostics),
}

impl SemanticsError {
    /// The process exit code the binary uses for this error: 2 for I/O, 1 for invalid input.
    pub fn exit_code(&self) -> i32 {
        match self {
            SemanticsError::Io { .. } => 2,
            SemanticsError::Invalid(_) => 1,
        }
    }
}
