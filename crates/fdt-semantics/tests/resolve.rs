//! Resolution of semantics files against scenes built in code.

mod common;

use common::*;
use fdt_semantics::fap_impl::MoveKind;
use fdt_semantics::{FapuKind, FpId, FpSource, Role, summary};
use glam::DVec3;

fn close(a: f64, b: f64) -> bool {
    (a - b).abs() <= 1e-9 * a.abs().max(b.abs()).max(1.0)
}

#[test]
fn complete_head_resolves_without_warnings() {
    let (m, d, text) = resolve_ok(head(), &semantics_text(&[], ""));
    assert!(d.is_empty(), "{text}");
    assert_eq!(m.name, "test-head");
    assert_eq!(m.feature_points.len(), 84);
    assert_eq!(m.roles.len(), 6);
    assert_eq!(m.role(&Role::Skin).unwrap().name, "face");
    let f = m.frame;
    assert!((f.x - DVec3::X).length() < 1e-12);
    // y from the chin (0,-10,2.5) to the eyes (0,0,2): tilted back by atan(0.5/10).
    assert!((f.y - DVec3::new(0.0, 10.0, -0.5).normalize()).length() < 1e-12);
    assert!((f.z - f.x.cross(f.y)).length() < 1e-12);
    assert_eq!(f.origin, DVec3::new(0.0, 0.0, 2.0));
    assert!(close(m.fapu.es * 1024.0, 6.3));
    assert!(close(m.fapu.mw * 1024.0, 5.0));
    // IRISD0 along the tilted y: (0, 1.2, 0)·y.
    assert!(close(m.fapu.irisd * 1024.0, 1.2 * f.y.y));
    assert!(close(
        m.fapu.ens * 1024.0,
        (DVec3::new(0.0, 4.2, -1.0)).dot(f.y)
    ));
    assert!(close(
        m.fapu.mns * 1024.0,
        (DVec3::new(0.0, 2.1, -0.2)).dot(f.y)
    ));
    assert_eq!(m.fapu.au, 1e-5);
    // A vertex FP is in world coordinates and remembers its vertex.
    let chin = &m.feature_points[&FpId::new(2, 1)];
    assert_eq!(chin.position, DVec3::new(0.0, -10.0, 2.5));
    assert!(
        matches!(chin.source, FpSource::Vertex { vertex, .. } if vertex == fp_vertex(FpId::new(2, 1)))
    );
    assert!(matches!(
        m.feature_points[&FpId::new(7, 1)].source,
        FpSource::Point
    ));
    // The default implementation table is loaded.
    assert_eq!(m.fap_table.get(5).unwrap().kind, MoveKind::Slide);
}

#[test]
fn frame_and_fapu_follow_the_model_in_any_orientation_and_units() {
    // The head lies on its back, in metres, moved away from the origin.
    let t = placed(
        DVec3::X,
        -std::f64::consts::FRAC_PI_2,
        0.01,
        DVec3::new(1.0, 2.0, 3.0),
    );
    let (m, d, text) = resolve_ok(head_with(t, |_, p| p), &semantics_text(&[], ""));
    assert!(d.is_empty(), "{text}");
    let f = m.frame;
    assert!((f.x - DVec3::X).length() < 1e-9);
    // Rotating -90° about x maps +y to -z and +z to +y: the upright y (0, 10, -0.5) becomes
    // (0, -0.5, -10).
    assert!(
        (f.y - DVec3::new(0.0, -0.05, -1.0).normalize()).length() < 1e-9,
        "{:?}",
        f.y
    );
    assert!(close(m.fapu.es * 1024.0, 0.063));
    assert!(close(m.fapu.mw * 1024.0, 0.05));
    // Face coordinates of the chin are the same as in the upright head, scaled.
    let chin = f.to_face(m.fp(FpId::new(2, 1)).unwrap());
    let (up, _, _) = resolve_ok(head(), &semantics_text(&[], ""));
    let chin_up = up.frame.to_face(up.fp(FpId::new(2, 1)).unwrap());
    assert!((chin - chin_up * 0.01).length() < 1e-9);
}

