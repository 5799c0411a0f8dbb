//! A synthetic head for the tests: the scene is built in code (the front ends are tested
//! elsewhere), with one vertex per feature point at a typical adult position, in centimetres,
//! already in the MPEG-4 frame (+x the face's left, +y up, +z out of the face).

#![allow(dead_code)]

use fdt_diag::SourceMap;
use fdt_scene::{
    Appearance, AxisAngle, GroupKind, Mesh, MeshId, Node, NodeId, NodeKind, Scene, TransformFields,
};
use fdt_semantics::standard::standard;
use fdt_semantics::{FaceModel, FpId, SemanticsFile};
use glam::DVec3;
use std::fmt::Write;

/// Where the test head has each feature point (cm, face frame). Points not listed get a
/// distinct filler position on a sphere around the head.
pub fn fp_position(id: FpId) -> DVec3 {
    let p = |x, y, z| DVec3::new(x, y, z);
    match (id.group, id.index) {
        (3, 5) => p(3.15, 0.0, 2.0),
        (3, 6) => p(-3.15, 0.0, 2.0),
        (3, 1) => p(3.15, 0.6, 2.1),
        (3, 3) => p(3.15, -0.6, 2.1),
        (3, 2) => p(-3.15, 0.6, 2.1),
        (3, 4) => p(-3.15, -0.6, 2.1),
        (9, 15) => p(0.0, -4.2, 3.0),
        (9, 3) => p(0.0, -3.2, 4.5),
        (2, 2) => p(0.0, -6.3, 3.2),
        (2, 3) => p(0.0, -6.4, 3.2),
        (8, 1) => p(0.0, -5.9, 3.5),
        (8, 2) => p(0.0, -6.9, 3.4),
        (8, 3) => p(2.5, -6.4, 2.5),
        (8, 4) => p(-2.5, -6.4, 2.5),
        (2, 1) => p(0.0, -10.0, 2.5),
        (2, 10) => p(0.0, -9.0, 3.0),
        (7, 1) => p(0.0, -6.0, -5.0),
        (g, i) => {
            // Deterministic filler: spread over the front of a sphere of radius 9.
            let a = f64::from(g) * 0.7 + f64::from(i) * 0.23;
            let b = f64::from(i) * 0.31 - 1.0;
            p(
                9.0 * a.sin() * b.cos(),
                9.0 * b.sin(),
                9.0 * a.cos().abs() * b.cos(),
            )
        }
    }
}

/// Which object of the test head carries a feature point.
pub fn fp_object(id: FpId) -> &'static str {
    match id.group {
        6 => "Tongue",
        _ => "face",
    }
}

fn shape(scene: &mut Scene, name: &str, parent: Option<NodeId>, positions: Vec<DVec3>) -> NodeId {
    let node = NodeId(scene.nodes.len() as u32);
    let mesh = MeshId(scene.meshes.len() as u32);
    let n = positions.len() as u32;
    let triangles: Vec<[u32; 3]> = (0..n.saturating_sub(2))
        .map(|i| [0, i + 1, i + 2])
        .collect();
    scene.meshes.push(Mesh {
        name: Some(format!("{name}Mesh")),
        node: Some(node),
        positions,
        triangle_polygon: (0..triangles.len() as u32).collect(),
        triangles,
        ccw: true,
        solid: true,
        convex: true,
        ..Mesh::default()
    });
    scene.nodes.push(Node {
        name: Some(name.to_string()),
        parent,
        children: Vec::new(),
        kind: NodeKind::Shape {
            mesh: Some(mesh),
            appearance: Appearance::default(),
        },
        use_of: None,
        span: None,
    });
    match parent {
        Some(p) => scene.nodes[p.0 as usize].children.push(node),
        None => scene.roots.push(node),
    }
    node
}

fn sphere(centre: DVec3, r: f64) -> Vec<DVec3> {
    let mut v = Vec::new();
    for i in 0..6 {
        for j in 0..8 {
            let th = std::f64::consts::PI * (f64::from(i) + 0.5) / 6.0;
            let ph = std::f64::consts::TAU * f64::from(j) / 8.0;
            v.push(centre + r * DVec3::new(th.sin() * ph.cos(), th.cos(), th.sin() * ph.sin()));
        }
    }
    v
}

/// The skin vertex that carries a feature point: its index in the standard's order.
pub fn fp_vertex(id: FpId) -> u32 {
    standard()
        .feature_points
        .keys()
        .filter(|k| fp_object(**k) == fp_object(id))
        .position(|k| *k == id)
        .expect("a standard FP") as u32
}

