//! The sphere fits behind the eyeball pivots, and pivot Transform insertion.

mod rigid_support;

use fdt_model::pivot::{
    FitError, PivotTransform, fit_sphere_algebraic, fit_sphere_robust, insert_pivots,
    refine_sphere, unique_node_name,
};
use fdt_scene::{NodeId, NodeKind, Scene};
use glam::DVec3;
use proptest::prelude::*;
use rigid_support::*;

fn sphere_points(c: DVec3, r: f64, n: usize, cap: f64) -> Vec<DVec3> {
    // A spiral over the cap of half-angle `cap` (radians) about +z.
    (0..n)
        .map(|i| {
            let t = (i as f64 + 0.5) / n as f64;
            let th = (1.0 - t * (1.0 - cap.cos())).acos();
            let ph = i as f64 * 2.399_963;
            c + DVec3::new(th.sin() * ph.cos(), th.sin() * ph.sin(), th.cos()) * r
        })
        .collect()
}

#[test]
fn exact_points_give_the_exact_sphere() {
    let c = DVec3::new(3.0, -2.0, 40.0);
    let s = fit_sphere_algebraic(&sphere_points(c, 1.2, 200, std::f64::consts::PI)).unwrap();
    assert!((s.centre - c).length() < 1e-10 && (s.radius - 1.2).abs() < 1e-10);
    assert!(s.rms < 1e-10);
}

#[test]
fn a_cap_of_an_eyelid_still_fixes_the_centre() {
    // 50° half-angle: the front of an eyeball covered by a lid.
    let c = DVec3::new(0.0, 0.0, -1.2);
    let pts = sphere_points(c, 1.3, 150, 50f64.to_radians());
    let s = refine_sphere(&pts, fit_sphere_algebraic(&pts).unwrap(), false);
    assert!((s.centre - c).length() < 1e-8, "{s:?}");
}

#[test]
fn robust_fit_ignores_a_cornea_and_an_iris_disc() {
    let c = DVec3::new(-3.2, 0.1, -1.2);
    let mut pts = sphere_points(c, 1.2, 400, std::f64::consts::PI);
    // A cornea bulge and an iris disc in front.
    for i in 0..30 {
        let a = i as f64 * 0.21;
        pts.push(c + DVec3::new(0.3 * a.cos(), 0.3 * a.sin(), 1.35));
    }
    let s = fit_sphere_robust(&pts).unwrap();
    assert!(
        (s.centre - c).length() < 1e-6 && (s.radius - 1.2).abs() < 1e-6,
        "{s:?}"
    );
}

#[test]
fn degenerate_inputs_are_errors_not_panics() {
    assert_eq!(
        fit_sphere_algebraic(&[DVec3::ZERO, DVec3::X, DVec3::Y]),
        Err(FitError::TooFewPoints(3))
    );
    let flat: Vec<DVec3> = (0..50)
        .map(|i| DVec3::new(i as f64 % 7.0, (i / 7) as f64, 0.0))
        .collect();
    assert_eq!(fit_sphere_algebraic(&flat), Err(FitError::Degenerate));
    let same = vec![DVec3::ONE; 10];
    assert_eq!(fit_sphere_algebraic(&same), Err(FitError::Degenerate));
    let mut nan = sphere_points(DVec3::ZERO, 1.0, 20, 3.0);
    nan[3].x = f64::NAN;
    assert_eq!(fit_sphere_algebraic(&nan), Err(FitError::NonFinite));
}

proptest! {
    #[test]
    fn fit_recovers_any_sphere(
        cx in -100.0..100.0f64, cy in -100.0..100.0f64, cz in -100.0..100.0f64,
        r in 0.01..50.0f64, cap in 0.6..3.1f64, n in 12usize..200,
    ) {
        let c = DVec3::new(cx, cy, cz);
        let pts = sphere_points(c, r, n, cap);
        let s = fit_sphere_robust(&pts).unwrap();
        prop_assert!((s.centre - c).length() < 1e-6 * (1.0 + c.length()), "{:?}", s);
        prop_assert!((s.radius - r).abs() < 1e-6 * (1.0 + c.length()));
    }

    #[test]
    fn fit_never_panics(pts in proptest::collection::vec(
        (-1e3..1e3f64, -1e3..1e3f64, -1e3..1e3f64), 0..40)) {
        let pts: Vec<DVec3> = pts.into_iter().map(|(x, y, z)| DVec3::new(x, y, z)).collect();
        if let Ok(s) = fit_sphere_robust(&pts) {
            prop_assert!(s.centre.is_finite() && s.radius > 0.0);
        }
    }
}

#[test]
fn inserting_pivots_keeps_order_and_geometry() {
    let h = head(false);
    let mut s: Scene = h.model.scene.clone();
    let before: Vec<NodeId> = s.roots.clone();
    let eye = s.find_node("LeftEye").unwrap();
    let pupil = s.find_node("LeftPupil").unwrap();
    let pv = vec![
        PivotTransform {
            name: "Outer".into(),
            center: DVec3::new(1.0, 2.0, 3.0),
            wraps: vec![eye, pupil],
            reason: "test".into(),
        },
        PivotTransform {
            name: "Inner".into(),
            center: DVec3::new(1.0, 2.0, 3.0),
            wraps: vec![eye, pupil],
            reason: "test".into(),
        },
    ];
    let ids = insert_pivots(&mut s, &pv).unwrap();
    // The outer pivot takes the eye's place among the roots; the inner sits inside it.
    let pos = before.iter().position(|n| *n == eye).unwrap();
    assert_eq!(s.roots[pos], ids[0]);
    assert_eq!(s.roots.len(), before.len() - 1);
    assert_eq!(s.node(ids[0]).children, vec![ids[1]]);
    assert_eq!(s.node(ids[1]).children, vec![eye, pupil]);
    assert_eq!(s.node(eye).parent, Some(ids[1]));
    assert!(
        matches!(&s.node(ids[1]).kind, NodeKind::Transform(t) if t.center == DVec3::new(1.0, 2.0, 3.0))
    );
    for m in 0..s.meshes.len() {
        let id = fdt_scene::MeshId(m as u32);
        assert_eq!(s.world_positions(id), h.model.scene.world_positions(id));
    }
    // Names are kept unique; bad requests are errors.
    assert_eq!(unique_node_name(&s, "Outer", &[]), "Outer_2");
    assert_eq!(unique_node_name(&s, "Fresh", &["Fresh".into()]), "Fresh_2");
    let bad = [PivotTransform {
        name: "X".into(),
        center: DVec3::ZERO,
        wraps: vec![eye, s.find_node("Skin").unwrap()],
        reason: String::new(),
    }];
    assert!(insert_pivots(&mut s, &bad).is_err(), "not siblings");
    let bad = [PivotTransform {
        name: "Y".into(),
        center: DVec3::ZERO,
        wraps: vec![NodeId(9999)],
        reason: String::new(),
    }];
    assert!(insert_pivots(&mut s, &bad).is_err());
}
