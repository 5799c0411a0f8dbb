//! The rotation and transform FAPs on the shipped models: the reference head (eyes under
//! Transforms, teeth, tongue, mouth cavity, a Head Transform at 7.1), the small test head, and
//! the MediaPipe face (no eyes: the eyelids turn about a sphere fitted to the eyelid region).

use fdt_model::object_transform::plan;
use fdt_model::pivot::{PivotSource, Side, eyeball_pivot};
use fdt_model::{CompileOptions, compile};
use fdt_semantics::{FaceModel, FpId, FpSource, Role};
use fdt_table::{FaceDefTables, eval_mesh_table};
use glam::DVec3;
use std::path::PathBuf;

fn repo() -> PathBuf {
    PathBuf::from(env!("CARGO_MANIFEST_DIR")).join("../..")
}

fn load(model: &str, semantics: &str) -> FaceModel {
    let mut sources = fdt_diag::SourceMap::new();
    let (scene, _) = fdt_scene::load::load(&repo().join(model), &mut sources)
        .unwrap_or_else(|e| panic!("{model}: {e:?}"));
    let (sem, _) = fdt_semantics::load_semantics(&repo().join(semantics), &mut sources)
        .unwrap_or_else(|e| panic!("{semantics}: {e:?}"));
    let (m, _) = fdt_semantics::resolve(scene, &sem, &sources)
        .unwrap_or_else(|d| panic!("{semantics}: {d:?}"));
    m
}

fn reference() -> FaceModel {
    load(
        "models/reference-head/reference-head.wrl",
        "models/reference-head/semantics.toml",
    )
}

fn mediapipe() -> FaceModel {
    load(
        "models/mediapipe-face/mediapipe-face.obj",
        "models/mediapipe-face/semantics.toml",
    )
}

fn only(faps: &[u8]) -> CompileOptions {
    CompileOptions {
        faps: Some(faps.to_vec()),
        high_level: false,
        threads: Some(1),
        provenance: true,
    }
}

/// World positions of a mesh with the tables of `fap` applied at `f`.
fn moved(m: &FaceModel, t: &FaceDefTables, fap: u8, mesh: fdt_scene::MeshId, f: f64) -> Vec<DVec3> {
    let label = m.scene.mesh_label(mesh);
    let pos = &m.scene.mesh(mesh).positions;
    let mut off = vec![[0.0; 3]; pos.len()];
    for tab in t.tables.iter().filter(|x| x.fap_id == fap) {
        for mt in tab.meshes.iter().filter(|x| x.target == label) {
            eval_mesh_table(mt, f, &mut off).unwrap();
        }
    }
    let w = m.scene.mesh_world_matrix(mesh);
    pos.iter()
        .zip(off)
        .map(|(p, o)| w.transform_point3(*p + DVec3::from_array(o)))
        .collect()
}

fn fp_mesh_vertex(m: &FaceModel, fp: FpId) -> (fdt_scene::MeshId, usize) {
    match m.feature_points[&fp].source {
        FpSource::Vertex { mesh, vertex } => (mesh, vertex as usize),
        ref s => panic!("{fp} is {s:?}"),
    }
}

