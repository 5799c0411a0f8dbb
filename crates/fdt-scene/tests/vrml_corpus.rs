//! The VRML corpus in `tests/vrml/`: valid files read without diagnostics and give the world
//! positions worked out by hand; invalid files give the diagnostics in the committed snapshots.

mod common;

use common::{assert_points, corpus, files, instances, world_vertices};
use fdt_diag::SourceMap;
use fdt_scene::vrml::ast::FieldValue;
use fdt_scene::{GroupKind, LoadError, NodeKind, Scene};
use glam::{DVec2, DVec3};
use std::path::Path;

fn read_ok(path: &Path) -> Scene {
    let mut sources = SourceMap::new();
    match fdt_scene::vrml::read(path, &mut sources) {
        Ok((scene, diags)) => {
            assert!(
                diags.is_empty(),
                "{}: {}",
                path.display(),
                sources.render_all(&diags)
            );
            scene
        }
        Err(LoadError::Invalid(d)) => panic!("{}", sources.render_all(&d)),
        Err(e) => panic!("{e:?}"),
    }
}

fn valid(name: &str) -> Scene {
    read_ok(&corpus("valid").join(name))
}

#[test]
fn every_valid_file_reads_cleanly_and_has_geometry() {
    let all = files("valid");
    assert!(all.len() >= 11, "{all:?}");
    for f in all {
        let scene = read_ok(&f);
        assert!(!world_vertices(&scene).is_empty(), "{}", f.display());
        assert_eq!(scene.files_read[0], f);
    }
}

#[test]
fn triangle_keeps_names_polygons_and_material() {
    let s = valid("triangle.wrl");
    assert_eq!(s.meshes.len(), 1);
    let m = &s.meshes[0];
    assert_eq!(m.name.as_deref(), Some("TriMesh"));
    assert_eq!(m.coord_name.as_deref(), Some("TriCoord"));
    // The last polygon has no closing -1.
    assert_eq!(
        m.polygons.iter().collect::<Vec<_>>(),
        vec![&[0u32, 1, 2][..]]
    );
    assert_eq!(m.triangles, vec![[0, 1, 2]]);
    assert!(m.ccw && m.solid && m.convex);
    let shape = s.find_node("Tri").unwrap();
    let NodeKind::Shape { mesh, appearance } = &s.node(shape).kind else {
        panic!("not a shape")
    };
    assert_eq!(*mesh, Some(fdt_scene::MeshId(0)));
    let mat = &s.materials[appearance.material.unwrap().0 as usize];
    assert_eq!(mat.name.as_deref(), Some("Red"));
    assert_eq!(mat.diffuse_color, DVec3::new(1.0, 0.0, 0.0));
    assert_eq!(mat.shininess, 0.2); // VRML97 default
    assert_points(
        &world_vertices(&s),
        &[[0., 0., 0.], [1., 0., 0.], [0., 1., 0.]],
    );
}

#[test]
fn full_transform_composes_t_c_r_sr_s() {
    let s = valid("transform_full.wrl");
    // Worked by hand: C⁻¹, SR⁻¹ (−90° about z), S (2,1,1), SR, R (90° about z), C, T.
    assert_points(
        &world_vertices(&s),
        &[[1., 2., 0.], [-1., 1., 0.], [1., 1., 5.]],
    );
    // Local positions stay as written.
    assert_eq!(s.meshes[0].positions[0], DVec3::new(1.0, 1.0, 0.0));
    assert!(!s.meshes[0].solid);
}

fn check_nesting(s: &Scene) {
    assert_points(
        &world_vertices(s),
        &[
            [10., 1., 0.],
            [8., 1., 0.],
            [8., 3., 0.],
            [10., 3., 0.],
            [9., 5., 0.],
        ],
    );
    let m = &s.meshes[0];
    assert_eq!(m.polygons.len(), 2);
    assert_eq!(m.polygons.polygon(1), &[3, 2, 4]);
    assert_eq!(m.triangles.len(), 3);
    assert_eq!(m.triangle_polygon, vec![0, 0, 1]);
    assert!(!m.ccw && m.convex);
    assert_eq!(m.crease_angle, 0.5);
    let inner = s.find_node("Inner").unwrap();
    assert_eq!(
        s.node(s.node(inner).parent.unwrap()).name.as_deref(),
        Some("Middle")
    );
}

