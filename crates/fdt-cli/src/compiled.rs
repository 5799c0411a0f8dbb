//! Compiled models as inputs: the tables fdt-build wrote, with the scene they animate.
//!
//! `play` and `render` take, besides a model with its semantics (compiled on the spot):
//!
//! * an MPEG-4 face scene written by fdt-build (`.wrl`, `.bt`, VRML97 with PROTOs): the scene
//!   and the tables in one file;
//! * a glTF written by fdt-build (`.glb`, `.gltf`): the scene's nodes and meshes, the tables
//!   as its morph targets and extras;
//! * a `.fdt` with the scene it was compiled for (the input model, or the scene fdt-build
//!   wrote). A `.fdt` holds tables only; its `NVTX` section lets the scene be checked against
//!   the vertex counts the tables were built for, and its `PIVT` section lists the pivot
//!   Transforms the compiler inserted, which are inserted into an input scene the same way.
//!
//! Whatever the source, every target the tables name must be in the scene: a mesh by its label
//! and a Transform by its name. A mismatch is an input error that says which file to give.

use std::collections::BTreeSet;
use std::path::Path;

use fdt_build::{Failure, Session};
use fdt_diag::Diagnostic;
use fdt_formats::Format;
use fdt_model::pivot::PivotTransform;
use fdt_scene::{NodeKind, Scene};
use fdt_table::{FaceDefTables, FdtFile};

/// A compiled model ready to animate.
#[derive(Debug, Clone)]
pub struct CompiledModel {
    /// The model's name (from the file; else the file's stem).
    pub name: String,
    /// The scene, pivot Transforms included.
    pub scene: Scene,
    /// The tables; every target is in `scene`.
    pub tables: FaceDefTables,
    /// Per mesh of `scene`, the triangles that close the mouth and the eyes (their corners
    /// sorted), where the model's feature points say where those are: only for a model compiled
    /// here from its semantics.
    pub closing: Option<Vec<BTreeSet<[u32; 3]>>>,
}

/// Whether `path` holds a `.fdt` (by its magic bytes, else its extension).
pub fn is_fdt(path: &Path) -> bool {
    let mut head = [0u8; 8];
    let read = std::fs::File::open(path).and_then(|mut f| {
        use std::io::Read;
        f.read_exact(&mut head)
    });
    match read {
        Ok(()) => head == fdt_table::format::MAGIC,
        Err(_) => Format::from_path(path) == Some(Format::Fdt),
    }
}

/// The model named on a command line (`play`, `render`): `model` with its semantics `second`
/// compiled now (on `threads` workers); a `.fdt` `model` with its scene `second`; or a compiled
/// scene `model` alone.
pub fn load_any(
    session: &mut Session,
    model: &Path,
    second: Option<&Path>,
    threads: Option<usize>,
) -> Result<CompiledModel, Failure> {
    match second {
        Some(scene) if is_fdt(model) => load_fdt_with_scene(session, model, scene),
        Some(semantics) => {
            let face = fdt_build::load_model(session, model, semantics)?;
            let opts = fdt_build::CompileOptions {
                threads,
                // Playing and drawing read the tables alone.
                provenance: false,
                ..fdt_build::CompileOptions::default()
            };
            let compiled = fdt_build::compile(&face, &opts);
            let scene = fdt_build::output_scene(&face, &compiled)?;
            let closing = closing_triangles(&face);
            Ok(CompiledModel {
                name: face.name,
                scene,
                tables: compiled.tables,
                closing: Some(closing),
            })
        }
        None => load_compiled(session, model),
    }
}

/// Loads a compiled scene: an MPEG-4 face scene or a glTF written by fdt-build.
pub fn load_compiled(session: &mut Session, path: &Path) -> Result<CompiledModel, Failure> {
    let bytes = read(path)?;
    session.inputs.push(path.to_path_buf());
    let stem = stem(path);
    match classify(path, &bytes) {
        Held::FaceScene => {
            let (name, scene, tables) = mpeg4_scene(session, path, bytes)?;
            finish(session, path, name.unwrap_or(stem), scene, tables)
        }
        held @ (Held::WrittenGltf { .. } | Held::Gltf) => {
            let tables = fdt_formats::gltf_tables::read_tables_by_written_vertex(&bytes).map_err(|e| {
                invalid(
                    session,
                    format!("{}: {e}", path.display()),
                    "give a glTF that fdt-build wrote (`fdt-build MODEL SEMANTICS -o model.glb`)",
                )
            })?;
            let scene = fdt_build::load_scene(session, path)?;
            let name = match held {
                Held::WrittenGltf { name: Some(n) } => n,
                _ => stem,
            };
            finish(session, path, name, scene, tables)
        }
        Held::Fdt => Err(invalid(
            session,
            format!(
                "{} holds tables only, not the face they move",
                path.display()
            ),
            "give the scene too: `fdt-build play MODEL.fdt SCENE --fap …` (SCENE: the model the \
             tables were compiled from, or the .wrl fdt-build wrote)",
        )),
        Held::Json => Err(invalid(
            session,
            format!(
                "{} is fdt-build's JSON, which has no geometry",
                path.display()
            ),
            "play the .wrl, .glb or .fdt of the model instead",
        )),
        Held::Other => Err(invalid(
            session,
            format!("{} is not a compiled model", path.display()),
            "give its semantics to compile it first (`fdt-build play MODEL SEMANTICS --fap …`), \
             or a .fdt, .wrl, .bt, .glb or .gltf written by fdt-build",
        )),
    }
}

