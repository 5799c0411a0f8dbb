//! The MPEG-4 decode rule: the worked example, both sides, extrapolation, borders, additivity,
//! and the precomputing evaluator against the plain definition.

use fdt_table::{
    Evaluator, FaceDefMesh, FaceDefTables, FapTable, FapValues, eval_mesh_table, interval_of,
    vertex_offset,
};
use proptest::prelude::*;

fn worked_example() -> FaceDefMesh {
    FaceDefMesh {
        target: "face".into(),
        borders: vec![-1000, 0, 500, 1000],
        indices: vec![50, 51],
        displacements: vec![
            [1.0, 0.0, 0.0],
            [0.9, 0.0, 0.0],
            [1.5, 0.0, 4.0],
            [0.8, 0.0, 0.0],
            [0.7, 0.0, 0.0],
            [2.0, 0.0, 0.0],
        ],
    }
}

fn table(fap_id: u8, meshes: Vec<FaceDefMesh>) -> FapTable {
    FapTable {
        fap_id,
        high_level_select: 1,
        meshes,
        transforms: vec![],
    }
}

fn close(a: [f64; 3], b: [f64; 3]) -> bool {
    a.iter()
        .zip(&b)
        .all(|(x, y)| (x - y).abs() <= 1e-4 * (1.0 + y.abs()))
}

/// Offsets of vertices 50 and 51 of the worked example at `f`, by the one-table function.
fn at(f: f64) -> ([f64; 3], [f64; 3]) {
    let mut out = vec![[0.0; 3]; 52];
    assert_eq!(eval_mesh_table(&worked_example(), f, &mut out), Ok(0));
    (out[50], out[51])
}

#[test]
fn worked_example_f_600_moves_vertex_50_by_600_0_400() {
    let (v50, v51) = at(600.0);
    assert!(close(v50, [600.0, 0.0, 400.0]), "{v50:?}");
    // Vertex 51: 500·0.7 + 100·2.
    assert!(close(v51, [550.0, 0.0, 0.0]), "{v51:?}");
}

#[test]
fn zero_gives_no_offset() {
    assert_eq!(at(0.0), ([0.0; 3], [0.0; 3]));
}

#[test]
fn negative_side_mirrors_the_rule() {
    // F in [I_0, I_1] = [-1000, 0]: (F − I_1)·D_0.
    let (v50, v51) = at(-500.0);
    assert!(close(v50, [-500.0, 0.0, 0.0]), "{v50:?}");
    assert!(close(v51, [-400.0, 0.0, 0.0]), "{v51:?}");
}

#[test]
fn negative_side_sums_whole_intervals_between_zero_and_f() {
    // Borders [-30 -10 0 10]: F = -20 lies in [-30, -10]; offset = (F − I_1)·D_0 + (I_1 − I_2)·D_1.
    let mesh = FaceDefMesh {
        target: "m".into(),
        borders: vec![-30, -10, 0, 10],
        indices: vec![0],
        displacements: vec![[1.0, 0.0, 0.0], [0.0, 2.0, 0.0], [0.0, 0.0, 3.0]],
    };
    let o = vertex_offset(&mesh.borders, 2, &mesh.displacements, -20.0);
    assert!(close(o, [-10.0, -20.0, 0.0]), "{o:?}");
}

#[test]
fn extrapolates_linearly_beyond_both_ends() {
    // Above 1000: the last interval continues: 500·0.9 + 1000·1.5, 1000·4.
    let (v50, _) = at(1500.0);
    assert!(close(v50, [1950.0, 0.0, 4000.0]), "{v50:?}");
    // Below -1000: the first interval continues.
    let (v50, v51) = at(-2000.0);
    assert!(close(v50, [-2000.0, 0.0, 0.0]), "{v50:?}");
    assert!(close(v51, [-1600.0, 0.0, 0.0]), "{v51:?}");
}

