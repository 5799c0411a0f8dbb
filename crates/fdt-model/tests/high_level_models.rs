//! Visemes and expressions compiled on the shipped models: no triangle flips at full
//! intensity, and at full intensity every feature point moves as the sum of the low-level
//! FAPs at their amplitudes (each FAP's own FP by amplitude × FAPU along its direction).

use fdt_model::{CompileOptions, Compiled, compile};
use fdt_semantics::standard::standard;
use fdt_semantics::{FaceModel, FpSource};
use fdt_table::{FapTable, eval_mesh_table};
use glam::DVec3;
use std::collections::BTreeMap;
use std::path::PathBuf;

fn load(model: &str, semantics: &str) -> FaceModel {
    let root = PathBuf::from(env!("CARGO_MANIFEST_DIR")).join("../..");
    let mut sources = fdt_diag::SourceMap::new();
    let (scene, _) = fdt_scene::load::load(&root.join(model), &mut sources).unwrap();
    let (sem, _) = fdt_semantics::load_semantics(&root.join(semantics), &mut sources).unwrap();
    fdt_semantics::resolve(scene, &sem, &sources).unwrap().0
}

fn compiled(m: &FaceModel) -> Compiled {
    compile(m, &CompileOptions::default())
}

/// Offsets (local) per mesh label of the given tables at the given amplitudes.
fn offsets(m: &FaceModel, parts: &[(&FapTable, f64)]) -> BTreeMap<String, Vec<[f64; 3]>> {
    let mut out: BTreeMap<String, Vec<[f64; 3]>> = BTreeMap::new();
    for (t, f) in parts {
        for mt in &t.meshes {
            let Some(id) = (0..m.scene.meshes.len())
                .map(|i| fdt_scene::MeshId(i as u32))
                .find(|id| m.scene.mesh_label(*id) == mt.target)
            else {
                continue;
            };
            let n = m.scene.mesh(id).positions.len();
            let o = out
                .entry(mt.target.clone())
                .or_insert_with(|| vec![[0.0; 3]; n]);
            eval_mesh_table(mt, *f, o).unwrap();
        }
    }
    out
}

/// Triangles (by their corners) that close the mouth or the eyes: not skin
/// (`metrics::face_openings`), per mesh.
fn openings(m: &FaceModel) -> BTreeMap<u32, std::collections::BTreeSet<[u32; 3]>> {
    let ctx = fdt_model::Context::new(m);
    ctx.role_meshes("skin")
        .into_iter()
        .filter_map(|s| {
            let g = ctx.mesh(s)?;
            let set = fdt_model::metrics::face_openings(&ctx, s)
                .into_iter()
                .filter_map(|t| g.triangles.get(t as usize).copied())
                .collect();
            Some((s.0, set))
        })
        .collect()
}

fn flips(m: &FaceModel, off: &BTreeMap<String, Vec<[f64; 3]>>) -> usize {
    let skip = openings(m);
    let mut n = 0;
    for i in 0..m.scene.meshes.len() {
        let id = fdt_scene::MeshId(i as u32);
        let closing = skip.get(&id.0);
        let Some(o) = off.get(&m.scene.mesh_label(id)) else {
            continue;
        };
        let mesh = m.scene.mesh(id);
        let p1: Vec<DVec3> = mesh
            .positions
            .iter()
            .zip(o)
            .map(|(p, d)| *p + DVec3::from_array(*d))
            .collect();
        for t in &mesh.triangles {
            if closing.is_some_and(|c| c.contains(t)) {
                continue;
            }
            let nrm = |p: &[DVec3]| {
                let (a, b, c) = (p[t[0] as usize], p[t[1] as usize], p[t[2] as usize]);
                (b - a).cross(c - a)
            };
            let (n0, n1) = (nrm(&mesh.positions), nrm(&p1));
            if n0.length() > 1e-12 && n0.dot(n1) <= 0.0 {
                n += 1;
            }
        }
    }
    n
}

