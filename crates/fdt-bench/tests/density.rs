//! The fold-over bar on a denser mesh: the shipped MediaPipe face with every triangle split
//! into 9 (4 096 vertices, the benchmarks' 5k face; same surface, feature points and frame).
//!
//! The bar holds here as on the shipped 468-vertex meshes (`fdt-model`'s `fold_bar` test): no
//! FAP folds a skin triangle at a range end. The list of known folds stays, empty, for a
//! defect to be pinned while it is worked on (each FAP may then fold at most what it folds, so
//! a regression fails and an improvement shows in the message). The outer brows 35/36 turned 6
//! skin triangles each at the brow's outer end on the side of the head until their region grew
//! by 0.6 rather than 0.3 (FP 4.5 lay 0.15 inside its polygon's outer bound and travels 1.87
//! up or down: `semantics/mpeg4/fap_impl.toml`, FAP 33). (Until the sheets that
//! close this face's mouth and eyes were found as openings, their triangles counted as skin: 14
//! FAPs folded then. The inner corner stretches 6/7 folded 7 each until the regions of FPs in a
//! recess followed their FP by weight, the outer ones 53/54 8 each until a region whose guarded
//! paths on the skin still fold follows its FP by weight when that folds less:
//! `fdt_model::slide`; and the jaw 3 folded 2 at the mouth corner until its region stopped
//! reaching the upper lip round the corner: `fdt_model::region::across`.)

use fdt_bench::face::{BaseFace, BenchFace};
use fdt_model::metrics::{self, single};
use fdt_model::{CompileOptions, Compiled, Context, compile};
use fdt_table::{Evaluator, ExpressionBlend, FapValues, HIGH_LEVEL_FULL, VisemeBlend};
use std::sync::OnceLock;

/// The 5k face and its tables (visemes and expressions too), compiled once for both tests.
fn face_5k() -> &'static (BenchFace, Compiled) {
    static FACE: OnceLock<(BenchFace, Compiled)> = OnceLock::new();
    FACE.get_or_init(|| {
        let face = BaseFace::load().unwrap().subdivided("5k", 3).unwrap();
        let c = compile(&face.model, &CompileOptions::default());
        (face, c)
    })
}

/// Triangles turned over at the two range ends together, per FAP, on the 5k face today: none
/// (the outer brows 35/36 turned 8 each before their on-surface blend stepped only where it
/// tilts no triangle further, 6 before their region grew; the jaw 3 turned 2 before its region
/// kept out the upper lip).
const KNOWN: &[(u8, usize)] = &[];

#[test]
fn the_5k_face_folds_at_most_the_known_triangles_at_the_range_ends() {
    let (face, c) = face_5k();
    let m = &face.model;
    let ctx = Context::new(m);
    let ev = Evaluator::new(&c.tables);
    let skip = metrics::skin_openings(&ctx);
    let before = metrics::neutral(&ctx);
    let mut worse = Vec::new();
    let mut now = Vec::new();
    for t in c.tables.tables.iter().filter(|t| t.fap_id >= 3) {
        let Some(e) = m.fap_table.get(t.fap_id) else {
            continue;
        };
        let flips: usize = e
            .range
            .into_iter()
            .filter(|f| *f != 0)
            .map(|f| {
                let after = metrics::deform(&ctx, &ev, &single(t.fap_id, f64::from(f)));
                metrics::normal_flips(&ctx, &before, &after, &skip).len()
            })
            .sum();
        let known = KNOWN.iter().find(|k| k.0 == t.fap_id).map_or(0, |k| k.1);
        if flips > 0 {
            now.push(format!("{}: {flips}", t.fap_id));
        }
        if flips > known {
            worse.push(format!("FAP {}: {flips} (known {known})", t.fap_id));
        }
    }
    assert!(
        worse.is_empty(),
        "more folds at the range ends than known: {}\n(every FAP that folds now: {})",
        worse.join(", "),
        now.join(", ")
    );
    assert!(
        !now.is_empty() || KNOWN.is_empty(),
        "the 5k face folds nothing now: empty KNOWN"
    );
}

/// The viseme or expression of a high-level table (FAP 1 or 2) alone at full intensity.
fn at_full_intensity(t: &fdt_table::FapTable) -> FapValues {
    let mut v = FapValues::new();
    let select1 = t.high_level_select;
    if t.fap_id == 1 {
        v.viseme = Some(VisemeBlend {
            select1,
            select2: 0,
            blend: HIGH_LEVEL_FULL,
        });
    } else {
        v.expression = Some(ExpressionBlend {
            select1,
            intensity1: HIGH_LEVEL_FULL,
            select2: 0,
            intensity2: 0.0,
        });
    }
    v
}

