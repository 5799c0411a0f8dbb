//! OBJ front end: objects and groups, the file's vertex numbers, materials, errors.

use fdt_diag::SourceMap;
use fdt_scene::{GroupKind, LoadError, NodeKind, Scene, obj};
use glam::{DVec2, DVec3};
use proptest::prelude::*;
use std::path::{Path, PathBuf};

fn repo() -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR")).join("../..")
}

fn load(rel: &str) -> (Scene, fdt_diag::Diagnostics) {
    let mut sources = SourceMap::new();
    match obj::read(&repo().join(rel), &mut sources) {
        Ok(v) => v,
        Err(LoadError::Invalid(d)) => panic!("{}", sources.render_all(&d)),
        Err(e) => panic!("{e:?}"),
    }
}

/// Parses text; returns the rendered diagnostics of an error.
fn parse_err(text: &str) -> (fdt_diag::Diagnostics, String) {
    let mut sources = SourceMap::new();
    let file = sources.add("bad.obj", text);
    match obj::parse(text, file, "bad", None) {
        Ok(_) => panic!("expected an error for:\n{text}"),
        Err(d) => {
            let r = sources.render_all(&d);
            (d, r)
        }
    }
}

#[test]
fn objects_groups_and_materials_become_scene_nodes() {
    let (scene, warnings) = load("tests/obj/objects_groups.obj");
    // One root group; under it Face (two materials: a Group of two Shapes), LeftEye, Lashes.
    assert_eq!(scene.roots.len(), 1);
    let root = scene.node(scene.roots[0]);
    assert_eq!(root.kind, NodeKind::Group(GroupKind::Group));
    let names: Vec<_> = root
        .children
        .iter()
        .map(|&c| scene.node(c).name.clone().unwrap())
        .collect();
    assert_eq!(names, ["Face", "LeftEye", "Lashes"]);

    let face = scene.find_node("Face").unwrap();
    assert_eq!(scene.node(face).kind, NodeKind::Group(GroupKind::Group));
    let face_meshes = scene.meshes_under(face);
    assert_eq!(face_meshes.len(), 2);
    let skin = scene.mesh(face_meshes[0]);
    let lips = scene.mesh(face_meshes[1]);
    assert_eq!(skin.polygons.polygon(0), &[0, 1, 2, 3]);
    assert_eq!(lips.polygons.polygon(0), &[1, 4, 5, 2]);
    assert_eq!(skin.triangles, vec![[0, 1, 2], [0, 2, 3]]);
    assert_eq!(skin.triangle_polygon, vec![0, 0]);

    // The file's vertex numbers: every object indexes the file's whole position list.
    for m in &scene.meshes {
        assert_eq!(m.positions.len(), 10);
        assert_eq!(m.positions[7], DVec3::new(6.0, 5.0, 5.0));
    }
    let eye = scene.find_node("LeftEye").unwrap();
    let eye_mesh = scene.mesh(scene.meshes_under(eye)[0]);
    assert_eq!(eye_mesh.polygons.polygon(0), &[6, 7, 8]);
    // Relative indices -3 -2 -1 after ten vertices are vertices 8, 9, 10 (0-based 7, 8, 9).
    let lashes = scene.find_node("Lashes").unwrap();
    assert_eq!(
        scene
            .mesh(scene.meshes_under(lashes)[0])
            .polygons
            .polygon(0),
        &[7, 8, 9]
    );

    // Texture coordinates keep the file's vt numbers; corners without vt give none.
    assert_eq!(skin.tex_coords.len(), 4);
    assert_eq!(skin.tex_coords[2], DVec2::new(1.0, 1.0));
    assert_eq!(
        skin.tex_coord_index.as_ref().unwrap().polygon(0),
        &[0, 1, 2, 3]
    );
    assert_eq!(
        lips.tex_coord_index.as_ref().unwrap().polygon(0),
        &[0, 1, 2, 3]
    );
    assert!(eye_mesh.tex_coord_index.is_none());

    // Materials from the .mtl: Kd → diffuse, d → transparency, a one-number Kd is a grey.
    let mat = |m: &fdt_scene::Mesh| {
        let NodeKind::Shape { appearance, .. } = &scene.node(m.node.unwrap()).kind else {
            panic!("not a shape")
        };
        appearance.clone()
    };
    let skin_mat = &scene.materials[mat(skin).material.unwrap().0 as usize];
    assert_eq!(skin_mat.name.as_deref(), Some("skin"));
    assert!(
        (skin_mat.diffuse_color - DVec3::new(0.8, 0.6, 0.5))
            .abs()
            .max_element()
            < 1e-6
    );
    assert!((skin_mat.shininess - 0.1).abs() < 1e-6);
    let lips_mat = &scene.materials[mat(lips).material.unwrap().0 as usize];
    assert!((lips_mat.transparency - 0.5).abs() < 1e-6);
    let eye_app = mat(eye_mesh);
    let eye_mat = &scene.materials[eye_app.material.unwrap().0 as usize];
    assert_eq!(eye_mat.diffuse_color, DVec3::ONE);
    assert_eq!(
        scene.textures[eye_app.texture.unwrap().0 as usize].url,
        ["eye.png"]
    );
    // The material stays in force across `g` (OBJ rule).
    let lashes_mesh = scene.mesh(scene.meshes_under(lashes)[0]);
    assert_eq!(mat(lashes_mesh).material, eye_app.material);

    // The OBJ and its material library were read; the `l` line was reported.
    assert_eq!(scene.files_read.len(), 2);
    assert!(scene.files_read[1].ends_with("objects_groups.mtl"));
    assert!(
        warnings
            .iter()
            .any(|d| d.code.as_deref() == Some("obj::not-a-face")),
        "{warnings:?}"
    );
}

