//! The bar (design.md §5) for the skin modelers on the MediaPipe face: FP accuracy, locality,
//! fold-overs, surface departure, lip leakage, mirroring, determinism.

mod common;

use fdt_model::metrics::{self, single};
use fdt_model::region;
use fdt_scene::MeshId;
use fdt_semantics::fap_impl::MoveKind;
use fdt_table::Evaluator;
use std::collections::BTreeSet;

/// The skin FAPs (slide and translate) the MediaPipe face allows: everything but the tongue
/// (43–46) and the ears (65–68), which the mesh does not have.
const SKIN_FAPS: &[u8] = &[
    4, 5, 6, 7, 8, 9, 10, 11, 12, 13, 14, 15, 16, 17, 18, 31, 32, 33, 34, 35, 36, 37, 38, 39, 40,
    41, 42, 51, 52, 53, 54, 55, 56, 57, 58, 59, 60, 61, 62, 63, 64,
];

fn skin_kind(k: Option<MoveKind>) -> bool {
    matches!(k, Some(MoveKind::Slide) | Some(MoveKind::Translate))
}

#[test]
fn coverage_lists_every_skin_fap_with_a_reason() {
    let c = common::mediapipe_compiled();
    let implemented: Vec<u8> = c
        .coverage
        .iter()
        .filter(|x| x.implemented && skin_kind(x.kind))
        .map(|x| x.fap)
        .collect();
    assert_eq!(implemented, SKIN_FAPS);
    for x in c
        .coverage
        .iter()
        .filter(|x| !x.implemented && skin_kind(x.kind))
    {
        assert!(
            [43, 44, 45, 46, 65, 66, 67, 68].contains(&x.fap),
            "FAP {} not implemented: {}",
            x.fap,
            x.reason
        );
        assert!(x.reason.contains("absent"), "{}", x.reason);
    }
}

#[test]
fn feature_point_moves_by_amplitude_times_fapu() {
    let c = common::mediapipe_compiled();
    let ctx = common::mediapipe_ctx();
    let ev = Evaluator::new(&c.tables);
    let model = common::mediapipe();
    for &n in SKIN_FAPS {
        let e = model.fap_table.get(n).unwrap();
        let a = metrics::fp_accuracy(&ctx, &ev, n, e).unwrap();
        assert!(a.driven_error <= 0.01, "FAP {n}: {a:?}");
        assert!(a.off_axis <= 0.01, "FAP {n}: {a:?}");
        // Known gap: the inner lip corners (6, 7, 12, 13) pass the mouth-corner fold, where the
        // frontal view has no skin sheet to put them on.
        if e.kind == MoveKind::Slide && ![6, 7, 12, 13].contains(&n) {
            assert!(
                a.off_surface <= 0.01,
                "FAP {n}: the FP leaves the skin: {a:?}"
            );
        }
    }
}

