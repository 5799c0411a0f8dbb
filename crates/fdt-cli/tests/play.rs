//! `fdt-build play` on the real XFACE streams (tests/fap/xface), both shipped models and the
//! small test head: no NaN and no triangle flip in any frame,
//! a glTF the Khronos validator accepts, and morph weights that, evaluated from the glTF alone,
//! give the evaluator's positions.

use std::path::{Path, PathBuf};
use std::sync::OnceLock;

use assert_cmd::Command;
use fdt_scene::{MeshId, Scene};
use fdt_table::{Evaluator, FaceDefTables, FapValues};
use glam::{DMat4, DQuat, DVec3};

const STREAMS: [&str; 3] = ["joy", "anger", "fear"];

fn repo() -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR")).join("../..")
}

struct Model {
    wrl: PathBuf,
    toml: PathBuf,
    scene: Scene,
    tables: FaceDefTables,
}

fn load(wrl: &str, toml: &str) -> Model {
    let (wrl, toml) = (repo().join(wrl), repo().join(toml));
    let mut session = fdt_build::Session::new();
    let model = fdt_build::load_model(&mut session, &wrl, &toml).expect("model loads");
    let compiled = fdt_build::compile(&model, &fdt_build::CompileOptions::default());
    let mut scene = model.scene.clone();
    fdt_model::pivot::insert_pivots(&mut scene, &compiled.added_pivots).expect("pivots");
    Model {
        wrl,
        toml,
        scene,
        tables: compiled.tables,
    }
}

fn small() -> &'static Model {
    static M: OnceLock<Model> = OnceLock::new();
    M.get_or_init(|| load("tests/heads/small-head.wrl", "tests/heads/small-head.toml"))
}

fn reference() -> &'static Model {
    static M: OnceLock<Model> = OnceLock::new();
    M.get_or_init(|| {
        load(
            "models/reference-head/reference-head.wrl",
            "models/reference-head/semantics.toml",
        )
    })
}

fn mediapipe() -> &'static Model {
    static M: OnceLock<Model> = OnceLock::new();
    M.get_or_init(|| {
        load(
            "models/mediapipe-face/mediapipe-face.obj",
            "models/mediapipe-face/semantics.toml",
        )
    })
}

fn stream(name: &str) -> (f64, Vec<FapValues>) {
    let path = repo().join(format!("tests/fap/xface/{name}.fap"));
    let text = std::fs::read_to_string(&path).unwrap();
    let mut sources = fdt_diag::SourceMap::new();
    let file = sources.add(name, text);
    let (s, _) = fdt_fap::read(sources.text(file), file).expect("stream reads");
    (s.header.fps, s.fap_values())
}

/// Diagonal of the bounding box of every mesh: the model size.
fn model_size(scene: &Scene) -> f64 {
    let mut lo = DVec3::splat(f64::INFINITY);
    let mut hi = DVec3::splat(f64::NEG_INFINITY);
    for p in fdt_render::pose::world_positions(scene).iter().flatten() {
        lo = lo.min(*p);
        hi = hi.max(*p);
    }
    (hi - lo).length()
}

/// The FAPs of `faps` that on their own flip a triangle of mesh `mi`, with their values.
fn culprits(
    m: &Model,
    ev: &Evaluator,
    faps: &FapValues,
    mi: usize,
    neutral: &[DVec3],
    tris: &[[u32; 3]],
) -> Vec<(u8, f64)> {
    (3..=68u8)
        .filter_map(|id| {
            let v = faps.get(id)?;
            let mut one = FapValues::new();
            one.set(id, v);
            let posed = fdt_render::pose::world_positions(&fdt_render::pose::posed_scene(
                &m.scene, ev, &one,
            ));
            (fdt_render::pose::triangle_flips(neutral, &posed[mi], tris) > 0).then_some((id, v))
        })
        .collect()
}

