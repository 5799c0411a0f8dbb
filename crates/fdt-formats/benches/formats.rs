//! Write and read speed of the text formats on a synthetic 40 000-vertex face with 60 tables
//! of 2 000 vertices × 3 intervals each (about the size of a dense production head).

use criterion::{Criterion, criterion_group, criterion_main};
use fdt_diag::SourceMap;
use fdt_formats::mpeg4_vrml::{self, Flavour};
use fdt_formats::{OutputModel, json};
use fdt_scene::{Appearance, Mesh, MeshId, Node, NodeId, NodeKind, Polygons, Scene};
use fdt_table::{FaceDefMesh, FaceDefTables, FapTable};
use glam::DVec3;
use std::hint::black_box;

fn model() -> (Scene, FaceDefTables) {
    let n = 200u32;
    let mut positions = Vec::new();
    for y in 0..n {
        for x in 0..n {
            positions.push(DVec3::new(
                f64::from(x) * 0.013,
                f64::from(y) * 0.017,
                (f64::from(x * y) * 1e-4).sin(),
            ));
        }
    }
    let mut polygons = Polygons::default();
    for y in 0..n - 1 {
        for x in 0..n - 1 {
            let i = y * n + x;
            polygons.push(&[i, i + 1, i + n + 1, i + n]);
        }
    }
    let mesh = Mesh {
        name: Some("Skin".into()),
        node: Some(NodeId(0)),
        positions,
        polygons,
        ccw: true,
        solid: true,
        convex: true,
        normal_per_vertex: true,
        ..Mesh::default()
    };
    let scene = Scene {
        nodes: vec![Node {
            name: Some("SkinShape".into()),
            parent: None,
            children: vec![],
            kind: NodeKind::Shape {
                mesh: Some(MeshId(0)),
                appearance: Appearance::default(),
            },
            use_of: None,
            span: None,
        }],
        roots: vec![NodeId(0)],
        meshes: vec![mesh],
        ..Scene::default()
    };
    let tables = FaceDefTables {
        tables: (3..63u8)
            .map(|f| {
                let indices: Vec<u32> = (0..2000)
                    .map(|k| (k * 17 + u32::from(f) * 101) % (n * n))
                    .collect();
                let displacements = (0..indices.len() * 3)
                    .map(|k| {
                        let v = (k as f32 * 0.37 + f32::from(f)).sin() * 1e-3;
                        [v, -v * 0.5, v * 0.25]
                    })
                    .collect();
                FapTable {
                    fap_id: f,
                    high_level_select: 1,
                    meshes: vec![FaceDefMesh {
                        target: "Skin".into(),
                        borders: vec![-1000, 0, 500, 1000],
                        indices,
                        displacements,
                    }],
                    transforms: vec![],
                }
            })
            .collect(),
    };
    (scene, tables)
}

fn bench(c: &mut Criterion) {
    let (scene, tables) = model();
    let m = OutputModel::new("bench", &scene, &tables);
    let wrl = mpeg4_vrml::write(&m, Flavour::Wrl).unwrap();
    let js = json::write(&m);
    let mut g = c.benchmark_group("formats");
    g.sample_size(10);
    g.bench_function("wrl_write", |b| {
        b.iter(|| black_box(mpeg4_vrml::write(&m, Flavour::Wrl).unwrap()))
    });
    g.bench_function("wrl_read", |b| {
        b.iter(|| {
            let mut s = SourceMap::new();
            let f = s.add("b.wrl", String::new());
            black_box(mpeg4_vrml::read(&wrl, f, &s).unwrap())
        })
    });
    g.bench_function("json_write", |b| b.iter(|| black_box(json::write(&m))));
    g.bench_function("json_read", |b| {
        b.iter(|| black_box(json::read(&js).unwrap()))
    });
    g.finish();
    eprintln!("sizes: wrl {} bytes, json {} bytes", wrl.len(), js.len());
}

criterion_group!(benches, bench);
criterion_main!(benches);