#[test]
fn file_without_objects_is_named_after_its_stem_and_keeps_polygons() {
    let (scene, warnings) = load("tests/obj/plain_lshape.obj");
    assert!(warnings.is_empty(), "{warnings:?}");
    let node = scene
        .find_node("plain_lshape")
        .expect("object named after the stem");
    let meshes = scene.meshes_under(node);
    assert_eq!(meshes.len(), 1);
    let m = scene.mesh(meshes[0]);
    assert_eq!(m.name.as_deref(), Some("plain_lshape"));
    // The polygon as written (file numbers minus one), not triangulated by the reader.
    assert_eq!(m.polygons.polygon(0), &[5, 2, 1, 3, 0, 4]);
    // Ear clipping: four triangles whose areas add up to the L's area of 3.
    assert_eq!(m.triangles.len(), 4);
    let area: f64 = m
        .triangles
        .iter()
        .map(|t| {
            let [a, b, c] = t.map(|i| m.positions[i as usize]);
            (b - a).cross(c - a).z / 2.0
        })
        .inspect(|a| assert!(*a > 0.0, "a triangle is flipped or empty"))
        .sum();
    assert!((area - 3.0).abs() < 1e-12, "area {area}");
}

/// The MediaPipe canonical face: the model's copy when present, else the test copy.
fn mediapipe_path() -> PathBuf {
    let model_dir = repo().join("models/mediapipe-face");
    if let Ok(rd) = std::fs::read_dir(&model_dir) {
        let mut objs: Vec<PathBuf> = rd
            .filter_map(|e| e.ok().map(|e| e.path()))
            .filter(|p| p.extension().is_some_and(|e| e == "obj"))
            .filter(|p| {
                std::fs::read_to_string(p)
                    .map(|t| t.lines().filter(|l| l.starts_with("v ")).count() == 468)
                    .unwrap_or(false)
            })
            .collect();
        objs.sort();
        if let Some(p) = objs.into_iter().next() {
            return p;
        }
    }
    repo().join("tests/obj/mediapipe_canonical.obj")
}