/// The test head under a root Transform: `face` (skin), `LeftEye`, `RightEye`, `Tongue`, and
/// `Teeth`, a group with two meshes. `transform` places the head in the world.
pub fn head_with(transform: TransformFields, edit: impl Fn(FpId, DVec3) -> DVec3) -> Scene {
    let mut scene = Scene::default();
    scene.nodes.push(Node {
        name: Some("Head".into()),
        parent: None,
        children: Vec::new(),
        kind: NodeKind::Transform(transform),
        use_of: None,
        span: None,
    });
    scene.roots.push(NodeId(0));
    let std = standard();
    let on = |obj: &str| -> Vec<DVec3> {
        std.feature_points
            .keys()
            .filter(|k| fp_object(**k) == obj)
            .map(|k| edit(*k, fp_position(*k)))
            .collect()
    };
    let mut skin = on("face");
    // A few plain skin vertices that are no feature point.
    skin.extend((0..10).map(|i| DVec3::new(f64::from(i) - 5.0, 6.0, 1.0)));
    shape(&mut scene, "face", Some(NodeId(0)), skin);
    shape(
        &mut scene,
        "LeftEye",
        Some(NodeId(0)),
        sphere(DVec3::new(3.15, 0.0, 0.8), 1.2),
    );
    shape(
        &mut scene,
        "RightEye",
        Some(NodeId(0)),
        sphere(DVec3::new(-3.15, 0.0, 0.8), 1.2),
    );
    shape(&mut scene, "Tongue", Some(NodeId(0)), on("Tongue"));
    let teeth = NodeId(scene.nodes.len() as u32);
    scene.nodes.push(Node {
        name: Some("Teeth".into()),
        parent: Some(NodeId(0)),
        children: Vec::new(),
        kind: NodeKind::Group(GroupKind::Group),
        use_of: None,
        span: None,
    });
    scene.nodes[0].children.push(teeth);
    shape(
        &mut scene,
        "UpperTeeth",
        Some(teeth),
        sphere(DVec3::new(0.0, -5.8, 2.2), 1.5),
    );
    shape(
        &mut scene,
        "LowerTeeth",
        Some(teeth),
        sphere(DVec3::new(0.0, -7.0, 2.2), 1.5),
    );
    scene
}

/// The test head in the MPEG-4 frame, in centimetres.
pub fn head() -> Scene {
    head_with(TransformFields::default(), |_, p| p)
}

/// A rotation of `angle` about `axis` with a uniform scale.
pub fn placed(axis: DVec3, angle: f64, scale: f64, translation: DVec3) -> TransformFields {
    TransformFields {
        translation,
        rotation: AxisAngle { axis, angle },
        scale: DVec3::splat(scale),
        ..TransformFields::default()
    }
}

/// A complete semantics file for the test head: every FP on its vertex, 7.1 as a point.
/// `skip` leaves out FPs; `extra` is appended verbatim.
pub fn semantics_text(skip: &[&str], extra: &str) -> String {
    let mut s = String::from(
        "[model]\nname = \"test-head\"\nunits = \"cm\"\n\n[objects]\nskin = \"face\"\nleft_eye = \"LeftEye\"\nright_eye = \"RightEye\"\nupper_teeth = \"UpperTeeth\"\nlower_teeth = \"LowerTeeth\"\ntongue = \"Tongue\"\n\n[feature_points]\n",
    );
    for id in standard().feature_points.keys() {
        let label = id.to_string();
        if skip.contains(&label.as_str()) {
            continue;
        }
        if *id == FpId::new(7, 1) {
            let p = fp_position(*id);
            let _ = writeln!(
                s,
                "\"7.1\" = {{ point = [{:?}, {:?}, {:?}] }}",
                p.x, p.y, p.z
            );
            continue;
        }
        let _ = writeln!(
            s,
            "\"{label}\" = {{ object = \"{}\", vertex = {} }}",
            fp_object(*id),
            fp_vertex(*id)
        );
    }
    s.push_str(extra);
    s
}

/// Parses a semantics text (panics with the rendered diagnostics on failure).
pub fn parse(text: &str, sources: &mut SourceMap) -> SemanticsFile {
    match fdt_semantics::parse_semantics("test.toml", text, sources) {
        Ok((s, _)) => s,
        Err(d) => panic!("{}", sources.render_all(&d)),
    }
}

/// Parses and resolves against `scene`; returns the model and the rendered warnings.
pub fn resolve_ok(scene: Scene, text: &str) -> (FaceModel, fdt_diag::Diagnostics, String) {
    let mut sources = SourceMap::new();
    let sem = parse(text, &mut sources);
    match fdt_semantics::resolve(scene, &sem, &sources) {
        Ok((m, d)) => {
            let r = sources.render_all(&d);
            (m, d, r)
        }
        Err(d) => panic!("{}", sources.render_all(&d)),
    }
}

/// Parses and resolves, expecting errors; returns the rendered diagnostics.
pub fn resolve_err(scene: Scene, text: &str) -> String {
    let mut sources = SourceMap::new();
    let sem = parse(text, &mut sources);
    match fdt_semantics::resolve(scene, &sem, &sources) {
        Ok(_) => panic!("resolve succeeded"),
        Err(d) => {
            assert!(d.has_errors());
            sources.render_all(&d)
        }
    }
}
