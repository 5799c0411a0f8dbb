//! Compiling every FAP of the MediaPipe face, subdivided to about 30k and 500k vertices.
//!
//! The mesh is refined by midpoint subdivision (each triangle into four); new vertices are
//! appended, so the feature points keep their vertex numbers and the semantics still apply.

use criterion::{Criterion, criterion_group, criterion_main};
use fdt_diag::SourceMap;
use fdt_model::{CompileOptions, compile};
use fdt_scene::Polygons;
use fdt_semantics::FaceModel;
use glam::DVec3;
use std::collections::BTreeMap;
use std::path::PathBuf;
use std::time::Duration;

fn load() -> FaceModel {
    let dir = PathBuf::from(env!("CARGO_MANIFEST_DIR")).join("../../models/mediapipe-face");
    let mut sources = SourceMap::new();
    let (scene, _) = fdt_scene::load::load(&dir.join("mediapipe-face.obj"), &mut sources)
        .expect("the shipped MediaPipe mesh loads");
    let (sem, _) = fdt_semantics::load_semantics(&dir.join("semantics.toml"), &mut sources)
        .expect("its semantics load");
    fdt_semantics::resolve(scene, &sem, &sources)
        .expect("its semantics resolve")
        .0
}

/// One round of midpoint subdivision; shared edges share their midpoint.
fn subdivide(positions: &mut Vec<DVec3>, triangles: &[[u32; 3]]) -> Vec<[u32; 3]> {
    let mut mid: BTreeMap<(u32, u32), u32> = BTreeMap::new();
    let mut out = Vec::with_capacity(triangles.len() * 4);
    for t in triangles {
        let mut m = [0u32; 3];
        for k in 0..3 {
            let (a, b) = (t[k], t[(k + 1) % 3]);
            let key = (a.min(b), a.max(b));
            m[k] = *mid.entry(key).or_insert_with(|| {
                positions.push((positions[a as usize] + positions[b as usize]) * 0.5);
                (positions.len() - 1) as u32
            });
        }
        out.push([t[0], m[0], m[2]]);
        out.push([m[0], t[1], m[1]]);
        out.push([m[2], m[1], t[2]]);
        out.push([m[0], m[1], m[2]]);
    }
    out
}

/// The MediaPipe face subdivided until it has at least `min_vertices` vertices.
fn refined(base: &FaceModel, min_vertices: usize) -> FaceModel {
    let mut model = base.clone();
    let mesh = &mut model.scene.meshes[0];
    let mut tris = mesh.triangles.clone();
    while mesh.positions.len() < min_vertices {
        tris = subdivide(&mut mesh.positions, &tris);
    }
    let mut polys = Polygons::default();
    for t in &tris {
        polys.push(t);
    }
    mesh.triangle_polygon = (0..tris.len() as u32).collect();
    mesh.triangles = tris;
    mesh.polygons = polys;
    mesh.tex_coord_index = None;
    mesh.normal_index = None;
    mesh.tex_coords.clear();
    mesh.normals.clear();
    model
}

fn bench(c: &mut Criterion) {
    let base = load();
    let opts = CompileOptions {
        high_level: false,
        ..CompileOptions::default()
    };
    let mut group = c.benchmark_group("compile_all_faps");
    group.sample_size(10);
    group.measurement_time(Duration::from_secs(20));
    for (label, n) in [
        ("mediapipe_468", 0usize),
        ("mediapipe_30k", 25_000),
        ("mediapipe_500k", 400_000),
    ] {
        let model = refined(&base, n);
        let v = model.scene.meshes[0].positions.len();
        group.bench_function(format!("{label} ({v} vertices)"), |b| {
            b.iter(|| std::hint::black_box(compile(&model, &opts)))
        });
    }
    group.finish();
}

criterion_group!(benches, bench);
criterion_main!(benches);
