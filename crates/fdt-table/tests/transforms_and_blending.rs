//! The FaceDefTransform rules and high-level FAP (viseme/expression) blending.

use fdt_table::{
    Evaluator, ExpressionBlend, FaceDefMesh, FaceDefTables, FaceDefTransform, FapTable, FapValues,
    TransformField, TransformState, VisemeBlend, compose_rotations,
};

fn xfrm(
    field: TransformField,
    rotation: [f32; 4],
    scale: [f32; 3],
    translation: [f32; 3],
) -> FaceDefTransform {
    FaceDefTransform {
        target: "Eye".into(),
        field,
        rotation,
        scale,
        translation,
    }
}

fn tables(list: Vec<(u8, u8, Vec<FaceDefTransform>)>) -> FaceDefTables {
    FaceDefTables {
        tables: list
            .into_iter()
            .map(|(fap_id, high_level_select, transforms)| FapTable {
                fap_id,
                high_level_select,
                meshes: vec![],
                transforms,
            })
            .collect(),
    }
}

fn near(a: [f64; 3], b: [f64; 3]) -> bool {
    // rotationDef and scaleDef are f32: about 1e-7 relative.
    a.iter().zip(&b).all(|(x, y)| (x - y).abs() < 1e-6)
}

#[test]
fn rotation_is_axis_and_angle_times_f() {
    let ev = Evaluator::new(&tables(vec![(
        23,
        1,
        vec![xfrm(
            TransformField::Rotation,
            [0.0, 1.0, 0.0, 1e-5],
            [1.0; 3],
            [0.0; 3],
        )],
    )]));
    let mut faps = FapValues::new();
    faps.set(23, 50_000.0);
    let s = ev.transform_state("Eye", TransformState::default(), &faps);
    assert_eq!(&s.rotation[..3], &[0.0, 1.0, 0.0]);
    assert!((s.rotation[3] - 0.5).abs() < 1e-6, "{:?}", s.rotation);
    // The fields the table does not drive keep their neutral values.
    assert_eq!(s.translation, [0.0; 3]);
    assert_eq!(s.scale, [1.0; 3]);
    // Unset FAP: neutral.
    let n = TransformState {
        translation: [1.0, 2.0, 3.0],
        ..TransformState::default()
    };
    assert_eq!(ev.transform_state("Eye", n, &FapValues::new()), n);
    assert_eq!(ev.transform_state("Other", n, &faps), n);
}

#[test]
fn fap_rotation_applies_after_the_neutral_rotation() {
    // Neutral: 90° about z. FAP: 90° about x (parent frame). R' = R_fap · R_neutral.
    let half_pi = std::f64::consts::FRAC_PI_2;
    let ev = Evaluator::new(&tables(vec![(
        24,
        1,
        vec![xfrm(
            TransformField::Rotation,
            [1.0, 0.0, 0.0, 1e-3],
            [1.0; 3],
            [0.0; 3],
        )],
    )]));
    let mut faps = FapValues::new();
    faps.set(24, half_pi * 1000.0);
    let neutral = TransformState {
        rotation: [0.0, 0.0, 1.0, half_pi],
        ..TransformState::default()
    };
    let s = ev.transform_state("Eye", neutral, &faps);
    // x → (neutral) y → (fap, about x) z.
    assert!(
        near(s.rotate([1.0, 0.0, 0.0]), [0.0, 0.0, 1.0]),
        "{:?}",
        s.rotate([1.0, 0.0, 0.0])
    );
    // y → -x → -x.
    assert!(near(s.rotate([0.0, 1.0, 0.0]), [-1.0, 0.0, 0.0]));
}

#[test]
fn rotations_on_one_axis_add_and_others_compose_in_fap_order() {
    assert_eq!(
        compose_rotations([0.0, 1.0, 0.0, 0.25], [0.0, 1.0, 0.0, 0.5]),
        [0.0, 1.0, 0.0, 0.75]
    );
    assert_eq!(
        compose_rotations([0.0, 0.0, 1.0, 0.0], [1.0, 0.0, 0.0, 0.3]),
        [1.0, 0.0, 0.0, 0.3]
    );
    // Yaw (FAP 23, about y) then pitch (FAP 25, about x): pitch applies last.
    let half_pi = std::f64::consts::FRAC_PI_2;
    let ev = Evaluator::new(&tables(vec![
        (
            23,
            1,
            vec![xfrm(
                TransformField::Rotation,
                [0.0, 1.0, 0.0, 1e-3],
                [1.0; 3],
                [0.0; 3],
            )],
        ),
        (
            25,
            1,
            vec![xfrm(
                TransformField::Rotation,
                [1.0, 0.0, 0.0, 1e-3],
                [1.0; 3],
                [0.0; 3],
            )],
        ),
    ]));
    let mut faps = FapValues::new();
    faps.set(23, half_pi * 1000.0).set(25, half_pi * 1000.0);
    let s = ev.transform_state("Eye", TransformState::default(), &faps);
    // z → (yaw about y) x → (pitch about x) x.
    assert!(
        near(s.rotate([0.0, 0.0, 1.0]), [1.0, 0.0, 0.0]),
        "{:?}",
        s.rotate([0.0, 0.0, 1.0])
    );
}