#[test]
fn nested_transforms_multiply_outside_in() {
    check_nesting(&valid("nesting.wrl"));
}

#[test]
fn gzip_by_extension_and_magic() {
    let s = valid("compressed.wrl.gz");
    assert_eq!(s.meshes[0].name.as_deref(), Some("TriMesh"));
    check_nesting(&valid("compressed_nesting.wrz"));
}

#[test]
fn def_use_shares_nodes_meshes_and_materials() {
    let s = valid("def_use.wrl");
    assert_eq!(s.meshes.len(), 2, "Box3 once, Other once");
    let inst = instances(&s);
    assert_eq!(inst.len(), 4);
    assert_eq!(world_vertices(&s).len(), 16);
    let box3 = s.find_node("Box3").unwrap();
    let right = s.find_node("Right").unwrap();
    let used = s.node(right).children[0];
    assert_eq!(s.node(used).use_of, Some(box3));
    assert_eq!(s.node(used).kind, s.node(box3).kind);
    // The USE under Right is drawn at x + 2.
    let (mesh, m) = inst[1];
    assert_eq!(mesh, fdt_scene::MeshId(0));
    assert_eq!(m.transform_point3(DVec3::ZERO), DVec3::new(2.0, 0.0, 0.0));
    // Both meshes read the shared Coordinate; the appearance is shared too.
    assert_eq!(s.meshes[1].coord_name.as_deref(), Some("Corners"));
    assert_eq!(s.meshes[0].positions, s.meshes[1].positions);
    let other = s.find_node("Other").unwrap();
    let (NodeKind::Shape { appearance: a, .. }, NodeKind::Shape { appearance: b, .. }) =
        (&s.node(box3).kind, &s.node(other).kind)
    else {
        panic!()
    };
    assert_eq!(a.material, b.material);
    assert_eq!(s.materials.len(), 1);
    // Mesh 0 belongs to the first Shape that holds it.
    assert_eq!(s.meshes[0].node, Some(box3));
}

#[test]
fn proto_instances_expand_with_is_values() {
    let s = valid("proto.wrl");
    // First: Body + its USE; Second: Body + USE + extra; Pair: two Tris of two each.
    assert_eq!(instances(&s).len(), 9);
    assert_eq!(s.meshes.len(), 5);
    let origin = |i: usize| {
        let (_, m) = instances(&s)[i];
        m.transform_point3(DVec3::ZERO)
    };
    assert_eq!(origin(0), DVec3::new(1.0, 0.0, 0.0));
    assert_eq!(origin(1), DVec3::new(1.0, 0.0, 1.0));
    assert_eq!(origin(2), DVec3::new(0.0, 3.0, 0.0));
    assert_eq!(
        origin(4),
        DVec3::new(0.0, 3.0, 0.0),
        "extra shape under Second"
    );
    assert_eq!(origin(5), DVec3::new(0.0, 0.0, -10.0));
    assert_eq!(origin(7), DVec3::new(5.0, 0.0, -10.0));
    assert_eq!(origin(8), DVec3::new(5.0, 0.0, -9.0));
    // The instance's DEF name names the expanded node.
    assert!(matches!(
        s.node(s.find_node("First").unwrap()).kind,
        NodeKind::Transform(_)
    ));
    // IS tint: default white, green for the second Tri of Pair.
    let greens = s
        .materials
        .iter()
        .filter(|m| m.diffuse_color == DVec3::new(0.0, 1.0, 0.0))
        .count();
    assert_eq!(greens, 1);
    assert!(s.materials.iter().any(|m| m.diffuse_color == DVec3::ONE));
}

