//! Eyelid rotation (FAPs 19–22) on the synthetic head: the lid FP moves vertically by F·IRISD,
//! the lid turns about the fitted eyeball centre and never dips into the eyeball, the table
//! stays within its tolerance of the true arcs, and nothing outside the lid moves.

mod rigid_support;

use fdt_model::pivot::{PivotSource, Side, eyeball_pivot};
use fdt_model::rotate::{RotateOutput, WeightedVertex, build};
use fdt_semantics::FpId;
use glam::DVec3;
use rigid_support::*;

/// Lid weights for the test: full on the lid margin above (upper) or below (lower) the lid FP,
/// falling towards the eye corners and towards the brow or cheek.
fn lid_weights(h: &Head, fp: FpId, upper: bool) -> Vec<WeightedVertex> {
    let m = &h.model;
    let p = m.fp(fp).unwrap();
    let s = if upper { 1.0 } else { -1.0 };
    m.scene
        .mesh(h.skin)
        .positions
        .iter()
        .enumerate()
        .filter_map(|(i, v)| {
            let dy = s * (v.y - p.y);
            // The synthetic eye is closed by a sheet of skin (like the MediaPipe mesh): its
            // half on this lid's side of the eye's midline goes with this lid.
            if s * v.y < 0.0 || (v.x - p.x).abs() >= 1.3 {
                return None;
            }
            let wx = 1.0 - ((v.x - p.x) / 1.3).powi(2);
            // The fade spans more arc than the lid turns, so that opening (the lid rolling
            // up into the fade) cannot fold it.
            let wy = if dy < 0.0 {
                // The sheet between the lid and the midline compresses towards the midline.
                (s * v.y) / (s * p.y)
            } else if dy <= 0.3 {
                1.0
            } else if dy < 2.3 {
                let t = (dy - 0.3) / 2.0;
                1.0 - t * t * (3.0 - 2.0 * t)
            } else {
                0.0
            };
            (wx * wy > 0.0).then_some(WeightedVertex {
                mesh: h.skin,
                vertex: i as u32,
                weight: wx * wy,
            })
        })
        .collect()
}

fn lid(h: &Head, fap: u8, fp: FpId, upper: bool, side: Side) -> RotateOutput {
    let eye = eyeball_pivot(&h.model, side).unwrap();
    let entry = h.model.fap_table.get(fap).unwrap();
    build(&h.model, fap, entry, &lid_weights(h, fp, upper), Some(&eye)).unwrap()
}

fn fp_vertex(h: &Head, fp: FpId) -> usize {
    match h.model.feature_points[&fp].source {
        fdt_semantics::FpSource::Vertex { vertex, .. } => vertex as usize,
        _ => panic!("FP {fp} is not a vertex"),
    }
}

#[test]
fn eyeball_centre_is_fitted_to_the_eye_mesh() {
    for transforms in [true, false] {
        let h = head(transforms);
        for (side, s) in [(Side::Left, 1.0), (Side::Right, -1.0)] {
            let e = eyeball_pivot(&h.model, side).unwrap();
            assert!(
                matches!(e.source, PivotSource::EyeMesh { .. }),
                "{:?}",
                e.source
            );
            assert!(
                (e.sphere.centre - eye_centre(s)).length() < 1e-6,
                "{:?}",
                e.sphere
            );
            assert!((e.sphere.radius - EYE_R).abs() < 1e-6);
        }
    }
}

#[test]
fn upper_lid_fp_moves_down_by_f_irisd_within_one_percent() {
    let h = head(true);
    let out = lid(&h, 19, FpId::new(3, 1), true, Side::Left);
    let v = fp_vertex(&h, FpId::new(3, 1));
    let n = h.model.scene.mesh(h.skin).positions.len();
    let target = h.model.scene.mesh_label(h.skin);
    let irisd = h.model.fapu.irisd;
    let (lo, hi) = out.reachable;
    assert!(
        hi > 1080.0,
        "closing is reachable over the whole range: {hi}"
    );
    assert!(
        lo < -300.0 && lo > -1080.0,
        "opening ends at the top of the arc: {lo}"
    );
    let mut checked = 0;
    for f in (-1080..=1080).step_by(20) {
        let f = f64::from(f);
        if f == 0.0 || f < lo {
            continue;
        }
        let o = offsets(&out.meshes, &target, n, f)[v];
        let want = -f * irisd;
        assert!(
            (o.y - want).abs() <= 0.01 * want.abs(),
            "F = {f}: FP moved {} vertically, want {want}",
            o.y
        );
        checked += 1;
    }
    assert!(checked > 80);
    // Beyond the top of its arc the lid stays there (a note says so).
    assert!(
        out.notes.iter().any(|n| n.contains("only between")),
        "{:?}",
        out.notes
    );
}

#[test]
fn lower_lid_fp_moves_up() {
    let h = head(true);
    let out = lid(&h, 21, FpId::new(3, 3), false, Side::Left);
    let v = fp_vertex(&h, FpId::new(3, 3));
    let n = h.model.scene.mesh(h.skin).positions.len();
    let target = h.model.scene.mesh_label(h.skin);
    for f in [-600.0, -300.0, -50.0, 50.0, 300.0, 600.0] {
        if f < out.reachable.0 || f > out.reachable.1 {
            continue;
        }
        let o = offsets(&out.meshes, &target, n, f)[v];
        let want = f * h.model.fapu.irisd;
        assert!(
            (o.y - want).abs() <= 0.01 * want.abs(),
            "F = {f}: {} vs {want}",
            o.y
        );
    }
}

