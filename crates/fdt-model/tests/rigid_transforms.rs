//! Object transforms (FAPs 23–30, 48–50) on the synthetic head: the Transforms chosen or
//! inserted, and what they do when a player applies them — the eyeball turns about its fitted
//! centre (its vertices stay on the sphere), the head about 7.1, the pupil grows by F·IRISD.

mod rigid_support;

use fdt_model::object_transform::{TransformPlan, plan};
use fdt_model::pivot::insert_pivots;
use fdt_scene::{AxisAngle, MeshId, NodeKind, Scene};
use fdt_semantics::FpId;
use fdt_table::{TransformState, apply_transform};
use glam::DVec3;
use rigid_support::*;

/// The scene as a player shows it with FAPs `faps` (number, value) applied: pivots inserted,
/// each FaceDefTransform applied to its node's fields.
fn posed(scene: &Scene, p: &TransformPlan, faps: &[(u8, f64)]) -> Scene {
    let mut s = scene.clone();
    insert_pivots(&mut s, &p.pivots).unwrap();
    for &(n, f) in faps {
        let t = &p.tables[&n];
        let node = s.find_node(&t.target).expect("target exists");
        let NodeKind::Transform(tf) = &mut s.nodes[node.0 as usize].kind else {
            panic!("{} is not a Transform", t.target)
        };
        let a = tf.rotation.axis.normalize_or(DVec3::Z);
        let state = TransformState {
            translation: tf.translation.to_array(),
            rotation: [a.x, a.y, a.z, tf.rotation.angle],
            scale: tf.scale.to_array(),
        };
        let st = apply_transform(t, f, state);
        tf.translation = DVec3::from_array(st.translation);
        tf.rotation = AxisAngle {
            axis: DVec3::new(st.rotation[0], st.rotation[1], st.rotation[2]),
            angle: st.rotation[3],
        };
        tf.scale = DVec3::from_array(st.scale);
    }
    s
}

fn mesh_named(s: &Scene, name: &str) -> MeshId {
    s.find_mesh(name).unwrap()
}

#[test]
fn existing_eye_transform_takes_pitch_and_a_yaw_pivot_is_inserted() {
    let h = head(true);
    let p = plan(&h.model);
    assert_eq!(p.tables[&25].target, "LeftEye");
    assert_eq!(p.tables[&23].target, "LeftEye_yaw");
    assert_eq!(
        p.tables[&27].target, "LeftEye_yaw",
        "thrust moves the whole eye"
    );
    assert_eq!(p.tables[&29].target, "LeftPupil");
    assert!(p.pivots.iter().any(|v| v.name == "LeftEye_yaw"));
    assert!(!p.pivots.iter().any(|v| v.name == "LeftEye_pitch"));
    assert!(
        p.notes.iter().any(|n| n.contains("LeftEye_yaw")),
        "{:?}",
        p.notes
    );
    for n in [23, 24, 25, 26, 27, 28, 29, 30, 48, 49, 50] {
        assert!(
            p.tables.contains_key(&n),
            "FAP {n}: {:?}",
            p.unavailable.get(&n)
        );
    }
}

#[test]
fn eyes_without_transforms_get_nested_pivots_at_the_fitted_centre() {
    let h = head(false);
    let p = plan(&h.model);
    let names: Vec<&str> = p.pivots.iter().map(|v| v.name.as_str()).collect();
    let yaw = names.iter().position(|n| *n == "LeftEye_yaw").unwrap();
    let pitch = names.iter().position(|n| *n == "LeftEye_pitch").unwrap();
    assert!(
        yaw < pitch,
        "yaw is inserted first, so pitch sits inside it: {names:?}"
    );
    let v = &p.pivots[yaw];
    assert!(
        (v.center - eye_centre(1.0)).length() < 1e-6,
        "{:?}",
        v.center
    );
    // Inserting changes no geometry.
    let mut s = h.model.scene.clone();
    insert_pivots(&mut s, &p.pivots).unwrap();
    for m in 0..s.meshes.len() {
        let id = MeshId(m as u32);
        for (a, b) in s
            .world_positions(id)
            .iter()
            .zip(h.model.scene.world_positions(id))
        {
            assert!((*a - b).length() < 1e-12);
        }
    }
    // The pitch pivot is the eye's parent, the yaw pivot the pitch's.
    let eye = s.find_node("LeftEye").unwrap();
    let pn = s.node(eye).parent.unwrap();
    assert_eq!(s.node(pn).name.as_deref(), Some("LeftEye_pitch"));
    let yn = s.node(pn).parent.unwrap();
    assert_eq!(s.node(yn).name.as_deref(), Some("LeftEye_yaw"));
}

