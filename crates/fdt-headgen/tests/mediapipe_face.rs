//! The feature points of the MediaPipe face, checked on its geometry: each pick follows the
//! rule its comment in `semantics.toml` states, left points mirror their right twins, and the
//! measured symmetry is printed (`cargo test -p fdt-headgen --test mediapipe_face -- --nocapture`).

use fdt_headgen::obj::{ObjMesh, read_obj};
use fdt_headgen::semantics::{Fp, Resolved, resolve, scene_from_obj, standard_fps};
use fdt_headgen::topology::{
    INNER_LIP_LOWER, INNER_LIP_UPPER, LEFT_EYE_LOWER, LEFT_EYE_UPPER, OUTER_LIP_LOWER,
    OUTER_LIP_UPPER, RIGHT_EYE_UPPER,
};
use glam::DVec3;
use std::path::Path;

fn read(p: &str) -> String {
    let path = Path::new(env!("CARGO_MANIFEST_DIR")).join("../..").join(p);
    std::fs::read_to_string(&path).unwrap_or_else(|e| panic!("{p}: {e}"))
}

fn face() -> (ObjMesh, Resolved) {
    let obj = read_obj(&read("models/mediapipe-face/mediapipe-face.obj")).unwrap();
    let scene = scene_from_obj("mediapipe-face", &obj);
    let standard = standard_fps(&read("semantics/mpeg4/feature_points.toml")).unwrap();
    let sem = resolve(
        &read("models/mediapipe-face/semantics.toml"),
        &scene,
        &standard,
    )
    .unwrap_or_else(|e| panic!("{}", e.join("\n")));
    (obj, sem)
}

fn fp(s: &str) -> Fp {
    s.parse().unwrap()
}

fn vertex(sem: &Resolved, label: &str) -> u32 {
    sem.points[&fp(label)]
        .vertex
        .unwrap_or_else(|| panic!("{label} is not a vertex"))
}

/// Left FP and its right twin (the face's own left is +x).
const TWINS: [(&str, &str); 26] = [
    ("2.4", "2.5"),
    ("2.6", "2.7"),
    ("2.8", "2.9"),
    ("2.11", "2.12"),
    ("2.13", "2.14"),
    ("3.1", "3.2"),
    ("3.3", "3.4"),
    ("3.5", "3.6"),
    ("3.7", "3.12"),
    ("3.11", "3.8"),
    ("3.9", "3.10"),
    ("3.13", "3.14"),
    ("4.1", "4.2"),
    ("4.3", "4.4"),
    ("4.5", "4.6"),
    ("5.1", "5.2"),
    ("5.3", "5.4"),
    ("8.3", "8.4"),
    ("8.5", "8.6"),
    ("8.7", "8.8"),
    ("8.10", "8.9"),
    ("9.1", "9.2"),
    ("9.5", "9.4"),
    ("9.7", "9.6"),
    ("9.13", "9.14"),
    ("11.3", "11.2"),
];

const MIDLINE: [&str; 11] = [
    "2.1", "2.2", "2.3", "2.10", "7.1", "8.1", "8.2", "9.3", "9.12", "9.15", "11.1",
];

#[test]
fn left_points_mirror_their_right_twins() {
    let (_, sem) = face();
    eprintln!("MediaPipe FP symmetry (cm): left x + right x, left y - right y, left z - right z");
    let mut worst: f64 = 0.0;
    for (l, r) in TWINS {
        let (a, b) = (sem.points[&fp(l)].position, sem.points[&fp(r)].position);
        let d = DVec3::new(a.x + b.x, a.y - b.y, a.z - b.z);
        eprintln!(
            "  {l:>5} x={:>9.6} | {r:>5} -x={:>9.6} | dx={:+.1e} dy={:+.1e} dz={:+.1e}",
            a.x, -b.x, d.x, d.y, d.z
        );
        assert!(a.x > 0.0, "{l} should be on the face's left (+x)");
        worst = worst.max(d.abs().max_element());
    }
    eprintln!("  worst difference: {worst:e}");
    assert!(worst < 1e-9);
    for m in MIDLINE {
        assert_eq!(sem.points[&fp(m)].position.x, 0.0, "{m} is off the midline");
    }
}

