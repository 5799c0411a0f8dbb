//! Writers and readers of MPEG-4 BIFS-text/VRML, JSON and glTF.

pub mod format;
pub mod inspect;
pub mod json;
pub mod model;
pub mod mpeg4_vrml;
pub mod names;
pub mod number;

pub use format::{Format, UnknownFormat};
pub use model::{AddedPivot, OutputModel};
