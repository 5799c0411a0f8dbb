//! `fdt-build play`: plays a `.fap` stream on a compiled model.
//!
//! Output by the extension of `-o`: `.glb`/`.gltf` is the glTF of the model (written by
//! [`fdt_formats::gltf_out`]) with one animation added; anything else is a directory with one
//! OBJ per frame. `--png DIR` also draws every frame and a contact sheet.
//!
//! The animation reproduces the piecewise-linear tables exactly at every frame: the writer
//! gives each FaceDefMesh interval `k` a morph target holding `(I_{k+1} − I_k)·D_k`, and the
//! weight of that target at FAP value `F` is the signed fraction of interval `k` that the path
//! from 0 to `F` covers ([`fdt_formats::gltf_out::interval_weights`]): 1 (−1 on the negative
//! side) for intervals passed, the covered fraction for the interval holding `F`, 0 beyond, and
//! unclamped for the outer intervals so that extrapolation past the first or last border is
//! reproduced too. `Σ_k w_k·(I_{k+1} − I_k)·D_k` is then the decode rule's integral of the
//! piecewise-constant velocity from 0 to `F`. FAPs 1 and 2 drive the targets of each viseme and
//! expression with the amplitudes of [`fdt_table::FapValues::amplitude`]. Transforms driven by
//! FaceDefTransforms get rotation, translation and scale channels. Keys sit at `frame / fps`;
//! between keys glTF interpolates linearly.

use std::collections::{BTreeMap, BTreeSet, VecDeque};
use std::fmt::Write as _;
use std::path::{Path, PathBuf};

use clap::Args;
use fdt_build::{Failure, Session};
use fdt_formats::gltf_out::{interval_weights, target_name};
use fdt_scene::{MeshId, NodeKind, Scene};
use fdt_table::{Evaluator, FaceDefTables, FapValues, TransformState};

use serde_json::{Value, json};

/// Arguments of `fdt-build play`.
///
/// Three ways to name the model: `MODEL SEMANTICS` compiles it first; a compiled scene alone
/// (the `.wrl`, `.bt`, `.glb` or `.gltf` fdt-build wrote) plays the tables it holds; `TABLES.fdt
/// SCENE` plays a `.fdt` on the scene it was compiled for (the input model or a compiled scene).
#[derive(Args, Debug)]
pub struct PlayArgs {
    /// The face model (.wrl, .wrl.gz, .wrz, .obj, .gltf, .glb), a compiled scene, or a .fdt.
    pub model: PathBuf,
    /// The semantics file (semantics.toml) of a model to compile; with a .fdt, the scene it
    /// animates; none with a compiled scene.
    #[arg(value_name = "SEMANTICS|SCENE")]
    pub second: Option<PathBuf>,
    /// The FAP stream (.fap, MPEG-4 ASCII).
    #[arg(long)]
    pub fap: PathBuf,
    /// Output: an animated `.glb` or `.gltf`, else a directory of per-frame OBJ files.
    #[arg(short, long)]
    pub output: PathBuf,
    /// Also draw every frame into this directory as PNG, with a contact sheet.
    #[arg(long)]
    pub png: Option<PathBuf>,
    /// Picture height in pixels for --png.
    #[arg(long, default_value_t = 256)]
    pub size: u32,
    /// Worker threads for modelling (default: all cores).
    #[arg(short = 'j', long)]
    pub threads: Option<usize>,
    /// Print nothing but errors.
    #[arg(short, long)]
    pub quiet: bool,
    /// Also say, for every frame that turns a triangle over, which FAPs do it: each sent
    /// alone, the count without each (those it needs and those countering it), and the needed
    /// ones together (to standard output).
    #[arg(long)]
    pub explain_folds: bool,
}

/// Runs `play`; returns the exit code.
pub fn run(a: &PlayArgs) -> i32 {
    let mut session = Session::new();
    match play(&mut session, a) {
        Ok(summary) => {
            print_diagnostics(&session, a.quiet);
            if !a.quiet {
                eprintln!("{summary}");
            }
            0
        }
        Err(f) => {
            print_diagnostics(&session, a.quiet);
            match &f {
                Failure::Io(m) | Failure::Output(m) => eprintln!("error: {m}"),
                Failure::Invalid => {
                    let n = session.diagnostics.error_count();
                    eprintln!(
                        "error: the input has {n} error{}; nothing played",
                        if n == 1 { "" } else { "s" }
                    );
                }
            }
            f.exit_code()
        }
    }
}