#[test]
fn explicit_frame_and_fapu_win() {
    let extra = "\n[frame]\nx = [2, 0, 0]\ny = [0, 1, 0]\norigin = [0, 0, 0]\n\n[fapu]\nMW0 = 4.0\nAU = 2e-5\n";
    let (m, d, text) = resolve_ok(head(), &semantics_text(&[], extra));
    assert!(d.is_empty(), "{text}");
    assert_eq!(m.frame.y, DVec3::Y);
    assert_eq!(m.frame.z, DVec3::Z);
    assert_eq!(m.frame.origin, DVec3::ZERO);
    assert!(close(m.fapu.mw, 4.0 / 1024.0));
    assert!(close(m.fapu.irisd * 1024.0, 1.2));
    assert_eq!(m.fapu.au, 2e-5);
    let s = summary(&m, &d);
    let mw = s.fapu.iter().find(|u| u.name == "MW0").unwrap();
    assert_eq!(mw.source, "semantics file");
    assert_eq!(mw.measured, Some(5.0));
}

#[test]
fn closed_eyes_give_an_estimated_irisd() {
    let scene = head_with(Default::default(), |id, p| match (id.group, id.index) {
        (3, 1..=4) => DVec3::new(p.x, 0.0, p.z),
        _ => p,
    });
    let (m, d, text) = resolve_ok(scene, &semantics_text(&[], ""));
    assert_eq!(d.warning_count(), 1, "{text}");
    assert!(
        text.contains("IRISD0 measured as 0.0000 is implausible (eyes closed?)"),
        "{text}"
    );
    assert!(close(m.fapu.irisd * 1024.0, 6.3 * 0.186));
    let s = summary(&m, &d);
    assert_eq!(s.fapu[0].source, "estimated");
}

#[test]
fn a_wink_uses_the_open_eye() {
    let scene = head_with(Default::default(), |id, p| match (id.group, id.index) {
        (3, 2) | (3, 4) => DVec3::new(p.x, 0.0, p.z),
        _ => p,
    });
    let (m, d, text) = resolve_ok(scene, &semantics_text(&[], ""));
    assert_eq!(d.warning_count(), 1, "{text}");
    assert!(
        text.contains("the eyelid openings differ: left (3.1–3.3) 1.1985, right (3.2–3.4) 0.0000"),
        "{text}"
    );
    assert!(close(m.fapu.irisd * 1024.0, 1.2 * m.frame.y.y));
}

#[test]
fn a_smiling_mouth_is_flagged() {
    let scene = head_with(Default::default(), |id, p| match (id.group, id.index) {
        (8, 3) => DVec3::new(4.5, p.y, p.z),
        (8, 4) => DVec3::new(-4.5, p.y, p.z),
        _ => p,
    });
    let (m, _, text) = resolve_ok(scene, &semantics_text(&[], ""));
    assert!(text.contains("MW0 = 9.0000 is 1.43 × ES0"), "{text}");
    assert!(text.contains("smiling"), "{text}");
    // The measurement is still used: the warning says how to override it.
    assert!(close(m.fapu.mw * 1024.0, 9.0));
}

#[test]
fn pupils_fall_back_to_eyelids_then_eyeballs() {
    let (m, _, text) = resolve_ok(head(), &semantics_text(&["3.5"], ""));
    assert!(
        text.contains("pupil 3.5 is not given; the midpoint of the eyelid points 3.1 and 3.3"),
        "{text}"
    );
    // The eyelid midpoint is 1 mm in front of the pupil: ES0 hardly changes.
    assert!((m.fapu.es * 1024.0 - 6.3).abs() < 1e-3);
    let (m, _, text) = resolve_ok(head(), &semantics_text(&["3.5", "3.1", "3.6"], ""));
    assert!(
        text.contains("the centre of the `left_eye` object's bounding box"),
        "{text}"
    );
    // The right side uses its eyeball too, so that x stays level.
    assert!(
        text.contains(
            "pupil 3.6 is not given; the centre of the `right_eye` object's bounding box"
        ),
        "{text}"
    );
    assert!(m.frame.x.dot(DVec3::X) > 1.0 - 1e-12);
    assert!((m.fapu.es * 1024.0 - 6.3).abs() < 1e-9);
}

