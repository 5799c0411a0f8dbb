//! Any bytes as glTF (JSON or GLB; only embedded buffers): the scene reader returns a scene or
//! diagnostics, never panics, and every triangle of an accepted scene indexes its mesh's
//! positions; the table reader (`fdt_formats::gltf_tables`) returns tables or an error, never
//! panics, and what it accepts is well formed. Seeds: `tests/gltf/`.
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
    if let Ok(tables) = fdt_formats::gltf_tables::read_tables(data) {
        for t in &tables.tables {
            for m in &t.meshes {
                assert!(m.borders.windows(2).all(|w| w[0] < w[1]), "borders increase");
                assert_eq!(m.borders.iter().filter(|&&b| b == 0).count(), 1, "one 0 border");
                assert_eq!(
                    m.displacements.len(),
                    m.indices.len() * (m.borders.len() - 1),
                    "displacement count"
                );
            }
        }
    }
});
