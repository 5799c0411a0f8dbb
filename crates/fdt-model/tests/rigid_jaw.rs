//! Jaw opening (FAP 3) on the synthetic head: the chin moves down by F·MNS, the lower teeth and
//! the tongue turn rigidly about the 2.13–2.14 axis, the lower mouth cavity follows, the table
//! stays within its tolerance of the arcs, and nothing pierces the upper lip.

mod rigid_support;

use fdt_model::rotate::{RotateOutput, WeightedVertex, build};
use fdt_semantics::FpId;
use glam::DVec3;
use rigid_support::*;

/// Jaw weights for the test: skin strictly below the mouth line, full at the middle, falling
/// towards the jaw corners.
fn jaw_weights(h: &Head) -> Vec<WeightedVertex> {
    h.model
        .scene
        .mesh(h.skin)
        .positions
        .iter()
        .enumerate()
        .filter_map(|(i, v)| {
            if v.y >= -4.0 - 1e-9 || v.x.abs() >= 5.0 {
                return None;
            }
            let w = 1.0 - (v.x / 5.0).powi(2);
            Some(WeightedVertex {
                mesh: h.skin,
                vertex: i as u32,
                weight: w,
            })
        })
        .collect()
}

/// The end of open_jaw's range in the default table: the tests open the jaw that far.
fn jaw_end(h: &Head) -> i32 {
    h.model.fap_table.get(3).unwrap().range[1]
}

fn jaw(h: &Head) -> RotateOutput {
    let entry = h.model.fap_table.get(3).unwrap();
    build(&h.model, 3, entry, &jaw_weights(h), None).unwrap()
}

fn world(h: &Head, mesh: fdt_scene::MeshId, out: &RotateOutput, f: f64) -> Vec<DVec3> {
    let m = h.model.scene.mesh(mesh);
    let target = h.model.scene.mesh_label(mesh);
    let o = offsets(&out.meshes, &target, m.positions.len(), f);
    // The synthetic head's meshes are in world coordinates.
    m.positions.iter().zip(o).map(|(p, d)| *p + d).collect()
}

#[test]
fn chin_moves_down_by_f_mns_within_one_percent() {
    let h = head(true);
    let out = jaw(&h);
    assert_eq!(
        out.borders[0], 0,
        "open_jaw is unidirectional: {:?}",
        out.borders
    );
    assert_eq!(*out.borders.last().unwrap(), jaw_end(&h));
    let v = match h.model.feature_points[&FpId::new(2, 1)].source {
        fdt_semantics::FpSource::Vertex { vertex, .. } => vertex as usize,
        _ => unreachable!(),
    };
    for f in (20..=jaw_end(&h)).step_by(20) {
        let f = f64::from(f);
        let p = world(&h, h.skin, &out, f)[v];
        let d = p - h.model.scene.mesh(h.skin).positions[v];
        let want = -f * h.model.fapu.mns;
        assert!(
            (d.y - want).abs() <= 0.01 * want.abs(),
            "F = {f}: {} vs {want}",
            d.y
        );
        // Turning about an axis behind the chin also draws it back.
        assert!(d.z < 0.0);
    }
}

#[test]
fn teeth_and_tongue_turn_rigidly_with_the_chin() {
    let h = head(true);
    let out = jaw(&h);
    let rigid: Vec<usize> = out
        .rotation
        .group
        .iter()
        .enumerate()
        .filter(|(_, g)| g.mesh == h.teeth || g.mesh == h.tongue)
        .map(|(i, _)| i)
        .collect();
    let teeth_n = h.model.scene.mesh(h.teeth).positions.len();
    let tongue_n = h.model.scene.mesh(h.tongue).positions.len();
    assert_eq!(
        rigid.len(),
        teeth_n + tongue_n,
        "every tooth and tongue vertex turns"
    );
    assert!(rigid.iter().all(|i| out.rotation.group[*i].weight == 1.0));
    for f in [135.0, 500.0, f64::from(jaw_end(&h))] {
        // The exact motion is a rigid rotation: pairwise distances kept to 1e-9 (relative).
        let p: Vec<DVec3> = rigid.iter().map(|i| out.rotation.position(*i, f)).collect();
        let p0: Vec<DVec3> = rigid.iter().map(|i| out.rotation.group[*i].world).collect();
        for a in (0..p.len()).step_by(7) {
            for b in (a + 1..p.len()).step_by(11) {
                let d0 = (p0[a] - p0[b]).length();
                let d1 = (p[a] - p[b]).length();
                assert!(
                    (d1 - d0).abs() <= 1e-9 * d0.max(1.0),
                    "F = {f}: {d0} -> {d1}"
                );
            }
        }
        // Teeth and chin turn by the same angle: the angle of any tooth vertex about the axis.
        let theta = out.rotation.law.theta(f);
        let g = out.rotation.group[rigid[0]];
        let r0 = (g.world - out.rotation.origin).reject_from(out.rotation.axis);
        let r1 = (p[0] - out.rotation.origin).reject_from(out.rotation.axis);
        let ang = r0.cross(r1).dot(out.rotation.axis).atan2(r0.dot(r1));
        assert!((ang - theta).abs() < 1e-9);
    }
    // The table follows the arcs within the tolerance at every sampled amplitude.
    for f in (0..=jaw_end(&h)).step_by(9) {
        let f = f64::from(f);
        let teeth = world(&h, h.teeth, &out, f);
        let tongue = world(&h, h.tongue, &out, f);
        for (i, g) in out.rotation.group.iter().enumerate() {
            let got = if g.mesh == h.teeth {
                teeth[g.vertex as usize]
            } else if g.mesh == h.tongue {
                tongue[g.vertex as usize]
            } else {
                continue;
            };
            let err = (got - out.rotation.position(i, f)).length();
            assert!(
                err <= out.tolerance * 1.001 + 1e-5,
                "F = {f}: {err} > {}",
                out.tolerance
            );
        }
    }
}