#[test]
fn border_values_exactly() {
    assert!(close(at(500.0).0, [450.0, 0.0, 0.0]));
    assert!(close(at(1000.0).0, [1200.0, 0.0, 2000.0]));
    assert!(close(at(-1000.0).0, [-1000.0, 0.0, 0.0]));
    // Continuous across each inner border.
    for b in [0.0, 500.0] {
        let (lo, hi) = (at(b - 1e-6).0, at(b + 1e-6).0);
        assert!(close(lo, hi), "jump at {b}: {lo:?} vs {hi:?}");
    }
}

#[test]
fn interval_lookup_clamps_and_picks_the_right_interval() {
    let b = [-1000, 0, 500, 1000];
    assert_eq!(interval_of(&b, -5000.0), 0);
    assert_eq!(interval_of(&b, -1.0), 0);
    assert_eq!(interval_of(&b, 0.0), 1);
    assert_eq!(interval_of(&b, 499.0), 1);
    assert_eq!(interval_of(&b, 500.0), 2);
    assert_eq!(interval_of(&b, 1000.0), 2);
    assert_eq!(interval_of(&b, 1e9), 2);
    assert_eq!(interval_of(&[0, 7], -3.0), 0);
    // Degenerate inputs do not panic.
    assert_eq!(interval_of(&[0], 5.0), 0);
    assert_eq!(interval_of(&[], 5.0), 0);
    assert_eq!(vertex_offset(&[0], 0, &[], 5.0), [0.0; 3]);
    assert_eq!(vertex_offset(&[-1, 0, 1], 1, &[[1.0; 3]], 5.0), [0.0; 3]);
}

#[test]
fn zero_at_first_border() {
    let mesh = FaceDefMesh {
        target: "m".into(),
        borders: vec![0, 10, 20],
        indices: vec![0],
        displacements: vec![[1.0, 0.0, 0.0], [0.0, 1.0, 0.0]],
    };
    let o = |f| vertex_offset(&mesh.borders, 0, &mesh.displacements, f);
    assert!(close(o(15.0), [10.0, 5.0, 0.0]));
    // Negative F extrapolates the first interval.
    assert!(close(o(-5.0), [-5.0, 0.0, 0.0]));
    assert!(close(o(30.0), [10.0, 20.0, 0.0]));
}

#[test]
fn zero_at_last_border() {
    let mesh = FaceDefMesh {
        target: "m".into(),
        borders: vec![-20, -10, 0],
        indices: vec![0],
        displacements: vec![[1.0, 0.0, 0.0], [0.0, 1.0, 0.0]],
    };
    let o = |f| vertex_offset(&mesh.borders, 2, &mesh.displacements, f);
    assert!(close(o(-15.0), [-5.0, -10.0, 0.0]));
    // Positive F extrapolates the last interval.
    assert!(close(o(5.0), [0.0, 5.0, 0.0]));
    assert!(close(o(-30.0), [-20.0, -10.0, 0.0]));
}

#[test]
fn a_single_border_table_moves_nothing() {
    let mesh = FaceDefMesh {
        target: "m".into(),
        borders: vec![0],
        indices: vec![3],
        displacements: vec![],
    };
    let mut out = vec![[0.0; 3]; 4];
    assert_eq!(eval_mesh_table(&mesh, 100.0, &mut out), Ok(0));
    assert_eq!(out, vec![[0.0; 3]; 4]);
}

#[test]
fn displacements_add_up_over_faps() {
    let mut second = worked_example();
    second.indices = vec![50, 7];
    let tables = FaceDefTables {
        tables: vec![table(4, vec![worked_example()]), table(5, vec![second])],
    };
    let ev = Evaluator::new(&tables);
    let mut faps = FapValues::new();
    faps.set(4, 600.0).set(5, -500.0);
    let off = ev.mesh_offsets("face", 52, &faps);
    assert!(close(off[50], [100.0, 0.0, 400.0]), "{:?}", off[50]);
    // Vertex 7 takes the second vertex's displacements: (F − 0)·0.8.
    assert!(close(off[7], [-400.0, 0.0, 0.0]), "{:?}", off[7]);
    assert!(close(off[51], [550.0, 0.0, 0.0]), "{:?}", off[51]);
    // Only FAP 5: vertex 51 stays.
    faps.set(4, f64::NAN);
    let off = ev.mesh_offsets("face", 52, &faps);
    assert_eq!(off[51], [0.0; 3]);
}

