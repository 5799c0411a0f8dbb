//! semantics.toml text and feature point lists: parsing and checking return a schema or
//! diagnostics, never panic. Seeds: `tests/semantics/`, `models/*/semantics.toml`.
#![no_main]

use fdt_diag::SourceMap;
use libfuzzer_sys::fuzz_target;

fuzz_target!(|data: &[u8]| {
    let text = String::from_utf8_lossy(data);
    let mut sources = SourceMap::new();
    let _ = fdt_semantics::parse_semantics("fuzz.toml", &text, &mut sources);
    let _ = fdt_semantics::parse_feature_point_list("fuzz.tsv", &text, &mut sources);
});
