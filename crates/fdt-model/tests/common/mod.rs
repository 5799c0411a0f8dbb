//! Shared helpers of the skin tests: the shipped MediaPipe face, compiled once per test binary.
#![allow(dead_code)]

use fdt_diag::SourceMap;
use fdt_model::{CompileOptions, Compiled, Context, compile};
use fdt_semantics::FaceModel;
use std::path::PathBuf;
use std::sync::OnceLock;

/// The repository root.
pub fn repo() -> PathBuf {
    PathBuf::from(env!("CARGO_MANIFEST_DIR")).join("../..")
}

/// Loads a shipped model (`models/<name>/<name>.obj` with its `semantics.toml`).
pub fn load_model(name: &str, file: &str) -> FaceModel {
    let dir = repo().join("models").join(name);
    let mut sources = SourceMap::new();
    let (scene, _) = match fdt_scene::load::load(&dir.join(file), &mut sources) {
        Ok(s) => s,
        Err(e) => panic!("cannot load {name}: {e:?}"),
    };
    let (sem, _) = match fdt_semantics::load_semantics(&dir.join("semantics.toml"), &mut sources) {
        Ok(s) => s,
        Err(e) => panic!("cannot read the semantics of {name}: {e:?}"),
    };
    match fdt_semantics::resolve(scene, &sem, &sources) {
        Ok((m, _)) => m,
        Err(d) => panic!("{}", sources.render_all(&d)),
    }
}

/// The small test head (`tests/heads/small-head.wrl` with its semantics).
pub fn small_head() -> FaceModel {
    let root = repo();
    let mut sources = SourceMap::new();
    let (scene, _) =
        fdt_scene::load::load(&root.join("tests/heads/small-head.wrl"), &mut sources).unwrap();
    let (sem, _) =
        fdt_semantics::load_semantics(&root.join("tests/heads/small-head.toml"), &mut sources)
            .unwrap();
    fdt_semantics::resolve(scene, &sem, &sources).unwrap().0
}

/// The MediaPipe canonical face (mouth and eyes closed by triangles).
pub fn mediapipe() -> &'static FaceModel {
    static M: OnceLock<FaceModel> = OnceLock::new();
    M.get_or_init(|| load_model("mediapipe-face", "mediapipe-face.obj"))
}

/// The MediaPipe face compiled with the default options (low-level FAPs only).
pub fn mediapipe_compiled() -> &'static Compiled {
    static C: OnceLock<Compiled> = OnceLock::new();
    C.get_or_init(|| {
        compile(
            mediapipe(),
            &CompileOptions {
                high_level: false,
                ..CompileOptions::default()
            },
        )
    })
}

/// A context over the MediaPipe face.
pub fn mediapipe_ctx() -> Context<'static> {
    Context::new(mediapipe())
}

use fdt_scene::{Appearance, Mesh, MeshId, Node, NodeId, NodeKind, Scene};
use fdt_semantics::fap_impl::FapImplTable;
use fdt_semantics::{FaceFrame, Fapu, FeaturePoint, FpId, FpSource, Role, RoleObject};
use glam::DVec3;
use std::collections::BTreeMap;

