//! Ear clipping: random simple (star-shaped, non-convex) polygons in arbitrary planes.

use fdt_scene::{Polygons, triangulate::triangulate};
use glam::{DQuat, DVec3};
use proptest::prelude::*;

/// A star-shaped polygon: corners at increasing angles with random radii, so it is simple
/// but generally non-convex, then rotated and moved into an arbitrary plane.
fn star() -> impl Strategy<Value = (Vec<DVec3>, f64, DVec3)> {
    (
        // Every angular step below half a turn, so the origin is inside and the outline simple.
        proptest::collection::vec((0.05..1.0f64, 0.2..3.0f64), 3..24).prop_filter(
            "a step of half a turn or more",
            |s| {
                let total: f64 = s.iter().map(|x| x.0).sum();
                s.iter().all(|x| x.0 < 0.45 * total)
            },
        ),
        (-1.0..1.0f64, -1.0..1.0f64, -1.0..1.0f64, -3.2..3.2f64),
        (-100.0..100.0f64, -100.0..100.0f64, -100.0..100.0f64),
    )
        .prop_map(|(steps, (ax, ay, az, angle), (tx, ty, tz))| {
            let total: f64 = steps.iter().map(|s| s.0).sum();
            let mut a = 0.0;
            let flat: Vec<(f64, f64)> = steps
                .iter()
                .map(|&(step, r)| {
                    a += step / total * std::f64::consts::TAU;
                    (r * a.cos(), r * a.sin())
                })
                .collect();
            // Twice the signed area in the plane (counter-clockwise: positive).
            let area: f64 = (0..flat.len())
                .map(|i| {
                    let (x0, y0) = flat[i];
                    let (x1, y1) = flat[(i + 1) % flat.len()];
                    x0 * y1 - x1 * y0
                })
                .sum::<f64>()
                / 2.0;
            let axis = DVec3::new(ax, ay, az);
            let q = if axis.length() > 1e-3 {
                DQuat::from_axis_angle(axis.normalize(), angle)
            } else {
                DQuat::IDENTITY
            };
            let t = DVec3::new(tx, ty, tz);
            let pts = flat
                .iter()
                .map(|&(x, y)| q * DVec3::new(x, y, 0.0) + t)
                .collect();
            (pts, area, q * DVec3::Z)
        })
}

proptest! {
    #[test]
    fn ear_clipping_tiles_the_polygon_without_flips(
        (pts, area, normal) in star(),
        shift in 0usize..24,
    ) {
        // Start the polygon at any corner (a fan from a reflex corner would fail).
        let n = pts.len();
        let order: Vec<u32> = (0..n).map(|k| ((k + shift) % n) as u32).collect();
        let mut polys = Polygons::default();
        polys.push(&order);
        let (tris, owner) = triangulate(&pts, &polys);
        prop_assert_eq!(tris.len(), n - 2);
        prop_assert!(owner.iter().all(|&o| o == 0));
        let mut sum_abs = 0.0;
        for t in &tris {
            let [a, b, c] = t.map(|i| pts[i as usize]);
            let signed = (b - a).cross(c - a).dot(normal) / 2.0;
            // Same orientation as the polygon (no flipped triangle).
            prop_assert!(signed >= -1e-9 * area.abs().max(1.0), "flipped: {signed}");
            sum_abs += signed.abs();
            // Every triangle uses three distinct corners of the polygon.
            prop_assert!(t[0] != t[1] && t[1] != t[2] && t[0] != t[2]);
        }
        // Triangles that tile the outline add up to its area; overlaps or triangles
        // outside would add more.
        prop_assert!((sum_abs - area).abs() <= 1e-9 * area.abs().max(1.0),
            "sum {sum_abs} vs area {area}");
    }

    #[test]
    fn any_input_gives_n_minus_two_triangles(
        pts in proptest::collection::vec((-5i32..5, -5i32..5, -5i32..5), 0..12),
        polys in proptest::collection::vec(proptest::collection::vec(0u32..14, 0..9), 0..6),
    ) {
        let pts: Vec<DVec3> = pts.iter().map(|&(x, y, z)| DVec3::new(x as f64, y as f64, z as f64)).collect();
        let mut p = Polygons::default();
        for poly in &polys {
            p.push(poly);
        }
        let (tris, owner) = triangulate(&pts, &p);
        let want: usize = polys.iter().map(|q| q.len().saturating_sub(2)).sum();
        prop_assert_eq!(tris.len(), want);
        prop_assert_eq!(owner.len(), want);
        // Triangles only use the polygon's own corners.
        for (t, &o) in tris.iter().zip(&owner) {
            for i in t {
                prop_assert!(polys[o as usize].contains(i));
            }
        }
    }
}

#[test]
fn concave_comb_is_triangulated_inside() {
    // A comb with three teeth: many reflex corners.
    let xy = [
        (0.0, 0.0),
        (5.0, 0.0),
        (5.0, 3.0),
        (4.0, 3.0),
        (4.0, 1.0),
        (3.0, 1.0),
        (3.0, 3.0),
        (2.0, 3.0),
        (2.0, 1.0),
        (1.0, 1.0),
        (1.0, 3.0),
        (0.0, 3.0),
    ];
    let pts: Vec<DVec3> = xy.iter().map(|&(x, y)| DVec3::new(x, 0.0, y)).collect();
    let mut polys = Polygons::default();
    polys.push(&(0..12).collect::<Vec<u32>>());
    let (tris, _) = triangulate(&pts, &polys);
    assert_eq!(tris.len(), 10);
    let area: f64 = tris
        .iter()
        .map(|t| {
            let [a, b, c] = t.map(|i| pts[i as usize]);
            (b - a).cross(c - a).length() / 2.0
        })
        .sum();
    // 5×1 base + three teeth of 1×2.
    assert!((area - 11.0).abs() < 1e-12, "{area}");
}
