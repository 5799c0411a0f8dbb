//! Visemes and expressions from low-level tables: the high-level table at every whole
//! intensity equals the sum of the low-level tables at the scaled amplitudes (within the
//! tolerance; exactly at full intensity), transforms scale, missing FAPs are reported.

use fdt_model::high_level::{FULL, compile, integer_borders};
use fdt_semantics::standard::HighLevelDef;
use fdt_table::{
    FaceDefMesh, FaceDefTables, FaceDefTransform, FapTable, TransformField, eval_mesh_table,
};

fn mesh(target: &str, borders: Vec<i32>, indices: Vec<u32>, d: Vec<[f32; 3]>) -> FaceDefMesh {
    FaceDefMesh {
        target: target.into(),
        borders,
        indices,
        displacements: d,
    }
}

fn low() -> FaceDefTables {
    FaceDefTables {
        tables: vec![
            FapTable {
                fap_id: 3,
                high_level_select: 1,
                // A jaw-like table: faster, then slower.
                meshes: vec![mesh(
                    "Skin",
                    vec![0, 200, 500, 1080],
                    vec![0, 2],
                    vec![
                        [0.0, -0.002, 0.0],
                        [0.0, -0.0015, -0.0005],
                        [0.0, -0.0005, -0.001],
                        [0.0, -0.001, 0.0],
                        [0.0, -0.001, 0.0],
                        [0.0, -0.001, 0.0],
                    ],
                )],
                transforms: vec![],
            },
            FapTable {
                fap_id: 5,
                high_level_select: 1,
                meshes: vec![
                    mesh(
                        "Skin",
                        vec![-600, -100, 0, 300, 600],
                        vec![2, 3],
                        vec![
                            [0.001, 0.0, 0.0],
                            [0.0, 0.002, 0.0],
                            [0.0, 0.001, 0.0],
                            [0.0, 0.003, 0.0],
                            [0.0, 0.001, 0.0],
                            [0.0, 0.001, 0.0],
                            [0.0, 0.001, 0.0],
                            [0.0, 0.001, 0.0],
                        ],
                    ),
                    mesh("Teeth", vec![0, 600], vec![7], vec![[0.0, 0.001, 0.0]]),
                ],
                transforms: vec![],
            },
            FapTable {
                fap_id: 23,
                high_level_select: 1,
                meshes: vec![],
                transforms: vec![FaceDefTransform {
                    target: "LeftEye_yaw".into(),
                    field: TransformField::Rotation,
                    rotation: [0.0, 1.0, 0.0, 1e-5],
                    scale: [1.0; 3],
                    translation: [0.0; 3],
                }],
            },
            FapTable {
                fap_id: 49,
                high_level_select: 1,
                meshes: vec![],
                transforms: vec![FaceDefTransform {
                    target: "Head_yaw".into(),
                    field: TransformField::Rotation,
                    rotation: [0.0, 1.0, 0.0, 1e-5],
                    scale: [1.0; 3],
                    translation: [0.0; 3],
                }],
            },
        ],
    }
}

fn def(number: u8, faps: Vec<(u8, i32)>) -> HighLevelDef {
    HighLevelDef {
        number,
        name: format!("def{number}"),
        description: String::new(),
        phonemes: vec![],
        examples: vec![],
        faps,
    }
}

fn eval(tables: &[FaceDefMesh], target: &str, f: &dyn Fn(&FaceDefMesh) -> f64) -> Vec<[f64; 3]> {
    let mut out = vec![[0.0; 3]; 8];
    for t in tables.iter().filter(|t| t.target == target) {
        eval_mesh_table(t, f(t), &mut out).unwrap();
    }
    out
}