/// Loads a `.fdt` and the scene it animates (an input scene or a compiled MPEG-4 scene).
pub fn load_fdt_with_scene(
    session: &mut Session,
    fdt: &Path,
    scene_path: &Path,
) -> Result<CompiledModel, Failure> {
    let bytes = read(fdt)?;
    session.inputs.push(fdt.to_path_buf());
    let file = fdt_table::read_fdt(&bytes).map_err(|e| {
        invalid(
            session,
            format!("{}: {e}", fdt.display()),
            "rebuild the .fdt with fdt-build",
        )
    })?;
    let scene_bytes = read(scene_path)?;
    let mut scene = match classify(scene_path, &scene_bytes) {
        Held::FaceScene => {
            session.inputs.push(scene_path.to_path_buf());
            mpeg4_scene(session, scene_path, scene_bytes)?.1
        }
        // Its vertices are the written copies, not the input's: the .fdt's indices would miss.
        Held::WrittenGltf { .. } => {
            return Err(invalid(
                session,
                format!(
                    "{} is a glTF written by fdt-build, which numbers the vertices its own way",
                    scene_path.display()
                ),
                "give the input model, or play the glTF alone (it holds its own tables)",
            ));
        }
        _ => fdt_build::load_scene(session, scene_path)?,
    };
    check_vertex_counts(session, &file, &scene, fdt, scene_path)?;
    insert_listed_pivots(session, &file, &mut scene, fdt, scene_path)?;
    let FdtFile {
        model_name, tables, ..
    } = file;
    finish(session, scene_path, model_name, scene, tables)
}

/// What a file holds, by its content (else its extension).
enum Held {
    /// An MPEG-4 face scene (VRML or BIFS-text whose `FDP` has a scene graph), not a plain
    /// VRML97 model.
    FaceScene,
    /// A glTF that fdt-build wrote (its `asset.generator`), with the default scene's name.
    WrittenGltf { name: Option<String> },
    /// Another glTF.
    Gltf,
    /// A `.fdt`.
    Fdt,
    /// fdt-build's JSON.
    Json,
    /// Anything else: an input model.
    Other,
}

fn classify(path: &Path, bytes: &[u8]) -> Held {
    match fdt_formats::inspect::sniff(path, bytes) {
        Some(Format::Wrl | Format::Bt | Format::Vrml97)
            if bytes.windows(14).any(|w| w == b"faceSceneGraph") =>
        {
            Held::FaceScene
        }
        Some(Format::Glb | Format::Gltf) => match fdt_formats::gltf_tables::written_by(bytes) {
            Some((Some(generator), name)) if generator.starts_with("fdt-build") => {
                Held::WrittenGltf { name }
            }
            _ => Held::Gltf,
        },
        Some(Format::Fdt) => Held::Fdt,
        Some(Format::Json) => Held::Json,
        _ => Held::Other,
    }
}

fn read(path: &Path) -> Result<Vec<u8>, Failure> {
    std::fs::read(path).map_err(|e| Failure::Io(format!("cannot read {}: {e}", path.display())))
}

fn stem(path: &Path) -> String {
    path.file_stem()
        .map_or_else(|| "model".to_string(), |s| s.to_string_lossy().into_owned())
}

/// Records an error without a source position and returns [`Failure::Invalid`].
fn invalid(session: &mut Session, message: String, help: &str) -> Failure {
    session
        .diagnostics
        .push(Diagnostic::error(message).with_help(help));
    Failure::Invalid
}

/// The name, scene and tables of an MPEG-4 face scene.
fn mpeg4_scene(
    session: &mut Session,
    path: &Path,
    bytes: Vec<u8>,
) -> Result<(Option<String>, Scene, FaceDefTables), Failure> {
    let text = String::from_utf8(bytes).map_err(|e| {
        invalid(
            session,
            format!(
                "{} is not UTF-8 (byte {})",
                path.display(),
                e.utf8_error().valid_up_to()
            ),
            "give the file as fdt-build wrote it",
        )
    })?;
    let name = fdt_formats::mpeg4_vrml::model_name(&text);
    let file = session
        .sources
        .add(path.display().to_string(), text.clone());
    match fdt_formats::mpeg4_vrml::read_document(&text, file, &session.sources) {
        Ok(doc) => {
            session.diagnostics.extend(doc.diagnostics);
            Ok((name, doc.scene, doc.tables))
        }
        Err(ds) => {
            session.diagnostics.extend(ds);
            Err(Failure::Invalid)
        }
    }
}

