//! Any text as an MPEG-4 ASCII `.fap` stream: the reader returns a stream or diagnostics, never
//! panics. Seeds: `tests/fap/`.
#![no_main]

use fdt_diag::SourceMap;
use libfuzzer_sys::fuzz_target;

fuzz_target!(|data: &[u8]| {
    let text = String::from_utf8_lossy(data);
    let mut sources = SourceMap::new();
    let file = sources.add("fuzz.fap", text.as_ref());
    let _ = fdt_fap::read(sources.text(file), file);
});
