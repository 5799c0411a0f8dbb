//! glTF writer: read the output back with the `gltf` crate, drive the morph targets with FAP
//! values and compare with the MPEG-4 piecewise-linear rule; run the Khronos validator.

use fdt_formats::gltf_out::{self, GltfError, interval_weights};
use fdt_scene::{
    Appearance, AxisAngle, GroupKind, Material, MaterialId, Mesh, MeshId, Node, NodeId, NodeKind,
    Polygons, Scene, TransformFields,
};
use fdt_table::{FaceDefMesh, FaceDefTables, FapTable};
use glam::{DMat4, DVec2, DVec3};
use std::path::{Path, PathBuf};

fn push_node(scene: &mut Scene, parent: Option<NodeId>, name: &str, kind: NodeKind) -> NodeId {
    let id = NodeId(scene.nodes.len() as u32);
    scene.nodes.push(Node {
        name: (!name.is_empty()).then(|| name.to_string()),
        parent,
        children: Vec::new(),
        kind,
        use_of: None,
        span: None,
    });
    match parent {
        Some(p) => scene.nodes[p.0 as usize].children.push(id),
        None => scene.roots.push(id),
    }
    id
}

fn add_mesh(scene: &mut Scene, shape: NodeId, mut mesh: Mesh) -> MeshId {
    let id = MeshId(scene.meshes.len() as u32);
    mesh.node = Some(shape);
    let (t, o) = fdt_scene::triangulate::triangulate(&mesh.positions, &mesh.polygons);
    mesh.triangles = t;
    mesh.triangle_polygon = o;
    scene.meshes.push(mesh);
    if let NodeKind::Shape { mesh: m, .. } = &mut scene.nodes[shape.0 as usize].kind {
        *m = Some(id);
    }
    id
}

fn shape(material: Option<MaterialId>) -> NodeKind {
    NodeKind::Shape {
        mesh: None,
        appearance: Appearance {
            material,
            ..Appearance::default()
        },
    }
}

/// A face of two quads with a texture seam through vertices 1 and 4 (so they are written
/// twice), under a Transform with a centre; an eye under a Transform with centre and scale
/// orientation.
fn synthetic_scene() -> Scene {
    let mut s = Scene::default();
    s.materials.push(Material {
        name: Some("skin".into()),
        diffuse_color: DVec3::new(0.8, 0.6, 0.5),
        ..Material::default()
    });
    let root = push_node(&mut s, None, "Root", NodeKind::Group(GroupKind::Group));
    let head = push_node(
        &mut s,
        Some(root),
        "Head",
        NodeKind::Transform(TransformFields {
            translation: DVec3::new(0.0, 0.1, 0.0),
            rotation: AxisAngle {
                axis: DVec3::Y,
                angle: 0.2,
            },
            center: DVec3::new(0.0, -0.5, -0.2),
            ..TransformFields::default()
        }),
    );
    let face_shape = push_node(&mut s, Some(head), "FaceShape", shape(Some(MaterialId(0))));
    let mut polygons = Polygons::default();
    polygons.push(&[0, 1, 4, 3]);
    polygons.push(&[1, 2, 5, 4]);
    let mut tci = Polygons::default();
    tci.push(&[0, 1, 2, 3]);
    tci.push(&[4, 5, 6, 7]);
    add_mesh(
        &mut s,
        face_shape,
        Mesh {
            name: Some("Face".into()),
            positions: vec![
                DVec3::new(-1.0, 0.0, 0.0),
                DVec3::new(0.0, 0.0, 0.1),
                DVec3::new(1.0, 0.0, 0.0),
                DVec3::new(-1.0, 1.0, 0.0),
                DVec3::new(0.0, 1.0, 0.1),
                DVec3::new(1.0, 1.0, 0.0),
            ],
            polygons,
            tex_coords: vec![
                DVec2::new(0.0, 0.0),
                DVec2::new(0.5, 0.0),
                DVec2::new(0.5, 1.0),
                DVec2::new(0.0, 1.0),
                // The second quad's own coordinates at vertices 1 and 4: a seam.
                DVec2::new(0.0, 0.0),
                DVec2::new(1.0, 0.0),
                DVec2::new(1.0, 1.0),
                DVec2::new(0.0, 1.0),
            ],
            tex_coord_index: Some(tci),
            normal_per_vertex: true,
            ccw: true,
            solid: true,
            ..Mesh::default()
        },
    );
    let eye = push_node(
        &mut s,
        Some(root),
        "LeftEye",
        NodeKind::Transform(TransformFields {
            translation: DVec3::new(0.3, 0.2, 0.1),
            rotation: AxisAngle {
                axis: DVec3::new(1.0, 1.0, 0.0),
                angle: 0.4,
            },
            scale: DVec3::new(1.0, 2.0, 1.0),
            scale_orientation: AxisAngle {
                axis: DVec3::Z,
                angle: 0.3,
            },
            center: DVec3::new(0.05, 0.0, 0.0),
        }),
    );
    let eye_shape = push_node(&mut s, Some(eye), "", shape(None));
    let mut tri = Polygons::default();
    tri.push(&[0, 1, 2]);
    add_mesh(
        &mut s,
        eye_shape,
        Mesh {
            name: Some("Eye".into()),
            positions: vec![DVec3::ZERO, DVec3::X * 0.1, DVec3::Y * 0.1],
            polygons: tri,
            normals: vec![DVec3::new(0.0, 0.0, 2.0); 3],
            normal_per_vertex: true,
            // Clockwise in the file: the writer must flip the winding.
            ccw: false,
            ..Mesh::default()
        },
    );
    s
}