#[test]
fn every_field_type_is_typed() {
    let path = corpus("valid").join("field_types.wrl");
    let text = std::fs::read_to_string(&path).unwrap();
    let (doc, diags) = fdt_scene::vrml::parse(&text, fdt_diag::FileId(0));
    assert!(diags.is_empty(), "{diags:?}");
    let inst = doc
        .roots
        .iter()
        .map(|r| doc.node(r.id))
        .find(|n| n.type_name == "AllTypes")
        .unwrap();
    let v = |f: &str| inst.value(f).unwrap().clone();
    assert_eq!(v("b"), FieldValue::SFBool(false));
    assert_eq!(v("c"), FieldValue::SFColor(DVec3::ONE));
    assert_eq!(v("f"), FieldValue::SFFloat(2.0));
    let FieldValue::SFImage(img) = v("img") else {
        panic!()
    };
    assert_eq!((img.width, img.height, img.components), (1, 1, 1));
    assert_eq!(img.pixels, vec![255]);
    assert_eq!(v("i"), FieldValue::SFInt32(7));
    assert!(matches!(v("n"), FieldValue::SFNode(Some(_))));
    assert_eq!(v("r"), FieldValue::SFRotation([1.0, 0.0, 0.0, 0.0]));
    assert_eq!(v("s"), FieldValue::SFString("value".into()));
    assert_eq!(v("t"), FieldValue::SFTime(1000.0));
    assert_eq!(v("v2"), FieldValue::SFVec2f(DVec2::new(0.5, -0.5)));
    assert_eq!(v("v3"), FieldValue::SFVec3f(DVec3::new(1.0, -2.0, 3.0)));
    assert_eq!(v("mc"), FieldValue::MFColor(vec![DVec3::Z]));
    assert_eq!(v("mf"), FieldValue::MFFloat(vec![]));
    assert_eq!(v("mi"), FieldValue::MFInt32(vec![5]));
    assert_eq!(v("mr"), FieldValue::MFRotation(vec![]));
    assert_eq!(v("ms"), FieldValue::MFString(vec!["single".into()]));
    assert_eq!(v("mt"), FieldValue::MFTime(vec![1.5]));
    assert_eq!(v("m2"), FieldValue::MFVec2f(vec![DVec2::splat(2.0)]));
    assert_eq!(v("m3").as_vec3s().unwrap().len(), 2);
    assert_eq!(v("kids").as_nodes().len(), 1);
    // Defaults come from the interface.
    let decl = doc.proto_of(inst).unwrap();
    let FieldValue::SFImage(img) = decl.decl("img").unwrap().default.clone().unwrap() else {
        panic!()
    };
    assert_eq!(img.pixels, vec![0xFF0000, 0x00FF00]);
    assert_eq!(
        decl.decl("mi").unwrap().default,
        Some(FieldValue::MFInt32(vec![1, -1, 16]))
    );
    assert_eq!(
        doc.field(inst, "f"),
        Some(&FieldValue::SFFloat(2.0)),
        "written value wins over the default"
    );
    // Strings are unescaped.
    let info = doc.node(doc.roots[0].id).value("info").unwrap();
    assert_eq!(
        info.as_strings().unwrap(),
        vec!["a \"quoted\" word", "back\\slash", "ünïcödé"]
    );
    assert_eq!(doc.routes.len(), 1);
    assert_eq!(doc.routes[0].to_field, "set_fraction");

    let s = valid("field_types.wrl");
    let textured = s.find_node("Textured").unwrap();
    let NodeKind::Shape {
        mesh: Some(mid),
        appearance,
    } = &s.node(textured).kind
    else {
        panic!()
    };
    let m = s.mesh(*mid);
    assert_eq!(m.tex_coords.len(), 4);
    assert_eq!(m.tex_coord_index.as_ref().unwrap().polygon(1), &[0, 2, 3]);
    assert_eq!(m.normals, vec![DVec3::Z]);
    assert_eq!(m.normal_index.as_ref().unwrap().len(), 2);
    let tex = &s.textures[appearance.texture.unwrap().0 as usize];
    assert_eq!(tex.url, vec!["skin.png", "skin.jpg"]);
    assert!(!tex.repeat_s && tex.repeat_t);
    let mat = &s.materials[appearance.material.unwrap().0 as usize];
    assert_eq!(mat.transparency, 0.25);
    assert_eq!(mat.emissive_color, DVec3::new(0.0, 0.0, 0.1));
    assert!(!s.meshes[1].normal_per_vertex);
    let others: Vec<&str> = s
        .nodes
        .iter()
        .filter_map(|n| match &n.kind {
            NodeKind::Other { type_name } => Some(type_name.as_str()),
            _ => None,
        })
        .collect();
    assert_eq!(
        others,
        vec!["WorldInfo", "OrientationInterpolator", "TimeSensor"]
    );
}