#[test]
fn reference_head_eyes_are_fitted_and_transforms_reuse_the_scene() {
    let m = reference();
    for side in [Side::Left, Side::Right] {
        let e = eyeball_pivot(&m, side).unwrap();
        assert!(
            matches!(e.source, PivotSource::EyeMesh { .. }),
            "{:?}",
            e.source
        );
        // The eye's Transform is centred on the eyeball: the fit must agree with it.
        let node = m.role(&side.eye_role()).unwrap().node;
        let fdt_scene::NodeKind::Transform(t) = &m.scene.node(node).kind else {
            panic!("eye is not a Transform")
        };
        let parent = fdt_model::pivot::parent_world_matrix(&m.scene, node);
        let c = parent.transform_point3(t.translation + t.center);
        assert!(
            (c - e.sphere.centre).length() < 0.01 * e.sphere.radius,
            "{c} vs {:?}",
            e.sphere
        );
    }
    let p = plan(&m);
    assert_eq!(p.tables[&25].target, "LeftEye");
    assert_eq!(p.tables[&26].target, "RightEye");
    assert_eq!(p.tables[&29].target, "LeftPupil");
    assert_eq!(
        p.tables[&50].target, "Head",
        "the Head Transform at 7.1 takes the roll"
    );
    for n in [23, 24, 27, 28, 48, 49] {
        assert!(p.slots[&n].inserted, "FAP {n}");
    }
    assert!(p.unavailable.is_empty(), "{:?}", p.unavailable);
    // The shoulders do not turn with the head.
    let sh = m.role(&Role::Shoulders).unwrap().node;
    for pv in &p.pivots {
        assert!(!pv.wraps.contains(&sh), "{} wraps the shoulders", pv.name);
    }
}

#[test]
fn reference_head_jaw_opens_with_rigid_teeth_and_tongue() {
    let m = reference();
    let c = compile(&m, &only(&[3]));
    assert!(
        c.coverage.iter().any(|x| x.fap == 3 && x.implemented),
        "{:?}",
        c.coverage
    );
    let (skin, chin) = fp_mesh_vertex(&m, FpId::new(2, 1));
    let mns = m.fapu.mns;
    let y = m.frame.y;
    // To the end of the range the table is built for.
    let end = f64::from(m.fap_table.get(3).unwrap().range[1]);
    for f in [200.0, 600.0, end] {
        let p = moved(&m, &c.tables, 3, skin, f)[chin];
        let p0 = m.scene.world_positions(skin)[chin];
        let dy = (p - p0).dot(y);
        assert!(
            (dy + f * mns).abs() <= 0.01 * f * mns,
            "F = {f}: chin {dy} vs {}",
            -f * mns
        );
    }
    for role in [Role::LowerTeeth, Role::Tongue] {
        let o = m.role(&role).unwrap();
        for &mesh in &o.meshes {
            let p0 = m.scene.world_positions(mesh);
            let p1 = moved(&m, &c.tables, 3, mesh, end);
            assert!(p0.iter().zip(&p1).all(|(a, b)| (*a - *b).length() > 0.0));
            // Distances within the object are kept to the table's tolerance (a rigid turn).
            let tol = end * mns * 0.005 * 2.0 + 1e-4;
            for i in (0..p0.len()).step_by(13) {
                for j in (0..p0.len()).step_by(17) {
                    let d0 = (p0[i] - p0[j]).length();
                    let d1 = (p1[i] - p1[j]).length();
                    assert!((d0 - d1).abs() <= tol, "{role:?}: {d0} -> {d1}");
                }
            }
        }
    }
    // The upper teeth never move with the jaw.
    let up = m.role(&Role::UpperTeeth).unwrap();
    let label = m.scene.mesh_label(up.meshes[0]);
    assert!(
        c.tables
            .tables
            .iter()
            .all(|t| t.meshes.iter().all(|x| x.target != label))
    );
}

#[test]
fn reference_head_eyelids_follow_f_irisd() {
    let m = reference();
    let c = compile(&m, &only(&[19, 20, 21, 22]));
    for (fap, fp, sign) in [
        (19, (3, 1), -1.0),
        (20, (3, 2), -1.0),
        (21, (3, 3), 1.0),
        (22, (3, 4), 1.0),
    ] {
        assert!(
            c.coverage.iter().any(|x| x.fap == fap && x.implemented),
            "FAP {fap}: {:?}",
            c.coverage.iter().find(|x| x.fap == fap)
        );
        let (mesh, v) = fp_mesh_vertex(&m, FpId::new(fp.0, fp.1));
        let p0 = m.scene.world_positions(mesh)[v];
        for f in [50.0, 200.0, 400.0] {
            let p = moved(&m, &c.tables, fap, mesh, f)[v];
            let dy = (p - p0).dot(m.frame.y);
            let want = sign * f * m.fapu.irisd;
            assert!(
                (dy - want).abs() <= 0.01 * want.abs(),
                "FAP {fap} F = {f}: {dy} vs {want}"
            );
        }
    }
}