fn d(x: f32, y: f32, z: f32) -> [f32; 3] {
    [x, y, z]
}

fn synthetic_tables() -> FaceDefTables {
    FaceDefTables {
        tables: vec![
            FapTable {
                fap_id: 3,
                high_level_select: 1,
                meshes: vec![FaceDefMesh {
                    target: "Face".into(),
                    borders: vec![0, 500, 1080],
                    indices: vec![1, 4],
                    // Vertex-major: vertex 1's two intervals, then vertex 4's.
                    displacements: vec![
                        d(0.0, -1e-3, 0.0),
                        d(0.0, -2e-3, 1e-4),
                        d(0.0, -5e-4, 0.0),
                        d(1e-4, -1e-3, 0.0),
                    ],
                }],
                transforms: vec![],
            },
            FapTable {
                fap_id: 19,
                high_level_select: 1,
                meshes: vec![FaceDefMesh {
                    target: "Face".into(),
                    borders: vec![-1000, 0, 500, 1000],
                    indices: vec![4, 5],
                    displacements: vec![
                        d(1e-3, 0.0, 0.0),
                        d(9e-4, 0.0, 0.0),
                        d(1.5e-3, 0.0, 4e-3),
                        d(8e-4, 0.0, 0.0),
                        d(7e-4, 0.0, 0.0),
                        d(2e-3, 0.0, 0.0),
                    ],
                }],
                transforms: vec![],
            },
            fdt_testkit::tables::rotation_table(23, "LeftEye"),
        ],
    }
}

struct Read {
    doc: gltf::Document,
    buffers: Vec<gltf::buffer::Data>,
}

fn read(bytes: &[u8]) -> Read {
    let (doc, buffers, _) = gltf::import_slice(bytes).expect("the gltf crate reads the output");
    Read { doc, buffers }
}

struct ReadMesh {
    positions: Vec<DVec3>,
    targets: Vec<Vec<DVec3>>,
    names: Vec<String>,
    indices: Vec<u32>,
    uvs: Vec<[f32; 2]>,
}

