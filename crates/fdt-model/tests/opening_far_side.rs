//! Regions keep out the far side of an opening, not only its contour: on every shipped model a
//! lip or lid FAP's region holds no vertex of the other lip's or lid's first row (the vertices
//! next to its contour), however that row hangs in the frontal view.

mod common;

use fdt_model::{Context, region};
use fdt_semantics::fap_impl::Side;
use fdt_semantics::{FaceModel, FpId};
use std::collections::BTreeSet;

fn ids(l: &[&str]) -> Vec<FpId> {
    l.iter().map(|s| s.parse().unwrap()).collect()
}

/// The vertices adjacent to an inner vertex of `other` (corners excepted) and to no vertex of
/// `own`: the first row of the far side, found from the mesh's edges alone.
fn first_row(ctx: &Context, own: &region::Chain, other: &region::Chain) -> BTreeSet<u32> {
    let g = ctx.mesh(other.mesh).unwrap();
    let own_set: BTreeSet<u32> = own.vertices.iter().copied().collect();
    let other_set: BTreeSet<u32> = other.vertices.iter().copied().collect();
    let sheet = ctx.openings_of(other.mesh);
    let mut row = BTreeSet::new();
    for &v in other.vertices.iter().filter(|v| !own_set.contains(v)) {
        for &w in g.topology().neighbours(v) {
            let touches_own = g
                .topology()
                .neighbours(w)
                .iter()
                .any(|x| own_set.contains(x));
            if !other_set.contains(&w) && !own_set.contains(&w) && !touches_own && !sheet.follows(w)
            {
                row.insert(w);
            }
        }
    }
    row
}

/// Checks each FAP of `faps` (its contour, the other contour) on `model`; returns how many
/// first-row vertices were checked.
fn check(model: &FaceModel, name: &str, faps: &[Case]) -> usize {
    let ctx = Context::new(model);
    let mut checked = 0;
    for &(n, own, other, far) in faps {
        let entry = model.fap_table.get(n).unwrap();
        let Ok(reg) = region::build(&ctx, n, entry) else {
            continue;
        };
        let home = reg.fp_vertex.0;
        let (Some(a), Some(b)) = (
            region::chain(&ctx, home, &ids(own)),
            region::chain(&ctx, home, &ids(other)),
        ) else {
            continue;
        };
        let row = first_row(&ctx, &a, &b);
        let held: Vec<u32> = row
            .iter()
            .copied()
            .filter(|v| reg.contains(home, *v))
            .collect();
        assert!(
            held.is_empty(),
            "{name}: FAP {n}'s region holds {} vertices of the far side's first row: {held:?}",
            held.len()
        );
        // The far side as the regions see it holds that row.
        let far = region::across(&ctx, &a, &b, far);
        checked += row.iter().filter(|v| far.contains(v)).count();
    }
    checked
}

const UPPER_LIP: &[&str] = &["2.5", "2.7", "2.2", "2.6", "2.4"];
const LOWER_LIP: &[&str] = &["2.5", "2.9", "2.3", "2.8", "2.4"];
const L_UP: &[&str] = &["3.11", "3.1", "3.7"];
const L_LO: &[&str] = &["3.11", "3.3", "3.7"];
const R_UP: &[&str] = &["3.12", "3.2", "3.8"];
const R_LO: &[&str] = &["3.12", "3.4", "3.8"];

/// A FAP, its own contour, the other contour, and the side the other lies on.
type Case = (u8, &'static [&'static str], &'static [&'static str], Side);

fn all_faps() -> Vec<Case> {
    let mut v: Vec<Case> = Vec::new();
    for n in [3u8, 5, 10, 11, 14, 15, 16, 18, 52, 57, 58] {
        v.push((n, LOWER_LIP, UPPER_LIP, Side::Above));
    }
    for n in [4u8, 8, 9, 17, 51, 55, 56] {
        v.push((n, UPPER_LIP, LOWER_LIP, Side::Below));
    }
    v.extend([
        (19, L_UP, L_LO, Side::Below),
        (21, L_LO, L_UP, Side::Above),
        (20, R_UP, R_LO, Side::Below),
        (22, R_LO, R_UP, Side::Above),
    ]);
    v
}

#[test]
fn mediapipe_jaw_regions_keep_out_the_upper_lips_first_row() {
    let model = common::mediapipe();
    // 183 and 407 hang below the upper inner contour near the corners; the jaw's regions
    // reached them around the corner before the far side was kept out.
    let checked = check(model, "mediapipe-face", &all_faps());
    assert!(checked > 0, "no first-row vertex was checked");
    let ctx = Context::new(model);
    let reg = region::build(&ctx, 3, model.fap_table.get(3).unwrap()).unwrap();
    for v in [183, 407] {
        assert!(!reg.contains(reg.fp_vertex.0, v), "the jaw holds {v}");
    }
}

#[test]
fn reference_head_lid_regions_keep_out_the_other_lids_lining() {
    let model = common::load_model("reference-head", "reference-head.wrl");
    // The upper lids' regions held 7 vertices of the lower lid's lining (the strip from the
    // margin into the socket), reached around the eye's corners.
    let checked = check(&model, "reference-head", &all_faps());
    assert!(checked > 0, "no first-row vertex was checked");
}

#[test]
fn small_head_regions_keep_out_the_far_side() {
    let model = common::small_head();
    let checked = check(&model, "small-head", &all_faps());
    assert!(checked > 0, "no first-row vertex was checked");
}
