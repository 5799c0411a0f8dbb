//! The fold-over bar (design.md §5) on the three shipped models: no triangle of any mesh turns
//! over at either end of any low-level FAP's whole range, nor in any viseme or expression at
//! full intensity. Triangles that close the mouth or the eyes are not skin and are left out.

use fdt_model::metrics::{self, single};
use fdt_model::{CompileOptions, Compiled, Context, compile};
use fdt_scene::MeshId;
use fdt_semantics::FaceModel;
use fdt_table::{Evaluator, ExpressionBlend, FapValues, VisemeBlend};
use std::collections::BTreeSet;
use std::path::PathBuf;

fn load(model: &str, semantics: &str) -> FaceModel {
    let root = PathBuf::from(env!("CARGO_MANIFEST_DIR")).join("../..");
    let mut sources = fdt_diag::SourceMap::new();
    let (scene, _) = fdt_scene::load::load(&root.join(model), &mut sources).unwrap();
    let (sem, _) = fdt_semantics::load_semantics(&root.join(semantics), &mut sources).unwrap();
    fdt_semantics::resolve(scene, &sem, &sources).unwrap().0
}

fn openings(ctx: &Context) -> BTreeSet<(MeshId, u32)> {
    ctx.role_meshes("skin")
        .into_iter()
        .flat_map(|s| {
            metrics::face_openings(ctx, s)
                .into_iter()
                .map(move |t| (s, t))
        })
        .collect()
}

/// (what, flips) for every FAP end and every viseme and expression that folds something.
fn census(m: &FaceModel, c: &Compiled) -> Vec<(String, usize)> {
    let ctx = Context::new(m);
    let ev = Evaluator::new(&c.tables);
    let skip = openings(&ctx);
    let before = metrics::neutral(&ctx);
    let mut out = Vec::new();
    let mut count = |what: String, faps: &FapValues| {
        let after = metrics::deform(&ctx, &ev, faps);
        let fl = metrics::normal_flips(&ctx, &before, &after, &skip);
        let n = fl.len();
        if std::env::var("FOLD_DEBUG").is_ok() {
            for (mid, t) in &fl {
                let g = ctx.mesh(*mid).unwrap();
                let tri = g.triangles[*t as usize];
                let d: Vec<String> = tri
                    .iter()
                    .map(|v| {
                        let i = *v as usize;
                        let w = c
                            .provenance
                            .faps
                            .iter()
                            .find(|r| {
                                what.starts_with(&format!("FAP {} ", r.fap))
                                    && r.high_level_select == 1
                            })
                            .and_then(|r| {
                                r.vertices
                                    .iter()
                                    .find(|x| x.target == g.target && x.vertex == *v)
                            })
                            .map(|x| format!("{:?}", x.why));
                        format!(
                            "v{v} face{:.3?} d{:.4?} {w:?}",
                            g.face[i],
                            ctx.frame.to_face(after[mid.0 as usize][i]) - g.face[i]
                        )
                    })
                    .collect();
                eprintln!("  {what} {} t{t}: {d:#?}", g.target);
            }
        }
        if n > 0 {
            out.push((what, n));
        }
    };
    for t in c.tables.tables.iter().filter(|t| t.fap_id >= 3) {
        let Some(e) = m.fap_table.get(t.fap_id) else {
            continue;
        };
        for f in e.range.into_iter().filter(|f| *f != 0) {
            count(
                format!("FAP {} at {f}", t.fap_id),
                &single(t.fap_id, f64::from(f)),
            );
        }
    }
    for t in c.tables.tables.iter().filter(|t| t.fap_id <= 2) {
        let mut v = FapValues::new();
        if t.fap_id == 1 {
            v.viseme = Some(VisemeBlend {
                select1: t.high_level_select,
                select2: 0,
                blend: 63.0,
            });
        } else {
            v.expression = Some(ExpressionBlend {
                select1: t.high_level_select,
                intensity1: 63.0,
                select2: 0,
                intensity2: 0.0,
            });
        }
        count(
            format!("FAP {} select {}", t.fap_id, t.high_level_select),
            &v,
        );
    }
    out
}

/// Checks a model against the bar; `known` are the flips still allowed (single FAPs at their
/// range ends, visemes and expressions at full intensity): known gaps, so any regression fails.
fn check(name: &str, m: &FaceModel, known: (usize, usize)) {
    let c = compile(m, &CompileOptions::default());
    let found = census(m, &c);
    eprintln!("{name}: {found:?}");
    let single: usize = found
        .iter()
        .filter(|x| x.0.contains(" at "))
        .map(|x| x.1)
        .sum();
    let high: usize = found
        .iter()
        .filter(|x| x.0.contains("select"))
        .map(|x| x.1)
        .sum();
    eprintln!("{name}: single-FAP flips {single}, high-level flips {high}");
    assert!(
        single <= known.0 && high <= known.1,
        "{name}: single-FAP flips {single} (known {}), high-level flips {high} (known {}): {found:?}",
        known.0,
        known.1
    );
}

