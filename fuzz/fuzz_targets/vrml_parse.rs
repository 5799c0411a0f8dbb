//! VRML97 text (or gzip bytes): decoding, parsing and conversion to a scene return results or
//! diagnostics, never panic. Seeds: `tests/vrml/`, `tests/heads/`, `tests/bad-inputs/vrml-*`.
#![no_main]

use fdt_diag::SourceMap;
use libfuzzer_sys::fuzz_target;

fuzz_target!(|data: &[u8]| {
    let Ok((text, _bad_byte)) = fdt_scene::vrml::input::decode(data) else {
        return;
    };
    let mut sources = SourceMap::new();
    let file = sources.add("fuzz.wrl", text.clone());
    let (doc, _) = fdt_scene::vrml::parse(&text, file);
    let (scene, _) = fdt_scene::vrml::to_scene(&doc, &text);
    // Whatever the parser accepted must be a consistent scene.
    for mesh in &scene.meshes {
        for t in &mesh.triangles {
            for &i in t {
                assert!(
                    (i as usize) < mesh.positions.len(),
                    "triangle index out of range"
                );
            }
        }
    }
});
