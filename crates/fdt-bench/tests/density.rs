//! The fold-over bar on a denser mesh: the shipped MediaPipe face with every triangle split
//! into 9 (4 096 vertices, the benchmarks' 5k face; same surface, feature points and frame).
//!
//! Known defect, pinned: the bar holds on the shipped 468-vertex meshes (`fdt-model`'s
//! `fold_bar` test) but not here, where 14 FAPs turn 2–9 triangles at a range end (and the
//! 30k face 25 FAPs, up to 456 triangles). It is not the solver's round limit (ten times the
//! rounds leaves 12 of them): the folds sit where a region's edge or a seam's end meets small
//! triangles (the jaw at the mouth corner, the outer brow's end). Each FAP may fold at most
//! what it folds now, so a regression fails; an improvement shows in the message.

use fdt_bench::face::BaseFace;
use fdt_model::metrics::{self, single};
use fdt_model::{CompileOptions, Context, compile};
use fdt_table::Evaluator;

/// Triangles turned over at the two range ends together, per FAP, on the 5k face today.
const KNOWN: &[(u8, usize)] = &[
    (3, 2),
    (4, 2),
    (5, 2),
    (6, 7),
    (7, 7),
    (8, 5),
    (9, 5),
    (16, 2),
    (19, 2),
    (20, 2),
    (35, 8),
    (36, 8),
    (53, 9),
    (54, 9),
];

#[test]
fn the_5k_face_folds_at_most_the_known_triangles_at_the_range_ends() {
    let face = BaseFace::load().unwrap().subdivided("5k", 3).unwrap();
    let m = &face.model;
    let c = compile(
        m,
        &CompileOptions {
            high_level: false,
            ..CompileOptions::default()
        },
    );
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