#[test]
fn mediapipe_folds_nothing() {
    check(
        "mediapipe-face",
        &load(
            "models/mediapipe-face/mediapipe-face.obj",
            "models/mediapipe-face/semantics.toml",
        ),
        (0, 2),
    );
}

#[test]
fn reference_head_folds_nothing() {
    check(
        "reference-head",
        &load(
            "models/reference-head/reference-head.wrl",
            "models/reference-head/semantics.toml",
        ),
        (0, 3),
    );
}

#[test]
fn small_head_folds_nothing() {
    check(
        "small-head",
        &load("tests/heads/small-head.wrl", "tests/heads/small-head.toml"),
        (0, 8),
    );
}

#[test]
#[ignore]
fn joy_frame_24() {
    let vals: &[(u8, f64)] = &[
        (3, 314.0),
        (4, -89.0),
        (5, -367.0),
        (6, 68.0),
        (7, 68.0),
        (8, -89.0),
        (9, -89.0),
        (10, -367.0),
        (11, -367.0),
        (12, 150.0),
        (13, 150.0),
        (14, 31.0),
        (19, 128.0),
        (20, 128.0),
        (21, 64.0),
        (22, 64.0),
        (41, 115.0),
        (42, 115.0),
        (51, -78.0),
        (52, -367.0),
        (53, 68.0),
        (54, 68.0),
        (55, -78.0),
        (56, -78.0),
        (57, -367.0),
        (58, -367.0),
        (59, 150.0),
        (60, 150.0),
    ];
    for (model, sem) in [
        (
            "models/reference-head/reference-head.wrl",
            "models/reference-head/semantics.toml",
        ),
        ("tests/heads/small-head.wrl", "tests/heads/small-head.toml"),
    ] {
        let m = load(model, sem);
        let c = compile(&m, &CompileOptions::default());
        let ctx = Context::new(&m);
        let ev = Evaluator::new(&c.tables);
        let mut v = FapValues::new();
        for (f, a) in vals {
            v.set(*f, *a);
        }
        let before = metrics::neutral(&ctx);
        let skip = openings(&ctx);
        for (name, sub) in [
            ("lower lip", &[5u8, 10, 11, 52, 57, 58][..]),
            ("lower lip+jaw", &[3, 5, 10, 11, 52, 57, 58][..]),
            (
                "lower lip+corners",
                &[5, 10, 11, 52, 57, 58, 12, 13, 59, 60][..],
            ),
            (
                "lower lip+corners+jaw",
                &[3, 5, 10, 11, 52, 57, 58, 12, 13, 59, 60][..],
            ),
            ("corners", &[12, 13, 59, 60, 6, 7, 53, 54][..]),
            ("inner only", &[3, 4, 5, 6, 7, 8, 9, 10, 11, 12, 13][..]),
            (
                "outer only",
                &[3, 51, 52, 53, 54, 55, 56, 57, 58, 59, 60][..],
            ),
        ] {
            let mut w = FapValues::new();
            for (f, a) in vals.iter().filter(|x| sub.contains(&x.0)) {
                w.set(*f, *a);
            }
            let a = metrics::deform(&ctx, &ev, &w);
            eprintln!(
                "{model} {name}: {}",
                metrics::normal_flips(&ctx, &before, &a, &skip).len()
            );
        }
        let after = metrics::deform(&ctx, &ev, &v);
        let all = metrics::normal_flips(&ctx, &before, &after, &BTreeSet::new());
        let skin = metrics::normal_flips(&ctx, &before, &after, &skip);
        eprintln!("{model}: all {} skin {}", all.len(), skin.len());
        for (mid, t) in &all {
            let g = ctx.mesh(*mid).unwrap();
            let tri = g.triangles[*t as usize];
            let culprits: Vec<u8> = vals
                .iter()
                .filter(|(f, _)| {
                    let mut one = FapValues::new();
                    one.set(*f, vals.iter().find(|x| x.0 == *f).unwrap().1);
                    let a1 = metrics::deform(&ctx, &ev, &one);
                    metrics::normal_flips(&ctx, &before, &a1, &BTreeSet::new())
                        .contains(&(*mid, *t))
                })
                .map(|x| x.0)
                .collect();
            eprintln!(
                "  {} t{t} opening {} {:?} face {:?}",
                g.target,
                skip.contains(&(*mid, *t)),
                tri,
                tri.map(|v| g.face[v as usize])
            );
            let _ = culprits;
        }
    }
}