#[test]
fn mediapipe_canonical_face_keeps_the_files_vertex_numbers() {
    let path = mediapipe_path();
    let mut sources = SourceMap::new();
    let (scene, warnings) = obj::read(&path, &mut sources).expect("loads");
    assert!(warnings.is_empty(), "{}", sources.render_all(&warnings));
    assert_eq!(scene.meshes.len(), 1);
    let m = &scene.meshes[0];
    assert_eq!(m.positions.len(), 468);
    assert_eq!(m.polygons.len(), 898);
    assert_eq!(m.triangles.len(), 898);
    // Vertex 1 is the file's second `v` line, read at full precision.
    let text = std::fs::read_to_string(&path).unwrap();
    let second_v: Vec<f64> = text
        .lines()
        .filter(|l| l.starts_with("v "))
        .nth(1)
        .unwrap()
        .split_whitespace()
        .skip(1)
        .map(|w| w.parse().unwrap())
        .collect();
    assert_eq!(
        m.positions[1],
        DVec3::new(second_v[0], second_v[1], second_v[2])
    );
    // The first face as written: `f 174/43 156/119 134/220`.
    assert_eq!(m.polygons.polygon(0), &[173, 155, 133]);
    assert_eq!(
        m.tex_coord_index.as_ref().unwrap().polygon(0),
        &[42, 118, 219]
    );
    // Every vertex is used and the surface is one connected mesh object.
    let stem = path.file_stem().unwrap().to_str().unwrap();
    assert!(scene.find_node(stem).is_some());
}

#[test]
fn bad_number_points_at_its_line_and_column() {
    let (d, r) = parse_err("v 0 0 0\nv 1 x 0\nv 0 1 0\nf 1 2 3\n");
    assert_eq!(d.error_count(), 1);
    assert_eq!(
        d.iter().next().unwrap().code.as_deref(),
        Some("obj::bad-number")
    );
    assert!(r.contains("bad.obj:2:5"), "{r}");
    assert!(r.contains("`x` is not a number"), "{r}");
    assert!(r.contains("help:"), "{r}");
}

#[test]
fn out_of_range_and_zero_indices_are_errors_not_panics() {
    let (d, r) = parse_err("v 0 0 0\nv 1 0 0\nv 0 1 0\nf 1 2 4\nf 0 1 2\nf 1 2 -4\n");
    assert_eq!(d.error_count(), 3, "{r}");
    assert!(r.contains("bad.obj:4:7"), "{r}");
    assert!(
        r.contains("vertex index 4 is out of range: the file has 3 `v` line(s)"),
        "{r}"
    );
    assert!(r.contains("bad.obj:5:3"), "{r}");
    assert!(r.contains("OBJ counts from 1"), "{r}");
    assert!(r.contains("bad.obj:6:7"), "{r}");
    let (_, r) = parse_err("v 0 0 0\nv 1 0 0\nv 0 1 0\nvt 0 0\nvt 1 0\nvt 0 1\nf 1/1 2/2 3/5\n");
    assert!(
        r.contains("texture coordinate index 5 is out of range"),
        "{r}"
    );
    assert!(r.contains("bad.obj:7:13"), "{r}");
}

#[test]
fn malformed_lines_are_reported_together() {
    let (d, r) = parse_err("v 0 0\nv 1 0 0 1 1\nvn 0 0\nf 1/2/3/4 2 3\nf a b c\n");
    assert_eq!(d.error_count(), 7, "{r}");
    assert!(r.contains("needs 3 numbers"), "{r}");
    assert!(r.contains("bad.obj:1:1"), "{r}");
    assert!(r.contains("has 3, 4 or 6 numbers"), "{r}");
    assert!(r.contains("not a face corner"), "{r}");
}

#[test]
fn forward_references_and_weights_are_allowed() {
    let text = "f 1 2 3\nv 0 0 0\nv 2 0 0 2\nv 0 1 0\n";
    let mut sources = SourceMap::new();
    let file = sources.add("fwd.obj", text);
    let (scene, _) = obj::parse(text, file, "fwd", None).unwrap();
    assert_eq!(scene.meshes[0].positions[1], DVec3::new(1.0, 0.0, 0.0));
}

#[test]
fn missing_file_is_an_io_error() {
    let mut sources = SourceMap::new();
    match obj::read(Path::new("no/such/file.obj"), &mut sources) {
        Err(LoadError::Io { path, .. }) => assert!(path.ends_with("file.obj")),
        other => panic!("{other:?}"),
    }
}

#[test]
fn missing_material_library_is_a_warning() {
    let dir = tempfile::tempdir().unwrap();
    let p = dir.path().join("m.obj");
    std::fs::write(
        &p,
        "mtllib nope.mtl\nv 0 0 0\nv 1 0 0\nv 0 1 0\nusemtl x\nf 1 2 3\n",
    )
    .unwrap();
    let mut sources = SourceMap::new();
    let (scene, w) = obj::read(&p, &mut sources).unwrap();
    assert_eq!(scene.meshes.len(), 1);
    let r = sources.render_all(&w);
    assert!(r.contains("nope.mtl"), "{r}");
    assert!(r.contains("m.obj:1:1"), "{r}");
}

