//! A small synthetic scene with tables, shared by the integration tests.
#![allow(dead_code)]

pub mod gltf_form;
pub mod strategy;

use fdt_formats::{AddedPivot, OutputModel};
use fdt_scene::{
    Appearance, AxisAngle, GroupKind, Material, MaterialId, Mesh, MeshId, Node, NodeId, NodeKind,
    Polygons, Scene, Texture, TextureId, TransformFields,
};
use fdt_table::{FaceDefMesh, FaceDefTables, FaceDefTransform, FapTable, TransformField};
use fdt_testkit::tables::{mesh_table, rotation_table, worked_example};
use glam::{DVec2, DVec3};
use std::path::PathBuf;

pub fn golden_dir() -> PathBuf {
    PathBuf::from(env!("CARGO_MANIFEST_DIR")).join("tests/golden")
}

fn add_node(s: &mut Scene, name: Option<&str>, parent: Option<NodeId>, kind: NodeKind) -> NodeId {
    let id = NodeId(s.nodes.len() as u32);
    s.nodes.push(Node {
        name: name.map(str::to_string),
        parent,
        children: Vec::new(),
        kind,
        use_of: None,
        span: None,
    });
    match parent {
        Some(p) => s.nodes[p.0 as usize].children.push(id),
        None => s.roots.push(id),
    }
    id
}

fn mesh(name: Option<&str>, positions: Vec<DVec3>, polys: &[&[u32]]) -> Mesh {
    let mut polygons = Polygons::default();
    for p in polys {
        polygons.push(p);
    }
    let (triangles, triangle_polygon) = fdt_scene::triangulate::triangulate(&positions, &polygons);
    Mesh {
        name: name.map(str::to_string),
        positions,
        polygons,
        triangles,
        triangle_polygon,
        normal_per_vertex: true,
        ccw: true,
        solid: true,
        convex: true,
        ..Mesh::default()
    }
}

fn add_shape(
    s: &mut Scene,
    name: Option<&str>,
    parent: NodeId,
    m: Mesh,
    appearance: Appearance,
) -> NodeId {
    let mid = MeshId(s.meshes.len() as u32);
    let mut m = m;
    let id = NodeId(s.nodes.len() as u32);
    m.node = Some(id);
    s.meshes.push(m);
    add_node(
        s,
        name,
        Some(parent),
        NodeKind::Shape {
            mesh: Some(mid),
            appearance,
        },
    )
}

