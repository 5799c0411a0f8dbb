//! Scene IR and front ends for fdt-build.
//!
//! (Crate header: to be written by the front-end work; see docs/architecture.md.)

pub mod gltf_in;
pub mod ir;
pub mod load;
pub mod obj;
pub mod transform;
pub mod triangulate;
pub mod vrml;

pub use ir::*;
pub use transform::{AxisAngle, TransformFields};

use fdt_diag::Diagnostics;

/// Why a model could not be loaded.
#[derive(Debug)]
pub enum LoadError {
    /// The file (or an Inline'd file) could not be read: exit code 2.
    Io {
        /// The path as given.
        path: std::path::PathBuf,
        /// The operating system's message.
        message: String,
    },
    /// The input has errors (at least one in the list): exit code 1.
    Invalid(Diagnostics),
}

/// A loaded scene with its warnings, or why it could not be loaded.
pub type LoadResult = Result<(Scene, Diagnostics), LoadError>;