#[test]
fn missing_points_warn_once_and_absent_points_do_not() {
    let (m, d, text) = resolve_ok(head(), &semantics_text(&["11.5", "10.3"], ""));
    assert_eq!(d.warning_count(), 1, "{text}");
    assert!(
        text.contains("2 feature points of the standard are neither given nor declared absent"),
        "{text}"
    );
    assert!(text.contains("group 10: 10.3"), "{text}");
    assert!(
        text.contains("FAPs that move them cannot be modelled: 67"),
        "{text}"
    );
    let s = summary(&m, &d);
    assert_eq!(s.feature_points.missing, ["10.3", "11.5"]);
    assert!(!s.faps[66].supported);
    assert!(
        s.faps[66]
            .reason
            .contains("needs FP 10.3 (back of left ear): not given")
    );

    let absent = "\n[absent]\n\"11.5\" = \"bald\"\n\"10.3\" = \"ears are hidden\"\n";
    let (m, d, text) = resolve_ok(head(), &semantics_text(&["11.5", "10.3"], absent));
    assert!(d.is_empty(), "{text}");
    assert_eq!(m.absent_feature_points[&FpId::new(11, 5)], "bald");
    let s = summary(&m, &d);
    assert!(s.faps[66].reason.contains(": absent (ears are hidden)"));
}

#[test]
fn chin_falls_back_with_a_warning() {
    let (_, _, text) = resolve_ok(
        head(),
        &semantics_text(&["2.1"], "[absent]\n\"2.1\" = \"cut\"\n"),
    );
    assert!(
        text.contains("the chin 2.1 is not given; 2.10 gives the face's up direction"),
        "{text}"
    );
}

#[test]
fn frame_needs_pupils_unless_given() {
    let skip = ["3.5", "3.6", "3.1", "3.2", "3.3", "3.4"];
    let text = semantics_text(&skip, "").replace("left_eye = \"LeftEye\"\n", "");
    let err = resolve_err(head(), &text);
    assert!(err.contains("cannot derive the face frame: no left pupil (3.5), no eyelid points 3.1 and 3.3, no `left_eye` object"), "{err}");

    // With a frame and FAPU given, the same file resolves.
    let extra =
        "[frame]\nx = [1, 0, 0]\ny = [0, 1, 0]\n[fapu]\nES0 = 6.3\nIRISD0 = 1.2\nENS0 = 4.2\n";
    let (m, _, w) = resolve_ok(head(), &format!("{text}{extra}"));
    assert!(close(m.fapu.es * 1024.0, 6.3), "{w}");
}

#[test]
fn fapu_points_missing_is_an_error() {
    let err = resolve_err(head(), &semantics_text(&["8.3"], ""));
    assert!(
        err.contains("cannot measure MW0: feature point 8.3 missing"),
        "{err}"
    );
    assert!(err.contains("set `MW0 = …` in [fapu]"), "{err}");
    // Overriding MW0 makes it fine (with the missing-FP warning).
    let (m, _, _) = resolve_ok(head(), &semantics_text(&["8.3"], "[fapu]\nMW0 = 5.1\n"));
    assert!(close(m.fapu.mw * 1024.0, 5.1));
}

