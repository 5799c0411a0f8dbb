//! The skin modelers on synthetic meshes with known answers: a mouth that is open or closed by
//! triangles, on a flat and on a curved face.

mod common;

use fdt_model::metrics::{self, single};
use fdt_model::{CompileOptions, Context, compile};
use fdt_table::Evaluator;
use glam::DVec3;

fn run(model: &fdt_semantics::FaceModel, faps: &[u8]) -> fdt_model::Compiled {
    compile(
        model,
        &CompileOptions {
            faps: Some(faps.to_vec()),
            high_level: false,
            threads: Some(1),
            provenance: true,
        },
    )
}

/// Every vertex a FAP moves at its range ends and halves.
fn moved(model: &fdt_semantics::FaceModel, c: &fdt_model::Compiled, fap: u8) -> Vec<(DVec3, u32)> {
    let ctx = Context::new(model);
    let ev = Evaluator::new(&c.tables);
    let e = model.fap_table.get(fap).unwrap();
    metrics::moved(&ctx, &ev, fap, &metrics::test_amplitudes(e.range))
        .into_iter()
        .map(|(m, v)| (ctx.mesh(m).unwrap().world[v as usize], v))
        .collect()
}

#[test]
fn lower_lip_faps_never_move_the_upper_lip_open_or_closed() {
    for closed in [false, true] {
        for curved in [false, true] {
            let (model, lower) = common::mouth(closed, 0.05, |x, y| {
                if curved {
                    3.0 - 0.2 * x * x - 0.1 * y * y
                } else {
                    0.0
                }
            });
            let c = run(&model, &[5, 10, 11, 52, 4, 8, 9, 51]);
            for fap in [5u8, 10, 11, 52] {
                let m = moved(&model, &c, fap);
                assert!(!m.is_empty(), "FAP {fap} moves nothing (closed {closed})");
                for (p, v) in &m {
                    // The lip corners, from the inner 2.4/2.5 (x = ±1) to the outer 8.3/8.4
                    // (±1.5), belong to both lips, as in the MediaPipe leakage test.
                    let corner = p.y == 0.0 && (1.0..=1.5).contains(&p.x.abs());
                    assert!(
                        p.y < 0.0 || lower.contains(v) || corner,
                        "FAP {fap} (closed {closed}, curved {curved}) moves upper vertex {v} at {p}"
                    );
                }
            }
            for fap in [4u8, 8, 9, 51] {
                for (p, v) in moved(&model, &c, fap) {
                    assert!(
                        p.y >= 0.0 && !lower.contains(&v),
                        "FAP {fap} (closed {closed}) moves lower vertex {v} at {p}"
                    );
                }
            }
        }
    }
}

#[test]
fn a_flat_face_needs_no_interval_borders_but_the_range_ends() {
    let (model, _) = common::mouth(false, 0.05, |_, _| 0.0);
    let c = run(&model, &[5]);
    let t = &c.tables.tables[0];
    assert_eq!(t.meshes.len(), 1);
    let e = model.fap_table.get(5).unwrap();
    assert_eq!(t.meshes[0].borders, vec![e.range[0], 0, e.range[1]]);
}

#[test]
fn on_a_curved_face_the_fp_follows_the_surface() {
    let height = |x: f64, y: f64| 3.0 - 0.2 * x * x - 0.1 * y * y;
    let (model, _) = common::mouth(true, 0.05, height);
    let c = run(&model, &[5, 8]);
    let ctx = Context::new(&model);
    let ev = Evaluator::new(&c.tables);
    for fap in [5u8, 8] {
        let e = model.fap_table.get(fap).unwrap();
        let borders = &c
            .tables
            .tables
            .iter()
            .find(|t| t.fap_id == fap)
            .unwrap()
            .meshes[0]
            .borders;
        assert!(
            borders.len() > 3,
            "FAP {fap}: the path crosses facets: {borders:?}"
        );
        assert!(borders.windows(2).all(|w| w[0] < w[1]) && borders.contains(&0));
        let a = metrics::fp_accuracy(&ctx, &ev, fap, e).unwrap();
        assert!(
            a.driven_error < 1e-4 && a.off_surface < 0.01,
            "FAP {fap}: {a:?}"
        );
        for f in metrics::test_amplitudes(e.range) {
            let after = metrics::deform(&ctx, &ev, &single(fap, f));
            let worst = metrics::surface_departure(&ctx, &after, f * ctx.unit(e));
            assert!(worst <= 0.01, "FAP {fap} at {f}: departure {worst}");
        }
    }
}

#[test]
fn a_missing_object_or_fp_is_reported_not_compiled() {
    let (mut model, _) = common::mouth(false, 0.05, |_, _| 0.0);
    model.feature_points.remove(&"2.8".parse().unwrap());
    model
        .absent_feature_points
        .insert("2.8".parse().unwrap(), "cut off".into());
    let c = run(&model, &[10, 43]);
    let r10 = c.coverage.iter().find(|x| x.fap == 10).unwrap();
    assert!(
        !r10.implemented && r10.reason.contains("2.8") && r10.reason.contains("cut off"),
        "{}",
        r10.reason
    );
    let r43 = c.coverage.iter().find(|x| x.fap == 43).unwrap();
    assert!(
        !r43.implemented && r43.reason.contains("6.1"),
        "{}",
        r43.reason
    );
    assert!(c.tables.tables.is_empty());
}

/// An FP in a recess of the frontal view: a fan of facets at depth 0 that ends at the FP
/// (all of it at x ≤ 0), and in front of it, 0.3 nearer the viewer, a sheet of skin that
/// covers x ≥ −0.5 (it hides the FP, as the skin at a mouth corner hides the inner corner). Walking towards −x the FP follows its facets; towards +x its own facets end
/// at it, and it keeps its depth (the path says how far the skin in front is) instead of
/// stepping onto that skin.
#[test]
fn an_fp_in_a_recess_keeps_its_depth_where_its_facets_end() {
    let positions = vec![
        DVec3::new(0.0, 0.0, 0.0),   // 0: the FP
        DVec3::new(-1.0, -1.0, 0.0), // 1..3: its fan, all at x ≤ 0
        DVec3::new(-1.0, 1.0, 0.0),
        DVec3::new(-1.0, 0.0, 0.5),
        DVec3::new(-0.5, -1.0, 0.3), // 4..7: the skin in front, at x ≥ −0.5
        DVec3::new(2.0, -1.0, 0.3),
        DVec3::new(2.0, 1.0, 0.3),
        DVec3::new(-0.5, 1.0, 0.3),
    ];
    let triangles = vec![[0, 2, 3], [0, 3, 1], [4, 5, 6], [4, 6, 7]];
    let model = common::synthetic(positions, triangles, &[("2.4", 0)], 1.0);
    let ctx = Context::new(&model);
    let g = ctx.mesh(ctx.role_meshes("skin")[0]).unwrap();
    let start = g.face[0];
    let path = fdt_model::slide::fp_path(g, start, glam::DVec2::X, 0.001, [-500, 500], 2.0);
    let recess = path.recess.expect("the FP's facets end at it towards +x");
    assert!((recess - 0.3).abs() < 1e-9, "the skin in front: {recess}");
    assert!(!path.left_surface);
    assert_eq!(path.z(500.0), start.z, "it keeps its depth towards +x");
    // Towards −x it follows its fan: z = −0.5·x on the facet [0, 3, 1] along y = 0.
    assert!((path.z(-500.0) - 0.25).abs() < 1e-9, "{:?}", path.breaks);
}
