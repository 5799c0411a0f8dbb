//! The small test head's left and right lower-lip FAPs (10, 11) get mirror-image regions: the
//! difference in the weight of FP 2.3 under them (issue #4) comes from the mesh's
//! triangulation, which splits every quad along the same diagonal and so is not mirror
//! symmetric, through the fold guard (`fdt_model::fold::limit_weights`) — not from the region.

mod common;

use fdt_model::Context;
use fdt_model::region;
use glam::DVec2;

fn key(p: DVec2) -> (i64, i64) {
    ((p.x * 1e6).round() as i64, (p.y * 1e6).round() as i64)
}

#[test]
fn lower_lip_regions_mirror_each_other() {
    let m = common::small_head();
    let ctx = Context::new(&m);
    let r10 = region::build(&ctx, 10, m.fap_table.get(10).unwrap()).unwrap();
    let r11 = region::build(&ctx, 11, m.fap_table.get(11).unwrap()).unwrap();
    assert_eq!(r10.polygon.len(), r11.polygon.len());
    for (a, b) in r10.polygon.iter().zip(&r11.polygon) {
        assert!(
            (a.x + b.x).abs() < 1e-9 && (a.y - b.y).abs() < 1e-9,
            "{a} / {b}"
        );
    }
    // The same frontal places are in both regions, mirrored (coincident vertices of the closed
    // mouth make vertex ids useless for this).
    let places = |r: &region::Region, flip: f64| {
        let mut v: Vec<(i64, i64)> = r
            .vertices
            .iter()
            .map(|v| {
                let q = ctx.mesh(v.mesh).unwrap().face[v.vertex as usize].truncate();
                key(DVec2::new(q.x * flip, q.y))
            })
            .collect();
        v.sort_unstable();
        v.dedup();
        v
    };
    let (p10, p11) = (places(&r10, 1.0), places(&r11, -1.0));
    let shared = p10.iter().filter(|p| p11.contains(p)).count();
    assert!(
        shared + 1 >= p10.len().max(p11.len()),
        "regions differ beyond the one weight the fold guard zeroes: {p10:?} / {p11:?}"
    );
}