#[test]
fn grouping_nodes_follow_vrml97() {
    let s = valid("grouping.wrl");
    let kind = |n: &str| s.node(s.find_node(n).unwrap()).kind.clone();
    assert_eq!(
        kind("Sw"),
        NodeKind::Group(GroupKind::Switch { which_choice: 1 })
    );
    assert_eq!(s.node(s.find_node("Sw").unwrap()).children.len(), 2);
    assert_eq!(kind("Bb"), NodeKind::Group(GroupKind::Billboard));
    assert_eq!(kind("Col"), NodeKind::Group(GroupKind::Collision));
    assert_eq!(kind("Link"), NodeKind::Group(GroupKind::Anchor));
    // Switch shows choice 1 (4 points); Billboard, Collision and Anchor 3 each.
    assert_eq!(world_vertices(&s).len(), 4 + 3 * 3);
    assert_eq!(s.meshes.len(), 5, "all choices are kept as meshes");
    assert!(
        matches!(&s.node(s.roots[0]).kind, NodeKind::Other { type_name } if type_name == "Viewpoint")
    );
}

#[test]
fn inline_resolves_relative_to_each_file() {
    let s = valid("inline.wrl");
    let names: Vec<String> = s
        .files_read
        .iter()
        .map(|p| p.file_name().unwrap().to_string_lossy().into_owned())
        .collect();
    assert_eq!(names, vec!["inline.wrl", "ear.wrl", "earring.wrl"]);
    let earring = s.find_node("Earring").unwrap();
    let mesh = s.meshes_under(earring)[0];
    assert_points(
        &s.world_positions(mesh),
        &[[1., 0., 0.], [1.5, 0., 0.], [1., 0.5, 0.], [1.5, 0.5, 0.]],
    );
    let ear = s.find_node("Ear").unwrap();
    let inline = s.node(ear).parent.unwrap();
    assert_eq!(
        s.node(inline).kind,
        NodeKind::Group(GroupKind::Inline {
            url: "parts/ear.wrl".into()
        })
    );
    assert_eq!(s.node(inline).parent, s.find_node("Head"));
}

