//! Any bytes as a `.fdt`: the reader returns Ok or Err, never panics; what it accepts writes
//! back and reads to the same tables. Seed: `tests/fdt/sample.fdt`.
#![no_main]

use fdt_table::{FdtMeta, read_fdt, read_fdt_header, write_fdt};
use libfuzzer_sys::fuzz_target;

fuzz_target!(|data: &[u8]| {
    let _ = read_fdt_header(data);
    if let Ok(file) = read_fdt(data) {
        let counts: Vec<(&str, u32)> = file
            .vertex_counts
            .iter()
            .map(|(n, c)| (n.as_str(), *c))
            .collect();
        let meta = FdtMeta {
            input_hash: file.header.input_hash,
            tool_version: &file.tool_version,
            model_name: &file.model_name,
            vertex_counts: &counts,
        };
        if let Ok(bytes) = write_fdt(&file.tables, &meta) {
            let again = read_fdt(&bytes).expect("written bytes read back");
            assert_eq!(again.tables, file.tables);
        }
    }
});
