//! MPEG-4 scene: write → read gives the same tables and the same geometry, in every flavour;
//! the re-read tables deform the re-read meshes exactly as the originals deform the originals;
//! the output is deterministic; bad files get located errors.

mod common;

use common::strategy;
use common::{small_model, small_scene, small_tables};
use fdt_diag::SourceMap;
use fdt_formats::OutputModel;
use fdt_formats::mpeg4_vrml::{self, Flavour, Mpeg4Document};
use fdt_scene::{MeshId, NodeKind, Scene};
use fdt_table::{Evaluator, FaceDefTables, FapValues};
use proptest::prelude::*;

const FLAVOURS: [Flavour; 3] = [Flavour::Wrl, Flavour::Bt, Flavour::Vrml97];

fn read(text: &str) -> Mpeg4Document {
    let mut sources = SourceMap::new();
    let file = sources.add("out.wrl", text.to_string());
    match mpeg4_vrml::read_document(text, file, &sources) {
        Ok(d) => d,
        Err(ds) => panic!("{}\n--- text ---\n{text}", sources.render_all(&ds)),
    }
}

fn read_err(text: &str) -> String {
    let mut sources = SourceMap::new();
    let file = sources.add("bad.wrl", text.to_string());
    match mpeg4_vrml::read_document(text, file, &sources) {
        Ok(_) => panic!("expected an error for:\n{text}"),
        Err(ds) => {
            assert!(ds.has_errors());
            sources.render_all(&ds)
        }
    }
}

#[test]
fn small_scene_round_trips_in_every_flavour() {
    let (s, t) = (small_scene(), small_tables());
    let model = small_model(&s, &t);
    for flavour in FLAVOURS {
        let text = mpeg4_vrml::write(&model, flavour).unwrap();
        let doc = read(&text);
        assert_eq!(doc.tables, t, "{flavour:?}");
        assert!(
            doc.diagnostics.is_empty(),
            "{flavour:?}: {:?}",
            doc.diagnostics
        );
        assert_eq!(
            doc.feature_points,
            vec![[0.0, 1.48, 0.002], [0.0, 1.49, 0.002], [0.3, 1.504, 0.001]],
            "label order"
        );
        // Geometry comes back bit for bit, in each mesh's local coordinates.
        for (i, m) in s.meshes.iter().enumerate() {
            let label = s.mesh_label(MeshId(i as u32));
            let Some(back) = doc.scene.find_mesh_by_label(&label) else {
                // The unnamed mesh is found under its generated Shape name.
                assert_eq!(label, "mesh#2");
                continue;
            };
            let b = doc.scene.mesh(back);
            assert_eq!(b.positions, m.positions, "{label}");
            assert_eq!(b.polygons, m.polygons, "{label}");
            assert_eq!(b.tex_coords, m.tex_coords, "{label}");
            assert_eq!(
                (b.ccw, b.solid, b.convex, b.crease_angle),
                (m.ccw, m.solid, m.convex, m.crease_angle)
            );
        }
        // The added pivot is a real Transform with its center, around the right eye.
        let pivot = doc.scene.find_node("RightEyePivot").expect("pivot");
        match &doc.scene.node(pivot).kind {
            NodeKind::Transform(tf) => assert_eq!(tf.center.to_array(), [-0.3, 0.35, 0.12]),
            other => panic!("{other:?}"),
        }
        assert_eq!(doc.scene.meshes_under(pivot).len(), 1);
        // World matrices survive: the skin's world positions are the same.
        let skin = doc.scene.find_mesh_by_label("Skin").unwrap();
        assert_eq!(
            doc.scene.world_positions(skin),
            s.world_positions(MeshId(0))
        );
    }
}