/// Worst distance of a moved vertex from the neutral skin, relative to F·FAPU, measured on
/// this mesh over `metrics::test_amplitudes`. The bar is 0.01; the FAPs above it are known
/// gaps, kept here so that any regression fails: vertices on facets that face sideways or down
/// keep their depth, vertices whose surface depth would fold a triangle follow the FP's depth
/// by their weight (the fold guard, `fdt_model::fold`), and the lips pass folds of the frontal
/// view. Vertices that frontal localisation cannot place go to the nearest point of the skin
/// (18, 37 and 38 now meet the bar); the fold guard stretched the falloffs, so more of each
/// lip and brow region moves, and departs where it follows the FP's depth. The brows (31–36)
/// blend along the skin first (`slide::ON_SURFACE_BLEND`), step only where that tilts no
/// triangle further (33/34 were 0.16 before that rule, now within the bar; 31/32 0.3601 with
/// the off-skin blend, 0.0961 with it) and leave it only where that still turns a triangle and
/// staying on it, with the last check's scaling, would tilt a triangle further (35/36 were
/// 0.22, their vertex at the hairline moved past the border; now within the bar, as with their
/// wider regions); the lips still blend off it. Where the FP's own path steps off the lip line
/// onto the lip's front (a cliff in depth), the fallback follows a depth limited to `slide::MAX_SLOPE` when that
/// turns no more triangles and departs less: 4 was 1.0, 10/11 0.63. The outer lip FAPs'
/// weights fall towards the inner contour (`reach = false` on their seams): 51 was 0.95,
/// 52 1.0, 55/56 1.0, 57/58 0.67. FAP 5 0.47 -> 0.58: its weights fall off faster below the
/// inner lip (t^6, fap_impl.toml) so that, with the outer lip FAP 52 that streams send with it,
/// the lip is not moved twice (the Xface fear stream folded 66 triangle-frames on the small
/// head with t², 25 now); where the guard lets them fall, more vertices follow the FP's depth.
/// Loosened for the lips' FAPs given together (the Xface fear stream): the FAPs of a lip
/// contour now share it as a partition of unity along x (`fdt_model::contour_group`), which
/// moves the upper outer side FAPs 55/56 a hair off the skin (0.88 -> 0.8818), and the outer
/// lower lip FAPs reach down to the chin's bottom 2.1 (fap_impl.toml), whose underside faces
/// down and follows the FP's depth: 52 0.26 -> 0.383 (fear folded 950 triangle-frames on the
/// reference head before that, 403 after). Across the lower lip the inner and outer FAPs now
/// share the band between the contours (`fdt_model::lip_band`), with the inner FAPs' ranges
/// fitted to it: 5 0.58 -> 0.282, 10/11 0.59 -> 0.292, 52 0.383 -> 0.135, 57/58 0.70 -> 0.182.
const DEPARTURE_BOUND: &[(u8, f64)] = &[
    (4, 0.81),
    (5, 0.29),
    (6, 0.93),
    (7, 0.93),
    (8, 1.0),
    (9, 1.0),
    (10, 0.30),
    (11, 0.30),
    (12, 1.0),
    (13, 1.0),
    (31, 0.097),
    (32, 0.097),
    (51, 0.56),
    (52, 0.14),
    (53, 0.99),
    (54, 0.99),
    (55, 0.885),
    (56, 0.885),
    (57, 0.19),
    (58, 0.19),
    (59, 1.0),
    (60, 1.0),
];

#[test]
fn sliding_vertices_stay_on_the_neutral_surface() {
    let c = common::mediapipe_compiled();
    let ctx = common::mediapipe_ctx();
    let ev = Evaluator::new(&c.tables);
    let model = common::mediapipe();
    // Every FAP over its bound, so that one run shows them all.
    let mut over = Vec::new();
    for &n in SKIN_FAPS {
        let e = model.fap_table.get(n).unwrap();
        if e.kind != MoveKind::Slide {
            continue;
        }
        let bound = DEPARTURE_BOUND
            .iter()
            .find(|b| b.0 == n)
            .map_or(0.01, |b| b.1);
        for f in metrics::test_amplitudes(e.range) {
            let after = metrics::deform(&ctx, &ev, &single(n, f));
            let worst = metrics::surface_departure(&ctx, &after, f * ctx.unit(e));
            if worst > bound {
                over.push(format!(
                    "FAP {n} at {f}: a vertex is {worst} of the displacement off the skin (bound {bound})"
                ));
            }
        }
    }
    assert!(over.is_empty(), "{}", over.join("\n"));
}

