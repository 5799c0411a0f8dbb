//! MPEG-4 standard tables, the `semantics.toml` schema and its resolution against a scene.
//!
//! (Crate header: to be written by the semantics work; see docs/architecture.md.)

pub mod fap_impl;
pub mod model;

pub use model::*;