#[test]
fn bt_has_no_header_and_no_proto_and_uses_shapes() {
    let (s, t) = (small_scene(), small_tables());
    let text = mpeg4_vrml::write(&small_model(&s, &t), Flavour::Bt).unwrap();
    assert!(!text.contains("#VRML"));
    assert!(!text.contains("PROTO"));
    assert!(text.contains("faceSceneGraphNode USE SkinShape"));
    assert!(text.contains("faceSceneGraphNode USE mesh_2_shape"));
    assert!(
        !text.contains("faceSceneGraphNode USE Skin\n"),
        "must USE the Shape, not the IFS"
    );
    let vrml97 = mpeg4_vrml::write(&small_model(&s, &t), Flavour::Vrml97).unwrap();
    assert!(vrml97.starts_with("#VRML V2.0 utf8\n"));
    for p in [
        "Face",
        "FDP",
        "FaceDefTables",
        "FaceDefMesh",
        "FaceDefTransform",
    ] {
        assert!(vrml97.contains(&format!("PROTO {p} [")), "{p}");
    }
}

#[test]
fn second_cycle_is_a_fixpoint() {
    // write → read → write → read → write: the second and third texts are identical and every
    // read gives the original tables (the pivot and the generated Shape name are in the scene
    // from the first read on).
    let (s, t) = (small_scene(), small_tables());
    let model = small_model(&s, &t);
    for flavour in FLAVOURS {
        let d1 = read(&mpeg4_vrml::write(&model, flavour).unwrap());
        let again = |d: &Mpeg4Document| {
            let mut m = OutputModel::new("small-scene", &d.scene, &d.tables);
            m.feature_points = model.feature_points.clone();
            mpeg4_vrml::write(&m, flavour).unwrap()
        };
        let text2 = again(&d1);
        let d2 = read(&text2);
        let text3 = again(&d2);
        assert_eq!(text2, text3, "{flavour:?}");
        assert_eq!(d2.tables, t);
    }
}

fn amplitudes() -> Vec<f64> {
    vec![
        -1500.0, -1000.0, -250.5, 0.0, 31.0, 63.0, 499.0, 600.0, 1000.0, 2048.0,
    ]
}

/// Every mesh target deformed by every table at several amplitudes, in world-independent local
/// coordinates: the re-read scene and tables give the same numbers, bit for bit.
fn assert_same_deformation(orig: (&Scene, &FaceDefTables), back: (&Scene, &FaceDefTables)) {
    let ev_orig = Evaluator::new(orig.1);
    let ev_back = Evaluator::new(back.1);
    for table in &orig.1.tables {
        for a in amplitudes() {
            let mut faps = FapValues::new();
            faps.set(table.fap_id, a);
            for fm in &table.meshes {
                let m0 = orig.0.find_mesh_by_label(&fm.target).unwrap();
                let neutral0: Vec<[f64; 3]> = orig
                    .0
                    .mesh(m0)
                    .positions
                    .iter()
                    .map(|p| p.to_array())
                    .collect();
                let want = ev_orig.deform(&fm.target, &neutral0, &faps);
                // The re-read scene knows the mesh by the same target (via the mapping comment
                // for the unnamed one) — find it through the re-read table's Shape.
                let m1 = back
                    .0
                    .find_mesh_by_label(&fm.target)
                    .or_else(|| {
                        back.0
                            .find_mesh_by_label(&format!("{}_shape", fm.target.replace('#', "_")))
                    })
                    .unwrap();
                let neutral1: Vec<[f64; 3]> = back
                    .0
                    .mesh(m1)
                    .positions
                    .iter()
                    .map(|p| p.to_array())
                    .collect();
                let got = ev_back.deform(&fm.target, &neutral1, &faps);
                assert_eq!(got, want, "FAP {} at {a}, {}", table.fap_id, fm.target);
                if a != 0.0 && table.fap_id > 2 && fm.displacements.iter().any(|d| d != &[0.0; 3]) {
                    assert_ne!(want, neutral0, "the check must see a deformation");
                }
            }
        }
    }
}