/// No viseme or expression at full intensity folds a skin triangle of the 5k face. The anger
/// expression turned 2 until the weight guard, where it stalls with a fold, tried looser limits
/// (`fdt_model::region::LOOSER_LADDER`; 16 of the 5k face's lip and brow regions stall so).
#[test]
fn no_viseme_or_expression_folds_the_5k_face() {
    let (face, c) = face_5k();
    let ctx = Context::new(&face.model);
    let ev = Evaluator::new(&c.tables);
    let skip = metrics::skin_openings(&ctx);
    let before = metrics::neutral(&ctx);
    let high: Vec<_> = c.tables.tables.iter().filter(|t| t.fap_id < 3).collect();
    assert_eq!(high.len(), 20, "14 visemes and 6 expressions");
    let folded: Vec<String> = high
        .iter()
        .filter_map(|t| {
            let after = metrics::deform(&ctx, &ev, &at_full_intensity(t));
            let n = metrics::normal_flips(&ctx, &before, &after, &skip).len();
            (n > 0).then(|| format!("FAP {} select {}: {n}", t.fap_id, t.high_level_select))
        })
        .collect();
    assert!(folded.is_empty(), "triangles turned over: {folded:?}");
}

/// The 5k face closes its mouth and eyes with sheets: each triangle of the shipped face's
/// closing strips split into 9, with vertices inside the openings. They are found whole, and in
/// every table their inner vertices move by the blend of the contour vertices they follow, so a
/// sheet turns over only where its contours cross (an upper lid closed past the lower one, a
/// lip lowered past the other): in the Xface fear stream no sheet triangle turns over (24
/// triangle-frames when the sheets moved with the lip regions that held them).
#[test]
fn the_5k_face_s_closing_sheets_are_found_and_follow_their_contours() {
    let base = BaseFace::load().unwrap();
    let shipped = base.subdivided("shipped", 1).unwrap();
    let shipped_ctx = Context::new(&shipped.model);
    let strips = shipped_ctx
        .openings(shipped_ctx.role_meshes("skin")[0])
        .len();
    let (face, c) = face_5k();
    let m = &face.model;
    let ctx = Context::new(m);
    let skin = ctx.role_meshes("skin")[0];
    let openings = ctx.openings_of(skin);
    assert_eq!(
        openings.triangles.len(),
        9 * strips,
        "every closing triangle, split in 9"
    );
    assert!(
        openings.membrane.len() > 100,
        "the sheets' inner vertices: {}",
        openings.membrane.len()
    );
    let ev = Evaluator::new(&c.tables);
    let g = ctx.mesh(skin).unwrap();
    let (lo, hi) = g.world.iter().fold(
        (glam::DVec3::splat(f64::MAX), glam::DVec3::splat(f64::MIN)),
        |(lo, hi), p| (lo.min(*p), hi.max(*p)),
    );
    let size = (hi - lo).length();
    let mut off_rule = Vec::new();
    // Every low-level FAP at its range ends, every viseme and expression at full intensity
    // (their fold guard may scale contour vertices; the sheets follow that too).
    let mut cases: Vec<(String, FapValues)> = Vec::new();
    for t in &c.tables.tables {
        if t.fap_id >= 3 {
            let Some(e) = m.fap_table.get(t.fap_id) else {
                continue;
            };
            for f in e.range.into_iter().filter(|f| *f != 0) {
                cases.push((
                    format!("FAP {} at {f}", t.fap_id),
                    single(t.fap_id, f64::from(f)),
                ));
            }
        } else {
            let name = format!("FAP {} select {}", t.fap_id, t.high_level_select);
            cases.push((name, at_full_intensity(t)));
        }
    }
    for (name, values) in &cases {
        let after = metrics::deform(&ctx, &ev, values);
        let off = |v: u32| after[skin.0 as usize][v as usize] - g.world[v as usize];
        for s in &openings.membrane {
            let blend: glam::DVec3 = s.follows.iter().map(|&(c, w)| off(c) * w).sum();
            if (off(s.vertex) - blend).length() > 1e-5 * size {
                off_rule.push(format!("{name}: vertex {}", s.vertex));
            }
        }
    }
    assert!(
        cases.iter().filter(|(n, _)| n.contains("select")).count() == 20,
        "every viseme and expression is checked"
    );
    assert!(
        off_rule.is_empty(),
        "sheet vertices off the blend: {off_rule:?}"
    );

    let path =
        std::path::Path::new(env!("CARGO_MANIFEST_DIR")).join("../../tests/fap/xface/fear.fap");
    let mut sources = fdt_diag::SourceMap::new();
    let (stream, _) = fdt_fap::load(&path, &mut sources).unwrap();
    let before = metrics::neutral(&ctx);
    let strips_only: std::collections::BTreeSet<_> = ctx
        .guard_openings(skin)
        .iter()
        .map(|&t| (skin, t))
        .collect();
    let mut turned = 0;
    for frame in stream.fap_values() {
        let after = metrics::deform(&ctx, &ev, &frame);
        turned += metrics::normal_flips(&ctx, &before, &after, &strips_only)
            .iter()
            .filter(|(mesh, tri)| *mesh == skin && openings.triangles.contains(tri))
            .count();
    }
    assert_eq!(
        turned, 0,
        "sheet triangles turned over in fear.fap (triangle-frames)"
    );
}

