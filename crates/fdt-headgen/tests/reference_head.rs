//! The reference head: the generator reproduces the committed file byte for byte, VRML tools
//! read it cleanly, and its geometry does what the semantics promise (lips that can part, lids
//! resting on the eyeballs, nothing poking through the skin, pivots where they belong).

use fdt_headgen::head::{EYE_RADIUS, FACE_VERTICES, LID_CLEARANCE, TOP_OF_SPINE, build_head};
use fdt_headgen::obj::read_obj;
use fdt_headgen::semantics::{Fp, object_meshes, resolve, standard_fps};
use fdt_headgen::topology::{
    INNER_LIP_LOWER, INNER_LIP_UPPER, LEFT_EYE_LOWER, LEFT_EYE_UPPER, RIGHT_EYE_LOWER,
    RIGHT_EYE_UPPER,
};
use fdt_headgen::vrml_read::{VrmlScene, read_vrml};
use fdt_scene::{MeshId, NodeKind};
use fdt_testkit::tool::{self, TOVRMLX3D};
use fdt_testkit::validators;
use glam::{DVec2, DVec3};
use std::path::{Path, PathBuf};

fn repo(p: &str) -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR")).join("../..").join(p)
}

fn read(p: &str) -> String {
    std::fs::read_to_string(repo(p)).unwrap_or_else(|e| panic!("{p}: {e}"))
}

const FACE: &str = "models/mediapipe-face/mediapipe-face.obj";
const HEAD: &str = "models/reference-head/reference-head.wrl";

fn head_scene() -> VrmlScene {
    read_vrml(&read(HEAD)).expect("the reference head reads back")
}

fn mesh(s: &VrmlScene, name: &str) -> (MeshId, Vec<DVec3>) {
    let m = object_meshes(&s.scene, name);
    assert_eq!(m.len(), 1, "{name} should hold one mesh");
    (m[0], s.scene.world_positions(m[0]))
}

#[test]
fn generator_output_is_byte_identical_to_the_committed_model() {
    let face = read(FACE);
    let first = fdt_headgen::generate(&face).unwrap();
    let second = fdt_headgen::generate(&face).unwrap();
    assert_eq!(first, second, "two runs differ");
    let committed = std::fs::read(repo(HEAD)).unwrap();
    assert!(
        first.as_bytes() == committed.as_slice(),
        "{HEAD} is not what the generator writes: regenerate it with\n  cargo run -p fdt-headgen -- {FACE} -o {HEAD}"
    );
}

/// `tovrmlx3d` (Debian package view3dscene) exits 0 even on errors, so any stderr output fails.
#[test]
fn tovrmlx3d_reads_the_heads_without_a_message() {
    if !tool::require(&TOVRMLX3D, "the VRML97 check of the heads") {
        return;
    }
    for file in [HEAD, "tests/heads/small-head.wrl"] {
        let out = validators::tovrmlx3d(&repo(file));
        out.assert_silent(file);
        assert!(out.stdout_text().contains("DEF LeftPupil"), "{file}");
    }
}

#[test]
fn the_face_is_the_unchanged_mediapipe_mesh() {
    let face = read_obj(&read(FACE)).unwrap();
    assert_eq!(face.positions.len(), FACE_VERTICES);
    assert_eq!(face.triangles.len(), 898);
}

#[test]
fn skin_keeps_the_face_vertices_in_order() {
    let face = read_obj(&read(FACE)).unwrap();
    let s = head_scene();
    let (_, skin) = mesh(&s, "Face");
    let seam: Vec<u32> = INNER_LIP_UPPER[1..10]
        .iter()
        .chain(&INNER_LIP_LOWER[1..10])
        .copied()
        .collect();
    for (i, p) in face.positions.iter().enumerate() {
        if seam.contains(&(i as u32)) {
            continue;
        }
        assert!((skin[i] - *p).length() < 1e-9, "vertex {i} moved");
    }
    assert!(skin.len() > FACE_VERTICES);
}

