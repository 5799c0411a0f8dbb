//! Lip contour groups (`fdt_model::contour_group`): the slides of one lip contour (mid, sides
//! and corners) share the lip as a partition of unity along x, so that a stream that sends
//! them with one value (Xface fear: the lower lip's FAPs at -870) moves every FP of the
//! contour by that value, on the three models.

mod common;

use fdt_model::{CompileOptions, Context, compile, contour_group, metrics, region};
use fdt_semantics::FaceModel;
use fdt_table::{Evaluator, FapValues};

fn models() -> Vec<(&'static str, FaceModel)> {
    vec![
        (
            "reference-head",
            common::load_model("reference-head", "reference-head.wrl"),
        ),
        ("small-head", common::small_head()),
        (
            "mediapipe-face",
            common::load_model("mediapipe-face", "mediapipe-face.obj"),
        ),
    ]
}

/// The low-level tables of `m` (no visemes or expressions).
fn compile_low_level(m: &FaceModel) -> fdt_model::Compiled {
    compile(
        m,
        &CompileOptions {
            high_level: false,
            ..CompileOptions::default()
        },
    )
}

/// The groups along each contour: the inner and outer lower lip with their corners, the upper
/// lips without them (the corner FAPs raise, the upper lip FAPs lower: opposite senses).
const GROUPS: [&[u8]; 4] = [
    &[5, 10, 11, 12, 13],
    &[52, 57, 58, 59, 60],
    &[4, 8, 9],
    &[51, 55, 56],
];

#[test]
fn groups_are_the_alike_slides_of_a_lip_contour() {
    let m = common::load_model("reference-head", "reference-head.wrl");
    let ctx = Context::new(&m);
    for group in GROUPS {
        for &n in group {
            let e = m.fap_table.get(n).unwrap();
            assert_eq!(
                contour_group::members(&ctx, n, e),
                group.to_vec(),
                "FAP {n}"
            );
        }
    }
    // The corner stretches move along x, the jaw rotates: no group.
    for n in [3, 6, 7, 53, 54] {
        let e = m.fap_table.get(n).unwrap();
        assert!(contour_group::members(&ctx, n, e).is_empty(), "FAP {n}");
    }
}

/// No FAP of a group moves a neighbour's FP: its weight there is 0 (the region leaves the
/// vertex out).
#[test]
fn no_member_moves_another_members_fp() {
    for (name, m) in models() {
        let ctx = Context::new(&m);
        for group in GROUPS {
            for &k in group {
                let e = m.fap_table.get(k).unwrap();
                let Ok(r) = region::build(&ctx, k, e) else {
                    continue;
                };
                for &j in group.iter().filter(|j| **j != k) {
                    let fj = m.fap_table.get(j).unwrap().fp.unwrap();
                    if fj == e.fp.unwrap() {
                        continue;
                    }
                    let Some((mesh, v)) = ctx.fp_vertex(fj, &[r.fp_vertex.0]) else {
                        continue;
                    };
                    let w = r
                        .vertices
                        .iter()
                        .find(|x| x.mesh == mesh && x.vertex == v)
                        .map_or(0.0, |x| x.weight);
                    assert_eq!(w, 0.0, "{name}: FAP {k} at FP {fj} (of FAP {j})");
                }
            }
        }
    }
}

/// A contour's group at one value moves each of its FPs by that value along the axis (1 %),
/// as each FAP alone does: the group moves the contour as one piece.
#[test]
fn a_group_at_one_value_moves_each_fp_by_the_value() {
    for (name, m) in models() {
        let c = compile_low_level(&m);
        let ctx = Context::new(&m);
        let ev = Evaluator::new(&c.tables);
        for group in GROUPS {
            for f in [-300.0, 200.0] {
                let mut v = FapValues::new();
                for &n in group {
                    v.set(n, f);
                }
                let after = metrics::deform(&ctx, &ev, &v);
                for &n in group {
                    let e = m.fap_table.get(n).unwrap();
                    let meshes = region::object_meshes(&ctx, e).unwrap();
                    let (mesh, vx) = ctx.fp_vertex(e.fp.unwrap(), &meshes).unwrap();
                    let g = ctx.mesh(mesh).unwrap();
                    let d = after[mesh.0 as usize][vx as usize] - g.world[vx as usize];
                    let want = f * ctx.unit(e);
                    let got = d.dot(ctx.direction_world(e));
                    assert!(
                        (got - want).abs() <= 0.01 * want.abs(),
                        "{name}: FAPs {group:?} at {f}: FP of FAP {n} moves {got}, its own FAP {want}"
                    );
                }
            }
        }
    }
}

