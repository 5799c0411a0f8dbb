//! Scene IR and front ends for fdt-build.
//!
//! (Crate header: to be written by the front-end work; see docs/architecture.md.)

pub mod ir;
pub mod transform;

pub use ir::*;
pub use transform::{AxisAngle, TransformFields};