#[test]
fn re_read_tables_deform_like_the_originals() {
    let (s, t) = (small_scene(), small_tables());
    let model = small_model(&s, &t);
    for flavour in FLAVOURS {
        let doc = read(&mpeg4_vrml::write(&model, flavour).unwrap());
        assert_same_deformation((&s, &t), (&doc.scene, &doc.tables));
    }
    // The worked example of the standard: F = 600 moves vertex 0 of the skin by (600, 0, 400).
    let ev = Evaluator::new(&t);
    let mut faps = FapValues::new();
    faps.set(3, 600.0);
    let offs = ev.mesh_offsets("Skin", 5, &faps);
    assert!(
        (offs[0][0] - 600.0).abs() < 1e-9 && (offs[0][2] - 400.0).abs() < 1e-9,
        "{offs:?}"
    );
}

#[test]
fn output_is_identical_across_runs_and_threads() {
    let (s, t) = (small_scene(), small_tables());
    let model = small_model(&s, &t);
    for flavour in FLAVOURS {
        let first = mpeg4_vrml::write(&model, flavour).unwrap();
        std::thread::scope(|sc| {
            let hs: Vec<_> = (0..4)
                .map(|_| sc.spawn(|| mpeg4_vrml::write(&model, flavour).unwrap()))
                .collect();
            for h in hs {
                assert_eq!(h.join().unwrap(), first);
            }
        });
    }
}

#[test]
fn unknown_targets_are_write_errors() {
    let s = small_scene();
    let mut t = small_tables();
    t.tables[1].meshes[0].target = "Nose".into();
    let e = mpeg4_vrml::write(&OutputModel::new("m", &s, &t), Flavour::Wrl).unwrap_err();
    assert!(e.to_string().contains("`Nose`"), "{e}");
    let mut t = small_tables();
    t.tables[2].transforms[0].target = "SkinShape".into();
    let e = mpeg4_vrml::write(&OutputModel::new("m", &s, &t), Flavour::Wrl).unwrap_err();
    assert!(e.to_string().contains("neither a Transform"), "{e}");
}

const HAND: &str = "#VRML V2.0 utf8
Face { fdp FDP {
  faceSceneGraph [ DEF Skin Shape { geometry DEF SkinIFS IndexedFaceSet {
      coord Coordinate { point [ 0 0 0, 1 0 0, 0 1 0 ] } coordIndex [ 0 1 2 -1 ] } }
    DEF G Group { } ]
  faceDefTables [
    FaceDefTables { fapID 4 faceDefMesh [ FaceDefMesh { faceSceneGraphNode USE Skin
      intervalBorders [ -1000 0 500 1000 ] coordIndex [ 0 1 ]
      displacements [ 1 0 0, 0.9 0 0, 1.5 0 4, 0.8 0 0, 0.7 0 0, 2 0 0 ] } ] }
  ] } }
";

#[test]
fn hand_written_scene_reads_with_defaults() {
    let doc = read(HAND);
    let t = &doc.tables.tables[0];
    assert_eq!((t.fap_id, t.high_level_select), (4, 1));
    assert_eq!(t.meshes[0].target, "SkinIFS");
    assert_eq!(t.meshes[0].displacements[2], [1.5, 0.0, 4.0]);
    assert!(doc.feature_points.is_empty());
}

#[test]
fn ifs_use_is_accepted_group_use_is_an_error() {
    let ifs = HAND.replace(
        "faceSceneGraphNode USE Skin",
        "faceSceneGraphNode USE SkinIFS",
    );
    assert_eq!(read(&ifs).tables.tables[0].meshes[0].target, "SkinIFS");
    let grp = HAND.replace("faceSceneGraphNode USE Skin", "faceSceneGraphNode USE G");
    let e = read_err(&grp);
    assert!(e.contains("must USE the Shape"), "{e}");
    assert!(e.contains("bad.wrl:7:"), "{e}");
}