#[test]
fn eyeball_yaw_and_pitch_turn_about_the_fitted_centre() {
    for transforms in [true, false] {
        let h = head(transforms);
        let p = plan(&h.model);
        let c = eye_centre(1.0);
        let ball = if transforms {
            "LeftEyeBall_ifs"
        } else {
            "LeftEye_ifs"
        };
        let pupil = if transforms {
            "LeftPupilDisc_ifs"
        } else {
            "LeftPupil_ifs"
        };
        for (faps, gaze_x_sign, gaze_y_sign) in [
            (vec![(23u8, 20000.0)], 1.0, 0.0),
            (vec![(25u8, 15000.0)], 0.0, -1.0),
            (vec![(23u8, -20000.0), (25u8, -15000.0)], -1.0, 1.0),
        ] {
            let s = posed(&h.model.scene, &p, &faps);
            for q in s.world_positions(mesh_named(&s, ball)) {
                assert!(
                    ((q - c).length() - EYE_R).abs() < 1e-6,
                    "{faps:?}: an eyeball vertex left the sphere"
                );
            }
            // The pupil centre turns by F·AU: yaw to the face's left, pitch down.
            let pts = s.world_positions(mesh_named(&s, pupil));
            let pc = pts.iter().copied().sum::<DVec3>() / pts.len() as f64;
            let g = (pc - c).normalize();
            assert!(
                g.x * gaze_x_sign >= 0.0 && g.y * gaze_y_sign >= 0.0,
                "{faps:?}: gaze {g:?}"
            );
            if faps.len() == 1 {
                let angle = faps[0].1.abs() * 1e-5;
                let got = g.z.clamp(-1.0, 1.0).acos();
                assert!(
                    (got - angle).abs() < 1e-5,
                    "{faps:?}: turned {got}, want {angle}"
                );
            }
        }
    }
}

#[test]
fn eyeball_thrust_moves_the_eye_forward_by_f_es() {
    let h = head(false);
    let p = plan(&h.model);
    let s = posed(&h.model.scene, &p, &[(27, 100.0)]);
    let m = mesh_named(&s, "LeftEye_ifs");
    let d = s.world_positions(m)[0] - h.model.scene.world_positions(m)[0];
    let want = 100.0 * h.model.fapu.es;
    assert!((d - DVec3::new(0.0, 0.0, want)).length() < 1e-6, "{d:?}");
}

#[test]
fn pupil_diameter_grows_by_f_irisd() {
    for transforms in [true, false] {
        let h = head(transforms);
        let p = plan(&h.model);
        let name = if transforms {
            "LeftPupilDisc_ifs"
        } else {
            "LeftPupil_ifs"
        };
        for f in [-100.0, 150.0] {
            let s = posed(&h.model.scene, &p, &[(29, f)]);
            let pts = s.world_positions(mesh_named(&s, name));
            let ext = |a: fn(&DVec3) -> f64| {
                let lo = pts.iter().map(a).fold(f64::MAX, f64::min);
                let hi = pts.iter().map(a).fold(f64::MIN, f64::max);
                hi - lo
            };
            let want = 2.0 * PUPIL_R + f * h.model.fapu.irisd;
            assert!(
                (ext(|q| q.x) - want).abs() < 1e-6,
                "F = {f}: {} vs {want}",
                ext(|q| q.x)
            );
            assert!((ext(|q| q.y) - want).abs() < 1e-6);
            // In its plane only: the disc stays flat on the front of the eye.
            assert!(ext(|q| q.z) < 1e-9);
        }
    }
}

#[test]
fn head_turns_about_the_top_of_the_spine() {
    let h = head(true);
    let p = plan(&h.model);
    let spine = h.model.fp(FpId::new(7, 1)).unwrap();
    for (n, axis) in [(48u8, DVec3::X), (49, DVec3::Y), (50, DVec3::Z)] {
        let f = 30000.0;
        let s = posed(&h.model.scene, &p, &[(n, f)]);
        let q = glam::DQuat::from_axis_angle(axis, f * 1e-5);
        for m in 0..s.meshes.len() {
            let id = MeshId(m as u32);
            let before = h.model.scene.world_positions(id);
            for (a, b) in s.world_positions(id).iter().zip(&before) {
                let want = spine + q * (*b - spine);
                assert!((*a - want).length() < 1e-6, "FAP {n}: {a:?} vs {want:?}");
            }
        }
    }
    // Pitch is positive down: the nose (front) goes down.
    let s = posed(&h.model.scene, &p, &[(48, 10000.0)]);
    let skin = mesh_named(&s, "Skin_ifs");
    let front = h.model.scene.world_positions(skin)[60 * 97 + 48];
    let moved = s.world_positions(skin)[60 * 97 + 48];
    assert!(moved.y < front.y);
}

#[test]
fn head_without_7_1_is_reported_with_a_hint() {
    let mut h = head(true);
    h.model.feature_points.remove(&FpId::new(7, 1));
    let p = plan(&h.model);
    let why = &p.unavailable[&48];
    assert!(why.contains("7.1") && why.contains("point"), "{why}");
    assert!(p.tables.contains_key(&23), "eyes still work");
}

#[test]
fn model_without_eyes_reports_the_eye_faps() {
    let mut h = head(true);
    for r in [
        fdt_semantics::Role::LeftEye,
        fdt_semantics::Role::RightEye,
        fdt_semantics::Role::LeftPupil,
        fdt_semantics::Role::RightPupil,
    ] {
        h.model.roles.remove(&r);
    }
    let p = plan(&h.model);
    for n in 23..=30 {
        assert!(
            p.unavailable[&n].contains("eye"),
            "FAP {n}: {:?}",
            p.unavailable.get(&n)
        );
    }
    assert!(p.tables.contains_key(&49));
}