/// A one-mesh face model in the world frame, with the given vertex feature points.
pub fn synthetic(
    positions: Vec<DVec3>,
    triangles: Vec<[u32; 3]>,
    fps: &[(&str, u32)],
    unit: f64,
) -> FaceModel {
    let mut polygons = fdt_scene::Polygons::default();
    for t in &triangles {
        polygons.push(t);
    }
    let mesh = Mesh {
        name: Some("face".into()),
        node: Some(NodeId(0)),
        positions: positions.clone(),
        polygons,
        triangle_polygon: (0..triangles.len() as u32).collect(),
        triangles,
        ccw: true,
        ..Mesh::default()
    };
    let scene = Scene {
        nodes: vec![Node {
            name: Some("face".into()),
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
    let mut roles = BTreeMap::new();
    roles.insert(
        Role::Skin,
        RoleObject {
            node: NodeId(0),
            name: "face".into(),
            meshes: vec![MeshId(0)],
        },
    );
    let feature_points = fps
        .iter()
        .map(|(l, v)| {
            let id: FpId = l.parse().unwrap();
            (
                id,
                FeaturePoint {
                    id,
                    position: positions[*v as usize],
                    source: FpSource::Vertex {
                        mesh: MeshId(0),
                        vertex: *v,
                    },
                },
            )
        })
        .collect();
    FaceModel {
        name: "synthetic".into(),
        scene,
        roles,
        feature_points,
        absent_feature_points: BTreeMap::new(),
        frame: FaceFrame::WORLD,
        fapu: Fapu {
            irisd: unit,
            es: unit,
            ens: unit,
            mns: unit,
            mw: unit,
            au: 1e-5,
        },
        fap_table: FapImplTable::standard(),
    }
}

/// A mouth on a grid: `x, y` in [-2, 2] with step 0.25, z from `height`, a slit along y = 0 for
/// |x| < 1 whose lower lip is a separate row of vertices, `gap` below the upper one; `closed`
/// joins the two rows with triangles (as the MediaPipe mesh closes its mouth).
/// Returns the model and the index of each lower-row vertex.
pub fn mouth(closed: bool, gap: f64, height: impl Fn(f64, f64) -> f64) -> (FaceModel, Vec<u32>) {
    let n = 17usize;
    let h = 0.25;
    let coord = |i: usize| -2.0 + h * i as f64;
    let mut pos = Vec::new();
    for j in 0..n {
        for i in 0..n {
            let (x, y) = (coord(i), coord(j));
            pos.push(DVec3::new(x, y, height(x, y)));
        }
    }
    let id = |i: usize, j: usize| (j * n + i) as u32;
    let mid = 8usize; // row y = 0
    let in_slit = |i: usize| coord(i).abs() < 1.0 - 1e-9;
    // The lower row: duplicates of the slit's interior vertices.
    let mut lower = vec![u32::MAX; n];
    for (i, slot) in lower.iter_mut().enumerate() {
        if in_slit(i) {
            let (x, y) = (coord(i), -gap);
            pos.push(DVec3::new(x, y, height(x, y)));
            *slot = (pos.len() - 1) as u32;
        }
    }
    let low = |i: usize| if in_slit(i) { lower[i] } else { id(i, mid) };
    let mut tris = Vec::new();
    for j in 0..n - 1 {
        for i in 0..n - 1 {
            // Cells just below the slit use the lower row on their top edge.
            let (a, b) = if j + 1 == mid {
                (low(i), low(i + 1))
            } else {
                (id(i, j + 1), id(i + 1, j + 1))
            };
            let (c, d) = (id(i, j), id(i + 1, j));
            tris.push([c, d, b]);
            tris.push([c, b, a]);
        }
    }
    if closed {
        for i in 0..n - 1 {
            if in_slit(i) || in_slit(i + 1) {
                let (u0, u1) = (id(i, mid), id(i + 1, mid));
                let (l0, l1) = (low(i), low(i + 1));
                if l0 != u0 {
                    tris.push([l0, l1, u0]);
                }
                if l1 != u1 {
                    tris.push([l1, u1, u0]);
                }
            }
        }
    }
    let p = |x: f64, y: f64| {
        id(
            ((x + 2.0) / h).round() as usize,
            ((y + 2.0) / h).round() as usize,
        )
    };
    let lo = |x: f64| lower[((x + 2.0) / h).round() as usize];
    let fps = [
        ("2.2", p(0.0, 0.0)),
        ("2.3", lo(0.0)),
        ("2.4", p(1.0, 0.0)),
        ("2.5", p(-1.0, 0.0)),
        ("2.6", p(0.5, 0.0)),
        ("2.7", p(-0.5, 0.0)),
        ("2.8", lo(0.5)),
        ("2.9", lo(-0.5)),
        ("8.1", p(0.0, 0.5)),
        ("8.2", p(0.0, -0.5)),
        ("8.3", p(1.5, 0.0)),
        ("8.4", p(-1.5, 0.0)),
        ("9.15", p(0.0, 1.5)),
        ("9.1", p(0.75, 1.5)),
        ("9.2", p(-0.75, 1.5)),
        ("2.10", p(0.0, -1.5)),
        ("2.11", p(1.0, -1.5)),
        ("2.12", p(-1.0, -1.5)),
        ("2.1", p(0.0, -2.0)),
        ("5.1", p(1.75, -0.5)),
        ("5.2", p(-1.75, -0.5)),
    ];
    let lower_ids = lower.iter().copied().filter(|v| *v != u32::MAX).collect();
    (synthetic(pos, tris, &fps, 0.001), lower_ids)
}