/// The sheets' inner vertices lie outside every FAP's region polygon, yet move with the
/// contours around them: the report counts them as following the contours, not as vertices
/// outside the region (11 FAPs failed the locality check of the 5k face's report before).
#[test]
fn the_5k_face_s_report_moves_nothing_outside_a_region() {
    let (face, c) = face_5k();
    let report = fdt_report::collect(&face.model, c, &fdt_report::Gate::default());
    let outside: Vec<(u8, usize)> = report
        .faps
        .iter()
        .filter_map(|f| Some((f.fap, f.checks.locality.as_ref()?.count)))
        .filter(|(_, n)| *n > 0)
        .collect();
    assert!(outside.is_empty(), "FAP, vertices outside: {outside:?}");
    assert_eq!(report.summary.errors, 0, "{:?}", report.summary);
}

/// Skin triangles turned over, summed over the frames of each Xface stream on the 5k face today
/// (joy, anger, fear). Known defect, pinned like the range ends above: the shipped models and
/// the small head fold none (`fdt-cli`'s play test). Before the regions of FPs in a recess, and
/// regions whose guarded paths on the skin still fold, followed their FP by weight, `fdt-build
/// play` counted 125, 48 and 1321 (every triangle), and 14, 14 and 1055 until the jaw's and
/// lower lip's regions kept out the upper lip's first row round the mouth corners; it counts
/// 0, 0 and 179 then, this test (skin only, the metrics' deformation) 0, 0 and 188. Where the
/// weight guard stalls with a fold it now tries looser limits (`region::LOOSER_LADDER`): the
/// brows' and lip corners' regions here change, their range ends fold no more than before (none),
/// the anger expression's 2 folded triangles go, and fear gains 4 triangle-frames (`play`: 182),
/// where the 30k face's streams fold 472, 861 and 13 892 → 359, 278 and 13 357. Where an inner
/// lip FAP's guard stalls on the lip's curl it now keeps off the lip band (`region::hold_band`):
/// fear 188 → 168 here (`play`, which counts in each mesh's own frame: 190 → 166), the 30k
/// face's 360, 274, 13 200 → 180, 104, 11 702.
const KNOWN_STREAMS: &[(&str, usize)] = &[("joy", 0), ("anger", 0), ("fear", 168)];

#[test]
fn the_xface_streams_on_the_5k_face_fold_at_most_the_known_triangles() {
    let (face, c) = face_5k();
    let ctx = Context::new(&face.model);
    let ev = Evaluator::new(&c.tables);
    let skip = metrics::skin_openings(&ctx);
    let before = metrics::neutral(&ctx);
    let mut worse = Vec::new();
    let mut now = Vec::new();
    for &(name, known) in KNOWN_STREAMS {
        let path = std::path::Path::new(env!("CARGO_MANIFEST_DIR"))
            .join(format!("../../tests/fap/xface/{name}.fap"));
        let mut sources = fdt_diag::SourceMap::new();
        let (stream, _) = fdt_fap::load(&path, &mut sources).unwrap();
        let turned: usize = stream
            .fap_values()
            .iter()
            .map(|frame| {
                let after = metrics::deform(&ctx, &ev, frame);
                metrics::normal_flips(&ctx, &before, &after, &skip).len()
            })
            .sum();
        now.push(format!("{name}: {turned}"));
        if turned > known {
            worse.push(format!("{name}: {turned} (known {known})"));
        }
    }
    assert!(
        worse.is_empty(),
        "more triangle-frames folded than known: {}\n(now: {})",
        worse.join(", "),
        now.join(", ")
    );
}
