//! The shipped small test head (`tests/heads/small-head.wrl` at the repository root), compiled
//! for real: golden files for every text output, round trips in every format, the re-read
//! tables deform the re-read meshes exactly like the originals, and the output is the same for
//! one and two compiler threads.
//!
//! Run with `UPDATE_GOLDEN=1` to rewrite the golden files after an intended change.

mod common;

use fdt_diag::SourceMap;
use fdt_formats::mpeg4_vrml::{self, Flavour};
use fdt_formats::{AddedPivot, OutputModel, gltf_out, gltf_tables, json};
use fdt_model::{CompileOptions, Compiled};
use fdt_scene::{MeshId, Scene};
use fdt_semantics::model::FaceModel;
use fdt_table::{Evaluator, FapValues};
use std::path::PathBuf;

fn repo() -> PathBuf {
    PathBuf::from(env!("CARGO_MANIFEST_DIR")).join("../..")
}

fn load() -> FaceModel {
    let mut sources = SourceMap::new();
    let wrl = repo().join("tests/heads/small-head.wrl");
    let toml = repo().join("tests/heads/small-head.toml");
    let (scene, _) = fdt_scene::load::load(&wrl, &mut sources).expect("small head loads");
    let (sem, _) = fdt_semantics::load_semantics(&toml, &mut sources).expect("semantics load");
    match fdt_semantics::resolve(scene, &sem, &sources) {
        Ok((m, _)) => m,
        Err(ds) => panic!("{}", sources.render_all(&ds)),
    }
}

fn compile(model: &FaceModel, threads: usize) -> Compiled {
    let opts = CompileOptions {
        threads: Some(threads),
        high_level: true,
        ..CompileOptions::default()
    };
    fdt_model::compile(model, &opts)
}

fn output<'a>(model: &'a FaceModel, c: &'a Compiled) -> OutputModel<'a> {
    let mut out = OutputModel::new(model.name.clone(), &model.scene, &c.tables);
    out.feature_points = model
        .feature_points
        .iter()
        .map(|(id, fp)| (id.to_string(), fp.position.to_array()))
        .collect();
    out.pivots = c
        .added_pivots
        .iter()
        .map(|p| AddedPivot {
            name: p.name.clone(),
            center: p.center.to_array(),
            wraps: p.wraps.clone(),
        })
        .collect();
    out
}

fn texts(out: &OutputModel) -> Vec<(&'static str, String)> {
    vec![
        (
            "small-head.wrl",
            mpeg4_vrml::write(out, Flavour::Wrl).unwrap(),
        ),
        (
            "small-head.bt",
            mpeg4_vrml::write(out, Flavour::Bt).unwrap(),
        ),
        (
            "small-head.vrml97.wrl",
            mpeg4_vrml::write(out, Flavour::Vrml97).unwrap(),
        ),
        ("small-head.json", json::write(out)),
    ]
}

/// A mesh's positions (local coordinates), found by its label.
fn positions(scene: &Scene, label: &str) -> Option<Vec<[f64; 3]>> {
    let m = scene.find_mesh_by_label(label)?;
    Some(
        scene
            .mesh(m)
            .positions
            .iter()
            .map(|p| p.to_array())
            .collect(),
    )
}

#[test]
fn golden_files_and_thread_independence() {
    let model = load();
    let one = compile(&model, 1);
    let two = compile(&model, 2);
    assert!(
        !one.tables.tables.is_empty(),
        "the small head compiles to some tables"
    );
    let a = texts(&output(&model, &one));
    let b = texts(&output(&model, &two));
    assert_eq!(a, b, "1 and 2 threads give the same bytes");
    for (name, text) in &a {
        let path = common::golden_dir().join(name);
        if std::env::var_os("UPDATE_GOLDEN").is_some() {
            std::fs::write(&path, text).unwrap();
            continue;
        }
        let want = std::fs::read_to_string(&path)
            .unwrap_or_else(|e| panic!("{}: {e} (run with UPDATE_GOLDEN=1)", path.display()));
        assert!(
            want == *text,
            "{name} differs from its golden file; rerun with UPDATE_GOLDEN=1 and review the diff if intended"
        );
    }
}