/// Plays a stream frame by frame: every position finite, the stream moves something, and no
/// triangle of any mesh turns over in any frame (a failure names the FAPs that turn it alone).
fn check_frames(m: &Model, name: &str) {
    let ev = Evaluator::new(&m.tables);
    assert!(ev.rejected().is_empty(), "{:?}", ev.rejected());
    let (_, frames) = stream(name);
    let neutral = fdt_render::pose::world_positions(&m.scene);
    let tris: Vec<_> = (0..m.scene.meshes.len())
        .map(|i| fdt_render::pose::mesh_triangles(&m.scene, MeshId(i as u32)))
        .collect();
    let mut moved = 0.0f64;
    for (f, faps) in frames.iter().enumerate() {
        let posed =
            fdt_render::pose::world_positions(&fdt_render::pose::posed_scene(&m.scene, &ev, faps));
        for (mi, pos) in posed.iter().enumerate() {
            let label = m.scene.mesh_label(MeshId(mi as u32));
            assert!(
                pos.iter().all(|p| p.is_finite()),
                "{name} frame {f}: NaN in {label}"
            );
            let flips = fdt_render::pose::triangle_flips(&neutral[mi], pos, &tris[mi]);
            if flips > 0 {
                panic!(
                    "{name} frame {f}: {flips} triangles of {label} flipped; FAPs that flip it alone: {:?}",
                    culprits(m, &ev, faps, mi, &neutral[mi], &tris[mi])
                );
            }
            for (a, b) in neutral[mi].iter().zip(pos) {
                moved = moved.max(a.distance(*b));
            }
        }
    }
    assert!(moved > 0.0, "{name}: the stream moved nothing");
}

/// The zero-flip bar of the play issue: every stream folds no triangle in any frame, on both
/// shipped models and the small head. `fear` gives the six lower-lip FAPs (5, 10, 11, 52, 57,
/// 58) one value down to -870 with the jaw open to 713, and the corner FAPs 12, 13, 59, 60 one
/// value down to -400; the decoder adds them. Along each lip contour the FAPs share the lip as a
/// partition of unity (`fdt_model::contour_group`: 1510 -> 187 triangle-frames on the
/// reference head), and across the lower lip the inner and outer FAPs share the band between
/// the contours (`fdt_model::lip_band`: 187 -> 0 there, 210 -> 99 on the MediaPipe face). The
/// MediaPipe face's inner lip corners sit in a recess of the frontal view, and their regions
/// follow them by weight rather than the skin (`fdt_model::slide`): 99 -> 0.
#[test]
fn xface_streams_play_on_both_models_and_the_small_head_without_flips() {
    for m in [reference(), mediapipe(), small()] {
        for s in STREAMS {
            check_frames(m, s);
        }
    }
}

/// Runs `fdt-build play` and returns the glb bytes.
fn play_glb(m: &Model, name: &str, dir: &Path) -> PathBuf {
    let out = dir.join(format!("{name}.glb"));
    Command::cargo_bin("fdt-build")
        .unwrap()
        .arg("play")
        .arg(&m.wrl)
        .arg(&m.toml)
        .arg("--fap")
        .arg(repo().join(format!("tests/fap/xface/{name}.fap")))
        .arg("-o")
        .arg(&out)
        .assert()
        .success();
    out
}

/// Node TRS of a glTF document, with the animation's key `key` applied.
struct Trs {
    t: DVec3,
    r: DQuat,
    s: DVec3,
}

fn to_d3(v: [f32; 3]) -> DVec3 {
    DVec3::new(f64::from(v[0]), f64::from(v[1]), f64::from(v[2]))
}