#[test]
fn lips_meet_on_a_seam_and_can_part() {
    let s = head_scene();
    let (m, skin) = mesh(&s, "Face");
    let tris = &s.scene.mesh(m).triangles;
    for k in 1..10 {
        let (u, l) = (INNER_LIP_UPPER[k], INNER_LIP_LOWER[k]);
        assert_eq!(
            skin[u as usize], skin[l as usize],
            "seam pair {u}/{l} should touch"
        );
    }
    // No triangle joins an upper-lip seam vertex to a lower-lip one: the lips are separate.
    let upper = &INNER_LIP_UPPER[1..10];
    let lower = &INNER_LIP_LOWER[1..10];
    for t in tris {
        let u = t.iter().any(|v| upper.contains(v));
        let l = t.iter().any(|v| lower.contains(v));
        assert!(!(u && l), "triangle {t:?} bridges the lips");
    }
    // The eye openings have no triangle inside either.
    for (up, lo) in [
        (&LEFT_EYE_UPPER, &LEFT_EYE_LOWER),
        (&RIGHT_EYE_UPPER, &RIGHT_EYE_LOWER),
    ] {
        let on = |v: &u32| up.contains(v) || lo.contains(v);
        assert!(
            !tris.iter().any(|t| t.iter().all(on)),
            "an eye is still closed"
        );
    }
}

#[test]
fn eyes_are_centred_under_the_lids_which_rest_on_them() {
    let s = head_scene();
    let (_, skin) = mesh(&s, "Face");
    for (side, up, lo) in [
        ("Left", &LEFT_EYE_UPPER, &LEFT_EYE_LOWER),
        ("Right", &RIGHT_EYE_UPPER, &RIGHT_EYE_LOWER),
    ] {
        let node = s.scene.find_node(&format!("{side}Eye")).unwrap();
        let NodeKind::Transform(t) = &s.scene.node(node).kind else {
            panic!("{side}Eye is not a Transform")
        };
        let (_, ball) = mesh(&s, &format!("{side}Eyeball"));
        let centre = ball.iter().copied().sum::<DVec3>() / ball.len() as f64;
        assert!(
            (centre - t.center).length() < 1e-6,
            "{side}Eye centre is not the eyeball's"
        );
        assert!(
            ball.iter()
                .all(|p| (p.distance(t.center) - EYE_RADIUS).abs() < 1e-5)
        );
        let nearest = up
            .iter()
            .chain(lo.iter())
            .map(|&v| skin[v as usize].distance(t.center))
            .fold(f64::INFINITY, f64::min);
        assert!(
            (nearest - EYE_RADIUS - LID_CLEARANCE).abs() < 1e-5,
            "{side}: nearest lid vertex at {nearest}"
        );
        // The pupil: its vertex 0 is the frontmost point of the eye, on the gaze axis (+z).
        let (_, pupil) = mesh(&s, &format!("{side}Pupil"));
        assert!(pupil.iter().all(|p| p.z <= pupil[0].z));
        assert!(
            (DVec2::new(pupil[0].x, pupil[0].y) - DVec2::new(t.center.x, t.center.y)).length()
                < 1e-9
        );
    }
}

/// The skin (the face's own triangles) covers every inner object seen from the front, except
/// the eyeballs inside the eye openings: nothing pokes through.
#[test]
fn nothing_pokes_through_the_skin() {
    let s = head_scene();
    let (m, skin) = mesh(&s, "Face");
    let face_tris: Vec<[u32; 3]> = s
        .scene
        .mesh(m)
        .triangles
        .iter()
        .copied()
        .filter(|t| t.iter().all(|&v| (v as usize) < FACE_VERTICES))
        .collect();
    let skin_z_at = |q: DVec2| -> Vec<f64> {
        face_tris
            .iter()
            .filter_map(|t| {
                let [a, b, c] = t.map(|i| skin[i as usize]);
                let (a2, b2, c2) = (a.truncate(), b.truncate(), c.truncate());
                let area = (b2 - a2).perp_dot(c2 - a2);
                if area.abs() < 1e-12 {
                    return None;
                }
                let w0 = (b2 - q).perp_dot(c2 - q) / area;
                let w1 = (c2 - q).perp_dot(a2 - q) / area;
                let w2 = 1.0 - w0 - w1;
                (w0 >= -1e-9 && w1 >= -1e-9 && w2 >= -1e-9)
                    .then_some(w0 * a.z + w1 * b.z + w2 * c.z)
            })
            .collect()
    };
    let inside_polygon = |q: DVec2, poly: &[DVec2]| {
        let mut inside = false;
        for k in 0..poly.len() {
            let (a, b) = (poly[k], poly[(k + 1) % poly.len()]);
            if (a.y > q.y) != (b.y > q.y) && q.x < a.x + (q.y - a.y) * (b.x - a.x) / (b.y - a.y) {
                inside = !inside;
            }
        }
        inside
    };
    let opening = |up: &[u32], lo: &[u32]| -> Vec<DVec2> {
        up.iter()
            .chain(lo.iter().rev())
            .map(|&v| skin[v as usize].truncate())
            .collect()
    };
    let eyes = [
        opening(&LEFT_EYE_UPPER, &LEFT_EYE_LOWER),
        opening(&RIGHT_EYE_UPPER, &RIGHT_EYE_LOWER),
    ];
    let mut checked = 0;
    for obj in [
        "LeftEye",
        "RightEye",
        "UpperTeeth",
        "LowerTeeth",
        "Tongue",
        "MouthCavity",
    ] {
        for id in object_meshes(&s.scene, obj) {
            for p in s.scene.world_positions(id) {
                let q = p.truncate();
                if obj.ends_with("Eye") && eyes.iter().any(|e| inside_polygon(q, e)) {
                    continue;
                }
                let zs = skin_z_at(q);
                assert!(!zs.is_empty(), "{obj} vertex {p} is outside the face");
                let front = zs.iter().copied().fold(f64::NEG_INFINITY, f64::max);
                // The eyeballs touch the lids (clearance 0.01); the mouth keeps a 0.05 margin.
                let margin = if obj.ends_with("Eye") { 0.0 } else { 0.05 };
                assert!(
                    p.z < front - margin,
                    "{obj} vertex {p} pokes through the skin (skin z {front})"
                );
                checked += 1;
            }
        }
    }
    assert!(checked > 1000, "only {checked} vertices checked");
}