#[test]
fn every_format_round_trips_and_deforms_the_same() {
    let model = load();
    let c = compile(&model, 2);
    let out = output(&model, &c);
    let from_json = json::read(&json::write(&out)).unwrap();
    assert_eq!(from_json.tables, c.tables);
    // glTF holds the tables in its normalised form (see fdt_formats::gltf_tables), and
    // deforms every mesh like the originals, within f32 rounding of the interval widths.
    let want = common::gltf_form::normalised(&c.tables, &model.scene);
    let glb = gltf_out::write_glb_model(&out).unwrap();
    let from_glb = gltf_tables::read_tables(&glb).unwrap();
    assert_eq!(from_glb, want);
    let gltf_text = gltf_out::write_gltf_json_model(&out).unwrap();
    assert_eq!(
        gltf_tables::read_tables(gltf_text.as_bytes()).unwrap(),
        want
    );
    let keys = |t: &fdt_table::FaceDefTables| -> Vec<(u8, u8)> {
        t.tables
            .iter()
            .map(|t| (t.fap_id, t.high_level_select))
            .collect()
    };
    assert_eq!(keys(&from_glb), keys(&c.tables));
    let (ev0, ev1) = (Evaluator::new(&c.tables), Evaluator::new(&from_glb));
    let size = model.fapu.mw * 1024.0;
    for t in &c.tables.tables {
        for amp in [-700.0, 350.0, 1000.0] {
            let mut f = FapValues::new();
            f.set(t.fap_id, amp);
            for fm in &t.meshes {
                let p = positions(&model.scene, &fm.target).unwrap();
                let (a, b) = (
                    ev0.deform(&fm.target, &p, &f),
                    ev1.deform(&fm.target, &p, &f),
                );
                for (x, y) in a.iter().zip(&b) {
                    for c in 0..3 {
                        assert!(
                            (x[c] - y[c]).abs() <= 1e-6 * size,
                            "FAP {} at {amp}, {}: {x:?} vs {y:?}",
                            t.fap_id,
                            fm.target
                        );
                    }
                }
            }
        }
    }
    for flavour in [Flavour::Wrl, Flavour::Bt, Flavour::Vrml97] {
        let text = mpeg4_vrml::write(&out, flavour).unwrap();
        let mut sources = SourceMap::new();
        let file = sources.add("small-head.out", text.clone());
        let doc = match mpeg4_vrml::read_document(&text, file, &sources) {
            Ok(d) => d,
            Err(ds) => panic!("{flavour:?}: {}", sources.render_all(&ds)),
        };
        assert_eq!(doc.tables, c.tables, "{flavour:?}");
        assert_eq!(doc.feature_points.len(), model.feature_points.len());
        // Evaluate every table at a few amplitudes on the original and on the re-read scene.
        let ev0 = Evaluator::new(&c.tables);
        let ev1 = Evaluator::new(&doc.tables);
        for t in &c.tables.tables {
            for amp in [-700.0, 350.0, 1000.0] {
                let mut f = FapValues::new();
                f.set(t.fap_id, amp);
                for fm in &t.meshes {
                    let p0 = positions(&model.scene, &fm.target).unwrap();
                    let p1 = positions(&doc.scene, &fm.target).expect("target in re-read scene");
                    assert_eq!(p0, p1, "{}", fm.target);
                    assert_eq!(
                        ev0.deform(&fm.target, &p0, &f),
                        ev1.deform(&fm.target, &p1, &f)
                    );
                }
            }
        }
        // World positions of every mesh survive (pivots inserted with centers change nothing).
        for i in 0..model.scene.meshes.len() {
            let label = model.scene.mesh_label(MeshId(i as u32));
            if let Some(m1) = doc.scene.find_mesh_by_label(&label) {
                let w0 = model.scene.world_positions(MeshId(i as u32));
                let w1 = doc.scene.world_positions(m1);
                for (a, b) in w0.iter().zip(&w1) {
                    assert!((*a - *b).length() < 1e-9, "{label}: {a} vs {b}");
                }
            }
        }
    }
}