fn print_diagnostics(session: &Session, quiet: bool) {
    for d in session.diagnostics.iter() {
        if quiet && !d.is_error() {
            continue;
        }
        eprint!("{}", session.sources.render(d));
    }
}

/// Reads and checks a FAP stream, registering it in the session's source map.
pub fn load_stream(session: &mut Session, path: &Path) -> Result<fdt_fap::FapStream, Failure> {
    match fdt_fap::load(path, &mut session.sources) {
        Ok((s, w)) => {
            session.diagnostics.extend(w);
            Ok(s)
        }
        Err(fdt_fap::LoadError::Io { path, message }) => Err(Failure::Io(format!(
            "cannot read {}: {message}",
            path.display()
        ))),
        Err(fdt_fap::LoadError::Invalid(e)) => {
            session.diagnostics.extend(e);
            Err(Failure::Invalid)
        }
    }
}

fn play(session: &mut Session, a: &PlayArgs) -> Result<String, Failure> {
    let stream = load_stream(session, &a.fap)?;
    let model = crate::compiled::load_any(session, &a.model, a.second.as_deref(), a.threads)?;
    let scene = model.scene;
    let tables = &model.tables;
    let ev = Evaluator::new(tables);
    let frames = stream.fap_values();
    let fps = stream.header.fps;

    let ext = a
        .output
        .extension()
        .and_then(|e| e.to_str())
        .map(str::to_ascii_lowercase);
    if let Some(parent) = a.output.parent().filter(|p| !p.as_os_str().is_empty()) {
        std::fs::create_dir_all(parent)
            .map_err(|e| Failure::Io(format!("cannot create {}: {e}", parent.display())))?;
    }
    let what = match ext.as_deref() {
        Some("glb") => {
            let bytes = animated_glb(&scene, tables, &ev, &frames, fps)?;
            fdt_build::write_atomic(&a.output, &bytes)
                .map_err(|e| Failure::Io(format!("cannot write {}: {e}", a.output.display())))?;
            format!("{} ({} bytes)", a.output.display(), bytes.len())
        }
        Some("gltf") => {
            let bytes = animated_glb(&scene, tables, &ev, &frames, fps)?;
            let text = glb_to_gltf(&bytes)?;
            fdt_build::write_atomic(&a.output, text.as_bytes())
                .map_err(|e| Failure::Io(format!("cannot write {}: {e}", a.output.display())))?;
            format!("{} ({} bytes)", a.output.display(), text.len())
        }
        _ => {
            write_obj_frames(&scene, &ev, &frames, &a.output)?;
            format!("{} frames as OBJ in {}", frames.len(), a.output.display())
        }
    };
    let counter = crate::fold_explain::FoldCounter::new(&scene, &ev);
    let (flips, closing) = count_flips(&counter, &frames, model.closing.as_deref());
    if a.explain_folds {
        let folds = counter.explain_all(&frames);
        let text = crate::fold_explain::render(&folds, fps, |m| scene.mesh_label(m));
        crate::stdout_all(text.as_bytes())
            .map_err(|e| Failure::Io(format!("cannot write to standard output: {e}")))?;
    }
    if let Some(dir) = &a.png {
        // The header's name is often a path on the machine that wrote the stream.
        let file = a
            .fap
            .file_name()
            .map_or_else(String::new, |f| f.to_string_lossy().into_owned());
        let title = format!("{}: {file}", model.name);
        crate::render_cmd::write_frame_pngs(&scene, &ev, &frames, &title, dir, a.size)?;
    }
    // Every triangle counts; where the model says which triangles close the mouth and the
    // eyes (they are visible geometry, but no skin), the split is given too.
    let split = match closing {
        Some(c) => format!(" ({c} of them in triangles that close the mouth or the eyes)"),
        None => String::new(),
    };
    Ok(format!(
        "played {} frames at {fps} fps on {}: wrote {what}; {flips} triangle flips{split}",
        frames.len(),
        model.name,
    ))
}