#[test]
fn extreme_points() {
    let (obj, sem) = face();
    let p = &obj.positions;
    let argmax = |f: &dyn Fn(&DVec3) -> f64| {
        (0..p.len())
            .max_by(|&i, &j| f(&p[i]).total_cmp(&f(&p[j])))
            .unwrap() as u32
    };
    assert_eq!(
        vertex(&sem, "2.1"),
        argmax(&|v| -v.y),
        "2.1 is the lowest vertex"
    );
    assert_eq!(
        vertex(&sem, "9.3"),
        argmax(&|v| v.z),
        "9.3 is the most forward vertex"
    );
    assert_eq!(
        vertex(&sem, "11.1"),
        argmax(&|v| v.y),
        "11.1 is the top of the border"
    );
    // 2.10: most forward midline vertex below the lower lip.
    let below =
        (0..p.len()).filter(|&i| p[i].x == 0.0 && p[i].y < sem.points[&fp("8.2")].position.y);
    let boss = below.max_by(|&i, &j| p[i].z.total_cmp(&p[j].z)).unwrap() as u32;
    assert_eq!(vertex(&sem, "2.10"), boss);
}

fn arc_midpoint(p: &[DVec3], chain: &[u32]) -> u32 {
    let mut acc = vec![0.0];
    for w in chain.windows(2) {
        acc.push(acc.last().unwrap() + p[w[0] as usize].distance(p[w[1] as usize]));
    }
    let half = acc.last().unwrap() / 2.0;
    let k = (0..chain.len())
        .min_by(|&a, &b| (acc[a] - half).abs().total_cmp(&(acc[b] - half).abs()))
        .unwrap();
    chain[k]
}

#[test]
fn lip_points_follow_the_contours() {
    let (obj, sem) = face();
    let p = &obj.positions;
    let v = |l: &str| vertex(&sem, l);
    // Middles and corners of the inner and outer contours.
    assert_eq!(
        (v("2.2"), v("2.3")),
        (INNER_LIP_UPPER[5], INNER_LIP_LOWER[5])
    );
    assert_eq!(
        (v("8.1"), v("8.2")),
        (OUTER_LIP_UPPER[5], OUTER_LIP_LOWER[5])
    );
    assert_eq!(
        (v("2.4"), v("2.5")),
        (INNER_LIP_UPPER[10], INNER_LIP_UPPER[0])
    );
    assert_eq!(
        (v("8.3"), v("8.4")),
        (OUTER_LIP_UPPER[10], OUTER_LIP_UPPER[0])
    );
    assert!(p[v("2.4") as usize].x > 0.0 && p[v("8.3") as usize].x > p[v("2.4") as usize].x);
    // Midpoints by arc length; the upper-lip points are on the upper contour, the lower on the lower.
    assert_eq!(v("2.6"), arc_midpoint(p, &INNER_LIP_UPPER[5..]));
    assert_eq!(
        v("2.7"),
        arc_midpoint(
            p,
            &INNER_LIP_UPPER[..6]
                .iter()
                .rev()
                .copied()
                .collect::<Vec<_>>()
        )
    );
    assert_eq!(v("2.8"), arc_midpoint(p, &INNER_LIP_LOWER[5..]));
    assert_eq!(
        v("2.9"),
        arc_midpoint(
            p,
            &INNER_LIP_LOWER[..6]
                .iter()
                .rev()
                .copied()
                .collect::<Vec<_>>()
        )
    );
    assert_eq!(v("8.5"), arc_midpoint(p, &OUTER_LIP_UPPER[5..]));
    assert_eq!(v("8.7"), arc_midpoint(p, &OUTER_LIP_LOWER[5..]));
    for (l, chain) in [
        ("2.6", &INNER_LIP_UPPER),
        ("2.7", &INNER_LIP_UPPER),
        ("2.8", &INNER_LIP_LOWER),
        ("2.9", &INNER_LIP_LOWER),
    ] {
        assert!(chain.contains(&v(l)), "{l} is not on its contour");
    }
    // Cupid's bow: the highest vertex of the upper outer contour on each side.
    let highest = |side: &[u32]| {
        *side
            .iter()
            .max_by(|&&a, &&b| p[a as usize].y.total_cmp(&p[b as usize].y))
            .unwrap()
    };
    assert_eq!(v("8.10"), highest(&OUTER_LIP_UPPER[6..]));
    assert_eq!(v("8.9"), highest(&OUTER_LIP_UPPER[..5]));
}

