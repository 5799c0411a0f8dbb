//! Property: what the VRML writer writes, the reader reads back exactly (positions on the
//! writer's 10⁻⁶ grid, triangles, colours, Transform centres and DEF names).

use fdt_headgen::scene::{HeadScene, Item, Material, Shape, TriMesh};
use fdt_headgen::vrml::{snap, write_vrml};
use fdt_headgen::vrml_read::read_vrml;
use fdt_scene::NodeKind;
use glam::DVec3;
use proptest::prelude::*;

fn point() -> impl Strategy<Value = DVec3> {
    (-1e3..1e3f64, -1e3..1e3f64, -1e3..1e3f64).prop_map(|(x, y, z)| DVec3::new(x, y, z))
}

fn mesh() -> impl Strategy<Value = TriMesh> {
    (3usize..40).prop_flat_map(|n| {
        (
            prop::collection::vec(point(), n),
            prop::collection::vec((0..n as u32, 0..n as u32, 0..n as u32), 1..60),
            prop::collection::vec((0.0..1.0f64, 0.0..1.0f64, 0.0..1.0f64), n),
        )
            .prop_map(|(positions, tris, colors)| TriMesh {
                positions,
                triangles: tris.into_iter().map(|(a, b, c)| [a, b, c]).collect(),
                tex_coords: None,
                colors: Some(
                    colors
                        .into_iter()
                        .map(|(r, g, b)| DVec3::new(r, g, b))
                        .collect(),
                ),
                crease_angle: 0.5,
            })
    })
}

proptest! {
    #[test]
    fn written_scenes_read_back(m in mesh(), center in point()) {
        let scene = HeadScene {
            title: "round \"trip\"".into(),
            roots: vec![Item::Transform {
                def: "Pivot".into(),
                center,
                children: vec![Item::Shape(Shape {
                    def: "Thing".into(),
                    geometry_def: "ThingMesh".into(),
                    material: Material::matte(0.5, 0.25, 1.0),
                    mesh: m.clone(),
                })],
            }],
            ..HeadScene::default()
        };
        let back = read_vrml(&write_vrml(&scene)).unwrap();
        let id = back.scene.find_mesh("ThingMesh").unwrap();
        let got = back.scene.mesh(id);
        let want: Vec<DVec3> = m.positions.iter().copied().map(snap).collect();
        prop_assert_eq!(&got.positions, &want);
        // With only a centre, the Transform is the identity: world = local.
        prop_assert_eq!(back.scene.world_positions(id), want);
        prop_assert_eq!(&got.triangles, &m.triangles);
        let colors: Vec<DVec3> = m.colors.unwrap().into_iter().map(snap).collect();
        prop_assert_eq!(&back.colors[id.0 as usize], &colors);
        let pivot = back.scene.find_node("Pivot").unwrap();
        match &back.scene.node(pivot).kind {
            NodeKind::Transform(t) => prop_assert_eq!(t.center, snap(center)),
            other => prop_assert!(false, "Pivot is {:?}", other),
        }
    }
}

proptest! {
    /// The readers return errors, never panic, whatever the text.
    #[test]
    fn readers_do_not_panic(body in "[ -~\n\u{e9}]{0,200}", tokens in prop::collection::vec(
        prop::sample::select(vec!["DEF", "USE", "Shape", "Transform", "{", "}", "[", "]", "\"", "\\", "1", "-1", "coordIndex", "point", "coord", "Coordinate", "geometry", "IndexedFaceSet", "children", "#", "\n", "1e", "TRUE"]), 0..60)) {
        let _ = read_vrml(&format!("#VRML V2.0 utf8\n{body}"));
        let _ = read_vrml(&format!("#VRML V2.0 utf8\n{}", tokens.join(" ")));
        let _ = fdt_headgen::obj::read_obj(&body);
        let _ = fdt_headgen::obj::read_obj(&tokens.join(" ").replace('{', "v").replace('}', "f"));
    }
}