/// Triangle flips over all frames and meshes (face normals against the neutral face), and
/// with `closing` (per mesh, the triangles that close an opening, corners sorted) how many of
/// them are those triangles'.
fn count_flips(
    counter: &crate::fold_explain::FoldCounter,
    frames: &[FapValues],
    closing: Option<&[BTreeSet<[u32; 3]>]>,
) -> (usize, Option<usize>) {
    let closes = |m: MeshId, t: &[u32; 3]| {
        let mut k = *t;
        k.sort_unstable();
        closing
            .and_then(|c| c.get(m.0 as usize))
            .is_some_and(|c| c.contains(&k))
    };
    let (mut all, mut of_closing) = (0, 0);
    for f in frames {
        for (m, t) in counter.turned(f) {
            all += 1;
            of_closing += usize::from(closes(m, &t));
        }
    }
    (all, closing.map(|_| of_closing))
}

/// One OBJ per frame (`frame_0000.obj`, …) with every mesh posed, in world coordinates.
fn write_obj_frames(
    scene: &Scene,
    ev: &Evaluator,
    frames: &[FapValues],
    dir: &Path,
) -> Result<(), Failure> {
    std::fs::create_dir_all(dir)
        .map_err(|e| Failure::Io(format!("cannot create {}: {e}", dir.display())))?;
    let tris: Vec<Vec<[u32; 3]>> = (0..scene.meshes.len())
        .map(|i| fdt_render::pose::mesh_triangles(scene, MeshId(i as u32)))
        .collect();
    for (i, f) in frames.iter().enumerate() {
        let posed = fdt_render::pose::posed_scene(scene, ev, f);
        let mut out = format!("# fdt-build play: frame {i}\n");
        let mut base = 1usize;
        for (m, pos) in fdt_render::pose::world_positions(&posed).iter().enumerate() {
            let label = scene.mesh_label(MeshId(m as u32));
            let _ = writeln!(out, "o {}", label.replace(char::is_whitespace, "_"));
            for p in pos {
                let _ = writeln!(out, "v {} {} {}", p.x, p.y, p.z);
            }
            for t in &tris[m] {
                let _ = writeln!(
                    out,
                    "f {} {} {}",
                    base + t[0] as usize,
                    base + t[1] as usize,
                    base + t[2] as usize
                );
            }
            base += pos.len();
        }
        let path = dir.join(format!("frame_{i:04}.obj"));
        fdt_build::write_atomic(&path, out.as_bytes())
            .map_err(|e| Failure::Io(format!("cannot write {}: {e}", path.display())))?;
    }
    Ok(())
}

/// Splits a GLB into its JSON document and binary chunk.
fn split_glb(glb: &[u8]) -> Result<(Value, Vec<u8>), Failure> {
    let bad = |m: &str| Failure::Output(format!("the glTF writer's output is not a GLB: {m}"));
    let u32_at = |o: usize| -> Option<usize> {
        Some(u32::from_le_bytes(glb.get(o..o + 4)?.try_into().ok()?) as usize)
    };
    if glb.get(..4) != Some(b"glTF") {
        return Err(bad("no magic"));
    }
    let jlen = u32_at(12).ok_or_else(|| bad("short header"))?;
    let js = glb
        .get(20..20 + jlen)
        .ok_or_else(|| bad("short JSON chunk"))?;
    let doc: Value = serde_json::from_slice(js).map_err(|e| bad(&e.to_string()))?;
    let bin = match u32_at(20 + jlen) {
        Some(blen) => glb
            .get(28 + jlen..28 + jlen + blen)
            .ok_or_else(|| bad("short BIN chunk"))?
            .to_vec(),
        None => Vec::new(),
    };
    Ok((doc, bin))
}

fn join_glb(doc: &Value, bin: &[u8]) -> Result<Vec<u8>, Failure> {
    let js = serde_json::to_vec(doc).map_err(|e| Failure::Output(e.to_string()))?;
    fdt_formats::gltf_out::glb_container(js, bin.to_vec())
        .map_err(|_| Failure::Output("the animated glTF is larger than 4 GiB".into()))
}

/// A `.gltf` document with the GLB's buffer embedded as a base64 `data:` URI.
fn glb_to_gltf(glb: &[u8]) -> Result<String, Failure> {
    let (mut doc, bin) = split_glb(glb)?;
    if let Some(b) = doc.get_mut("buffers").and_then(|b| b.get_mut(0)) {
        b["uri"] = Value::String(format!(
            "data:application/octet-stream;base64,{}",
            base64(&bin)
        ));
    }
    let mut s = serde_json::to_string_pretty(&doc).map_err(|e| Failure::Output(e.to_string()))?;
    s.push('\n');
    Ok(s)
}

fn base64(data: &[u8]) -> String {
    use base64::Engine as _;
    base64::engine::general_purpose::STANDARD.encode(data)
}