fn read_mesh(r: &Read, name: &str) -> ReadMesh {
    let mesh = r
        .doc
        .meshes()
        .find(|m| m.name() == Some(name))
        .unwrap_or_else(|| panic!("mesh {name}"));
    let prim = mesh.primitives().next().unwrap();
    let reader = prim.reader(|b| Some(&r.buffers[b.index()]));
    let v = |a: [f32; 3]| DVec3::new(a[0] as f64, a[1] as f64, a[2] as f64);
    let positions: Vec<DVec3> = reader.read_positions().unwrap().map(v).collect();
    let targets = reader
        .read_morph_targets()
        .map(|(p, _, _)| p.unwrap().map(v).collect())
        .collect();
    // A mesh without targets has no extras.
    let names = mesh.extras().as_ref().map_or_else(Vec::new, |raw| {
        let extras: serde_json::Value = serde_json::from_str(raw.get()).unwrap();
        extras["targetNames"]
            .as_array()
            .unwrap()
            .iter()
            .map(|s| s.as_str().unwrap().to_string())
            .collect()
    });
    let indices = reader.read_indices().unwrap().into_u32().collect();
    let uvs = reader
        .read_tex_coords(0)
        .map(|t| t.into_f32().collect())
        .unwrap_or_default();
    ReadMesh {
        positions,
        targets,
        names,
        indices,
        uvs,
    }
}

/// For each written vertex, the source vertex at the same position.
fn source_of(scene: &Scene, mesh: &str, written: &[DVec3]) -> Vec<usize> {
    let m = &scene.meshes[scene.find_mesh(mesh).unwrap().0 as usize];
    written
        .iter()
        .map(|w| {
            m.positions
                .iter()
                .position(|p| (*p - *w).length() < 1e-6)
                .expect("a written vertex is a source vertex")
        })
        .collect()
}

#[test]
fn morph_targets_reproduce_the_piecewise_linear_rule() {
    let scene = synthetic_scene();
    let tables = synthetic_tables();
    let r = read(&gltf_out::write_glb(&scene, &tables).unwrap());
    let face = read_mesh(&r, "Face");
    assert_eq!(
        face.names,
        [
            "fap3.open_jaw[0,500]",
            "fap3.open_jaw[500,1080]",
            "fap19.close_t_l_eyelid[-1000,0]",
            "fap19.close_t_l_eyelid[0,500]",
            "fap19.close_t_l_eyelid[500,1000]",
        ]
    );
    // The seam: 6 source vertices, 8 written (vertices 1 and 4 twice).
    assert_eq!(face.positions.len(), 8);
    let src = source_of(&scene, "Face", &face.positions);
    let source = &scene.meshes[0];

    let mut first_target = 0;
    for t in &tables.tables {
        for fm in &t.meshes {
            let n = fm.borders.len() - 1;
            let lo = *fm.borders.first().unwrap();
            let hi = *fm.borders.last().unwrap();
            // Every border exactly, points inside intervals, and beyond both ends.
            let mut values: Vec<f64> = fm.borders.iter().map(|&b| b as f64).collect();
            values.extend([
                lo as f64 - 300.0,
                hi as f64 + 400.0,
                250.0,
                777.0,
                -1.0,
                1.0,
            ]);
            if lo < 0 {
                values.extend([-250.0, -999.0]);
            }
            for f in values {
                let w = interval_weights(&fm.borders, f);
                if fm.borders.contains(&(f as i32)) && f.fract() == 0.0 {
                    assert!(w.iter().all(|x| x.fract() == 0.0), "border {f}: {w:?}");
                }
                let mut want = vec![[0.0f64; 3]; source.positions.len()];
                fdt_table::eval_mesh_table(fm, f, &mut want).unwrap();
                for (j, p) in face.positions.iter().enumerate() {
                    let mut got = *p;
                    for (t, wk) in face.targets[first_target..first_target + n].iter().zip(&w) {
                        got += t[j] * *wk;
                    }
                    let s = src[j];
                    let expect = source.positions[s] + DVec3::from_array(want[s]);
                    assert!(
                        (got - expect).length() < 1e-5,
                        "FAP {} F={f} written vertex {j} (source {s}): {got} vs {expect}",
                        t.fap_id
                    );
                }
            }
            first_target += n;
        }
    }
    // Vertices outside every table never move.
    for (j, &s) in src.iter().enumerate() {
        if ![1, 4, 5].contains(&s) {
            assert!(face.targets.iter().all(|t| t[j] == DVec3::ZERO));
        }
    }
}