#[test]
fn mediapipe_has_no_eyes_but_its_lids_turn_about_a_fitted_sphere() {
    let m = mediapipe();
    for side in [Side::Left, Side::Right] {
        let e = eyeball_pivot(&m, side).unwrap();
        assert!(
            matches!(e.source, PivotSource::EyelidRegion { .. }),
            "{:?}",
            e.source
        );
        let pupil = m.fp(side.pupil_fp()).unwrap();
        // The centre lies behind the pupil, about an eyeball radius deep.
        let back = (pupil - e.sphere.centre).dot(m.frame.z);
        assert!(back > 0.3 * e.sphere.radius, "{back} {:?}", e.sphere);
    }
    let p = plan(&m);
    for n in 23..=30 {
        assert!(p.unavailable.contains_key(&n), "FAP {n}");
    }
    let c = compile(&m, &only(&[19, 21]));
    for (fap, fp, sign) in [(19, (3, 1), -1.0), (21, (3, 3), 1.0)] {
        let (mesh, v) = fp_mesh_vertex(&m, FpId::new(fp.0, fp.1));
        let p0 = m.scene.world_positions(mesh)[v];
        for f in [50.0, 150.0] {
            let p = moved(&m, &c.tables, fap, mesh, f)[v];
            let dy = (p - p0).dot(m.frame.y);
            let want = sign * f * m.fapu.irisd;
            assert!(
                (dy - want).abs() <= 0.01 * want.abs(),
                "FAP {fap} F = {f}: {dy} vs {want}"
            );
        }
    }
}

/// Triangles whose normal turns over between the neutral face and `f` of `fap`, leaving out
/// the triangles that close the mouth and the eyes (not skin: `metrics::face_openings`).
fn flips_at(m: &FaceModel, t: &FaceDefTables, fap: u8, f: f64) -> usize {
    let ctx = fdt_model::Context::new(m);
    let mut n = 0;
    for i in 0..m.scene.meshes.len() {
        let id = fdt_scene::MeshId(i as u32);
        let p0 = m.scene.world_positions(id);
        let p1 = moved(m, t, fap, id, f);
        let closing: Vec<[u32; 3]> = fdt_model::metrics::face_openings(&ctx, id)
            .into_iter()
            .filter_map(|t| {
                ctx.mesh(id)
                    .and_then(|g| g.triangles.get(t as usize).copied())
            })
            .collect();
        for tri in &m.scene.mesh(id).triangles {
            if closing.contains(tri) {
                continue;
            }
            let nrm = |p: &[DVec3]| {
                let (a, b, c) = (p[tri[0] as usize], p[tri[1] as usize], p[tri[2] as usize]);
                (b - a).cross(c - a)
            };
            let n0 = nrm(&p0);
            if n0.length() > 1e-12 && n0.dot(nrm(&p1)) <= 0.0 {
                n += 1;
            }
        }
    }
    n
}

#[test]
fn rotations_fold_no_triangle_at_the_ends_of_their_ranges() {
    for (name, m) in [
        ("reference-head", reference()),
        ("mediapipe-face", mediapipe()),
        (
            "small-head",
            load("tests/heads/small-head.wrl", "tests/heads/small-head.toml"),
        ),
    ] {
        let c = compile(&m, &only(&[3, 19, 20, 21, 22]));
        for fap in [3u8, 19, 20, 21, 22] {
            let Some(e) = m.fap_table.get(fap) else {
                continue;
            };
            if !c.coverage.iter().any(|x| x.fap == fap && x.implemented) {
                continue;
            }
            // The whole range: closed lids and the open jaw included (the rotation's fold guard
            // and regions that reach far enough for the lid's and the chin's travel).
            for f in [e.range[0], e.range[1]] {
                let f = f64::from(f);
                assert_eq!(
                    flips_at(&m, &c.tables, fap, f),
                    0,
                    "{name}: FAP {fap} at {f}"
                );
            }
        }
    }
}