/// Appends buffer views and accessors for animation data to a glTF document.
struct Appender<'a> {
    doc: &'a mut Value,
    bin: &'a mut Vec<u8>,
}

impl Appender<'_> {
    fn push(&mut self, key: &str, v: Value) -> usize {
        if !self.doc[key].is_array() {
            self.doc[key] = json!([]);
        }
        let arr = self.doc[key].as_array_mut().expect("made an array above");
        arr.push(v);
        arr.len() - 1
    }

    /// An f32 accessor of `count` elements of `ty` (SCALAR, VEC3, VEC4) with `data`.
    fn floats(&mut self, data: &[f32], ty: &str, count: usize, min_max: bool) -> usize {
        while !self.bin.len().is_multiple_of(4) {
            self.bin.push(0);
        }
        let offset = self.bin.len();
        for x in data {
            self.bin.extend_from_slice(&x.to_le_bytes());
        }
        let view = self.push(
            "bufferViews",
            json!({ "buffer": 0, "byteOffset": offset, "byteLength": data.len() * 4 }),
        );
        let mut acc =
            json!({ "bufferView": view, "componentType": 5126, "count": count, "type": ty });
        if min_max {
            let lo = data.iter().copied().fold(f32::INFINITY, f32::min);
            let hi = data.iter().copied().fold(f32::NEG_INFINITY, f32::max);
            acc["min"] = json!([lo]);
            acc["max"] = json!([hi]);
        }
        self.push("accessors", acc)
    }
}

/// Where a morph target's weight comes from: table `(fap, select)` and its interval `k`.
#[derive(Debug, Clone)]
struct TargetSource {
    fap: u8,
    select: u8,
    borders: Vec<i32>,
    k: usize,
}

/// Morph targets of mesh `label`, by the writer's target names, in table order.
fn target_sources(tables: &FaceDefTables, label: &str) -> BTreeMap<String, VecDeque<TargetSource>> {
    let mut out: BTreeMap<String, VecDeque<TargetSource>> = BTreeMap::new();
    for t in &tables.tables {
        for fm in t.meshes.iter().filter(|m| m.target == label) {
            for k in 0..fm.borders.len().saturating_sub(1) {
                let name = target_name(
                    t.fap_id,
                    t.high_level_select,
                    fm.borders[k],
                    fm.borders[k + 1],
                );
                out.entry(name).or_default().push_back(TargetSource {
                    fap: t.fap_id,
                    select: t.high_level_select,
                    borders: fm.borders.clone(),
                    k,
                });
            }
        }
    }
    out
}

/// The weight of one target in one frame.
fn weight(src: &TargetSource, faps: &FapValues) -> f64 {
    match faps.amplitude(src.fap, src.select) {
        Some(f) => interval_weights(&src.borders, f)
            .get(src.k)
            .copied()
            .unwrap_or(0.0),
        None => 0.0,
    }
}

fn quat_of(r: [f64; 4]) -> [f64; 4] {
    let len = (r[0] * r[0] + r[1] * r[1] + r[2] * r[2]).sqrt();
    if len <= f64::EPSILON || !len.is_finite() || !r[3].is_finite() {
        return [0.0, 0.0, 0.0, 1.0];
    }
    let (s, c) = (r[3] * 0.5).sin_cos();
    [r[0] / len * s, r[1] / len * s, r[2] / len * s, c]
}

