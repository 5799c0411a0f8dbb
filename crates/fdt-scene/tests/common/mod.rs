//! Helpers shared by the VRML tests.
#![allow(dead_code)] // each test binary uses a different subset

use fdt_scene::{MeshId, NodeId, NodeKind, Scene};
use glam::{DMat4, DVec3};
use std::path::PathBuf;

/// `tests/vrml/<sub>` of the repository, relative to the crate directory (cargo runs tests
/// there), so rendered diagnostics carry no machine-specific path.
pub fn corpus(sub: &str) -> PathBuf {
    PathBuf::from("../../tests/vrml").join(sub)
}

/// Every file of a corpus directory (not recursing), sorted.
pub fn files(sub: &str) -> Vec<PathBuf> {
    let mut v: Vec<PathBuf> = std::fs::read_dir(corpus(sub))
        .expect("corpus directory")
        .filter_map(|e| e.ok().map(|e| e.path()))
        .filter(|p| p.is_file())
        .collect();
    v.sort();
    v
}

/// Every drawn mesh instance: (mesh, its world matrix), following `USE` nodes into the
/// subtree of the node they refer to.
pub fn instances(scene: &Scene) -> Vec<(MeshId, DMat4)> {
    fn walk(scene: &Scene, n: NodeId, m: DMat4, out: &mut Vec<(MeshId, DMat4)>, depth: usize) {
        assert!(depth < 1000, "scene too deep");
        let node = scene.node(n);
        let m = match &node.kind {
            NodeKind::Transform(t) => m * t.matrix(),
            _ => m,
        };
        if let NodeKind::Shape {
            mesh: Some(mesh), ..
        } = node.kind
        {
            out.push((mesh, m));
        }
        let children = match node.use_of {
            Some(orig) => &scene.node(orig).children,
            None => &node.children,
        };
        // A Switch draws only its chosen child.
        if let NodeKind::Group(fdt_scene::GroupKind::Switch { which_choice }) = node.kind {
            if let Some(&c) = usize::try_from(which_choice)
                .ok()
                .and_then(|i| children.get(i))
            {
                walk(scene, c, m, out, depth + 1);
            }
            return;
        }
        for &c in children {
            walk(scene, c, m, out, depth + 1);
        }
    }
    let mut out = Vec::new();
    for &r in &scene.roots {
        walk(scene, r, DMat4::IDENTITY, &mut out, 0);
    }
    out
}

/// World positions of every drawn mesh instance, concatenated.
pub fn world_vertices(scene: &Scene) -> Vec<DVec3> {
    instances(scene)
        .into_iter()
        .flat_map(|(mesh, m)| {
            scene
                .mesh(mesh)
                .positions
                .iter()
                .map(move |p| m.transform_point3(*p))
                .collect::<Vec<_>>()
        })
        .collect()
}

/// Asserts two point lists are equal within 1e-9.
pub fn assert_points(got: &[DVec3], want: &[[f64; 3]]) {
    assert_eq!(got.len(), want.len(), "{got:?}");
    for (g, w) in got.iter().zip(want) {
        let w = DVec3::from_array(*w);
        assert!((*g - w).length() < 1e-9, "got {g}, want {w} (all: {got:?})");
    }
}