#[test]
fn evaluator_uses_the_worked_example_and_deform_adds_to_neutral() {
    let ev = Evaluator::new(&FaceDefTables {
        tables: vec![table(4, vec![worked_example()])],
    });
    let mut faps = FapValues::new();
    faps.set(4, 600.0);
    let neutral: Vec<[f64; 3]> = (0..52).map(|i| [i as f64, 1.0, 2.0]).collect();
    let moved = ev.deform("face", &neutral, &faps);
    assert!(close(moved[50], [650.0, 1.0, 402.0]), "{:?}", moved[50]);
    assert_eq!(moved[49], neutral[49]);
    assert_eq!(ev.mesh_targets().collect::<Vec<_>>(), ["face"]);
    // Other targets and unset FAPs move nothing.
    assert_eq!(ev.mesh_offsets("teeth", 3, &faps), vec![[0.0; 3]; 3]);
    assert_eq!(
        ev.mesh_offsets("face", 52, &FapValues::new()),
        vec![[0.0; 3]; 52]
    );
}

#[test]
fn indices_beyond_the_mesh_are_skipped_not_a_panic() {
    let ev = Evaluator::new(&FaceDefTables {
        tables: vec![table(4, vec![worked_example()])],
    });
    let mut faps = FapValues::new();
    faps.set(4, 600.0);
    let mut out = vec![[0.0; 3]; 51];
    assert_eq!(ev.add_mesh_offsets("face", &faps, &mut out), 1);
    assert!(close(out[50], [600.0, 0.0, 400.0]));
    let mut small = vec![[0.0; 3]; 51];
    assert_eq!(eval_mesh_table(&worked_example(), 600.0, &mut small), Ok(1));
}

#[test]
fn malformed_tables_are_rejected_with_a_reason() {
    let mut bad = worked_example();
    bad.borders = vec![-1000, 10, 500, 1000];
    let mut out = vec![[0.0; 3]; 52];
    let err = eval_mesh_table(&bad, 1.0, &mut out).unwrap_err();
    assert!(err.to_string().contains("do not contain 0"), "{err}");

    let mut short = worked_example();
    short.displacements.pop();
    let tables = FaceDefTables {
        tables: vec![table(4, vec![short, worked_example()]), table(99, vec![])],
    };
    let ev = Evaluator::new(&tables);
    assert_eq!(ev.rejected().len(), 2, "{:?}", ev.rejected());
    assert!(ev.rejected()[0].to_string().contains("5 displacements"));
    assert!(ev.rejected()[1].to_string().contains("fapID 99"));
    // The good mesh still works.
    let mut faps = FapValues::new();
    faps.set(4, 600.0);
    assert!(close(
        ev.mesh_offsets("face", 52, &faps)[50],
        [600.0, 0.0, 400.0]
    ));
    assert!(Evaluator::try_new(&tables).is_err());

    let mut unsorted = worked_example();
    unsorted.borders = vec![-1000, 0, 500, 500];
    assert!(
        unsorted
            .validate()
            .unwrap_err()
            .to_string()
            .contains("strictly increasing")
    );
    let mut nan = worked_example();
    nan.displacements[3][1] = f32::NAN;
    assert!(
        nan.validate()
            .unwrap_err()
            .to_string()
            .contains("not finite")
    );
}

