//! MPEG-4 standard tables, the `semantics.toml` schema and its resolution against a scene.
//!
//! (Header being written; see the module docs.)

pub mod error;
pub mod fap_impl;
pub mod fapu;
pub mod frame;
pub mod model;
pub mod parse;
pub mod resolve;
pub mod schema;
pub mod standard;
pub mod suggest;
pub mod summary;
pub mod support;

pub use error::SemanticsError;
pub use model::*;
pub use parse::{load_semantics, parse_feature_point_list, parse_semantics};
pub use resolve::resolve;
pub use schema::*;
pub use summary::{CheckSummary, summary};
pub use support::{FapSupport, fap_support};