/// Triangles that a viseme or expression at full intensity may flip on each model, all visemes
/// and expressions together: the bar, 0 (kept as a parameter so that a model with a known gap
/// can name it).
fn check(m: &FaceModel, c: &Compiled, model: &str, known_flips: usize) {
    let std = standard();
    let mut total_flips = 0;
    let mut flipping = Vec::new();
    let low: BTreeMap<u8, &FapTable> = c
        .tables
        .tables
        .iter()
        .filter(|t| t.fap_id >= 3)
        .map(|t| (t.fap_id, t))
        .collect();
    let mut checked = 0;
    let mut scaled_total = 0;
    for (fap_id, defs) in [(1u8, &std.visemes), (2u8, &std.expressions)] {
        for d in defs.iter().filter(|d| d.number != 0) {
            let Some(hl) = c
                .tables
                .tables
                .iter()
                .find(|t| t.fap_id == fap_id && t.high_level_select == d.number)
            else {
                continue;
            };
            let full = offsets(m, &[(hl, 63.0)]);
            let parts: Vec<(&FapTable, f64)> = d
                .faps
                .iter()
                .filter_map(|(n, a)| low.get(n).map(|t| (*t, f64::from(*a))))
                .collect();
            let sum = offsets(m, &parts);
            let n = flips(m, &full);
            total_flips += n;
            if n > 0 {
                flipping.push(format!("{} {}: {n}", fap_id, d.name));
            }
            // Combining adds no fold-over: the viseme flips no more triangles than its
            // low-level FAPs applied together (the fold check of the combination removes
            // folds where their compressions add up; the low-level tables own the rest).
            let (nf, ns) = (flips(m, &full), flips(m, &sum));
            assert!(
                nf <= ns,
                "{model}: {} {} folds {nf} triangles, its low-level FAPs together {ns}",
                fap_id,
                d.name
            );
            // Every vertex moves along the sum of its low-level FAPs: by the sum itself, or
            // (where the fold check scaled it) by a factor in [0, MAX_SCALE] of it; feature
            // points by exactly the sum.
            let max = sum
                .values()
                .flatten()
                .map(|o| DVec3::from_array(*o).length())
                .fold(0.0, f64::max);
            let fp_vertices: Vec<(String, usize)> = d
                .faps
                .iter()
                .filter(|(n, _)| low.contains_key(n))
                .filter_map(|(n, _)| m.feature_points.get(&m.fap_table.get(*n)?.fp?))
                .filter_map(|f| match f.source {
                    FpSource::Vertex { mesh, vertex } => {
                        Some((m.scene.mesh_label(mesh), vertex as usize))
                    }
                    _ => None,
                })
                .collect();
            let mut scaled = 0;
            for (target, s) in &sum {
                let h = &full[target];
                for (v, (a, b)) in h.iter().zip(s).enumerate() {
                    let (a, b) = (DVec3::from_array(*a), DVec3::from_array(*b));
                    let k = if b.length_squared() > 0.0 {
                        a.dot(b) / b.length_squared()
                    } else {
                        1.0
                    };
                    let exact = (a - b).length() <= 1e-5 * max.max(1.0);
                    if fp_vertices.contains(&(target.clone(), v)) {
                        assert!(exact, "{model}: {} moves FP vertex {v} off the sum", d.name);
                    }
                    if !exact {
                        scaled += 1;
                        assert!(
                            (a - b * k).length() <= 1e-5 * max.max(1.0)
                                && (-1e-6..=fdt_model::fold::MAX_SCALE + 1e-6).contains(&k),
                            "{model}: {} on {target}: vertex {v} moves {a}, the sum {b}",
                            d.name
                        );
                    }
                }
            }
            scaled_total += scaled;
            // Each FAP's own FP, moved by its own table at its amplitude: amplitude × FAPU along
            // the FAP's direction (the sum above then holds it in the combination).
            for (n, a) in &d.faps {
                let (Some(t), Some(entry), Some(def)) =
                    (low.get(n), m.fap_table.get(*n), std.fap(*n))
                else {
                    continue;
                };
                let (Some(fp), Some(dir)) = (entry.fp, def.direction.vector()) else {
                    continue;
                };
                if entry.kind == fdt_semantics::fap_impl::MoveKind::Transform {
                    continue;
                }
                let Some(FpSource::Vertex { mesh, vertex }) =
                    m.feature_points.get(&fp).map(|f| f.source.clone())
                else {
                    continue;
                };
                let own = offsets(m, &[(t, f64::from(*a))]);
                let Some(o) = own.get(&m.scene.mesh_label(mesh)) else {
                    continue;
                };
                let lin = glam::DMat3::from_mat4(m.scene.mesh_world_matrix(mesh));
                let dw = lin * DVec3::from_array(o[vertex as usize]);
                let along = dw.dot(m.frame.dir_to_world(dir));
                let want = f64::from(*a) * m.fapu.get(entry.fapu);
                assert!(
                    (along - want).abs() <= 0.01 * want.abs() + 1e-9,
                    "{model}: {} FAP {n} at {a}: FP {fp} moved {along}, want {want}",
                    d.name
                );
                checked += 1;
            }
        }
    }
    assert!(checked > 20, "{model}: only {checked} FP checks");
    // The fold check changes few vertices: the rest is the exact sum.
    let listed: usize = c
        .tables
        .tables
        .iter()
        .filter(|t| t.fap_id <= 2)
        .flat_map(|t| t.meshes.iter().map(|x| x.indices.len()))
        .sum();
    assert!(
        scaled_total * 10 < listed,
        "{model}: {scaled_total} of {listed} vertices scaled"
    );
    assert!(
        total_flips <= known_flips,
        "{model}: visemes and expressions flip {total_flips} triangles (known {known_flips}): {flipping:?}"
    );
}

#[test]
fn reference_head_visemes_and_expressions() {
    let m = load(
        "models/reference-head/reference-head.wrl",
        "models/reference-head/semantics.toml",
    );
    let c = compiled(&m);
    let hl = c.tables.tables.iter().filter(|t| t.fap_id <= 2).count();
    assert_eq!(hl, 20, "14 visemes and 6 expressions");
    check(&m, &c, "reference-head", 0);
}

#[test]
fn mediapipe_visemes_and_expressions() {
    let m = load(
        "models/mediapipe-face/mediapipe-face.obj",
        "models/mediapipe-face/semantics.toml",
    );
    let c = compiled(&m);
    assert!(c.tables.tables.iter().filter(|t| t.fap_id <= 2).count() >= 18);
    check(&m, &c, "mediapipe-face", 0);
}