/// An independent definition: integrate the piecewise-constant velocity from 0 to `f` by
/// walking the borders.
fn integrate(borders: &[i32], d: &[[f32; 3]], f: f64) -> [f64; 3] {
    let n = borders.len() - 1;
    let slope_at = |t: f64| {
        let mut k = 0;
        while k + 1 < n && t >= f64::from(borders[k + 1]) {
            k += 1;
        }
        d[k]
    };
    let mut cuts: Vec<f64> = borders[1..n].iter().map(|&b| f64::from(b)).collect();
    cuts.push(0.0);
    cuts.push(f);
    let (lo, hi) = if f < 0.0 { (f, 0.0) } else { (0.0, f) };
    cuts.retain(|&c| c >= lo && c <= hi);
    cuts.sort_by(f64::total_cmp);
    let mut out = [0.0; 3];
    for w in cuts.windows(2) {
        let s = slope_at(0.5 * (w[0] + w[1]));
        let sign = if f < 0.0 { -1.0 } else { 1.0 };
        for c in 0..3 {
            out[c] += sign * (w[1] - w[0]) * f64::from(s[c]);
        }
    }
    out
}

fn arb_mesh() -> impl Strategy<Value = FaceDefMesh> {
    (1usize..8, 0usize..8, 1usize..6).prop_flat_map(|(n_borders, z_pick, n_vertices)| {
        let z = z_pick % n_borders;
        (
            proptest::collection::vec(1i32..400, n_borders - 1),
            proptest::collection::vec(0u32..20, n_vertices),
            proptest::collection::vec(
                proptest::array::uniform3(-4.0f32..4.0),
                (n_borders - 1) * n_vertices,
            ),
        )
            .prop_map(move |(gaps, indices, displacements)| {
                // Borders from positive gaps, shifted so border z is 0.
                let mut borders = vec![0i32];
                for g in &gaps {
                    borders.push(borders.last().copied().unwrap_or(0) + g);
                }
                let shift = borders[z];
                let borders = borders.iter().map(|b| b - shift).collect();
                FaceDefMesh {
                    target: "m".into(),
                    borders,
                    indices,
                    displacements,
                }
            })
    })
}

proptest! {
    #[test]
    fn the_rule_is_the_integral_of_the_velocity(mesh in arb_mesh(), f in -3000.0f64..3000.0) {
        let z = mesh.zero_index().unwrap();
        let n = mesh.interval_count();
        for m in 0..mesh.indices.len() {
            let d = &mesh.displacements[m * n..(m + 1) * n];
            if n == 0 { continue; }
            let got = vertex_offset(&mesh.borders, z, d, f);
            let want = integrate(&mesh.borders, d, f);
            prop_assert!(close(got, want), "{got:?} vs {want:?}");
        }
    }

    #[test]
    fn the_evaluator_agrees_with_the_plain_rule(meshes in proptest::collection::vec(arb_mesh(), 1..4),
                                                f in -3000.0f64..3000.0) {
        let tables = FaceDefTables { tables: vec![table(7, meshes.clone())] };
        let ev = Evaluator::try_new(&tables).unwrap();
        let mut faps = FapValues::new();
        faps.set(7, f);
        let got = ev.mesh_offsets("m", 20, &faps);
        let mut want = vec![[0.0; 3]; 20];
        for m in &meshes {
            eval_mesh_table(m, f, &mut want).unwrap();
        }
        for (g, w) in got.iter().zip(&want) {
            prop_assert!(close(*g, *w), "{g:?} vs {w:?}");
        }
    }
}

#[test]
fn table_lookup_and_canonical_order() {
    let mut t = FaceDefTables {
        tables: vec![
            table(5, vec![]),
            table(4, vec![worked_example()]),
            table(3, vec![]),
        ],
    };
    t.sort();
    let ids: Vec<u8> = t.tables.iter().map(|t| t.fap_id).collect();
    assert_eq!(ids, [3, 4, 5]);
    assert_eq!(t.get(4, 1).map(|t| t.meshes.len()), Some(1));
    assert!(t.get(4, 2).is_none());
}

#[test]
fn the_evaluator_can_be_shared_between_threads() {
    fn shared<T: Send + Sync>() {}
    shared::<Evaluator>();
    shared::<FapValues>();
}