/// The inner lip corners (FPs 2.4 and 2.5 of FAPs 6, 7, 12 and 13) sit in a recess of the
/// frontal view: towards one end of each range the FP's own facets end at it, and it keeps its
/// depth there, off the skin. Their regions follow them by weight rather than the skin the FP
/// does not follow (`fdt_model::slide`): in every interval no vertex moves farther than the FP,
/// nor against it. Localised on the skin, vertex 62 beside the corner 2.5 was pushed past the
/// corner by the path guard, to 1.14 of the FP's displacement under FAP 13, and with the outer
/// corner raises sent at the same value the Xface fear stream folded 99 triangle-frames there.
#[test]
fn regions_of_fps_in_a_recess_move_no_farther_than_the_fp() {
    let c = common::mediapipe_compiled();
    let target = "mediapipe-face";
    for n in [6u8, 7, 12, 13] {
        let table = c
            .tables
            .tables
            .iter()
            .find(|t| t.fap_id == n)
            .unwrap_or_else(|| panic!("FAP {n} has a table"));
        let m = &table.meshes[0];
        assert_eq!(m.target, target);
        let ni = m.borders.len() - 1;
        let fp_row = m
            .indices
            .iter()
            .position(|&v| {
                matches!(
                    c.provenance.why(n, 1, target, v),
                    Some(fdt_model::Why::FeaturePoint { .. })
                )
            })
            .unwrap_or_else(|| panic!("FAP {n}: the FP is in its table"));
        let d = |r: usize, k: usize| {
            let [x, y, z] = m.displacements[r * ni + k];
            glam::DVec3::new(f64::from(x), f64::from(y), f64::from(z))
        };
        for k in 0..ni {
            let f = d(fp_row, k);
            let ff = f.length_squared();
            assert!(ff > 0.0, "FAP {n} interval {k}: the FP does not move");
            for (r, &v) in m.indices.iter().enumerate() {
                let u = d(r, k);
                // f32 displacements: no longer than the FP's within their rounding.
                assert!(
                    u.length_squared() <= ff * (1.0 + 1e-5) && u.dot(f) >= 0.0,
                    "FAP {n} interval {k}: vertex {v} moves {u}, the FP {f}"
                );
            }
        }
    }
}

#[test]
fn no_fold_overs_across_each_range() {
    let c = common::mediapipe_compiled();
    let ctx = common::mediapipe_ctx();
    let ev = Evaluator::new(&c.tables);
    let model = common::mediapipe();
    let skin = ctx.role_meshes("skin")[0];
    let skip: BTreeSet<(MeshId, u32)> = metrics::face_openings(&ctx, skin)
        .into_iter()
        .map(|t| (skin, t))
        .collect();
    assert!(
        skip.len() > 10,
        "the mouth and eyes are closed by triangles"
    );
    let before = metrics::neutral(&ctx);
    for &n in SKIN_FAPS {
        let e = model.fap_table.get(n).unwrap();
        for f in metrics::test_amplitudes(e.range) {
            let after = metrics::deform(&ctx, &ev, &single(n, f));
            let flips = metrics::normal_flips(&ctx, &before, &after, &skip);
            assert!(
                flips.is_empty(),
                "FAP {n} at {f}: {} flipped triangles {flips:?}",
                flips.len()
            );
        }
    }
}

#[test]
fn translations_of_the_lips_and_nose_fold_nothing_at_the_range_ends() {
    let c = common::mediapipe_compiled();
    let ctx = common::mediapipe_ctx();
    let ev = Evaluator::new(&c.tables);
    let model = common::mediapipe();
    let skin = ctx.role_meshes("skin")[0];
    let skip: BTreeSet<(MeshId, u32)> = metrics::face_openings(&ctx, skin)
        .into_iter()
        .map(|t| (skin, t))
        .collect();
    let before = metrics::neutral(&ctx);
    for n in [16u8, 17, 39, 40, 63, 64] {
        let e = model.fap_table.get(n).unwrap();
        for f in e.range {
            let after = metrics::deform(&ctx, &ev, &single(n, f64::from(f)));
            assert!(
                metrics::normal_flips(&ctx, &before, &after, &skip).is_empty(),
                "FAP {n} at {f}"
            );
        }
    }
}