#[test]
fn texture_seam_copies_keep_their_coordinates_and_share_the_offsets() {
    let scene = synthetic_scene();
    let r = read(&gltf_out::write_glb(&scene, &synthetic_tables()).unwrap());
    let face = read_mesh(&r, "Face");
    let src = source_of(&scene, "Face", &face.positions);
    let copies: Vec<usize> = (0..src.len()).filter(|&j| src[j] == 4).collect();
    assert_eq!(copies.len(), 2);
    // VRML t = 0 at the bottom is glTF v = 1.
    let mut uvs: Vec<[f32; 2]> = copies.iter().map(|&j| face.uvs[j]).collect();
    uvs.sort_by(|a, b| a.partial_cmp(b).unwrap());
    assert_eq!(uvs, [[0.0, 0.0], [0.5, 0.0]]);
    for t in &face.targets {
        assert_eq!(t[copies[0]], t[copies[1]]);
    }
    assert_eq!(face.indices.len(), 12);
}

/// The product of the node matrices from the scene root to the node holding `mesh`.
fn gltf_world(r: &Read, mesh: &str) -> DMat4 {
    let mut parent = vec![None; r.doc.nodes().len()];
    for n in r.doc.nodes() {
        for c in n.children() {
            parent[c.index()] = Some(n.index());
        }
    }
    let nodes: Vec<_> = r.doc.nodes().collect();
    let holder = nodes
        .iter()
        .find(|n| n.mesh().is_some_and(|m| m.name() == Some(mesh)))
        .unwrap();
    let mut m = DMat4::IDENTITY;
    let mut cur = Some(holder.index());
    while let Some(i) = cur {
        let local = nodes[i].transform().matrix();
        m = DMat4::from_cols_array_2d(&local.map(|c| c.map(f64::from))) * m;
        cur = parent[i];
    }
    m
}

#[test]
fn hierarchy_and_vrml_transforms_are_kept() {
    let scene = synthetic_scene();
    let r = read(&gltf_out::write_glb(&scene, &synthetic_tables()).unwrap());
    let names: Vec<_> = r
        .doc
        .nodes()
        .filter_map(|n| n.name().map(str::to_string))
        .collect();
    for want in [
        "Root",
        "Head",
        "Head.center",
        "FaceShape",
        "LeftEye",
        "LeftEye.scaleOrientation",
        "LeftEye.center",
    ] {
        assert!(names.iter().any(|n| n == want), "{want} in {names:?}");
    }
    for (i, mesh) in ["Face", "Eye"].iter().enumerate() {
        let want = scene.mesh_world_matrix(MeshId(i as u32));
        let got = gltf_world(&r, mesh);
        for c in 0..4 {
            assert!(
                (want.col(c) - got.col(c)).abs().max_element() < 1e-6,
                "{mesh}: {want} vs {got}"
            );
        }
    }
    // The named eye node carries exactly the Transform's rotation (what FAP 23 drives).
    let eye = r.doc.nodes().find(|n| n.name() == Some("LeftEye")).unwrap();
    let (_, rot, _) = eye.transform().decomposed();
    let q = glam::DQuat::from_axis_angle(DVec3::new(1.0, 1.0, 0.0).normalize(), 0.4);
    let got = glam::DQuat::from_xyzw(rot[0] as f64, rot[1] as f64, rot[2] as f64, rot[3] as f64);
    assert!(got.dot(q).abs() > 1.0 - 1e-6);
    // Eye: clockwise in the file, counter-clockwise in glTF; written normals normalised.
    let e = read_mesh(&r, "Eye");
    let [a, b, c] = [0, 1, 2].map(|k| e.positions[e.indices[k] as usize]);
    assert!(
        (b - a).cross(c - a).z < 0.0,
        "winding flipped to face the written normal"
    );
    let mat = r.doc.materials().next().unwrap();
    assert_eq!(mat.name(), Some("skin"));
}

