//! FaceDefTables IR, evaluator and the binary `.fdt` format.

pub mod ir;

pub use ir::*;
