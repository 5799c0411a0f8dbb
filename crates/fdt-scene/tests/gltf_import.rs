//! glTF front end: node hierarchy, TRS and matrix nodes, primitives, morph targets, errors.

use fdt_diag::SourceMap;
use fdt_scene::{GroupKind, LoadError, NodeKind, Scene, TransformFields, gltf_in};
use glam::{DMat4, DQuat, DVec2, DVec3};
use std::path::{Path, PathBuf};

fn repo() -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR")).join("../..")
}

fn load(rel: &str) -> Scene {
    let mut sources = SourceMap::new();
    match gltf_in::read(&repo().join(rel), &mut sources) {
        Ok((scene, warnings)) => {
            assert!(warnings.is_empty(), "{}", sources.render_all(&warnings));
            scene
        }
        Err(LoadError::Invalid(d)) => panic!("{}", sources.render_all(&d)),
        Err(e) => panic!("{e:?}"),
    }
}

fn transform(scene: &Scene, name: &str) -> TransformFields {
    match &scene.node(scene.find_node(name).unwrap()).kind {
        NodeKind::Transform(t) => *t,
        other => panic!("{name} is {other:?}"),
    }
}

fn close(a: DMat4, b: DMat4) -> bool {
    (0..4).all(|c| (a.col(c) - b.col(c)).abs().max_element() < 1e-6)
}

fn check_hierarchy_morph(scene: &Scene) {
    // The scene root, then the glTF hierarchy as Transforms.
    assert_eq!(scene.roots.len(), 1);
    let root = scene.node(scene.roots[0]);
    assert_eq!(root.name.as_deref(), Some("HeadScene"));
    assert_eq!(root.kind, NodeKind::Group(GroupKind::Group));
    let head = scene.find_node("Head").unwrap();
    assert_eq!(scene.node(head).parent, Some(scene.roots[0]));
    let kids: Vec<_> = scene
        .node(head)
        .children
        .iter()
        .map(|&c| scene.node(c).name.clone().unwrap())
        .collect();
    assert_eq!(kids, ["LeftEye", "Jaw", "Sheared"]);

    // TRS node: the quaternion as an axis-angle.
    let h = transform(scene, "Head");
    assert!((h.translation - DVec3::new(0.0, 1.5, 0.0)).length() < 1e-6);
    assert!((h.rotation.axis.normalize() - DVec3::Y).length() < 1e-6);
    assert!((h.rotation.angle - 30f64.to_radians()).abs() < 1e-6);
    assert!((h.scale - DVec3::splat(2.0)).length() < 1e-6);

    // Matrix node without shear: plain TRS.
    let e = transform(scene, "LeftEye");
    assert!((e.translation - DVec3::new(0.3, 0.2, 0.1)).length() < 1e-6);
    assert!((e.rotation.axis.normalize() - DVec3::Z).length() < 1e-6);
    assert!((e.rotation.angle - 90f64.to_radians()).abs() < 1e-6);
    assert!((e.scale - DVec3::new(1.0, 2.0, 1.0)).length() < 1e-6);
    assert_eq!(e.scale_orientation.angle, 0.0);

    // Matrix node with shear: exact through the scale orientation.
    let s = transform(scene, "Sheared");
    let shear = DMat4::from_cols_array(&[
        1.0, 0.0, 0.0, 0.0, 0.5, 1.0, 0.0, 0.0, 0.0, 0.0, 1.0, 0.0, 0.0, 0.0, -1.0, 1.0,
    ]);
    assert!(close(s.matrix(), shear));
    assert!(s.scale_orientation.angle.abs() > 1e-3);

    // An unnamed node takes its mesh's name; the primitive is a Shape under it.
    let face_node = scene.find_node("FaceMesh").unwrap();
    assert!(matches!(scene.node(face_node).kind, NodeKind::Transform(_)));
    assert_eq!(scene.node(face_node).parent, scene.find_node("Jaw"));
    let meshes = scene.meshes_under(face_node);
    assert_eq!(meshes.len(), 1);
    let m = scene.mesh(meshes[0]);
    assert_eq!(m.name.as_deref(), Some("FaceMesh"));
    assert_eq!(m.positions.len(), 4);
    assert_eq!(m.positions[2], DVec3::new(1.0, 1.0, 0.0));
    assert_eq!(m.triangles, vec![[0, 1, 2], [0, 2, 3]]);
    assert_eq!(m.polygons.len(), 2);
    assert_eq!(m.normals.len(), 4);
    // glTF's v runs down, VRML's t up.
    assert_eq!(m.tex_coords[2], DVec2::new(1.0, 1.0));
    assert!(!m.solid, "doubleSided material");

    // Morph targets with their names from extras.targetNames.
    assert_eq!(m.morph_targets.len(), 2);
    assert_eq!(m.morph_targets[0].name.as_deref(), Some("fap3.open_jaw"));
    assert_eq!(m.morph_targets[1].name.as_deref(), Some("smile"));
    assert_eq!(
        m.morph_targets[0].position_offsets[2],
        DVec3::new(0.0, -0.5, 0.0)
    );
    assert_eq!(
        m.morph_targets[1].position_offsets[2],
        DVec3::new(0.0, 0.0, 0.25)
    );

    // Material.
    let NodeKind::Shape { appearance, .. } = &scene.node(m.node.unwrap()).kind else {
        panic!()
    };
    let mat = &scene.materials[appearance.material.unwrap().0 as usize];
    assert_eq!(mat.name.as_deref(), Some("Skin"));
    assert!((mat.diffuse_color - DVec3::new(0.8, 0.6, 0.5)).length() < 1e-6);

    // World transform = Head · Jaw · (identity node) for the face mesh.
    let expect = DMat4::from_scale_rotation_translation(
        DVec3::splat(2.0),
        DQuat::from_rotation_y(30f64.to_radians()),
        DVec3::new(0.0, 1.5, 0.0),
    ) * DMat4::from_translation(DVec3::new(0.0, -0.25, 0.1));
    assert!(close(scene.mesh_world_matrix(meshes[0]), expect));
    let wp = scene.world_positions(meshes[0]);
    assert!((wp[2] - expect.transform_point3(DVec3::new(1.0, 1.0, 0.0))).length() < 1e-6);

    // The eye mesh is used by two nodes: one Mesh, the second Shape a use of the first.
    let eye = scene.find_node("LeftEye").unwrap();
    let sheared = scene.find_node("Sheared").unwrap();
    assert_eq!(scene.meshes_under(eye), scene.meshes_under(sheared));
    let second = scene.node(sheared).children[0];
    assert_eq!(scene.node(second).use_of, Some(scene.node(eye).children[0]));
    assert_eq!(scene.meshes.len(), 2);
    // No indices: the triangle is the vertices in order.
    assert_eq!(
        scene.mesh(scene.meshes_under(eye)[0]).triangles,
        vec![[0, 1, 2]]
    );
}

