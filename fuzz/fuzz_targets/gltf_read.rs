//! Any bytes as glTF (JSON or GLB; only embedded buffers): the reader returns a scene or
//! diagnostics, never panics, and every triangle of an accepted scene indexes its mesh's
//! positions. Seeds: `tests/gltf/`.
#![no_main]

use fdt_diag::SourceMap;
use libfuzzer_sys::fuzz_target;

fuzz_target!(|data: &[u8]| {
    let mut sources = SourceMap::new();
    if let Ok((scene, _)) = fdt_scene::gltf_in::read_bytes(data, "fuzz.glb", None, &mut sources) {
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