/// The reference head with `extra` appended to its semantics file.
fn reference_with(extra: &str) -> FaceModel {
    let dir = common::repo().join("models/reference-head");
    let mut sources = fdt_diag::SourceMap::new();
    let (scene, _) = fdt_scene::load::load(&dir.join("reference-head.wrl"), &mut sources).unwrap();
    let text = std::fs::read_to_string(dir.join("semantics.toml")).unwrap() + extra;
    let (sem, _) = fdt_semantics::parse_semantics("semantics.toml", &text, &mut sources).unwrap();
    match fdt_semantics::resolve(scene, &sem, &sources) {
        Ok((m, _)) => m,
        Err(d) => panic!("{}", sources.render_all(&d)),
    }
}

/// The contours are data (`[lip_contours]` of the implementation table): a model that removes
/// one loses that group, and a model that redraws one gets the group its FPs give.
#[test]
fn a_model_redraws_or_removes_a_lip_contour() {
    let m = reference_with(
        "\n[lip_contours]\nlower_outer = []\nupper_inner = [\"2.5\", \"2.2\", \"2.4\"]\n",
    );
    let ctx = Context::new(&m);
    let members = |n: u8| contour_group::members(&ctx, n, m.fap_table.get(n).unwrap());
    for n in [52, 57, 58] {
        assert!(members(n).is_empty(), "FAP {n}: {:?}", members(n));
        assert!(
            contour_group::share(&ctx, n, m.fap_table.get(n).unwrap()).is_none(),
            "FAP {n}"
        );
    }
    // The outer corners still lie on the upper outer contour, where they raise alike.
    assert_eq!(members(59), [59, 60]);
    // Without 2.6 and 2.7 the upper inner lip's side FAPs 8 and 9 leave its group; FAP 4
    // (2.2) has no alike member left on the contour.
    for n in [4, 8, 9] {
        assert!(members(n).is_empty(), "FAP {n}: {:?}", members(n));
    }
    // The others are as before.
    assert_eq!(members(5), GROUPS[0].to_vec());
    assert_eq!(members(51), GROUPS[3].to_vec());
    // And the compiled tables differ where the groups went: FAP 52's weight at a side FP.
    let before = common::load_model("reference-head", "reference-head.wrl");
    let weight_at = |m: &FaceModel, n: u8, fp: &str| {
        let ctx = Context::new(m);
        let e = m.fap_table.get(n).unwrap();
        let reg = region::build(&ctx, n, e).unwrap();
        let (g, i) = fp.split_once('.').unwrap();
        let id = fdt_semantics::FpId::new(g.parse().unwrap(), i.parse().unwrap());
        let v = ctx.fp_vertex(id, &[reg.fp_vertex.0]).unwrap();
        reg.vertices
            .iter()
            .find(|r| (r.mesh, r.vertex) == v)
            .map_or(0.0, |r| r.weight)
    };
    assert_eq!(weight_at(&before, 52, "8.7"), 0.0);
    assert!(weight_at(&m, 52, "8.7") > 0.0);
    // Without its outer contour the lower lip has no band: the inner FAPs keep their default
    // ranges (fitted to the band before) and drag the outer contour again.
    assert!(m.fap_table.band_of(5).is_none());
    assert_eq!(m.fap_table.get(5).unwrap().range, [-1000, 300]);
    assert!(before.fap_table.get(5).unwrap().range[0] > -1000);
    assert!(weight_at(&m, 5, "8.2") > 0.0);
    assert_eq!(weight_at(&before, 5, "8.2"), 0.0);
}

