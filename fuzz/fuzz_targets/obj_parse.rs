//! Any text as Wavefront OBJ: the parser returns a scene or diagnostics, never panics, and every
//! triangle of an accepted scene indexes its mesh's positions. Seeds: `tests/obj/`.
#![no_main]

use fdt_diag::SourceMap;
use libfuzzer_sys::fuzz_target;

fuzz_target!(|data: &[u8]| {
    let text = String::from_utf8_lossy(data);
    let mut sources = SourceMap::new();
    let file = sources.add("fuzz.obj", text.as_ref());
    if let Ok((scene, _)) = fdt_scene::obj::parse(&text, file, "fuzz", None) {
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
    }
});