#[test]
fn nothing_outside_the_region_moves() {
    let c = common::mediapipe_compiled();
    let ctx = common::mediapipe_ctx();
    let ev = Evaluator::new(&c.tables);
    let model = common::mediapipe();
    for &n in SKIN_FAPS {
        let e = model.fap_table.get(n).unwrap();
        let reg = region::build(&ctx, n, e).unwrap();
        let moved = metrics::moved(&ctx, &ev, n, &metrics::test_amplitudes(e.range));
        assert!(!moved.is_empty(), "FAP {n} moves nothing");
        for (m, v) in &moved {
            assert!(
                reg.contains(*m, *v),
                "FAP {n} moves vertex {v} outside its region"
            );
            let q = ctx.mesh(*m).unwrap().face[*v as usize].truncate();
            assert!(
                region::inside_polygon(&reg.polygon, q),
                "FAP {n}: vertex {v} outside the polygon"
            );
        }
        assert!(
            moved.contains(&reg.fp_vertex),
            "FAP {n}: the FP does not move"
        );
    }
}

// MediaPipe's published lip rows (landmark numbers), corners 78/308 (inner) and 61/291 (outer)
// left out: they belong to both lips; then each lip's row next to its inner contour (each of
// those vertices is adjacent to its own lip's inner contour and not to the other's; the corners
// 62/292 of those rows are adjacent to both). The upper row hangs below its contour in the
// frontal view near the corners (407 at y −6.83, its contour −6.80 at the same x), where a jaw
// region once reached it around the corner.
const UPPER_LIP: &[u32] = &[
    191, 80, 81, 82, 13, 312, 311, 310, 415, 185, 40, 39, 37, 0, 267, 269, 270, 409, 183, 42, 41,
    38, 12, 268, 271, 272, 407,
];
const LOWER_LIP: &[u32] = &[
    95, 88, 178, 87, 14, 317, 402, 318, 324, 146, 91, 181, 84, 17, 314, 405, 321, 375, 96, 89, 179,
    86, 15, 316, 403, 319, 325,
];

#[test]
fn lip_faps_never_move_the_other_lip() {
    let c = common::mediapipe_compiled();
    let ctx = common::mediapipe_ctx();
    let ev = Evaluator::new(&c.tables);
    let model = common::mediapipe();
    let skin = ctx.role_meshes("skin")[0];
    let lower_faps = [3, 5, 10, 11, 14, 15, 16, 18, 52, 57, 58];
    let upper_faps = [4, 8, 9, 17, 51, 55, 56];
    for (faps, other, own) in [
        (&lower_faps[..], UPPER_LIP, LOWER_LIP),
        (&upper_faps[..], LOWER_LIP, UPPER_LIP),
    ] {
        for &n in faps {
            let e = model.fap_table.get(n).unwrap();
            let moved = metrics::moved(&ctx, &ev, n, &metrics::test_amplitudes(e.range));
            let leak: Vec<u32> = other
                .iter()
                .copied()
                .filter(|v| moved.contains(&(skin, *v)))
                .collect();
            assert!(
                leak.is_empty(),
                "FAP {n} moves the other lip's vertices {leak:?}"
            );
            assert!(
                own.iter().any(|v| moved.contains(&(skin, *v))),
                "FAP {n} moves none of its own lip"
            );
        }
    }
}

// MediaPipe's eyelid rows: left eye (+x) upper 466 388 387 386 385 384 398, lower 249 390 373
// 374 380 381 382; right eye upper 246 161 160 159 158 157 173, lower 7 163 144 145 153 154 155.
#[test]
fn lid_regions_never_contain_the_other_lid() {
    let ctx = common::mediapipe_ctx();
    let model = common::mediapipe();
    let skin = ctx.role_meshes("skin")[0];
    let l_up: &[u32] = &[466, 388, 387, 386, 385, 384, 398];
    let l_lo: &[u32] = &[249, 390, 373, 374, 380, 381, 382];
    let r_up: &[u32] = &[246, 161, 160, 159, 158, 157, 173];
    let r_lo: &[u32] = &[7, 163, 144, 145, 153, 154, 155];
    for (n, own, other) in [
        (19u8, l_up, l_lo),
        (21, l_lo, l_up),
        (20, r_up, r_lo),
        (22, r_lo, r_up),
    ] {
        let reg = region::build(&ctx, n, model.fap_table.get(n).unwrap()).unwrap();
        for v in other {
            assert!(
                !reg.contains(skin, *v),
                "FAP {n}'s region holds vertex {v} of the other lid"
            );
        }
        assert!(reg.contains(reg.fp_vertex.0, reg.fp_vertex.1));
        // The lid's ends lie on the polygon's bound, where the weight is 0.
        let held = own.iter().filter(|v| reg.contains(skin, **v)).count();
        assert!(
            held >= 5,
            "FAP {n}'s region holds {held} of its own lid's 7 vertices: {}",
            reg.describe()
        );
    }
}