#[test]
fn added_pivots_become_named_nodes_around_the_wrapped_ones() {
    let scene = synthetic_scene();
    let tables = synthetic_tables();
    let mut model = fdt_formats::OutputModel::new("synthetic", &scene, &tables);
    let eye = scene.find_node("LeftEye").unwrap();
    model.pivots.push(fdt_formats::AddedPivot {
        name: "LeftEyePivot".into(),
        center: [0.3, 0.25, 0.1],
        wraps: vec![eye],
    });
    let r = read(&gltf_out::write_glb_model(&model).unwrap());
    let nodes: Vec<_> = r.doc.nodes().collect();
    let pivot = nodes
        .iter()
        .find(|n| n.name() == Some("LeftEyePivot"))
        .unwrap();
    assert_eq!(pivot.transform().decomposed().0, [0.3, 0.25, 0.1]);
    let back = pivot.children().next().unwrap();
    assert_eq!(back.name(), Some("LeftEyePivot.center"));
    assert_eq!(back.children().next().unwrap().name(), Some("LeftEye"));
    // The root holds the face's Transform and the pivot, in scene order; nothing moved.
    let root = nodes.iter().find(|n| n.name() == Some("Root")).unwrap();
    let kids: Vec<_> = root
        .children()
        .map(|c| c.name().unwrap().to_string())
        .collect();
    assert_eq!(kids, ["Head", "LeftEyePivot"]);
    let want = scene.mesh_world_matrix(MeshId(1));
    let got = gltf_world(&r, "Eye");
    for c in 0..4 {
        assert!((want.col(c) - got.col(c)).abs().max_element() < 1e-6);
    }
    let text = gltf_out::write_gltf_json_model(&model).unwrap();
    assert!(text.contains("LeftEyePivot.center"));
}

#[test]
fn gltf_json_with_embedded_buffer_reads_back_the_same() {
    let scene = synthetic_scene();
    let tables = synthetic_tables();
    let text = gltf_out::write_gltf_json(&scene, &tables).unwrap();
    assert!(text.contains("data:application/octet-stream;base64,"));
    let a = read_mesh(&read(text.as_bytes()), "Face");
    let b = read_mesh(
        &read(&gltf_out::write_glb(&scene, &tables).unwrap()),
        "Face",
    );
    assert_eq!(a.positions, b.positions);
    assert_eq!(a.targets, b.targets);
    assert_eq!(a.names, b.names);
}

#[test]
fn output_is_deterministic() {
    let scene = synthetic_scene();
    let tables = synthetic_tables();
    assert_eq!(
        gltf_out::write_glb(&scene, &tables).unwrap(),
        gltf_out::write_glb(&scene, &tables).unwrap()
    );
}

#[test]
fn bad_tables_are_errors() {
    let scene = synthetic_scene();
    let mut t = synthetic_tables();
    t.tables[0].meshes[0].target = "Nose".into();
    assert_eq!(
        gltf_out::write_glb(&scene, &t),
        Err(GltfError::UnknownMesh {
            fap: 3,
            target: "Nose".into()
        })
    );
    let mut t = synthetic_tables();
    t.tables[0].meshes[0].indices[1] = 6;
    assert!(matches!(
        gltf_out::write_glb(&scene, &t),
        Err(GltfError::VertexOutOfRange {
            index: 6,
            count: 6,
            ..
        })
    ));
    let mut t = synthetic_tables();
    t.tables[0].meshes[0].borders = vec![100, 500, 1080];
    assert!(matches!(
        gltf_out::write_glb(&scene, &t),
        Err(GltfError::BadTable { .. })
    ));
    let mut t = synthetic_tables();
    t.tables[0].meshes[0].displacements.pop();
    assert!(matches!(
        gltf_out::write_glb(&scene, &t),
        Err(GltfError::BadTable { .. })
    ));
}

fn repo() -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR")).join("../..")
}