/// A head-like scene: a skin with a texture, a left eye under its own Transform, a right eye
/// with no names at all (so the writer must invent a Shape DEF and a pivot wraps it), a
/// shared material, a USE of a Shape, and an unsupported node.
pub fn small_scene() -> Scene {
    let mut s = Scene::default();
    s.materials.push(Material {
        name: Some("SkinMat".into()),
        diffuse_color: DVec3::new(0.9, 0.7, 0.6),
        shininess: 0.1,
        ..Material::default()
    });
    s.materials.push(Material {
        name: None,
        diffuse_color: DVec3::new(1.0, 1.0, 1.0),
        specular_color: DVec3::new(0.5, 0.5, 0.5),
        ..Material::default()
    });
    s.textures.push(Texture {
        name: None,
        url: vec!["skin.png".into()],
        repeat_s: false,
        repeat_t: true,
    });
    let head = add_node(
        &mut s,
        Some("Head"),
        None,
        NodeKind::Transform(TransformFields {
            translation: DVec3::new(0.0, 1.5, 0.0),
            scale: DVec3::splat(0.01),
            ..TransformFields::default()
        }),
    );
    let mut skin = mesh(
        Some("Skin"),
        vec![
            DVec3::new(-1.0, -1.0, 0.1),
            DVec3::new(1.0, -1.0, 0.1),
            DVec3::new(1.0, 1.0, 0.3),
            DVec3::new(-1.0, 1.0, 0.3),
            DVec3::new(0.0, 2.0, 0.2),
        ],
        &[&[0, 1, 2, 3], &[3, 2, 4]],
    );
    skin.tex_coords = vec![
        DVec2::new(0.0, 0.0),
        DVec2::new(1.0, 0.0),
        DVec2::new(1.0, 1.0),
        DVec2::new(0.0, 1.0),
        DVec2::new(0.5, 1.5),
    ];
    skin.crease_angle = 0.5;
    skin.solid = false;
    add_shape(
        &mut s,
        Some("SkinShape"),
        head,
        skin,
        Appearance {
            name: None,
            material: Some(MaterialId(0)),
            texture: Some(TextureId(0)),
        },
    );
    let left = add_node(
        &mut s,
        Some("LeftEye"),
        Some(head),
        NodeKind::Transform(TransformFields {
            center: DVec3::new(0.3, 0.4, 0.1),
            rotation: AxisAngle {
                axis: DVec3::new(0.0, 1.0, 0.0),
                angle: 0.1,
            },
            ..TransformFields::default()
        }),
    );
    let eye_appearance = Appearance {
        name: Some("EyeLook".into()),
        material: Some(MaterialId(1)),
        texture: None,
    };
    let tri = |dx: f64| {
        vec![
            DVec3::new(dx, 0.3, 0.1),
            DVec3::new(dx + 0.1, 0.3, 0.1),
            DVec3::new(dx + 0.05, 0.4, 0.15),
        ]
    };
    add_shape(
        &mut s,
        None,
        left,
        mesh(Some("LeftEyeMesh"), tri(0.25), &[&[0, 1, 2]]),
        eye_appearance.clone(),
    );
    // The right eye: no names anywhere.
    let right_group = add_node(&mut s, None, Some(head), NodeKind::Group(GroupKind::Group));
    add_shape(
        &mut s,
        None,
        right_group,
        mesh(None, tri(-0.35), &[&[0, 1, 2]]),
        eye_appearance,
    );
    // A USE of the skin Shape elsewhere, and a node the IR does not model.
    let extra = add_node(
        &mut s,
        Some("Extras"),
        None,
        NodeKind::Group(GroupKind::Switch { which_choice: -1 }),
    );
    let u = add_node(
        &mut s,
        Some("SkinShape"),
        Some(extra),
        NodeKind::Shape {
            mesh: Some(MeshId(0)),
            appearance: Appearance::default(),
        },
    );
    s.nodes[u.0 as usize].use_of = Some(NodeId(1));
    add_node(
        &mut s,
        None,
        None,
        NodeKind::Other {
            type_name: "Viewpoint".into(),
        },
    );
    s
}

/// Tables over [`small_scene`]: meshes on the skin and the unnamed right eye (`mesh#2`),
/// transforms on the left eye and on an added pivot, a high-level table.
pub fn small_tables() -> FaceDefTables {
    FaceDefTables {
        tables: vec![
            mesh_table(
                1,
                3,
                vec![FaceDefMesh {
                    target: "Skin".into(),
                    borders: vec![0, 63],
                    indices: vec![0, 1],
                    displacements: vec![[0.001, 0.0, 0.0], [-0.001, 0.0, 0.0]],
                }],
            ),
            mesh_table(
                3,
                1,
                vec![
                    worked_example("Skin", [0, 1]),
                    FaceDefMesh {
                        target: "mesh#2".into(),
                        borders: vec![0, 1024],
                        indices: vec![2],
                        displacements: vec![[0.1, -0.000_123_45, 1e-7]],
                    },
                ],
            ),
            rotation_table(23, "LeftEye"),
            rotation_table(24, "RightEyePivot"),
            FapTable {
                fap_id: 27,
                high_level_select: 1,
                meshes: vec![],
                transforms: vec![FaceDefTransform {
                    target: "LeftEye".into(),
                    field: TransformField::Translation,
                    rotation: [0.0, 0.0, 1.0, 0.0],
                    scale: [1.0, 1.0, 1.0],
                    translation: [0.0, 0.0, 0.0001],
                }],
            },
        ],
    }
}

/// The model: scene, tables, three feature points out of order, a pivot around the right eye.
pub fn small_model<'a>(scene: &'a Scene, tables: &'a FaceDefTables) -> OutputModel<'a> {
    let mut m = OutputModel::new("small-scene", scene, tables);
    m.feature_points = vec![
        ("3.5".into(), [0.3, 1.504, 0.001]),
        ("2.10".into(), [0.0, 1.49, 0.002]),
        ("2.1".into(), [0.0, 1.48, 0.002]),
    ];
    m.pivots = vec![AddedPivot {
        name: "RightEyePivot".into(),
        center: [-0.3, 0.35, 0.12],
        wraps: vec![NodeId(5)],
    }];
    m
}