#[test]
fn left_and_right_faps_mirror_each_other() {
    let c = common::mediapipe_compiled();
    let ctx = common::mediapipe_ctx();
    let ev = Evaluator::new(&c.tables);
    let model = common::mediapipe();
    let skin = ctx.role_meshes("skin")[0];
    let map = metrics::mirror_map(&ctx, skin, 1e-4).expect("the MediaPipe mesh is symmetric");
    let pairs = [
        (6, 7),
        (8, 9),
        (10, 11),
        (12, 13),
        (31, 32),
        (33, 34),
        (35, 36),
        (37, 38),
        (39, 40),
        (41, 42),
        (53, 54),
        (55, 56),
        (57, 58),
        (59, 60),
        (61, 62),
    ];
    for (l, r) in pairs {
        let e = model.fap_table.get(l).unwrap();
        for f in [e.range[0], e.range[1]] {
            if f == 0 {
                continue;
            }
            let f = f64::from(f);
            let err = metrics::mirror_error(&ctx, &ev, skin, &map, (l, r), f, f * ctx.unit(e));
            assert!(err <= 0.01, "FAPs {l}/{r} at {f}: mirror error {err}");
        }
    }
}

#[test]
fn output_is_the_same_for_any_thread_count() {
    let model = common::mediapipe();
    let faps = Some(vec![5, 12, 31, 39, 53, 63]);
    let run = |threads| {
        fdt_model::compile(
            model,
            &fdt_model::CompileOptions {
                faps: faps.clone(),
                high_level: false,
                threads: Some(threads),
                provenance: true,
            },
        )
    };
    let a = run(1);
    let b = run(3);
    assert_eq!(a.tables, b.tables);
    assert_eq!(a.provenance, b.provenance);
    assert_eq!(a.coverage, b.coverage);
    assert_eq!(a.tables.tables.len(), 6);
}

#[test]
fn provenance_says_why_a_vertex_moves() {
    let c = common::mediapipe_compiled();
    let target = "mediapipe-face";
    // FP 2.3 is vertex 14.
    assert!(matches!(
        c.provenance.why(5, 1, target, 14),
        Some(fdt_model::Why::FeaturePoint { fp }) if fp.to_string() == "2.3"
    ));
    // Vertex 15 lies in the lower lip's band, between the inner contour and the outer (FP 8.2,
    // vertex 17), which FAP 5 leaves to raise_b_midlip_o (fdt_model::lip_band).
    match c.provenance.why(5, 1, target, 15) {
        Some(fdt_model::Why::Weighted { weight, .. }) => assert!(*weight > 0.0 && *weight < 1.0),
        other => panic!("vertex 15 under FAP 5: {other:?}"),
    }
    assert_eq!(c.provenance.why(5, 1, target, 17), None);
    assert!(matches!(
        c.provenance.why(52, 1, target, 17),
        Some(fdt_model::Why::FeaturePoint { fp }) if fp.to_string() == "8.2"
    ));
    assert_eq!(c.provenance.why(5, 1, target, 13), None);
}