#[test]
fn lower_cavity_follows_and_upper_cavity_stays() {
    let h = head(true);
    let out = jaw(&h);
    let m = h.model.scene.mesh(h.cavity);
    let moved = world(&h, h.cavity, &out, f64::from(jaw_end(&h)));
    let mut lower_moved = 0;
    let mut upper_kept = 0;
    for (p, q) in m.positions.iter().zip(&moved) {
        let d = (*q - *p).length();
        // The roof of the cavity (above the plane through the jaw axis and the mouth line, and
        // above the blending band) stays.
        if p.y >= -2.9 {
            assert!(d == 0.0, "upper cavity vertex {p:?} moved by {d}");
            upper_kept += 1;
        }
        if p.y < -4.5 {
            assert!(d > 0.1, "lower cavity vertex {p:?} did not follow the jaw");
            lower_moved += 1;
        }
    }
    assert!(
        lower_moved > 10 && upper_kept > 10,
        "{lower_moved} {upper_kept}"
    );
}

#[test]
fn nothing_pierces_the_upper_lip() {
    let h = head(true);
    let out = jaw(&h);
    let skin = h.model.scene.mesh(h.skin);
    let upper_lip: Vec<[DVec3; 3]> = skin
        .triangles
        .iter()
        .map(|t| t.map(|v| skin.positions[v as usize]))
        .filter(|t| {
            t.iter()
                .all(|p| p.y >= -4.0 - 1e-9 && p.y <= -3.0 && p.x.abs() < 2.5)
        })
        .collect();
    assert!(upper_lip.len() > 50);
    let steps: Vec<f64> = (0..=24).map(|k| 45.0 * f64::from(k)).collect();
    for mesh in [h.teeth, h.tongue, h.cavity] {
        let frames: Vec<Vec<DVec3>> = steps.iter().map(|f| world(&h, mesh, &out, *f)).collect();
        for w in frames.windows(2) {
            for (a, b) in w[0].iter().zip(&w[1]) {
                for t in &upper_lip {
                    assert!(
                        !segment_hits_triangle(*a, *b, t[0], t[1], t[2]),
                        "a vertex of mesh {mesh:?} crosses the upper lip between {a:?} and {b:?}"
                    );
                }
            }
        }
        // And at full opening every moved vertex is still behind or below the upper lip.
        for (p0, p) in frames[0].iter().zip(frames.last().unwrap()) {
            if p0 != p {
                assert!(
                    p.y < -4.0 || p.z < skin_z(p.x, p.y),
                    "{p:?} in front of the lip"
                );
            }
        }
    }
}

#[test]
fn no_triangle_of_the_skin_flips_at_full_opening() {
    let h = head(true);
    let out = jaw(&h);
    let skin = h.model.scene.mesh(h.skin);
    let before = normals(&skin.positions, &skin.triangles);
    let after = normals(
        &world(&h, h.skin, &out, f64::from(jaw_end(&h))),
        &skin.triangles,
    );
    let flips = before
        .iter()
        .zip(&after)
        .filter(|(a, b)| a.dot(**b) < 0.0)
        .count();
    assert_eq!(flips, 0);
}

#[test]
fn missing_axis_fp_is_reported() {
    let mut h = head(true);
    h.model.feature_points.remove(&FpId::new(2, 14));
    let entry = h.model.fap_table.get(3).unwrap().clone();
    let e = build(&h.model, 3, &entry, &jaw_weights(&h), None).unwrap_err();
    assert!(e.contains("2.14"), "{e}");
}