/// World positions of every glTF mesh at animation key `key`, computed from the glTF alone:
/// base positions + Σ weight·target (sparse targets included), then the node hierarchy with
/// the animated rotation/translation/scale. Returns per glTF mesh index: (positions, indices,
/// the node used).
fn gltf_world_at(bytes: &[u8], key: usize) -> Vec<Option<(Vec<DVec3>, Vec<u32>)>> {
    // Without the crate's validation: it rejects accessors with neither a bufferView nor a
    // sparse part, which glTF 2.0 defines as all zeros (morph targets of intervals that move
    // nothing); the Khronos validator accepts them.
    let gltf = gltf::Gltf::from_slice_without_validation(bytes).expect("glb parses");
    let blob = gltf.blob.clone().unwrap_or_default();
    let doc = gltf.document;
    let get = |_b: gltf::Buffer<'_>| Some(blob.as_slice());
    let mut trs: Vec<Trs> = doc
        .nodes()
        .map(|n| {
            let (t, r, s) = n.transform().decomposed();
            Trs {
                t: to_d3(t),
                r: DQuat::from_xyzw(
                    f64::from(r[0]),
                    f64::from(r[1]),
                    f64::from(r[2]),
                    f64::from(r[3]),
                ),
                s: to_d3(s),
            }
        })
        .collect();
    let mut weights: Vec<Option<Vec<f64>>> = vec![None; doc.nodes().len()];
    for anim in doc.animations() {
        for ch in anim.channels() {
            let node = ch.target().node().index();
            let r = ch.reader(get);
            let times: Vec<f32> = r.read_inputs().unwrap().collect();
            assert!(key < times.len());
            use gltf::animation::util::ReadOutputs;
            match r.read_outputs().unwrap() {
                ReadOutputs::Translations(mut it) => trs[node].t = to_d3(it.nth(key).unwrap()),
                ReadOutputs::Scales(mut it) => trs[node].s = to_d3(it.nth(key).unwrap()),
                ReadOutputs::Rotations(it) => {
                    let q = it.into_f32().nth(key).unwrap();
                    trs[node].r = DQuat::from_xyzw(
                        f64::from(q[0]),
                        f64::from(q[1]),
                        f64::from(q[2]),
                        f64::from(q[3]),
                    );
                }
                ReadOutputs::MorphTargetWeights(it) => {
                    let all: Vec<f32> = it.into_f32().collect();
                    let n = all.len() / times.len();
                    weights[node] = Some(
                        all[key * n..(key + 1) * n]
                            .iter()
                            .map(|&w| f64::from(w))
                            .collect(),
                    );
                }
            }
        }
    }
    // World matrices from the roots down.
    let mut world = vec![DMat4::IDENTITY; doc.nodes().len()];
    let mut stack: Vec<(gltf::Node<'_>, DMat4)> = doc
        .default_scene()
        .unwrap()
        .nodes()
        .map(|n| (n, DMat4::IDENTITY))
        .collect();
    while let Some((n, parent)) = stack.pop() {
        let t = &trs[n.index()];
        let m = parent * DMat4::from_scale_rotation_translation(t.s, t.r, t.t);
        world[n.index()] = m;
        stack.extend(n.children().map(|c| (c, m)));
    }
    let mut out = vec![None; doc.meshes().len()];
    for node in doc.nodes() {
        let Some(mesh) = node.mesh() else { continue };
        if out[mesh.index()].is_some() {
            continue;
        }
        let Some(prim) = mesh.primitives().next() else {
            continue;
        };
        let r = prim.reader(get);
        let mut pos: Vec<DVec3> = r.read_positions().unwrap().map(to_d3).collect();
        let w = weights[node.index()]
            .clone()
            .or_else(|| {
                mesh.weights()
                    .map(|w| w.iter().map(|&x| f64::from(x)).collect())
            })
            .unwrap_or_default();
        for (k, (tp, _, _)) in r.read_morph_targets().enumerate() {
            let wk = w.get(k).copied().unwrap_or(0.0);
            if wk == 0.0 {
                continue;
            }
            // No data at all: an all-zero target.
            let Some(tp) = tp else { continue };
            for (p, d) in pos.iter_mut().zip(tp) {
                *p += wk * to_d3(d);
            }
        }
        let m = world[node.index()];
        let pos = pos.into_iter().map(|p| m.transform_point3(p)).collect();
        let idx: Vec<u32> = r.read_indices().unwrap().into_u32().collect();
        out[mesh.index()] = Some((pos, idx));
    }
    out
}

/// The glTF, evaluated on its own, matches the evaluator at every `step`-th frame.
fn check_glb_matches_evaluator(m: &Model, name: &str, glb: &Path, step: usize) {
    let bytes = std::fs::read(glb).unwrap();
    let ev = Evaluator::new(&m.tables);
    let (_, frames) = stream(name);
    let tol = 1e-5 * model_size(&m.scene);
    let mut worst = 0.0f64;
    let mut compared = 0usize;
    for key in (0..frames.len()).step_by(step) {
        let posed = fdt_render::pose::world_positions(&fdt_render::pose::posed_scene(
            &m.scene,
            &ev,
            &frames[key],
        ));
        let from_gltf = gltf_world_at(&bytes, key);
        for (mi, pos) in posed.iter().enumerate() {
            let Some(Some((gpos, gidx))) = from_gltf.get(mi) else {
                continue;
            };
            // The writer emits the triangles in this order, one glTF index per corner.
            let tris = fdt_render::pose::mesh_triangles(&m.scene, MeshId(mi as u32));
            assert_eq!(
                gidx.len(),
                3 * tris.len(),
                "{name}: mesh {mi} triangle count"
            );
            for (j, &g) in gidx.iter().enumerate() {
                let src = tris[j / 3][j % 3] as usize;
                let d = gpos[g as usize].distance(pos[src]);
                worst = worst.max(d);
                compared += 1;
            }
        }
    }
    assert!(compared > 0);
    assert!(
        worst <= tol,
        "{name}: glTF and evaluator differ by {worst} (tolerance {tol})"
    );
    eprintln!(
        "{name}: {compared} corners compared, worst difference {worst:e} (tolerance {tol:e})"
    );
}

fn check_model_glbs(m: &Model, step: usize) {
    let tmp = tempfile::tempdir().unwrap();
    let mut files = Vec::new();
    for s in STREAMS {
        let glb = play_glb(m, s, tmp.path());
        check_glb_matches_evaluator(m, s, &glb, step);
        files.push(glb);
    }
    if let Some(report) = fdt_testkit::validators::gltf_validator(&files, "the glTF validator") {
        report.assert_valid(&files);
    }
}

#[test]
fn small_head_glb_is_valid_and_matches_the_evaluator() {
    check_model_glbs(small(), 1);
}

#[test]
fn reference_head_glb_is_valid_and_matches_the_evaluator() {
    check_model_glbs(reference(), 9);
}

#[test]
fn mediapipe_face_glb_is_valid_and_matches_the_evaluator() {
    check_model_glbs(mediapipe(), 9);
}

#[test]
fn obj_frames_are_written_one_per_frame() {
    let m = small();
    let tmp = tempfile::tempdir().unwrap();
    let out = tmp.path().join("frames");
    Command::cargo_bin("fdt-build")
        .unwrap()
        .arg("play")
        .arg(&m.wrl)
        .arg(&m.toml)
        .arg("--fap")
        .arg(repo().join("tests/fap/xface/fear.fap"))
        .arg("-o")
        .arg(&out)
        .assert()
        .success();
    let mut names: Vec<String> = std::fs::read_dir(&out)
        .unwrap()
        .map(|e| e.unwrap().file_name().to_string_lossy().into_owned())
        .collect();
    names.sort();
    assert_eq!(names.len(), 107);
    assert_eq!(names[0], "frame_0000.obj");
    // Frame 50: every vertex of every mesh, finite, and the OBJ front end reads it.
    let text = std::fs::read_to_string(out.join("frame_0050.obj")).unwrap();
    let v: Vec<&str> = text.lines().filter(|l| l.starts_with("v ")).collect();
    let expect: usize = m.scene.meshes.iter().map(|m| m.positions.len()).sum();
    assert_eq!(v.len(), expect);
    assert!(v.iter().all(|l| {
        l.split(' ')
            .skip(1)
            .all(|x| x.parse::<f64>().is_ok_and(f64::is_finite))
    }));
    let mut sources = fdt_diag::SourceMap::new();
    fdt_scene::obj::read(&out.join("frame_0050.obj"), &mut sources).expect("OBJ reads");
}

#[test]
fn a_broken_stream_is_reported_with_its_location() {
    let m = small();
    let tmp = tempfile::tempdir().unwrap();
    let fap = tmp.path().join("broken.fap");
    std::fs::write(&fap, "2.1 broken 25 1\n0 0 1\n0 5\n").unwrap();
    let out = Command::cargo_bin("fdt-build")
        .unwrap()
        .arg("play")
        .arg(&m.wrl)
        .arg(&m.toml)
        .arg("--fap")
        .arg(&fap)
        .arg("-o")
        .arg(tmp.path().join("x.glb"))
        .assert()
        .failure()
        .code(1);
    let err = String::from_utf8_lossy(&out.get_output().stderr).into_owned();
    assert!(err.contains("broken.fap:2:6"), "{err}");
    assert!(err.contains("a mask line needs 68 values"), "{err}");
    assert!(!tmp.path().join("x.glb").exists());
}

#[test]
fn render_draws_neutral_expressions_visemes_and_a_montage() {
    let m = small();
    let tmp = tempfile::tempdir().unwrap();
    Command::cargo_bin("fdt-build")
        .unwrap()
        .arg("render")
        .arg(&m.wrl)
        .arg(&m.toml)
        .arg("-o")
        .arg(tmp.path())
        .arg("--size")
        .arg("64")
        .assert()
        .success();
    let mut pngs: Vec<String> = std::fs::read_dir(tmp.path())
        .unwrap()
        .map(|e| e.unwrap().file_name().to_string_lossy().into_owned())
        .collect();
    pngs.sort();
    assert_eq!(pngs.len(), 1 + 6 + 14 + 1, "{pngs:?}");
    for f in [
        "neutral.png",
        "expression-1-joy.png",
        "viseme-14-u.png",
        "montage.png",
    ] {
        let bytes = std::fs::read(tmp.path().join(f)).unwrap();
        assert!(bytes.starts_with(b"\x89PNG\r\n\x1a\n"), "{f}");
    }
    // Full-intensity joy differs from the neutral face.
    assert_ne!(
        std::fs::read(tmp.path().join("neutral.png")).unwrap(),
        std::fs::read(tmp.path().join("expression-1-joy.png")).unwrap()
    );
}