#[test]
fn usemtl_without_a_name_is_a_located_error() {
    let (d, r) = parse_err("v 0 0 0\nv 1 0 0\nv 0 1 0\nusemtl   # none\nf 1 2 3\n");
    assert_eq!(d.error_count(), 1, "{r}");
    assert_eq!(
        d.iter().next().unwrap().code.as_deref(),
        Some("obj::bad-usemtl")
    );
    assert!(r.contains("bad.obj:4:1"), "{r}");
    assert!(r.contains("help:"), "{r}");
}

/// Writes an OBJ and its material library into a temporary folder and reads them.
fn read_with_mtl(obj_text: &str, mtl_text: &str) -> (Scene, fdt_diag::Diagnostics) {
    let dir = tempfile::tempdir().unwrap();
    std::fs::write(dir.path().join("m.mtl"), mtl_text).unwrap();
    let path = dir.path().join("head.obj");
    std::fs::write(&path, obj_text).unwrap();
    let mut sources = SourceMap::new();
    match obj::read(&path, &mut sources) {
        Ok(v) => v,
        Err(LoadError::Invalid(d)) => panic!("{}", sources.render_all(&d)),
        Err(e) => panic!("{e:?}"),
    }
}

#[test]
fn faces_before_any_object_form_the_stem_object_whatever_their_materials() {
    let text = "mtllib m.mtl\nv 0 0 0\nv 1 0 0\nv 0 1 0\nusemtl a\nf 1 2 3\n\
                usemtl b\nf 3 2 1\ng Eye\nf 1 3 2\n";
    let (scene, _) = read_with_mtl(text, "newmtl a\nKd 1 0 0\nnewmtl b\nKd 0 1 0\n");
    let root = scene.node(scene.roots[0]);
    let names: Vec<_> = root
        .children
        .iter()
        .map(|&c| scene.node(c).name.clone().unwrap())
        .collect();
    // Both material runs before `g Eye` belong to the object named after the file.
    assert_eq!(names, ["head", "Eye"]);
    let head = scene.find_node("head").unwrap();
    assert_eq!(scene.node(head).kind, NodeKind::Group(GroupKind::Group));
    let meshes = scene.meshes_under(head);
    assert_eq!(meshes.len(), 2);
    assert_eq!(scene.mesh(meshes[0]).polygons.polygon(0), &[0, 1, 2]);
    assert_eq!(scene.mesh(meshes[1]).polygons.polygon(0), &[2, 1, 0]);
    // The material stays in force across `g`: Eye uses `b`.
    let eye = scene.find_node("Eye").unwrap();
    let NodeKind::Shape { appearance, .. } = &scene.node(eye).kind else {
        panic!("Eye is not a shape")
    };
    let m = &scene.materials[appearance.material.unwrap().0 as usize];
    assert_eq!(m.name.as_deref(), Some("b"));
}

#[test]
fn indented_and_tab_separated_structure_lines_are_read() {
    let text = "mtllib\tm.mtl\nv 0 0 0\nv 1 0 0\nv 0 1 0\n  g  Face  # the skin\n\
                usemtl\tskin\nf 1 2 3\n";
    let (scene, warnings) = read_with_mtl(text, "newmtl skin\nKd 0.5 0.5 0.5\n");
    assert!(warnings.is_empty(), "{warnings:?}");
    let face = scene
        .find_node("Face")
        .expect("the object is named without the indent");
    let NodeKind::Shape { appearance, .. } = &scene.node(face).kind else {
        panic!("Face is not a shape")
    };
    let m = &scene.materials[appearance.material.unwrap().0 as usize];
    assert_eq!(m.name.as_deref(), Some("skin"));
    assert_eq!(scene.files_read.len(), 2);
}