#[test]
fn eye_points_follow_the_lids() {
    let (obj, sem) = face();
    let p = &obj.positions;
    let v = |l: &str| vertex(&sem, l);
    assert_eq!((v("3.1"), v("3.3")), (LEFT_EYE_UPPER[4], LEFT_EYE_LOWER[4]));
    assert_eq!(v("3.2"), RIGHT_EYE_UPPER[4]);
    assert_eq!(
        p[v("3.1") as usize].x,
        p[v("3.3") as usize].x,
        "3.1 is straight above 3.3"
    );
    assert_eq!(
        (v("3.7"), v("3.11")),
        (LEFT_EYE_UPPER[0], LEFT_EYE_UPPER[8])
    );
    assert!(
        p[v("3.7") as usize].x > p[v("3.11") as usize].x,
        "3.7 is the left (outer) corner"
    );
    assert_eq!(
        (v("3.12"), v("3.8")),
        (RIGHT_EYE_UPPER[0], RIGHT_EYE_UPPER[8])
    );
    // Outer lid contours: above 3.1 and below 3.3, in the next vertex ring.
    assert!((p[v("3.13") as usize].x - p[v("3.1") as usize].x).abs() < 0.05);
    assert!(p[v("3.13") as usize].y > p[v("3.1") as usize].y);
    assert!(p[v("3.9") as usize].y < p[v("3.3") as usize].y);
    // The pupil sits in the middle of the opening.
    let pupil = sem.points[&fp("3.5")].position;
    let mid = 0.5 * (p[v("3.1") as usize] + p[v("3.3") as usize]);
    assert!((pupil - mid).length() < 1e-12);
    // IRISD0 (3.1.y − 3.3.y) and ES0 (3.5.x − 3.6.x) are plausible for a face in cm.
    let irisd0 = p[v("3.1") as usize].y - p[v("3.3") as usize].y;
    let es0 = pupil.x - sem.points[&fp("3.6")].position.x;
    assert!(
        (0.5..1.3).contains(&irisd0) && (5.5..7.0).contains(&es0),
        "{irisd0} {es0}"
    );
}

#[test]
fn nose_jaw_and_brow_points() {
    let (obj, sem) = face();
    let p = &obj.positions;
    let v = |l: &str| p[vertex(&sem, l) as usize];
    // 9.15 is where the steep columella meets the upright upper lip (midline profile).
    let mut mid: Vec<DVec3> = p
        .iter()
        .copied()
        .filter(|q| q.x == 0.0 && q.y < v("9.3").y && q.y > v("8.1").y)
        .collect();
    mid.sort_by(|a, b| b.y.total_cmp(&a.y));
    let k = mid.iter().position(|q| *q == v("9.15")).unwrap();
    let slope = |a: DVec3, b: DVec3| ((a.z - b.z) / (a.y - b.y)).abs();
    assert!(slope(mid[k - 1], mid[k]) > 1.0 && slope(mid[k], mid[k + 1]) < 0.5);
    // Nostril border above and outside the nose base; both beside the tip.
    assert!(v("9.1").y > v("9.5").y && v("9.1").x > v("9.5").x);
    assert!(v("9.5").y > v("9.15").y);
    // Nose bone: 9.12 on the dorsum between the nasion (above 9.6/9.7) and the tip.
    assert!(v("9.6").y > v("9.12").y && v("9.12").y > v("9.3").y);
    assert!((v("9.13").y - v("9.12").y).abs() < 0.2);
    // Brows: 4.3 the highest, 4.1 the most medial, 4.5 the most lateral of the left brow band.
    let brow = [336u32, 296, 334, 293, 300, 285, 295, 282, 283, 276];
    let by = |f: &dyn Fn(&DVec3) -> f64| {
        *brow
            .iter()
            .max_by(|&&a, &&b| f(&p[a as usize]).total_cmp(&f(&p[b as usize])))
            .unwrap()
    };
    assert_eq!(vertex(&sem, "4.3"), by(&|q| q.y));
    assert_eq!(vertex(&sem, "4.1"), by(&|q| -q.x));
    assert_eq!(vertex(&sem, "4.5"), by(&|q| q.x));
    // Jaw corner: the sharpest turn of the border outline (front view) along the jaw.
    let border = [
        356u32, 454, 323, 361, 288, 397, 365, 379, 378, 400, 377, 152,
    ];
    let turn = |k: usize| {
        let (a, b, c) = (
            p[border[k - 1] as usize].truncate(),
            p[border[k] as usize].truncate(),
            p[border[k + 1] as usize].truncate(),
        );
        (b - a).angle_to(c - b).abs()
    };
    let sharpest = (1..border.len() - 1)
        .max_by(|&a, &b| turn(a).total_cmp(&turn(b)))
        .unwrap();
    assert_eq!(vertex(&sem, "2.13"), border[sharpest]);
    // Cheeks: the cheekbone above and outside the cheek centre, both outside the mouth corner.
    assert!(v("5.3").y > v("5.1").y && v("5.3").x > v("5.1").x && v("5.1").x > v("8.3").x);
}