#[test]
fn feature_points_of_the_generated_objects_are_where_the_standard_puts_them() {
    let s = head_scene();
    let standard = standard_fps(&read("semantics/mpeg4/feature_points.toml")).unwrap();
    let sem = resolve(
        &read("models/reference-head/semantics.toml"),
        &s.scene,
        &standard,
    )
    .unwrap();
    let fp = |g: u8, i: u8| sem.points[&Fp(g, i)].position;
    // Tongue: 6.1 is its frontmost vertex, 6.3/6.4 its widest, 6.2 on top between them.
    let (_, tongue) = mesh(&s, "Tongue");
    let max = |f: &dyn Fn(&DVec3) -> f64| tongue.iter().map(f).fold(f64::NEG_INFINITY, f64::max);
    assert_eq!(fp(6, 1).z, max(&|p| p.z));
    assert_eq!(fp(6, 3).x, max(&|p| p.x));
    assert_eq!(fp(6, 4).x, -max(&|p| p.x));
    assert_eq!(fp(6, 2).y, max(&|p| p.y).min(fp(6, 2).y));
    assert!(fp(6, 2).x == 0.0 && fp(6, 2).y > fp(6, 3).y);
    // Neutral face: the tip touches the boundary between the upper and lower teeth.
    let boundary = 0.5 * (fp(9, 10).y + fp(9, 11).y);
    assert!(
        (fp(6, 1).y - boundary).abs() < 0.1,
        "tongue tip {} vs teeth {}",
        fp(6, 1).y,
        boundary
    );
    // Teeth: 9.8 above 9.10 (upper), 9.11 above 9.9 (lower), touching, on the midline front.
    assert!(fp(9, 8).y > fp(9, 10).y && fp(9, 10).y > fp(9, 11).y && fp(9, 11).y > fp(9, 9).y);
    assert!(fp(9, 10).y - fp(9, 11).y < 0.05);
    for (g, i) in [(9, 8), (9, 9), (9, 10), (9, 11), (6, 1), (6, 2)] {
        assert_eq!(fp(g, i).x, 0.0, "{g}.{i} is off the midline");
    }
    // The teeth meet at the lip seam's height, just behind it.
    assert!((fp(9, 10).y - fp(2, 2).y).abs() < 0.02);
    assert!(fp(9, 10).z < fp(2, 2).z && fp(9, 10).z > fp(2, 2).z - 1.0);
    // Pupils: 3.5 on the left (+x), mirrored by 3.6.
    assert!(
        fp(3, 5).x > 0.0 && (fp(3, 5) + fp(3, 6) * DVec3::new(1.0, -1.0, -1.0)).length() < 1e-9
    );
    // 7.1 is the Head Transform's centre and lies inside the neck.
    assert_eq!(fp(7, 1), TOP_OF_SPINE);
    let head = s.scene.find_node("Head").unwrap();
    let NodeKind::Transform(t) = &s.scene.node(head).kind else {
        panic!("Head is not a Transform")
    };
    assert_eq!(t.center, TOP_OF_SPINE);
    let (_, neck) = mesh(&s, "Neck");
    let top = neck.iter().map(|p| p.y).fold(f64::NEG_INFINITY, f64::max);
    let (lo, hi) = neck
        .iter()
        .fold((DVec3::INFINITY, DVec3::NEG_INFINITY), |(a, b), p| {
            (a.min(*p), b.max(*p))
        });
    assert!(
        TOP_OF_SPINE.y < top
            && TOP_OF_SPINE.x > lo.x
            && TOP_OF_SPINE.x < hi.x
            && TOP_OF_SPINE.z > lo.z
            && TOP_OF_SPINE.z < hi.z
    );
    // Nothing of the neck shows through an open mouth: it is all behind the cavity.
    let (_, cavity) = mesh(&s, "MouthCavity");
    let cavity_back = cavity.iter().map(|p| p.z).fold(f64::INFINITY, f64::min);
    assert!(
        hi.z < cavity_back,
        "neck front {} is not behind the cavity {cavity_back}",
        hi.z
    );
    // The back of the head: 11.4 highest, 11.6 rearmost.
    let (_, skin) = mesh(&s, "Face");
    assert_eq!(
        fp(11, 4).y,
        skin.iter().map(|p| p.y).fold(f64::NEG_INFINITY, f64::max)
    );
    assert_eq!(
        fp(11, 6).z,
        skin.iter().map(|p| p.z).fold(f64::INFINITY, f64::min)
    );
}