#[test]
fn combination_matches_the_low_level_sum_at_every_intensity() {
    let low = low();
    let d = def(4, vec![(3, 900), (5, -450), (23, 6300)]);
    let out = compile(&low, std::slice::from_ref(&d), 2, 0.002);
    assert_eq!(out.tables.len(), 1);
    let t = &out.tables[0];
    assert_eq!((t.fap_id, t.high_level_select), (2, 4));
    let skin = t.meshes.iter().find(|m| m.target == "Skin").unwrap();
    assert_eq!(skin.indices, vec![0, 2, 3]);
    assert_eq!(skin.borders[0], 0);
    assert_eq!(*skin.borders.last().unwrap(), FULL);
    assert!(
        skin.borders.len() > 2,
        "the kinks need interior borders: {:?}",
        skin.borders
    );
    let max = {
        let full = eval(&low.tables[0].meshes, "Skin", &|_| 900.0);
        let full5 = eval(&low.tables[1].meshes, "Skin", &|_| -450.0);
        full.iter()
            .zip(&full5)
            .map(|(a, b)| {
                ((a[0] + b[0]).powi(2) + (a[1] + b[1]).powi(2) + (a[2] + b[2]).powi(2)).sqrt()
            })
            .fold(0.0, f64::max)
    };
    for s in 0..=FULL {
        let k = f64::from(s) / f64::from(FULL);
        let hl = eval(std::slice::from_ref(skin), "Skin", &|_| f64::from(s));
        let a = eval(&low.tables[0].meshes, "Skin", &|_| 900.0 * k);
        let b = eval(&low.tables[1].meshes, "Skin", &|_| -450.0 * k);
        for v in 0..8 {
            let err: f64 = (0..3)
                .map(|c| (hl[v][c] - a[v][c] - b[v][c]).powi(2))
                .sum::<f64>()
                .sqrt();
            let tol = if s == FULL { 1e-6 } else { 0.002 * max + 1e-6 };
            assert!(err <= tol, "s = {s}, vertex {v}: off by {err}");
        }
    }
    // The eye's rotation is scaled by a/63 per unit of intensity.
    let eye = t
        .transforms
        .iter()
        .find(|x| x.target == "LeftEye_yaw")
        .unwrap();
    assert!((f64::from(eye.rotation[3]) - 1e-5 * 100.0).abs() < 1e-9);
    assert_eq!(&eye.rotation[..3], &[0.0, 1.0, 0.0]);
}

#[test]
fn a_linear_combination_needs_no_interior_border() {
    let low = low();
    // FAP 5 at +300 stays within its first positive interval: the sum is linear.
    let out = compile(&low, &[def(2, vec![(5, 300)])], 1, 0.001);
    let t = &out.tables[0];
    assert_eq!(
        t.meshes
            .iter()
            .find(|m| m.target == "Skin")
            .unwrap()
            .borders,
        vec![0, 63]
    );
    let teeth = t.meshes.iter().find(|m| m.target == "Teeth").unwrap();
    assert_eq!(teeth.indices, vec![7]);
    let d = teeth.displacements[0][1];
    assert!((f64::from(d) - 0.001 * 300.0 / 63.0).abs() < 1e-9);
}

#[test]
fn missing_faps_are_noted_and_neutral_is_skipped() {
    let low = low();
    let out = compile(
        &low,
        &[def(0, vec![]), def(3, vec![(3, 100), (31, 50), (32, 50)])],
        2,
        0.005,
    );
    assert_eq!(out.tables.len(), 1);
    assert_eq!(out.tables[0].high_level_select, 3);
    assert!(
        out.notes.iter().any(|n| n.contains("31, 32")),
        "{:?}",
        out.notes
    );
    // A definition whose FAPs all miss makes no table.
    let out = compile(&low, &[def(5, vec![(31, 50)])], 2, 0.005);
    assert!(out.tables.is_empty());
}

#[test]
fn rotations_of_one_node_add_about_the_same_axis() {
    let mut low = low();
    // A second FAP turning the same node about the same axis.
    low.tables.push(FapTable {
        fap_id: 24,
        high_level_select: 1,
        meshes: vec![],
        transforms: vec![FaceDefTransform {
            target: "LeftEye_yaw".into(),
            field: TransformField::Rotation,
            rotation: [0.0, 1.0, 0.0, 2e-5],
            scale: [1.0; 3],
            translation: [0.0; 3],
        }],
    });
    let out = compile(
        &low,
        &[def(1, vec![(23, 630), (24, 630), (49, -63)])],
        1,
        0.005,
    );
    let t = &out.tables[0];
    let eye = t
        .transforms
        .iter()
        .find(|x| x.target == "LeftEye_yaw")
        .unwrap();
    assert!((f64::from(eye.rotation[3]) - 3e-5 * 10.0).abs() < 1e-9);
    let head = t
        .transforms
        .iter()
        .find(|x| x.target == "Head_yaw")
        .unwrap();
    assert!((f64::from(head.rotation[3]) + 1e-5).abs() < 1e-12);
}

#[test]
fn integer_borders_reproduce_the_samples_within_tolerance() {
    // One vertex following a parabola: borders must bound the chord error.
    let exact: Vec<Vec<[f64; 3]>> = (0..=63)
        .map(|s| vec![[f64::from(s) * f64::from(s) * 1e-3, 0.0, 0.0]])
        .collect();
    let b = integer_borders(&exact, 0.01);
    assert_eq!((b[0], *b.last().unwrap()), (0, 63));
    for w in b.windows(2) {
        for s in w[0]..=w[1] {
            let t = f64::from(s - w[0]) / f64::from(w[1] - w[0]);
            let lin = exact[w[0] as usize][0][0] * (1.0 - t) + exact[w[1] as usize][0][0] * t;
            assert!((lin - exact[s as usize][0][0]).abs() <= 0.01 + 1e-12);
        }
    }
    assert!(b.len() < 20, "{b:?}");
}