fn check_face(s: &Scene, path: &Path) {
    let skin = s.find_node("SkinShape").unwrap();
    assert!(s.roots.contains(&skin) || s.node(skin).parent.is_some());
    let mesh = s.find_mesh("Skin").unwrap();
    assert_eq!(s.mesh(mesh).positions.len(), 4);
    let eye = s.find_node("LeftEye").unwrap();
    assert!(matches!(s.node(eye).kind, NodeKind::Transform(_)));
    // No Face/FDP/FaceDefTables in the scene: it is the faceSceneGraph.
    assert!(s.nodes.iter().all(
        |n| !matches!(&n.kind, NodeKind::Other { type_name } if type_name.starts_with("Face"))
    ));
    assert_eq!(world_vertices(s).len(), 7);

    // The document keeps the tables, typed, with USE resolved to the DEF'd node.
    let text = std::fs::read_to_string(path).unwrap();
    let (doc, diags) = fdt_scene::vrml::parse(&text, fdt_diag::FileId(0));
    assert!(!diags.has_errors());
    let tables: Vec<_> = doc
        .reachable()
        .into_iter()
        .map(|id| doc.node(id))
        .filter(|n| n.type_name == "FaceDefTables")
        .collect();
    assert_eq!(tables.len(), 2);
    assert_eq!(doc.field(tables[0], "fapID"), Some(&FieldValue::SFInt32(4)));
    assert_eq!(
        doc.field(tables[0], "highLevelSelect"),
        Some(&FieldValue::SFInt32(1)),
        "default"
    );
    let fdm = doc.node(doc.field(tables[0], "faceDefMesh").unwrap().as_nodes()[0].id);
    let target = doc
        .field(fdm, "faceSceneGraphNode")
        .unwrap()
        .as_node()
        .unwrap();
    assert!(target.is_use());
    assert_eq!(doc.node(target.id).def_name.as_deref(), Some("SkinShape"));
    assert_eq!(doc.find_def("SkinShape"), Some(target.id));
    assert_eq!(
        doc.field(fdm, "intervalBorders")
            .unwrap()
            .as_i32s()
            .unwrap(),
        &[-1000, 0, 500, 1000]
    );
    assert_eq!(
        doc.field(fdm, "displacements")
            .unwrap()
            .as_vec3s()
            .unwrap()
            .len(),
        6
    );
    let fdt = doc.node(doc.field(tables[1], "faceDefTransform").unwrap().as_nodes()[0].id);
    assert_eq!(doc.field(fdt, "fieldId"), Some(&FieldValue::SFInt32(1)));
    assert_eq!(
        doc.field(fdt, "scaleDef"),
        Some(&FieldValue::SFVec3f(DVec3::ONE)),
        "default"
    );
}

#[test]
fn mpeg4_face_declared_as_protos() {
    let p = corpus("valid").join("mpeg4_face_protos.wrl");
    check_face(&read_ok(&p), &p);
}

#[test]
fn mpeg4_face_with_built_in_nodes() {
    let p = corpus("mpeg4").join("face_bifs.wrl");
    let s = read_ok(&p);
    check_face(&s, &p);
    let text = std::fs::read_to_string(&p).unwrap();
    let (doc, _) = fdt_scene::vrml::parse(&text, fdt_diag::FileId(0));
    let face = doc.node(doc.roots[0].id);
    let fap = doc.node(doc.field(face, "fap").unwrap().as_node().unwrap().id);
    assert_eq!(doc.field(fap, "open_jaw"), Some(&FieldValue::SFInt32(100)));
    assert_eq!(
        doc.field(fap, "stretch_l_cornerlip"),
        Some(&FieldValue::SFInt32(5))
    );
    assert_eq!(
        doc.field(fap, "head_yaw"),
        Some(&FieldValue::SFInt32(fdt_scene::vrml::fields::FAP_NOT_SET))
    );
    let vis = doc.node(doc.field(fap, "viseme").unwrap().as_node().unwrap().id);
    assert_eq!(
        doc.field(vis, "viseme_blend"),
        Some(&FieldValue::SFInt32(63))
    );
}

/// Renders every diagnostic of reading one invalid file; I/O errors as one line.
fn render(path: &Path) -> String {
    let mut sources = SourceMap::new();
    match fdt_scene::vrml::read(path, &mut sources) {
        Ok((_, diags)) => format!(
            "[loaded with {} warning(s)]\n{}",
            diags.len(),
            sources.render_all(&diags)
        ),
        Err(LoadError::Invalid(diags)) => format!(
            "[rejected: {} error(s), {} warning(s)]\n{}",
            diags.error_count(),
            diags.warning_count(),
            sources.render_all(&diags)
        ),
        Err(LoadError::Io { path, message }) => format!("[io] {}: {message}\n", path.display()),
    }
}

#[test]
fn invalid_files_match_their_snapshots() {
    let all = files("invalid");
    assert!(all.len() >= 15);
    for path in all {
        let text = render(&path);
        assert!(!text.ends_with("]\n"), "{}: no diagnostics", path.display());
        let name = path.file_name().unwrap().to_string_lossy().into_owned();
        insta::with_settings!({
            snapshot_path => "snapshots/vrml_invalid",
            prepend_module_to_snapshot => false,
            omit_expression => true,
        }, {
            insta::assert_snapshot!(name, text);
        });
    }
}