#[test]
fn swapped_pupils_are_detected() {
    let text = semantics_text(&[], "")
        .replace(
            &format!(
                "\"3.5\" = {{ object = \"face\", vertex = {} }}",
                fp_vertex(FpId::new(3, 5))
            ),
            "\"3.5\" = { object = \"face\", vertex = SIX }",
        )
        .replace(
            &format!(
                "\"3.6\" = {{ object = \"face\", vertex = {} }}",
                fp_vertex(FpId::new(3, 6))
            ),
            &format!(
                "\"3.6\" = {{ object = \"face\", vertex = {} }}",
                fp_vertex(FpId::new(3, 5))
            ),
        )
        .replace("SIX", &fp_vertex(FpId::new(3, 6)).to_string());
    let err = resolve_err(head(), &text);
    assert!(
        err.contains("the nose tip 9.3 is behind the eyes: are 3.5 and 3.6 swapped?"),
        "{err}"
    );
    // With x flipped, the mouth width comes out negative: an error, not a silent mirror.
    assert!(err.contains("MW0 measures -5.0000"), "{err}");
}

#[test]
fn object_and_vertex_errors_point_at_the_value() {
    let text = semantics_text(&[], "").replace("tongue = \"Tongue\"", "tongue = \"Tounge\"");
    let err = resolve_err(head(), &text);
    assert!(
        err.contains("role `tongue`: no object `Tounge` in the scene"),
        "{err}"
    );
    assert!(err.contains("did you mean `Tongue`?"), "{err}");

    let text = semantics_text(&[], "").replace(
        &format!(
            "\"2.1\" = {{ object = \"face\", vertex = {} }}",
            fp_vertex(FpId::new(2, 1))
        ),
        "\"2.1\" = { object = \"face\", vertex = 500 }",
    );
    let err = resolve_err(head(), &text);
    assert!(
        err.contains("feature point 2.1: vertex 500 is out of range"),
        "{err}"
    );
    assert!(err.contains("`faceMesh` has 90 vertices"), "{err}");
    assert!(
        err.contains("vertex indices of `faceMesh` are 0 to 89"),
        "{err}"
    );

    let text = semantics_text(&[], "").replace(
        &format!(
            "\"9.9\" = {{ object = \"face\", vertex = {} }}",
            fp_vertex(FpId::new(9, 9))
        ),
        "\"9.9\" = { object = \"Teeth\", vertex = 0 }",
    );
    let err = resolve_err(head(), &text);
    assert!(
        err.contains("the object `Teeth` has 2 meshes, so a vertex index is ambiguous"),
        "{err}"
    );
    assert!(
        err.contains("name one of its meshes: UpperTeethMesh, LowerTeethMesh"),
        "{err}"
    );
    // A role key stands for its object.
    let text2 = text.replace(
        "object = \"Teeth\", vertex = 0",
        "object = \"lower_teeth\", vertex = 0",
    );
    let (m, _, _) = resolve_ok(head(), &text2);
    assert!(
        matches!(m.feature_points[&FpId::new(9, 9)].source, FpSource::Vertex { mesh, .. } if m.scene.mesh_label(mesh) == "LowerTeethMesh")
    );
    // Naming the mesh works.
    let text = text.replace(
        "object = \"Teeth\", vertex = 0",
        "object = \"LowerTeethMesh\", vertex = 0",
    );
    let (m, _, _) = resolve_ok(head(), &text);
    assert!(m.fp(FpId::new(9, 9)).is_some());
}

#[test]
fn shared_vertices_and_shared_objects_warn() {
    let text = semantics_text(&[], "").replace(
        &format!(
            "\"9.9\" = {{ object = \"face\", vertex = {} }}",
            fp_vertex(FpId::new(9, 9))
        ),
        &format!(
            "\"9.9\" = {{ object = \"face\", vertex = {} }}",
            fp_vertex(FpId::new(9, 8))
        ),
    );
    let (_, d, w) = resolve_ok(head(), &text);
    assert_eq!(d.warning_count(), 1, "{w}");
    assert!(
        w.contains("feature points 9.8 and 9.9 are the same vertex"),
        "{w}"
    );

    let text =
        semantics_text(&[], "").replace("[feature_points]", "hair = \"face\"\n\n[feature_points]");
    let (m, _, w) = resolve_ok(head(), &text);
    assert!(
        w.contains("`face` plays two roles: `skin` and `hair`"),
        "{w}"
    );
    assert!(m.role(&Role::Hair).is_some());
}