#[test]
fn count_and_range_errors_point_at_the_field() {
    let e = read_err(&HAND.replace("0.7 0 0, 2 0 0", "0.7 0 0"));
    assert!(e.contains("displacements"), "{e}");
    assert!(e.contains("bad.wrl:9:21"), "{e}");
    assert!(e.contains("5 vectors in `displacements`"), "{e}");
    let e = read_err(&HAND.replace("fapID 4", "fapID 70"));
    assert!(e.contains("`fapID` must be one integer in 1..=68"), "{e}");
    assert!(e.contains("bad.wrl:7:27"), "{e}");
    let e = read_err(&HAND.replace("[ -1000 0 500 1000 ]", "[ -1000 10 500 1000 ]"));
    assert!(e.contains("contain 0"), "{e}");
    let e = read_err(&HAND.replace("coordIndex [ 0 1 ]", "coordIndex [ 0 -1 ]"));
    assert!(e.contains("negative"), "{e}");
}

#[test]
fn not_a_face_scene() {
    let e = read_err("#VRML V2.0 utf8\nGroup { }\n");
    assert!(e.contains("no `Face` node"), "{e}");
    let e = read_err("#VRML V2.0 utf8\nFace { }\n");
    assert!(e.contains("fdp"), "{e}");
    let e = read_err("#VRML V2.0 utf8\nFace { fdp FDP { faceDefTables [ FaceDefTables { fapID 3 ");
    assert!(e.contains("error"), "{e}");
}

proptest! {
    #![proptest_config(ProptestConfig::with_cases(64))]

    #[test]
    fn random_tables_round_trip_in_every_flavour(tables in strategy::tables()) {
        let scene = small_scene();
        let model = small_model(&scene, &tables);
        for flavour in FLAVOURS {
            let text = mpeg4_vrml::write(&model, flavour).unwrap();
            let doc = read(&text);
            prop_assert_eq!(&doc.tables, &tables);
            prop_assert_eq!(mpeg4_vrml::write(&model, flavour).unwrap(), text);
        }
    }

    #[test]
    fn arbitrary_text_never_panics(text in "(Face|FDP|FaceDefTables|FaceDefMesh|USE|DEF|\\{|\\}|\\[|\\]| |[a-z0-9.-]{1,4}){0,40}") {
        let mut sources = SourceMap::new();
        let file = sources.add("x.wrl", text.clone());
        let _ = mpeg4_vrml::read_document(&text, file, &sources);
    }
}

#[test]
fn pivots_on_the_same_nodes_nest_in_list_order() {
    let (s, t) = (small_scene(), small_tables());
    let mut model = small_model(&s, &t);
    // Three head pivots on the same root, as the modelers emit for FAPs 48-50.
    for name in ["HeadPitch", "HeadYaw", "HeadRoll"] {
        model.pivots.push(fdt_formats::AddedPivot {
            name: name.into(),
            center: [0.0, -0.5, 0.0],
            wraps: vec![fdt_scene::NodeId(0)],
        });
    }
    let text = mpeg4_vrml::write(&model, Flavour::Wrl).unwrap();
    let p = text.find("DEF HeadPitch Transform").unwrap();
    let y = text.find("DEF HeadYaw Transform").unwrap();
    let r = text.find("DEF HeadRoll Transform").unwrap();
    let h = text.find("DEF Head Transform").unwrap();
    assert!(p < y && y < r && r < h, "pitch ⊃ yaw ⊃ roll ⊃ Head");
    let doc = read(&text);
    let pitch = doc.scene.find_node("HeadPitch").unwrap();
    let yaw = doc.scene.find_node("HeadYaw").unwrap();
    let roll = doc.scene.find_node("HeadRoll").unwrap();
    assert_eq!(doc.scene.node(yaw).parent, Some(pitch));
    assert_eq!(doc.scene.node(roll).parent, Some(yaw));
    assert_eq!(doc.scene.roots[0], pitch);
    // Pivots that are not siblings are refused.
    model.pivots.push(fdt_formats::AddedPivot {
        name: "Bad".into(),
        center: [0.0; 3],
        wraps: vec![fdt_scene::NodeId(0), fdt_scene::NodeId(6)],
    });
    assert!(mpeg4_vrml::write(&model, Flavour::Wrl).is_err());
}