#[test]
fn scale_and_translation_add_def_times_f_to_neutral() {
    let ev = Evaluator::new(&tables(vec![
        (
            27,
            1,
            vec![xfrm(
                TransformField::Translation,
                [0.0, 0.0, 1.0, 0.0],
                [1.0; 3],
                [0.0, 0.0, 0.5],
            )],
        ),
        (
            29,
            1,
            vec![xfrm(
                TransformField::Scale,
                [0.0, 0.0, 1.0, 0.0],
                [0.01, 0.01, 0.0],
                [9.0; 3],
            )],
        ),
    ]));
    let mut faps = FapValues::new();
    faps.set(27, 10.0).set(29, -20.0);
    let neutral = TransformState {
        translation: [1.0, 2.0, 3.0],
        rotation: [0.0, 0.0, 1.0, 0.0],
        scale: [2.0, 2.0, 2.0],
    };
    let s = ev.transform_state("Eye", neutral, &faps);
    // translationDef of the scale table is not used: only the field the table names counts.
    assert_eq!(s.translation, [1.0, 2.0, 8.0]);
    assert!(near(s.scale, [1.8, 1.8, 2.0]), "{:?}", s.scale);
    assert_eq!(s.rotation, neutral.rotation);
}

/// A viseme or expression table that moves vertex `k` of "face" by (1, 0, 0) per amplitude
/// unit over 0..=63.
fn high_level(fap_id: u8, select: u8, vertex: u32) -> FapTable {
    FapTable {
        fap_id,
        high_level_select: select,
        meshes: vec![FaceDefMesh {
            target: "face".into(),
            borders: vec![0, 63],
            indices: vec![vertex],
            displacements: vec![[1.0, 0.0, 0.0]],
        }],
        transforms: vec![],
    }
}

fn visemes() -> Evaluator {
    Evaluator::new(&FaceDefTables {
        tables: vec![
            high_level(1, 1, 0),
            high_level(1, 2, 1),
            high_level(1, 3, 2),
            high_level(2, 1, 3),
            high_level(2, 4, 4),
        ],
    })
}

fn xs(ev: &Evaluator, faps: &FapValues) -> Vec<f64> {
    ev.mesh_offsets("face", 5, faps)
        .iter()
        .map(|o| o[0])
        .collect()
}

#[test]
fn viseme_blend_weights_viseme1_by_blend_and_viseme2_by_the_rest() {
    let ev = visemes();
    let mut faps = FapValues::new();
    faps.viseme = Some(VisemeBlend {
        select1: 1,
        select2: 2,
        blend: 63.0,
    });
    assert_eq!(xs(&ev, &faps), [63.0, 0.0, 0.0, 0.0, 0.0]);
    faps.viseme = Some(VisemeBlend {
        select1: 1,
        select2: 2,
        blend: 0.0,
    });
    assert_eq!(xs(&ev, &faps), [0.0, 63.0, 0.0, 0.0, 0.0]);
    faps.viseme = Some(VisemeBlend {
        select1: 1,
        select2: 2,
        blend: 21.0,
    });
    assert_eq!(xs(&ev, &faps), [21.0, 42.0, 0.0, 0.0, 0.0]);
    // The same viseme twice is that viseme fully, whatever the blend.
    faps.viseme = Some(VisemeBlend {
        select1: 3,
        select2: 3,
        blend: 10.0,
    });
    assert_eq!(xs(&ev, &faps), [0.0, 0.0, 63.0, 0.0, 0.0]);
    // Select 0 is "none".
    faps.viseme = Some(VisemeBlend {
        select1: 0,
        select2: 2,
        blend: 40.0,
    });
    assert_eq!(xs(&ev, &faps), [0.0, 23.0, 0.0, 0.0, 0.0]);
}

#[test]
fn expression_intensities_are_independent() {
    let ev = visemes();
    let mut faps = FapValues::new();
    faps.expression = Some(ExpressionBlend {
        select1: 1,
        intensity1: 63.0,
        select2: 4,
        intensity2: 63.0,
    });
    assert_eq!(xs(&ev, &faps), [0.0, 0.0, 0.0, 63.0, 63.0]);
    faps.expression = Some(ExpressionBlend {
        select1: 4,
        intensity1: 10.0,
        select2: 1,
        intensity2: 5.0,
    });
    assert_eq!(xs(&ev, &faps), [0.0, 0.0, 0.0, 5.0, 10.0]);
    // Same expression twice: intensities add.
    faps.expression = Some(ExpressionBlend {
        select1: 1,
        intensity1: 10.0,
        select2: 1,
        intensity2: 5.0,
    });
    assert_eq!(xs(&ev, &faps), [0.0, 0.0, 0.0, 15.0, 0.0]);
    // Low-level values in the FAP 1/2 slots are ignored.
    let mut low = FapValues::new();
    low.values[0] = Some(50.0);
    low.values[1] = Some(50.0);
    assert_eq!(xs(&ev, &low), [0.0; 5]);
}

#[test]
fn amplitude_rules() {
    let mut faps = FapValues::new();
    assert_eq!(faps.amplitude(3, 1), None);
    faps.set(3, 12.0);
    assert_eq!(faps.amplitude(3, 1), Some(12.0));
    // highLevelSelect does not matter for low-level FAPs.
    assert_eq!(faps.amplitude(3, 5), Some(12.0));
    faps.set(3, f64::INFINITY);
    assert_eq!(faps.get(3), None);
    faps.set(0, 1.0).set(69, 1.0);
    assert_eq!(faps.get(0), None);
    assert_eq!(faps.get(69), None);
    faps.viseme = Some(VisemeBlend {
        select1: 2,
        select2: 5,
        blend: 50.0,
    });
    assert_eq!(faps.amplitude(1, 2), Some(50.0));
    assert_eq!(faps.amplitude(1, 5), Some(13.0));
    assert_eq!(faps.amplitude(1, 3), None);
}