#[test]
fn centroid_feature_points_average_world_vertices() {
    let text = semantics_text(
        &["3.5"],
        "\"3.5\" = { object = \"LeftEye\", centroid = [0, 4] }\n",
    );
    // The extra line lands after the [feature_points] entries, so it is still in that table.
    let (m, _, w) = resolve_ok(head(), &text);
    let p = m.fp(FpId::new(3, 5)).unwrap();
    let eye = m.role(&Role::LeftEye).unwrap().meshes[0];
    let wp = m.scene.world_positions(eye);
    assert!((p - (wp[0] + wp[4]) * 0.5).length() < 1e-12, "{w}");
    assert!(
        matches!(&m.feature_points[&FpId::new(3, 5)].source, FpSource::Centroid { vertices, .. } if vertices == &[0, 4])
    );
}

#[test]
fn fap_overrides_go_through_the_implementation_table() {
    let (m, _, _) = resolve_ok(
        head(),
        &semantics_text(&[], "\n[faps.19]\ntolerance = 0.002\n"),
    );
    assert_eq!(m.fap_table.get(19).unwrap().tolerance, 0.002);
    let err = resolve_err(
        head(),
        &semantics_text(&[], "\n[faps.19]\ntolerance = 2.0\n"),
    );
    assert!(err.contains("[faps.19] (close_t_l_eyelid)"), "{err}");
    assert!(err.contains("tolerance"), "{err}");
}

#[test]
fn support_follows_objects_and_points() {
    let (m, d, _) = resolve_ok(head(), &semantics_text(&[], ""));
    let s = summary(&m, &d);
    assert_eq!(s.faps.len(), 68);
    assert_eq!(s.supported_faps, 68, "{s}");

    // Without a tongue object or eyeballs.
    let text = semantics_text(&[], "")
        .replace("tongue = \"Tongue\"\n", "")
        .replace("left_eye = \"LeftEye\"\n", "");
    let (m, d, _) = resolve_ok(head(), &text);
    let s = summary(&m, &d);
    for n in [23u8, 25, 27, 29, 43, 44, 45, 46, 47] {
        let f = &s.faps[usize::from(n) - 1];
        assert!(!f.supported, "FAP {n}: {}", f.reason);
    }
    assert!(s.faps[42].reason.contains("needs a `tongue` object"));
    assert!(
        s.faps[28]
            .reason
            .contains("needs a `left_pupil` or `left_eye` object")
    );
    assert!(s.faps[23].supported, "right eye still there");
    assert_eq!(s.supported_faps, 68 - 9);
    assert!(s.faps[0].supported && s.faps[1].supported);

    // Without the jaw corners the jaw has no rotation axis.
    let absent = "[absent]\n\"2.13\" = \"hidden\"\n";
    let (m, d, _) = resolve_ok(head(), &semantics_text(&["2.13"], absent));
    let s = summary(&m, &d);
    let jaw = &s.faps[2];
    assert!(!jaw.supported);
    assert!(
        jaw.reason
            .contains("its region or pivot needs FP 2.13 (2.13 absent: hidden)"),
        "{}",
        jaw.reason
    );
}

#[test]
fn summary_serialises_and_renders() {
    let (m, d, _) = resolve_ok(head(), &semantics_text(&["11.5"], ""));
    let s = summary(&m, &d);
    assert_eq!(s.objects.len(), 6);
    let skin = s.objects.iter().find(|o| o.role == "skin").unwrap();
    assert_eq!((skin.vertices, skin.triangles), (90, 88));
    let json = serde_json::to_value(&s).unwrap();
    assert_eq!(json["model"], "test-head");
    assert_eq!(json["feature_points"]["missing"][0], "11.5");
    assert_eq!(json["fapu"][1]["name"], "ES0");
    assert_eq!(json["faps"][2]["name"], "open_jaw");
    insta::assert_snapshot!("summary_text", s.to_string());
    let _ = FapuKind::Es;
}