#[test]
fn build_rejects_a_face_without_the_mediapipe_topology() {
    let small = read_obj("v 0 0 0\nv 1 0 0\nv 0 1 0\nf 1 2 3\n").unwrap();
    let e = build_head(&small).unwrap_err();
    assert!(e.contains("468"), "{e}");
    let mut face = read_obj(&read(FACE)).unwrap();
    face.triangles
        .retain(|t| !(t.contains(&13) && t.contains(&82)));
    let e = build_head(&face).unwrap_err();
    assert!(e.contains("82") && e.contains("13"), "{e}");
}

/// The committed pictures are what `fdt-headgen-pictures -o docs/img/models` writes now.
#[test]
fn committed_pictures_are_up_to_date() {
    let files = fdt_headgen::pictures::render_all(&repo("")).unwrap();
    assert_eq!(files.len(), 11);
    for (name, png) in files {
        let committed = std::fs::read(repo("docs/img/models").join(&name)).unwrap_or_default();
        assert!(
            committed == png,
            "docs/img/models/{name} is out of date: run\n  cargo run -p fdt-headgen --bin fdt-headgen-pictures -- -o docs/img/models"
        );
    }
}

/// The skin is one consistently oriented surface: each edge shared by two triangles is run in
/// opposite directions by them, no edge has more than two, and every vertex is used.
#[test]
fn skin_is_consistently_oriented_and_has_no_loose_vertices() {
    let s = head_scene();
    let (m, skin) = mesh(&s, "Face");
    let tris = &s.scene.mesh(m).triangles;
    let mut directed = std::collections::BTreeMap::new();
    for t in tris {
        for k in 0..3 {
            *directed.entry((t[k], t[(k + 1) % 3])).or_insert(0) += 1;
        }
    }
    for (&(a, b), &n) in &directed {
        assert_eq!(n, 1, "edge {a}->{b} is run {n} times");
        let back = directed.get(&(b, a)).copied().unwrap_or(0);
        assert!(back <= 1, "edge {a}-{b} has more than two triangles");
    }
    let mut used = vec![false; skin.len()];
    for t in tris {
        for &v in t {
            used[v as usize] = true;
        }
    }
    let loose: Vec<usize> = (0..used.len()).filter(|&i| !used[i]).collect();
    assert!(loose.is_empty(), "unused skin vertices {loose:?}");
    // The closed head leaves exactly three holes: the mouth and the two eyes are lined, so the
    // only border edges are the inner edges of the lip rolls and eye sockets.
    let border: Vec<(u32, u32)> = directed
        .keys()
        .copied()
        .filter(|&(a, b)| !directed.contains_key(&(b, a)))
        .collect();
    assert!(
        border
            .iter()
            .all(|&(a, b)| a as usize >= FACE_VERTICES && b as usize >= FACE_VERTICES),
        "{border:?}"
    );
}