#[test]
fn khronos_validator_reports_zero_errors() {
    let tmp = tempfile::tempdir().unwrap();
    let scene = synthetic_scene();
    let tables = synthetic_tables();
    let glb = tmp.path().join("synthetic.glb");
    std::fs::write(&glb, gltf_out::write_glb(&scene, &tables).unwrap()).unwrap();
    let gltf = tmp.path().join("synthetic.gltf");
    std::fs::write(&gltf, gltf_out::write_gltf_json(&scene, &tables).unwrap()).unwrap();

    // With an added pivot, through the model API.
    let mut model = fdt_formats::OutputModel::new("synthetic", &scene, &tables);
    model.pivots.push(fdt_formats::AddedPivot {
        name: "LeftEyePivot".into(),
        center: [0.3, 0.25, 0.1],
        wraps: vec![scene.find_node("LeftEye").unwrap()],
    });
    let pivoted = tmp.path().join("pivoted.glb");
    std::fs::write(&pivoted, gltf_out::write_glb_model(&model).unwrap()).unwrap();

    // A real mesh: the MediaPipe face read by the OBJ front end, no tables.
    let mut files = vec![glb, gltf, pivoted];
    let obj = repo().join("tests/obj/mediapipe_canonical.obj");
    if obj.exists() {
        let mut sources = fdt_diag::SourceMap::new();
        let (face, _) = fdt_scene::obj::read(&obj, &mut sources).unwrap();
        let p = tmp.path().join("mediapipe.glb");
        std::fs::write(
            &p,
            gltf_out::write_glb(&face, &FaceDefTables::default()).unwrap(),
        )
        .unwrap();
        files.push(p);
    }
    if let Some(report) = fdt_testkit::validators::gltf_validator(&files, "the glTF validator") {
        report.assert_valid(&files);
    }
}

/// Borders with exactly one 0: `neg` gaps below it, `pos` gaps above, at least one interval.
fn borders_strategy() -> impl proptest::strategy::Strategy<Value = Vec<i32>> {
    use proptest::prelude::*;
    (
        proptest::collection::vec(1i32..700, 0..3),
        proptest::collection::vec(1i32..700, 0..3),
    )
        .prop_filter("one interval at least", |(n, p)| {
            !n.is_empty() || !p.is_empty()
        })
        .prop_map(|(neg, pos)| {
            let mut b = vec![0];
            for g in &neg {
                let first = b[0];
                b.insert(0, first - g);
            }
            for g in &pos {
                let last = *b.last().unwrap();
                b.push(last + g);
            }
            b
        })
}

proptest::proptest! {
    #![proptest_config(proptest::prelude::ProptestConfig::with_cases(48))]
    /// Any valid table written as morph targets and driven by `interval_weights` gives the
    /// decode rule's positions, at borders and between them.
    #[test]
    fn any_table_round_trips_through_morph_targets(
        borders in borders_strategy(),
        verts in proptest::sample::subsequence(vec![0u32, 1, 2, 3, 4, 5], 1..=6),
        disp in proptest::collection::vec(-1e-3f32..1e-3, 3 * 6 * 5),
        pick in 0usize..8,
        offset in -2000.0f64..2000.0,
    ) {
        let scene = synthetic_scene();
        let n = borders.len() - 1;
        let displacements = (0..verts.len() * n)
            .map(|i| [disp[3 * i], disp[3 * i + 1], disp[3 * i + 2]])
            .collect();
        let fm = FaceDefMesh {
            target: "Face".into(),
            borders: borders.clone(),
            indices: verts,
            displacements,
        };
        let tables = FaceDefTables {
            tables: vec![FapTable {
                fap_id: 5,
                high_level_select: 1,
                meshes: vec![fm.clone()],
                transforms: vec![],
            }],
        };
        let r = read(&gltf_out::write_glb(&scene, &tables).unwrap());
        let face = read_mesh(&r, "Face");
        proptest::prop_assert_eq!(face.targets.len(), n);
        let src = source_of(&scene, "Face", &face.positions);
        // A border itself, or any value.
        let f = borders.get(pick).map_or(offset, |&b| f64::from(b));
        let w = interval_weights(&borders, f);
        let mut want = vec![[0.0f64; 3]; 6];
        fdt_table::eval_mesh_table(&fm, f, &mut want).unwrap();
        for (j, p) in face.positions.iter().enumerate() {
            let mut got = *p;
            for (t, wk) in face.targets.iter().zip(&w) {
                got += t[j] * *wk;
            }
            let s = src[j];
            let expect = scene.meshes[0].positions[s] + DVec3::from_array(want[s]);
            proptest::prop_assert!((got - expect).length() < 1e-5, "F={} vertex {}: {} vs {}", f, s, got, expect);
        }
    }
}
