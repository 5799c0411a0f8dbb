//! The FAP implementation table: for each FAP, how the modelers implement it.
//!
//! Placeholder types; the modelers work defines the schema, the default table
//! (`semantics/mpeg4/fap_impl.toml`) and how `semantics.toml` overrides entries.

/// The implementation table for all FAPs (defaults plus model overrides).
#[derive(Debug, Clone, Default, PartialEq)]
pub struct FapImplTable {}