/// The model's glTF with an animation of `frames` at `fps`.
pub fn animated_glb(
    scene: &Scene,
    tables: &FaceDefTables,
    ev: &Evaluator,
    frames: &[FapValues],
    fps: f64,
) -> Result<Vec<u8>, Failure> {
    let glb = fdt_formats::gltf_out::write_glb(scene, tables)
        .map_err(|e| Failure::Output(e.to_string()))?;
    if frames.is_empty() {
        return Ok(glb);
    }
    let (mut doc, mut bin) = split_glb(&glb)?;
    let nodes: Vec<Value> = doc["nodes"].as_array().cloned().unwrap_or_default();
    let meshes: Vec<Value> = doc["meshes"].as_array().cloned().unwrap_or_default();
    let mut ap = Appender {
        doc: &mut doc,
        bin: &mut bin,
    };
    let times: Vec<f32> = (0..frames.len()).map(|i| (i as f64 / fps) as f32).collect();
    let input = ap.floats(&times, "SCALAR", times.len(), true);
    let mut samplers = Vec::new();
    let mut channels = Vec::new();
    let mut add =
        |ap: &mut Appender<'_>, data: Vec<f32>, ty: &str, count: usize, node: usize, path: &str| {
            let output = ap.floats(&data, ty, count, false);
            samplers.push(json!({ "input": input, "output": output, "interpolation": "LINEAR" }));
            channels.push(
                json!({ "sampler": samplers.len() - 1, "target": { "node": node, "path": path } }),
            );
        };

    // Morph weights, per node that shows a mesh with targets.
    for (mi, mesh) in meshes.iter().enumerate() {
        let names: Vec<&str> = mesh["extras"]["targetNames"]
            .as_array()
            .map(|a| a.iter().filter_map(Value::as_str).collect())
            .unwrap_or_default();
        if names.is_empty() {
            continue;
        }
        let label = mesh["name"].as_str().unwrap_or_default();
        let mut by_name = target_sources(tables, label);
        let sources: Vec<Option<TargetSource>> = names
            .iter()
            .map(|n| by_name.get_mut(*n).and_then(VecDeque::pop_front))
            .collect();
        if sources.iter().any(Option::is_none) {
            return Err(Failure::Output(format!(
                "mesh `{label}`: the glTF has morph targets that match no table"
            )));
        }
        let mut data = Vec::with_capacity(frames.len() * names.len());
        for f in frames {
            for s in sources.iter().flatten() {
                data.push(weight(s, f) as f32);
            }
        }
        let users: Vec<usize> = nodes
            .iter()
            .enumerate()
            .filter(|(_, n)| n["mesh"].as_u64() == Some(mi as u64))
            .map(|(i, _)| i)
            .collect();
        for node in users {
            add(&mut ap, data.clone(), "SCALAR", data.len(), node, "weights");
        }
    }

    // Transforms driven by FaceDefTransforms.
    let node_index = |name: &str| nodes.iter().position(|n| n["name"].as_str() == Some(name));
    for name in ev.transform_targets() {
        let Some(id) = scene.find_node(name) else {
            continue;
        };
        let NodeKind::Transform(t) = &scene.node(id).kind else {
            continue;
        };
        let Some(gi) = node_index(name) else {
            continue;
        };
        let neutral = fdt_render::pose::neutral_state(t);
        let states: Vec<TransformState> = frames
            .iter()
            .map(|f| ev.transform_state(name, neutral, f))
            .collect();
        let node = &nodes[gi];
        let vec_or = |key: &str, d: [f64; 3]| -> [f64; 3] {
            let a = node[key].as_array();
            let g = |i: usize| a.and_then(|a| a.get(i)?.as_f64()).unwrap_or(d[i]);
            [g(0), g(1), g(2)]
        };
        let t0 = vec_or("translation", [0.0; 3]);
        if states.iter().any(|s| s.rotation != neutral.rotation) {
            let data: Vec<f32> = states
                .iter()
                .flat_map(|s| quat_of(s.rotation).map(|x| x as f32))
                .collect();
            add(&mut ap, data, "VEC4", frames.len(), gi, "rotation");
        }
        if states.iter().any(|s| s.translation != neutral.translation) {
            // The writer's node holds T + C; a FAP moves T.
            let data: Vec<f32> = states
                .iter()
                .flat_map(|s| {
                    [0, 1, 2].map(|c| (t0[c] + s.translation[c] - neutral.translation[c]) as f32)
                })
                .collect();
            add(&mut ap, data, "VEC3", frames.len(), gi, "translation");
        }
        if states.iter().any(|s| s.scale != neutral.scale) {
            // With a scale orientation the scale sits on the writer's inner node.
            let si = node_index(&format!("{name}.scaleOrientation")).unwrap_or(gi);
            let data: Vec<f32> = states
                .iter()
                .flat_map(|s| s.scale.map(|x| x as f32))
                .collect();
            add(&mut ap, data, "VEC3", frames.len(), si, "scale");
        }
    }
    if !channels.is_empty() {
        let len = ap.bin.len();
        ap.push(
            "animations",
            json!({ "name": "fap", "samplers": samplers, "channels": channels }),
        );
        if !ap.doc["buffers"].is_array() || ap.doc["buffers"].as_array().is_some_and(Vec::is_empty)
        {
            ap.doc["buffers"] = json!([{ "byteLength": 0 }]);
        }
        ap.doc["buffers"][0]["byteLength"] = json!(len.div_ceil(4) * 4);
    }
    join_glb(&doc, &bin)
}