#[test]
fn small_head_lids_turn_and_a_jaw_axis_above_the_chin_is_refused() {
    let m = load("tests/heads/small-head.wrl", "tests/heads/small-head.toml");
    let c = compile(&m, &only(&[3, 19, 20, 21, 22, 23, 25, 29, 48]));
    // The small head's jaw corners 2.13/2.14 are points behind its flat front, so the jaw turns.
    for fap in [3u8, 19, 20, 21, 22, 23, 25, 29, 48] {
        let cov = c.coverage.iter().find(|x| x.fap == fap).unwrap();
        assert!(cov.implemented, "FAP {fap}: {}", cov.reason);
    }
    // The same head with 2.13/2.14 on its flat front, straight above the chin: no turn about
    // them moves 2.1 down, and the coverage says why.
    let text = std::fs::read_to_string(repo().join("tests/heads/small-head.toml")).unwrap();
    let flat: String = text
        .lines()
        .map(|l| {
            if l.starts_with("\"2.13\"") {
                "\"2.13\" = { object = \"Skin\", vertex = 237 }".to_string()
            } else if l.starts_with("\"2.14\"") {
                "\"2.14\" = { object = \"Skin\", vertex = 227 }".to_string()
            } else {
                l.to_string()
            }
        })
        .collect::<Vec<_>>()
        .join("\n");
    let path =
        std::env::temp_dir().join(format!("small-head-flat-jaw-{}.toml", std::process::id()));
    std::fs::write(&path, flat).unwrap();
    let flat_model = load("tests/heads/small-head.wrl", path.to_str().unwrap());
    let _ = std::fs::remove_file(&path);
    let flat_c = compile(&flat_model, &only(&[3]));
    let cov = flat_c.coverage.iter().find(|x| x.fap == 3).unwrap();
    assert!(!cov.implemented);
    assert!(
        cov.reason.contains("2.13") && cov.reason.contains("below it"),
        "{}",
        cov.reason
    );
    let (mesh, v) = fp_mesh_vertex(&m, FpId::new(3, 1));
    let p0 = m.scene.world_positions(mesh)[v];
    let p = moved(&m, &c.tables, 19, mesh, 300.0)[v];
    let want = -300.0 * m.fapu.irisd;
    let dy = (p - p0).dot(m.frame.y);
    assert!((dy - want).abs() <= 0.01 * want.abs(), "{dy} vs {want}");
}

/// The reference head lines each eye opening with a strip per lid that runs from the lid
/// margin into the eyeball and ends at a border of the mesh: a lining, not a sheet that closes
/// the eye. The two linings meet at the eye's corners, so together they meet both lids inside
/// the lids' loop; taken for a sheet, their vertices followed a blend of both lids and moved
/// with the lower lid's FAPs and the cheeks' (the report's locality check failed on FAPs 19–22,
/// 39 and 40). Each lining belongs to its own lid's region.
#[test]
fn the_reference_head_s_eye_sockets_line_its_eyes_and_close_nothing() {
    let m = reference();
    let ctx = fdt_model::Context::new(&m);
    let skin = ctx.role_meshes("skin")[0];
    let openings = ctx.openings_of(skin);
    assert!(
        openings.membrane.is_empty(),
        "sheet vertices: {:?}",
        openings
            .membrane
            .iter()
            .map(|s| s.vertex)
            .collect::<Vec<_>>()
    );
    assert_eq!(
        openings.triangles, openings.strips,
        "every closing triangle of the reference head is a strip's"
    );
}