/// The `.fdt`'s vertex counts against the scene's meshes.
fn check_vertex_counts(
    session: &mut Session,
    file: &FdtFile,
    scene: &Scene,
    fdt: &Path,
    scene_path: &Path,
) -> Result<(), Failure> {
    for (target, count) in &file.vertex_counts {
        let Some(id) = scene.find_mesh_by_label(target) else {
            continue; // reported with the other missing targets
        };
        let have = scene.mesh(id).positions.len();
        if have != *count as usize {
            return Err(invalid(
                session,
                format!(
                    "mesh `{target}` of {} has {have} vertices, but {} was compiled for {count}",
                    scene_path.display(),
                    fdt.display()
                ),
                "give the scene the tables were compiled from, or compile them again for this one",
            ));
        }
    }
    Ok(())
}

/// Inserts the pivots a `.fdt` lists that the scene lacks (an input scene lacks them all; a
/// scene fdt-build wrote has them).
fn insert_listed_pivots(
    session: &mut Session,
    file: &FdtFile,
    scene: &mut Scene,
    fdt: &Path,
    scene_path: &Path,
) -> Result<(), Failure> {
    for p in &file.pivots {
        if scene.find_node(&p.name).is_some() {
            continue;
        }
        let mut wraps = Vec::with_capacity(p.wraps.len());
        for w in &p.wraps {
            match scene.find_node(w) {
                Some(id) => wraps.push(id),
                None => {
                    return Err(invalid(
                        session,
                        format!(
                            "{} has no node `{w}`, which pivot `{}` of {} wraps",
                            scene_path.display(),
                            p.name,
                            fdt.display()
                        ),
                        "give the scene the tables were compiled from",
                    ));
                }
            }
        }
        let pivot = PivotTransform {
            name: p.name.clone(),
            center: glam::DVec3::from_array(p.center),
            wraps,
            reason: format!("listed in {}", fdt.display()),
        };
        if let Err(e) = fdt_model::pivot::insert_pivots(scene, &[pivot]) {
            return Err(invalid(
                session,
                format!("{}: {e}", scene_path.display()),
                "give the scene the tables were compiled from",
            ));
        }
    }
    Ok(())
}

/// Checks that every target of the tables is in the scene.
fn finish(
    session: &mut Session,
    scene_path: &Path,
    name: String,
    scene: Scene,
    tables: FaceDefTables,
) -> Result<CompiledModel, Failure> {
    let mut missing: Vec<String> = Vec::new();
    for t in &tables.tables {
        for m in &t.meshes {
            let ok = scene.find_mesh_by_label(&m.target).is_some_and(|id| {
                let n = scene.mesh(id).positions.len();
                m.indices.iter().all(|&i| (i as usize) < n)
            });
            if !ok && !missing.contains(&m.target) {
                missing.push(m.target.clone());
            }
        }
        for x in &t.transforms {
            let ok = scene
                .find_node(&x.target)
                .is_some_and(|id| matches!(scene.node(id).kind, NodeKind::Transform(_)));
            if !ok && !missing.contains(&x.target) {
                missing.push(x.target.clone());
            }
        }
    }
    if !missing.is_empty() {
        let list: Vec<String> = missing.iter().map(|m| format!("`{m}`")).collect();
        return Err(invalid(
            session,
            format!(
                "the tables move {} that {} lacks (or that has fewer vertices than they index)",
                list.join(", "),
                scene_path.display()
            ),
            "give the scene the tables were compiled from",
        ));
    }
    Ok(CompiledModel {
        name,
        scene,
        tables,
        closing: None,
    })
}

/// The triangles that close the mouth and the eyes of each mesh of `face`'s scene (corners
/// sorted; `fdt_model::opening`): the pivot Transforms of the output scene add nodes, not
/// meshes, so the meshes are the same.
fn closing_triangles(face: &fdt_semantics::FaceModel) -> Vec<BTreeSet<[u32; 3]>> {
    let ctx = fdt_model::Context::new(face);
    (0..face.scene.meshes.len())
        .map(|i| {
            let id = fdt_scene::MeshId(i as u32);
            let Some(g) = ctx.mesh(id) else {
                return BTreeSet::new();
            };
            ctx.openings(id)
                .iter()
                .filter_map(|&t| g.triangles.get(t as usize))
                .map(|t| {
                    let mut k = *t;
                    k.sort_unstable();
                    k
                })
                .collect()
        })
        .collect()
}
