//! The fold-over bar (design.md §5) on the three shipped models: no triangle of any mesh turns
//! over at either end of any low-level FAP's whole range, nor in any viseme or expression at
//! full intensity. Triangles that close the mouth or the eyes are not skin and are left out.

use fdt_model::metrics::{self, single};
use fdt_model::{CompileOptions, Compiled, Context, compile};
use fdt_semantics::FaceModel;
use fdt_table::{Evaluator, ExpressionBlend, FapValues, VisemeBlend};
use std::path::PathBuf;

fn load(model: &str, semantics: &str) -> FaceModel {
    let root = PathBuf::from(env!("CARGO_MANIFEST_DIR")).join("../..");
    let mut sources = fdt_diag::SourceMap::new();
    let (scene, _) = fdt_scene::load::load(&root.join(model), &mut sources).unwrap();
    let (sem, _) = fdt_semantics::load_semantics(&root.join(semantics), &mut sources).unwrap();
    fdt_semantics::resolve(scene, &sem, &sources).unwrap().0
}

/// (what, flips) for every FAP end and every viseme and expression that folds something.
fn census(m: &FaceModel, c: &Compiled) -> Vec<(String, usize)> {
    let ctx = Context::new(m);
    let ev = Evaluator::new(&c.tables);
    let skip = metrics::skin_openings(&ctx);
    let before = metrics::neutral(&ctx);
    let mut out = Vec::new();
    let mut count = |what: String, faps: &FapValues| {
        let after = metrics::deform(&ctx, &ev, faps);
        let n = metrics::normal_flips(&ctx, &before, &after, &skip).len();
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
        (0, 0),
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
        (0, 0),
    );
}

#[test]
fn small_head_folds_nothing() {
    check(
        "small-head",
        &load("tests/heads/small-head.wrl", "tests/heads/small-head.toml"),
        (0, 0),
    );
}

/// Frame 24 of the Xface `joy` stream (tests/fap/xface/joy.fap), its low-level FAP values:
/// the jaw open, both lips stretched and parted by inner and outer lip FAPs together, the six
/// lower-lip FAPs (5, 10, 11, 52, 57, 58) at one value. The decoder adds them; since the
/// mid-lip FAPs fall off with the paper's t² (fap_impl.toml) the FAPs of a contour share the
/// lip instead of each moving most of it, and the frame folds nothing (it folded 2 triangles
/// on the reference head and 1 on the small head with t^0.7). Across the lower lip the inner
/// and outer FAPs share the band between the contours the same way (`fdt_model::lip_band`).
#[test]
fn xface_joy_frame_24_folds_nothing() {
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
    for (model, sem, known) in [
        (
            "models/reference-head/reference-head.wrl",
            "models/reference-head/semantics.toml",
            0,
        ),
        (
            "tests/heads/small-head.wrl",
            "tests/heads/small-head.toml",
            0,
        ),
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
        let after = metrics::deform(&ctx, &ev, &v);
        let n = metrics::normal_flips(&ctx, &before, &after, &metrics::skin_openings(&ctx)).len();
        assert!(
            n <= known,
            "{model}: joy frame 24 folds {n} (known {known})"
        );
        // Each FAP alone within its range folds nothing. The lower lip's inner FAPs at -367
        // are beyond the ranges fitted to its band (fdt_semantics::lip_band): alone they
        // would fold the band; the frame sends them with the outer FAPs, which keep it whole.
        for (f, a) in vals {
            let r = m
                .fap_table
                .get(*f)
                .map_or([i32::MIN, i32::MAX], |e| e.range);
            if *a < f64::from(r[0]) || *a > f64::from(r[1]) {
                assert!(m.fap_table.band_of(*f).is_some(), "{model}: FAP {f} at {a}");
                continue;
            }
            let after = metrics::deform(&ctx, &ev, &single(*f, *a));
            assert!(
                metrics::normal_flips(&ctx, &before, &after, &metrics::skin_openings(&ctx))
                    .is_empty(),
                "{model}: FAP {f} at {a}"
            );
        }
    }
}
