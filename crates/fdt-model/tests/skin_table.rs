//! Tables from sampled paths: the MPEG-4 decode rule gives back every sample at every border,
//! on both sides of 0, for any borders and samples (property test).

use fdt_model::table::{eval_slot, mesh_table, valid_borders};
use fdt_model::{Context, MeshGeom};
use glam::DVec3;
use proptest::prelude::*;

mod common;

fn geom(model: &fdt_semantics::FaceModel) -> Context<'_> {
    Context::new(model)
}

fn borders_strategy() -> impl Strategy<Value = Vec<i32>> {
    (
        prop::collection::btree_set(1i32..2000, 0..5),
        prop::collection::btree_set(1i32..2000, 1..5),
    )
        .prop_map(|(neg, pos)| {
            let mut b: Vec<i32> = neg.into_iter().map(|x| -x).collect();
            b.push(0);
            b.extend(pos);
            b.sort_unstable();
            b
        })
}

proptest! {
    #[test]
    fn decode_reproduces_the_samples(borders in borders_strategy(), seed in prop::collection::vec(-1.0f64..1.0, 30)) {
        prop_assert!(valid_borders(&borders));
        let (model, _) = common::mouth(false, 0.05, |_, _| 0.0);
        let ctx = geom(&model);
        let g: &MeshGeom = &ctx.meshes[0];
        let z = borders.iter().position(|&b| b == 0).unwrap();
        let path: Vec<DVec3> = borders
            .iter()
            .enumerate()
            .map(|(k, _)| if k == z { DVec3::ZERO } else {
                DVec3::new(seed[k % 30], seed[(k + 7) % 30], seed[(k + 13) % 30])
            })
            .collect();
        let t = mesh_table(g, &borders, &[3], std::slice::from_ref(&path)).unwrap();
        for (k, b) in borders.iter().enumerate() {
            let got = eval_slot(&t, 0, f64::from(*b));
            prop_assert!((got - path[k]).length() < 1e-4 * (1.0 + path[k].length()), "border {b}: {got} vs {}", path[k]);
        }
    }
}

#[test]
fn vertices_that_never_move_are_left_out() {
    let (model, _) = common::mouth(false, 0.05, |_, _| 0.0);
    let ctx = geom(&model);
    let g = &ctx.meshes[0];
    let still = vec![DVec3::ZERO; 3];
    let moving = vec![
        DVec3::new(-1.0, 0.0, 0.0),
        DVec3::ZERO,
        DVec3::new(2.0, 0.0, 0.0),
    ];
    let t = mesh_table(g, &[-10, 0, 10], &[7, 4], &[still, moving]).unwrap();
    assert_eq!(t.indices, vec![4]);
    assert_eq!(t.displacements, vec![[0.1, 0.0, 0.0], [0.2, 0.0, 0.0]]);
    assert!(mesh_table(g, &[-10, 10], &[4], &[vec![DVec3::ZERO; 2]]).is_none());
}

#[test]
fn overrides_reshape_a_region() {
    // FAP 4 (the upper inner lip), whose region reaches up to the nose; the override stops it at
    // the outer lip 8.1.
    let (mut model, _) = common::mouth(true, 0.05, |_, _| 0.0);
    let ctx = Context::new(&model);
    let e = model.fap_table.get(4).unwrap();
    let before = fdt_model::region::build(&ctx, 4, e).unwrap().vertices.len();
    drop(ctx);
    let v: toml::Value =
        toml::from_str("region = { bounds = [\"2.5\", \"8.1\", \"2.4\", \"2.3\"] }").unwrap();
    fdt_semantics::fap_impl::apply_override(&mut model.fap_table, 4, &v).unwrap();
    let ctx = Context::new(&model);
    let after = fdt_model::region::build(&ctx, 4, model.fap_table.get(4).unwrap()).unwrap();
    assert!(
        after.vertices.len() < before,
        "{} vs {before}",
        after.vertices.len()
    );
    // The override kept the seam and the excluded contour of the default entry.
    assert!(after.seam.is_some() && !after.excluded.is_empty());
}

#[test]
fn skin_entries_move_in_the_standard_direction_and_unit() {
    let std = fdt_semantics::standard::standard();
    let t = fdt_semantics::fap_impl::FapImplTable::standard();
    for (n, e) in &t.faps {
        let d = std.fap(*n).unwrap();
        assert_eq!(Some(e.fapu), d.fapu, "FAP {n}");
        if matches!(
            e.kind,
            fdt_semantics::fap_impl::MoveKind::Slide | fdt_semantics::fap_impl::MoveKind::Translate
        ) {
            let [x, y, z] = e.direction();
            assert_eq!(d.direction.vector(), Some(DVec3::new(x, y, z)), "FAP {n}");
            assert_eq!(e.fp, d.fp, "FAP {n}");
        }
    }
}