#[test]
fn gltf_hierarchy_with_trs_matrix_and_morph_targets() {
    let scene = load("tests/gltf/hierarchy_morph.gltf");
    check_hierarchy_morph(&scene);
    assert_eq!(scene.files_read.len(), 1);
}

#[test]
fn glb_gives_the_same_scene() {
    let scene = load("tests/gltf/hierarchy_morph.glb");
    check_hierarchy_morph(&scene);
}

fn read_err(json: &str) -> String {
    let mut sources = SourceMap::new();
    match gltf_in::read_bytes(json.as_bytes(), "bad.gltf", None, &mut sources) {
        Err(LoadError::Invalid(d)) => {
            assert!(d.has_errors());
            sources.render_all(&d)
        }
        other => panic!("expected diagnostics, got {other:?}"),
    }
}

#[test]
fn json_syntax_error_points_at_line_and_column() {
    let r = read_err("{\n  \"asset\": {\"version\": \"2.0\"},\n  \"nodes\": [ {\"name\": } ]\n}\n");
    assert!(r.contains("bad.gltf:3:"), "{r}");
    assert!(r.contains("invalid glTF JSON"), "{r}");
}

#[test]
fn invalid_document_is_reported() {
    // Node 0 names a mesh that does not exist.
    let r = read_err(r#"{"asset":{"version":"2.0"},"nodes":[{"mesh":3}]}"#);
    assert!(r.contains("not valid"), "{r}");
    assert!(r.contains("nodes[0].mesh"), "{r}");
}

#[test]
fn broken_glb_headers_are_errors_not_panics() {
    for bytes in [
        b"glTF".to_vec(),
        [b"glTF".as_slice(), &2u32.to_le_bytes(), &4u32.to_le_bytes()].concat(),
        [
            b"glTF".as_slice(),
            &2u32.to_le_bytes(),
            &1000u32.to_le_bytes(),
            &[0; 12],
        ]
        .concat(),
        [
            b"glTF".as_slice(),
            &1u32.to_le_bytes(),
            &24u32.to_le_bytes(),
            &[0; 12],
        ]
        .concat(),
    ] {
        let mut sources = SourceMap::new();
        let r = gltf_in::read_bytes(&bytes, "bad.glb", None, &mut sources);
        assert!(matches!(r, Err(LoadError::Invalid(_))), "{r:?}");
    }
}

/// A one-triangle document over an external buffer `buf.bin` with u16 `indices`.
fn write_external(dir: &Path, indices: [u16; 3]) -> PathBuf {
    let mut bin = Vec::new();
    for v in [0f32, 0., 0., 1., 0., 0., 0., 1., 0.] {
        bin.extend_from_slice(&v.to_le_bytes());
    }
    for i in indices {
        bin.extend_from_slice(&i.to_le_bytes());
    }
    bin.extend_from_slice(&[0, 0]);
    std::fs::write(dir.join("buf.bin"), &bin).unwrap();
    let json = format!(
        r#"{{"asset":{{"version":"2.0"}},"scene":0,"scenes":[{{"nodes":[0]}}],
        "nodes":[{{"name":"T","mesh":0}}],
        "meshes":[{{"primitives":[{{"attributes":{{"POSITION":0}},"indices":1}}]}}],
        "accessors":[
          {{"bufferView":0,"componentType":5126,"count":3,"type":"VEC3","min":[0,0,0],"max":[1,1,0]}},
          {{"bufferView":1,"componentType":5123,"count":3,"type":"SCALAR"}}],
        "bufferViews":[{{"buffer":0,"byteOffset":0,"byteLength":36}},
                       {{"buffer":0,"byteOffset":36,"byteLength":6}}],
        "buffers":[{{"uri":"buf.bin","byteLength":{}}}]}}"#,
        bin.len()
    );
    let p = dir.join("t.gltf");
    std::fs::write(&p, json).unwrap();
    p
}