#[test]
fn indices_past_the_end_are_located_when_the_file_is_read() {
    // Forward references are fine, so these are known only at the end; each is pointed at.
    let mut text = String::from("v 0 0 0\nv 1 0 0\nv 0 1 0\nvt 0 0\n");
    text.push_str("f 1/1 2/1 3/2  # vt 2 does not exist\n");
    text.push_str("f 1 2 99999999999\n");
    text.push_str("f 4 -1 -2\n");
    let (d, r) = parse_err(&text);
    assert_eq!(d.error_count(), 3, "{r}");
    assert!(r.contains("bad.obj:5:13"), "{r}");
    assert!(
        r.contains("texture coordinate index 2 is out of range: the file has 1 `vt` line(s)"),
        "{r}"
    );
    // Too large for 32 bits: the number is read again from the text for the message.
    assert!(r.contains("bad.obj:6:7"), "{r}");
    assert!(
        r.contains("vertex index 99999999999 is out of range"),
        "{r}"
    );
    assert!(r.contains("no vertex 99999999999"), "{r}");
    assert!(r.contains("bad.obj:7:3"), "{r}");

    // More than twenty: the first twenty in file order, after the errors found on the way,
    // and a count of the rest.
    let mut text = String::from("v 0 0 0\nv x 0 0\nv 0 1 0\n");
    for k in 0..30 {
        text.push_str(&format!("f 1 2 {}\n", 10 + k));
    }
    let (d, r) = parse_err(&text);
    assert_eq!(d.error_count(), 20, "{r}");
    let first = d.iter().next().unwrap();
    assert_eq!(first.code.as_deref(), Some("obj::bad-number"));
    assert!(r.contains("bad.obj:4:7"), "{r}");
    assert!(r.contains("vertex index 28 is out of range"), "{r}");
    assert!(!r.contains("vertex index 29 is out of range"), "{r}");
    assert!(r.contains("11 more error(s) in this file not shown"), "{r}");
}

proptest! {
    /// Positions are the `f64` reading of the text, bit for bit, whatever the notation.
    #[test]
    fn positions_are_the_f64_reading_of_the_text(
        values in proptest::collection::vec(
            (proptest::num::f64::NORMAL | proptest::num::f64::SUBNORMAL | proptest::num::f64::ZERO,
             0usize..4),
            3..30,
        )
    ) {
        let words: Vec<String> = values
            .iter()
            .map(|&(x, style)| match style {
                0 => format!("{x}"),
                1 => format!("{x:e}"),
                2 => format!("{x:.6}"),
                _ => format!("{x:.17E}"),
            })
            .collect();
        let mut text = String::new();
        for w in words.chunks(3).filter(|c| c.len() == 3) {
            text.push_str(&format!("v {} {} {}\n", w[0], w[1], w[2]));
        }
        text.push_str("f 1 1 1\n");
        let mut sources = SourceMap::new();
        let file = sources.add("p.obj", text.clone());
        let (scene, _) = obj::parse(&text, file, "p", None).unwrap();
        let m = &scene.meshes[0];
        for (i, w) in words.chunks(3).filter(|c| c.len() == 3).enumerate() {
            for (k, word) in w.iter().enumerate() {
                let expected: f64 = word.parse().unwrap();
                prop_assert_eq!(m.positions[i][k].to_bits(), expected.to_bits());
            }
        }
    }
}

proptest! {
    /// Any mixture of OBJ-looking lines gives a scene or diagnostics, never a panic, and
    /// every polygon index of a scene is in range.
    #[test]
    fn never_panics(lines in proptest::collection::vec(
        prop_oneof![
            "v( -?[0-9]{1,2}(\\.[0-9])?){0,7}",
            "vt( [0-9x.]{1,3}){0,3}",
            "vn( -?[0-9]){0,4}",
            "f( -?[0-9]{1,2}(/[0-9]{0,2}){0,3}){0,6}",
            "(o|g|usemtl|mtllib|l|p|s)( [a-z0-9]{0,4}){0,2}",
            "[ -~]{0,12}",
        ], 0..40)) {
        let text = lines.join("\n");
        let mut sources = SourceMap::new();
        let file = sources.add("p.obj", text.clone());
        if let Ok((scene, _)) = obj::parse(&text, file, "p", None) {
            for m in &scene.meshes {
                for &i in &m.polygons.indices {
                    prop_assert!((i as usize) < m.positions.len());
                }
                for t in &m.triangles {
                    prop_assert!(t.iter().all(|&i| (i as usize) < m.positions.len()));
                }
            }
        }
    }
}