/// Where a sliding vertex leaves the skin, the provenance says what the fold guards made it do
/// instead (docs/report.md, "The shipped models' standing warnings"), and the report names it.
#[test]
fn provenance_says_where_a_sliding_vertex_leaves_the_skin() {
    use fdt_model::{OffSkin, Why};
    let c = common::mediapipe_compiled();
    let target = "mediapipe-face";
    let off = |fap: u8, v: u32| match c.provenance.why(fap, 1, target, v) {
        Some(Why::Weighted { off_skin, .. }) => *off_skin,
        other => panic!("vertex {v} under FAP {fap}: {other:?}"),
    };
    // The upper lip lowered across its curl: vertex 11 (81 % of the displacement off the
    // neutral surface at 300) follows the FP's depth, where the skin's depth would fold it.
    assert_eq!(off(4, 11), Some(OffSkin::FollowsDepth));
    // The inner lip corner sits in a recess: its whole region follows it by weight.
    let rec = c.provenance.faps.iter().find(|p| p.fap == 6).unwrap();
    let weighted: Vec<Option<OffSkin>> = rec
        .vertices
        .iter()
        .filter_map(|v| match &v.why {
            Why::Weighted { off_skin, .. } => Some(*off_skin),
            _ => None,
        })
        .collect();
    assert!(weighted.len() > 50);
    assert!(weighted.iter().all(|o| *o == Some(OffSkin::FollowsFp)));
    // The middle brow meets the bar: nothing of its region leaves the skin by the guards.
    let rec = c.provenance.faps.iter().find(|p| p.fap == 33).unwrap();
    assert!(rec.vertices.iter().all(|v| !matches!(
        v.why,
        Why::Weighted {
            off_skin: Some(_),
            ..
        }
    )));
    // Translations have no skin to leave.
    let rec = c.provenance.faps.iter().find(|p| p.fap == 39).unwrap();
    assert!(rec.vertices.iter().all(|v| matches!(
        v.why,
        Why::Weighted { off_skin: None, .. } | Why::FeaturePoint { .. }
    )));
}

/// A closed mouth drawn as one seam with separate vertices for each lip: the small head's
/// lower-lip copies 285–287 lie where the upper-lip vertices 201–203 do. Each maps to the
/// other side's vertex of its own lip (found by where its neighbours lie), not to whichever of
/// the two coincident vertices comes first; with the first, the report compared the upper lip
/// of one side with the lower lip of the other (FAPs 8/9 and 10/11 "mirrored" within 105 %).
#[test]
fn the_mirror_of_a_lip_seam_vertex_is_on_its_own_lip() {
    let model = common::small_head();
    let ctx = fdt_model::Context::new(&model);
    let skin = ctx.role_meshes("skin")[0];
    let map = metrics::mirror_map(&ctx, skin, 1e-6).expect("the small head is symmetric");
    // Upper lip (x = -1, 0, 1), lower-lip copies (x = -1, 0, 1).
    assert_eq!([map[201], map[202], map[203]], [203, 202, 201]);
    assert_eq!([map[285], map[286], map[287]], [287, 286, 285]);
    for (v, &m) in map.iter().enumerate() {
        assert_eq!(map[m as usize], v as u32, "vertex {v} and its mirror {m}");
    }
}

/// The MediaPipe face stops at the hairline: 332 and its mirror 103 above the outer brows are
/// on its open border (the outer brow raises 35/36 move them off the mesh, the one place those
/// FAPs leave the surface); the nasion side 417 and the lip corner 308 are inside.
#[test]
fn vertices_on_the_open_border_of_the_face_are_found() {
    let ctx = common::mediapipe_ctx();
    let g = ctx.mesh(ctx.role_meshes("skin")[0]).unwrap();
    for (v, border) in [
        (332, true),
        (103, true),
        (10, true),
        (152, true),
        (417, false),
        (308, false),
        (1, false),
    ] {
        assert_eq!(metrics::on_open_border(g, v), border, "vertex {v}");
    }
    let count = (0..g.world.len() as u32)
        .filter(|&v| metrics::on_open_border(g, v))
        .count();
    // The canonical mesh's silhouette loop.
    assert_eq!(count, 36);
}