#[test]
fn external_buffer_loads_and_bad_index_is_an_error() {
    let dir = tempfile::tempdir().unwrap();
    let p = write_external(dir.path(), [0, 1, 2]);
    let mut sources = SourceMap::new();
    let (scene, _) = gltf_in::read(&p, &mut sources).unwrap();
    assert_eq!(scene.meshes[0].triangles, vec![[0, 1, 2]]);
    // The node is unnamed-mesh, so it keeps its own name.
    assert!(scene.find_node("T").is_some());

    let p = write_external(dir.path(), [0, 1, 7]);
    match gltf_in::read(&p, &mut sources) {
        Err(LoadError::Invalid(d)) => {
            let r = sources.render_all(&d);
            assert!(r.contains("index 7 is out of range"), "{r}");
        }
        other => panic!("{other:?}"),
    }

    std::fs::remove_file(dir.path().join("buf.bin")).unwrap();
    assert!(matches!(
        gltf_in::read(&p, &mut sources),
        Err(LoadError::Io { .. })
    ));
    assert!(matches!(
        gltf_in::read(&dir.path().join("none.gltf"), &mut sources),
        Err(LoadError::Io { .. })
    ));
}

#[test]
fn scene_without_scenes_uses_parentless_nodes() {
    let json = r#"{"asset":{"version":"2.0"},
      "nodes":[{"name":"A","children":[1]},{"name":"B","translation":[1,2,3]},{"name":"C"}]}"#;
    let mut sources = SourceMap::new();
    let (scene, _) = gltf_in::read_bytes(json.as_bytes(), "n.gltf", None, &mut sources).unwrap();
    let root = scene.node(scene.roots[0]);
    let names: Vec<_> = root
        .children
        .iter()
        .map(|&c| scene.node(c).name.clone().unwrap())
        .collect();
    assert_eq!(names, ["A", "C"]);
    let b = scene.find_node("B").unwrap();
    assert_eq!(
        scene.world_matrix(b).w_axis.truncate(),
        DVec3::new(1.0, 2.0, 3.0)
    );
}

proptest::proptest! {
    #![proptest_config(proptest::prelude::ProptestConfig::with_cases(96))]
    /// Corrupted GLB bytes and truncated or edited JSON give a scene or diagnostics, never a
    /// panic.
    #[test]
    fn damaged_files_never_panic(
        edits in proptest::collection::vec((0usize..4000, proptest::num::u8::ANY), 1..6),
        cut in 0usize..4000,
        glb in proptest::bool::ANY,
    ) {
        let name = if glb { "hierarchy_morph.glb" } else { "hierarchy_morph.gltf" };
        let mut bytes = std::fs::read(repo().join("tests/gltf").join(name)).unwrap();
        for (at, b) in edits {
            let n = bytes.len();
            bytes[at % n] = b;
        }
        if !glb {
            bytes.truncate(cut.max(1).min(bytes.len()));
        }
        let mut sources = SourceMap::new();
        if let Ok((scene, _)) = gltf_in::read_bytes(&bytes, name, None, &mut sources) {
            for m in &scene.meshes {
                for t in &m.triangles {
                    proptest::prop_assert!(t.iter().all(|&i| (i as usize) < m.positions.len()));
                }
            }
        }
    }
}
