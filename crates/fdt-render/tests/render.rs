//! Rasteriser, posing and sheet tests.

use fdt_render::image::{BACKGROUND, Image, contact_sheet};
use fdt_render::pose::{posed_scene, triangle_flips};
use fdt_render::raster::{DrawMesh, View, render};
use fdt_scene::{Mesh, Scene};
use fdt_table::{Evaluator, FaceDefMesh, FaceDefTables, FapTable, FapValues};
use glam::DVec3;

fn square(z: f64) -> Vec<DVec3> {
    vec![
        DVec3::new(0., 0., z),
        DVec3::new(1., 0., z),
        DVec3::new(1., 1., z),
        DVec3::new(0., 1., z),
    ]
}

const QUAD: [[u32; 3]; 2] = [[0, 1, 2], [0, 2, 3]];

#[test]
fn a_triangle_is_drawn_inside_and_not_outside() {
    let p = [
        DVec3::new(0., 0., 0.),
        DVec3::new(1., 0., 0.),
        DVec3::new(0., 1., 0.),
    ];
    let view = View::fit_front(&p, 64);
    let img = render(
        &view,
        &[DrawMesh {
            positions: &p,
            triangles: &[[0, 1, 2]],
            color: [1., 0., 0.],
        }],
    );
    // Near the right-angle corner: red (shaded), no green or blue.
    let (w, h) = (img.width, img.height);
    let inside = img.get(w / 4, h * 3 / 4).unwrap();
    assert!(
        inside[0] > 100 && inside[1] == 0 && inside[2] == 0,
        "{inside:?}"
    );
    // Beyond the hypotenuse: background.
    assert_eq!(img.get(w * 9 / 10, h / 10).unwrap(), BACKGROUND);
}

#[test]
fn the_nearer_surface_wins_whatever_the_order() {
    let front = square(1.0);
    let back = square(0.0);
    let view = View::fit_front(front.iter().chain(&back), 32);
    let red = DrawMesh {
        positions: &front,
        triangles: &QUAD,
        color: [1., 0., 0.],
    };
    let blue = DrawMesh {
        positions: &back,
        triangles: &QUAD,
        color: [0., 0., 1.],
    };
    for order in [[red.clone(), blue.clone()], [blue.clone(), red.clone()]] {
        let img = render(&view, &order);
        let c = img.get(16, 16).unwrap();
        assert!(c[0] > 0 && c[2] == 0, "{c:?}");
    }
}

#[test]
fn both_sides_are_lit() {
    let p = square(0.0);
    let view = View::fit_front(&p, 32);
    let a = render(
        &view,
        &[DrawMesh {
            positions: &p,
            triangles: &QUAD,
            color: [1., 1., 1.],
        }],
    );
    let flipped: Vec<[u32; 3]> = QUAD.iter().map(|t| [t[0], t[2], t[1]]).collect();
    let b = render(
        &view,
        &[DrawMesh {
            positions: &p,
            triangles: &flipped,
            color: [1., 1., 1.],
        }],
    );
    assert_eq!(a, b);
}

#[test]
fn flips_are_counted() {
    let n = square(0.0);
    let mut p = n.clone();
    assert_eq!(triangle_flips(&n, &p, &QUAD), 0);
    // Vertex 2 pulled across the diagonal 0–... folds triangle [0, 1, 2] over.
    p[2] = DVec3::new(-1.0, -0.5, 0.0);
    assert_eq!(triangle_flips(&n, &p, &QUAD), 2);
    // Out-of-range indices are ignored, not a panic.
    assert_eq!(triangle_flips(&n, &p, &[[0, 1, 99]]), 0);
}

#[test]
fn posed_scene_applies_the_tables() {
    let mut scene = Scene::default();
    scene.meshes.push(Mesh {
        name: Some("skin".into()),
        positions: square(0.0),
        ..Mesh::default()
    });
    let tables = FaceDefTables {
        tables: vec![FapTable {
            fap_id: 3,
            high_level_select: 1,
            meshes: vec![FaceDefMesh {
                target: "skin".into(),
                borders: vec![0, 1000],
                indices: vec![1],
                displacements: vec![[0.0, -0.001, 0.0]],
            }],
            transforms: vec![],
        }],
    };
    let ev = Evaluator::new(&tables);
    assert!(ev.rejected().is_empty(), "{:?}", ev.rejected());
    let mut f = FapValues::new();
    f.set(3, 500.0);
    let posed = posed_scene(&scene, &ev, &f);
    let y = posed.meshes[0].positions[1].y;
    assert!((y + 0.5).abs() < 1e-6, "{y}");
    assert_eq!(posed.meshes[0].positions[0], scene.meshes[0].positions[0]);
}

#[test]
fn contact_sheet_lays_out_tiles_with_labels_and_encodes() {
    let tile = Image::new(40, 30, [200, 0, 0]);
    let tiles: Vec<(Image, String)> = (0..5).map(|i| (tile.clone(), format!("T{i}"))).collect();
    let sheet = contact_sheet(&tiles, 3, Some("SHEET"));
    assert!(sheet.width >= 3 * 40 && sheet.height >= 2 * 30);
    let dark = sheet
        .pixels
        .iter()
        .filter(|p| p[0] < 50 && p[1] < 50)
        .count();
    assert!(dark > 0, "labels are drawn");
    let png = sheet.to_png().unwrap();
    let dec = png::Decoder::new(std::io::Cursor::new(png));
    let mut r = dec.read_info().unwrap();
    let mut buf = vec![0; r.output_buffer_size().unwrap()];
    let info = r.next_frame(&mut buf).unwrap();
    assert_eq!((info.width, info.height), (sheet.width, sheet.height));
    assert_eq!(&buf[..3], &sheet.pixels[0]);
}