#[test]
fn lid_stays_outside_the_eyeball_and_table_follows_the_arc() {
    let h = head(true);
    let eye = eyeball_pivot(&h.model, Side::Left).unwrap();
    let out = lid(&h, 19, FpId::new(3, 1), true, Side::Left);
    let n = h.model.scene.mesh(h.skin).positions.len();
    let target = h.model.scene.mesh_label(h.skin);
    let neutral = &h.model.scene.mesh(h.skin).positions;
    assert!(
        out.borders.contains(&0) && out.borders.len() >= 4,
        "{:?}",
        out.borders
    );
    assert!(
        out.max_error <= out.tolerance,
        "{:?} {} {}",
        out.borders,
        out.max_error,
        out.tolerance
    );
    for f in (-1080..=1080).step_by(7) {
        let f = f64::from(f);
        let o = offsets(&out.meshes, &target, n, f);
        for (i, g) in out.rotation.group.iter().enumerate() {
            let p = neutral[g.vertex as usize] + o[g.vertex as usize];
            let r = (p - eye.sphere.centre).length();
            assert!(
                r > eye.sphere.radius,
                "F = {f}: vertex {} inside the eyeball ({r})",
                g.vertex
            );
            let truth = out.rotation.position(i, f);
            let err = (p - truth).length();
            assert!(
                err <= out.tolerance * 1.001 + 1e-5,
                "F = {f}: vertex {} is {err} off its arc (tolerance {})",
                g.vertex,
                out.tolerance
            );
        }
    }
}

#[test]
fn exact_lid_path_is_a_rotation_about_the_eyeball_centre() {
    let h = head(false);
    let eye = eyeball_pivot(&h.model, Side::Right).unwrap();
    let out = lid(&h, 20, FpId::new(3, 2), true, Side::Right);
    for (i, g) in out.rotation.group.iter().enumerate() {
        let r0 = (g.world - eye.sphere.centre).length();
        for f in [-500.0, 250.0, 1080.0] {
            let p = out.rotation.position(i, f);
            assert!(((p - eye.sphere.centre).length() - r0).abs() < 1e-9 * r0);
            // The axis is horizontal: x does not change.
            assert!((p.x - g.world.x).abs() < 1e-9);
        }
    }
}

#[test]
fn only_the_lid_moves() {
    let h = head(true);
    let out = lid(&h, 19, FpId::new(3, 1), true, Side::Left);
    let n = h.model.scene.mesh(h.skin).positions.len();
    let target = h.model.scene.mesh_label(h.skin);
    let o = offsets(&out.meshes, &target, n, 1080.0);
    let lower = fp_vertex(&h, FpId::new(3, 3));
    assert_eq!(o[lower], DVec3::ZERO, "the lower lid FP must not move");
    let members: std::collections::BTreeSet<u32> =
        out.rotation.group.iter().map(|g| g.vertex).collect();
    for (i, d) in o.iter().enumerate() {
        if !members.contains(&(i as u32)) {
            assert_eq!(*d, DVec3::ZERO, "vertex {i} outside the lid moved");
        }
    }
    // The eye and other meshes are untouched by a lid FAP.
    assert!(out.meshes.iter().all(|m| m.target == target));
}

#[test]
fn model_without_eyes_uses_a_sphere_fitted_to_the_eyelid_region() {
    let mut h = head(true);
    h.model.roles.remove(&fdt_semantics::Role::LeftEye);
    h.model.roles.remove(&fdt_semantics::Role::LeftPupil);
    let e = eyeball_pivot(&h.model, Side::Left).unwrap();
    assert!(
        matches!(e.source, PivotSource::EyelidRegion { .. }),
        "{:?}",
        e.source
    );
    // The lids lie on a sphere of radius LID_R about the eyeball centre; the region fit finds
    // a centre near it (the patch includes some socket skin, so not exactly).
    assert!(
        (e.sphere.centre - eye_centre(1.0)).length() < 0.35 * EYE_R,
        "{:?} vs {:?}",
        e.sphere,
        eye_centre(1.0)
    );
    let entry = h.model.fap_table.get(19).unwrap();
    let out = build(
        &h.model,
        19,
        entry,
        &lid_weights(&h, FpId::new(3, 1), true),
        Some(&e),
    )
    .unwrap();
    let v = fp_vertex(&h, FpId::new(3, 1));
    let n = h.model.scene.mesh(h.skin).positions.len();
    let target = h.model.scene.mesh_label(h.skin);
    for f in [100.0, 500.0, 1000.0] {
        let o = offsets(&out.meshes, &target, n, f)[v];
        let want = -f * h.model.fapu.irisd;
        assert!(
            (o.y - want).abs() <= 0.01 * want.abs(),
            "F = {f}: {} vs {want}",
            o.y
        );
    }
}

#[test]
fn lids_fold_no_triangle_over_their_ranges() {
    let h = head(true);
    let skin = h.model.scene.mesh(h.skin);
    let target = h.model.scene.mesh_label(h.skin);
    let before = normals(&skin.positions, &skin.triangles);
    for (fap, fp, upper, range) in [
        // Closing further than half the lid gap would push the sheet that closes this eye
        // through the other half: check the opening end and closing to just short of that.
        (19u8, FpId::new(3, 1), true, [-1080.0, 400.0]),
        (21u8, FpId::new(3, 3), false, [-600.0, 400.0]),
    ] {
        let out = lid(&h, fap, fp, upper, Side::Left);
        for f in range {
            let o = offsets(&out.meshes, &target, skin.positions.len(), f);
            let p: Vec<DVec3> = skin
                .positions
                .iter()
                .zip(&o)
                .map(|(a, d)| *a + *d)
                .collect();
            let after = normals(&p, &skin.triangles);
            let flips = before
                .iter()
                .zip(&after)
                .filter(|(a, b)| a.dot(**b) <= 0.0)
                .count();
            assert_eq!(flips, 0, "FAP {fap} at {f}");
        }
    }
}