/// Across the lower lip the inner and outer FAPs share the band between the two contours
/// (`fdt_model::lip_band`): on every vertex of the band (between the side FPs 2.9 and 2.8,
/// clear of the corners) the six lower-lip FAPs' weights sum to about 1, and the six at one value
/// move each of their FPs by that value (1 %), within and beyond the inner FAPs' fitted ranges
/// (-870 is the Xface fear stream's), on the three models. Before the band, the inner FAPs
/// dragged the outer contour (FAP 5 moved 8.2 by about 0.77 of its value on the reference
/// head) and the six moved the outer lip about 1.8 times the value.
#[test]
fn the_lower_lips_six_faps_at_one_value_move_the_band_as_one_piece() {
    const SIX: [u8; 6] = [5, 10, 11, 52, 57, 58];
    for (name, m) in models() {
        let c = compile_low_level(&m);
        let ctx = Context::new(&m);
        let ev = Evaluator::new(&c.tables);
        let e5 = m.fap_table.get(5).unwrap();
        assert!(
            e5.range[0] > -1000 && e5.extent == Some([-1000, 300]),
            "{name}: {e5:?}"
        );
        let meshes = region::object_meshes(&ctx, e5).unwrap();
        let (mesh, _) = ctx.fp_vertex(e5.fp.unwrap(), &meshes).unwrap();
        let band = fdt_model::lip_band::band(&ctx, 5, mesh).expect("a band");
        let g = ctx.mesh(mesh).unwrap();
        let x_of = |n: u8| {
            ctx.fp_face(m.fap_table.get(n).unwrap().fp.unwrap())
                .unwrap()
                .x
        };
        let (lo, hi) = (x_of(10).min(x_of(11)), x_of(10).max(x_of(11)));
        let regions: Vec<_> = SIX
            .iter()
            .map(|&n| region::build(&ctx, n, m.fap_table.get(n).unwrap()).unwrap())
            .collect();
        let mut inside = 0;
        for (i, q) in g.face.iter().enumerate() {
            let p = q.truncate();
            if !(p.x > lo && p.x < hi && band.across(p).is_some_and(|a| a.s > 0.0 && a.s < 1.0)) {
                continue;
            }
            inside += 1;
            let sum: f64 = regions
                .iter()
                .filter_map(|r| {
                    r.vertices
                        .iter()
                        .find(|v| v.mesh == mesh && v.vertex == i as u32)
                })
                .map(|v| v.weight)
                .sum();
            // Each FAP's fold guard moves its own weights where it must (`region::build`'s
            // notes), which the partition does not survive exactly: beside the side FPs the
            // inner side FAPs' guard raised their weights, to sums of 1.22 on the reference head
            // and 1.30 on the MediaPipe face (the outer lip under the six moved by 1.77 before).
            assert!(
                (0.95..=1.35).contains(&sum),
                "{name}: band vertex {i}: weights sum to {sum}"
            );
        }
        // The small head's band has no vertex between its contours.
        assert!(
            inside > 0 || name == "small-head",
            "{name}: no vertex inside the band"
        );
        for f in [-870.0, -100.0, 100.0] {
            let mut v = FapValues::new();
            for n in SIX {
                v.set(n, f);
            }
            let after = metrics::deform(&ctx, &ev, &v);
            for n in SIX {
                let e = m.fap_table.get(n).unwrap();
                let (mesh, vx) = ctx.fp_vertex(e.fp.unwrap(), &meshes).unwrap();
                let d = after[mesh.0 as usize][vx as usize]
                    - ctx.mesh(mesh).unwrap().world[vx as usize];
                let want = f * ctx.unit(e);
                let got = d.dot(ctx.direction_world(e));
                assert!(
                    (got - want).abs() <= 0.01 * want.abs(),
                    "{name}: the six at {f}: FP of FAP {n} moves {got}, the value {want}"
                );
            }
        }
    }
}
