//! FAP streams played on the tables: how many triangles each frame turns over, and which FAPs
//! each folding frame needs.
//!
//! The tables are linear in each FAP but a frame sends many at once, and a fold is often made
//! by several together that each fold nothing alone (the inner and outer lip corner FAPs, both
//! moving the same corner). [`explain_frame`] takes a frame apart with any fold count (the
//! report's, skin only with the openings left out, or `fdt-build play`'s, every mesh):
//!
//! - **alone**: each [`Part`] of the frame (a low-level FAP, the viseme blend, the expression
//!   blend) sent by itself, at its value in the frame;
//! - **needed**: the parts without which the frame turns fewer triangles over (the count
//!   without each), the largest drop first;
//! - **countering**: the parts without which it turns *more* over (they hold the needed ones
//!   back, as the outer lip FAPs move the lip band with the inner ones);
//! - **together**: the needed parts sent alone, at their values;
//! - **around**: the vertex that most of the turned triangles share.
//!
//! [`measure`] plays whole streams for the report ([`crate::StreamReport`]).

use crate::model::{StreamFrame, StreamPart, StreamReport};
use fdt_model::{Compiled, Context, metrics};
use fdt_scene::MeshId;
use fdt_semantics::FaceModel;
use fdt_table::{Evaluator, FapValues};
use rayon::prelude::*;
use std::collections::BTreeMap;

/// One part of a frame: what can be sent or left out on its own.
#[derive(Debug, Clone, Copy, PartialEq, Eq, PartialOrd, Ord, Hash)]
pub enum Part {
    /// A low-level FAP (3..=68).
    Fap(u8),
    /// FAP 1, the viseme blend.
    Viseme,
    /// FAP 2, the expression blend.
    Expression,
}

impl Part {
    /// The FAP number (1 for the viseme blend, 2 for the expression blend).
    pub fn fap(self) -> u8 {
        match self {
            Part::Fap(n) => n,
            Part::Viseme => 1,
            Part::Expression => 2,
        }
    }

    /// The standard's name of the FAP: `raise_l_cornerlip`, `viseme`.
    pub fn name(self) -> &'static str {
        fdt_semantics::standard::standard()
            .fap(self.fap())
            .map_or("?", |d| d.name.as_str())
    }

    /// The number and the name: `12 raise_l_cornerlip`.
    pub fn label(self) -> String {
        format!("{} {}", self.fap(), self.name())
    }
}

/// The parts a frame sends (a low-level FAP at 0 moves nothing and is not one), blends first.
pub fn parts(frame: &FapValues) -> Vec<Part> {
    let mut out = Vec::new();
    if frame.viseme.is_some() {
        out.push(Part::Viseme);
    }
    if frame.expression.is_some() {
        out.push(Part::Expression);
    }
    out.extend(
        (3..=68u8)
            .filter(|&n| frame.get(n).is_some_and(|v| v != 0.0))
            .map(Part::Fap),
    );
    out
}

/// `frame` with only `keep` of its parts sent.
pub fn only(frame: &FapValues, keep: &[Part]) -> FapValues {
    let mut out = FapValues::new();
    for p in keep {
        match *p {
            Part::Fap(n) => {
                if let Some(v) = frame.get(n) {
                    out.set(n, v);
                }
            }
            Part::Viseme => out.viseme = frame.viseme,
            Part::Expression => out.expression = frame.expression,
        }
    }
    out
}

/// What took one folding frame apart.
#[derive(Debug, Clone, PartialEq)]
pub struct FrameFolds {
    /// The frame's index in the stream.
    pub frame: usize,
    /// Triangles the whole frame turns over.
    pub turned: usize,
    /// Parts the frame sends.
    pub sent: usize,
    /// The parts that turn triangles over by themselves, with how many, in part order.
    pub alone: Vec<(Part, usize)>,
    /// The parts without which the frame turns fewer triangles over, with the count without
    /// each; the largest drop first (then in part order).
    pub needed: Vec<(Part, usize)>,
    /// The parts without which the frame turns more triangles over, with the count without
    /// each; the largest rise first.
    pub countering: Vec<(Part, usize)>,
    /// Triangles the needed parts turn over sent alone, at their values in the frame (more
    /// than the frame's own where countering parts are left out).
    pub together: usize,
    /// The vertex most of the frame's turned triangles share: mesh, vertex, how many.
    pub around: Option<(MeshId, u32, usize)>,
}

/// Takes frame `index` apart with `turned` (the triangles a frame turns over, as mesh and
/// corners); `None` when it turns nothing over. Costs two counts per part sent, and two.
pub fn explain_frame(
    index: usize,
    frame: &FapValues,
    turned: impl Fn(&FapValues) -> Vec<(MeshId, [u32; 3])>,
) -> Option<FrameFolds> {
    let all_turned = turned(frame);
    if all_turned.is_empty() {
        return None;
    }
    let count = |f: &FapValues| turned(f).len();
    let n = all_turned.len();
    let all = parts(frame);
    let alone: Vec<(Part, usize)> = all
        .iter()
        .map(|&p| (p, count(&only(frame, &[p]))))
        .filter(|(_, k)| *k > 0)
        .collect();
    let without: Vec<(Part, usize)> = all
        .iter()
        .map(|&p| {
            let rest: Vec<Part> = all.iter().copied().filter(|&q| q != p).collect();
            (p, count(&only(frame, &rest)))
        })
        .collect();
    let mut needed: Vec<(Part, usize)> = without.iter().copied().filter(|(_, k)| *k < n).collect();
    needed.sort_by_key(|&(p, k)| (k, p));
    let mut countering: Vec<(Part, usize)> = without.into_iter().filter(|(_, k)| *k > n).collect();
    countering.sort_by_key(|&(p, k)| (std::cmp::Reverse(k), p));
    let keep: Vec<Part> = needed.iter().map(|(p, _)| *p).collect();
    let together = if keep.is_empty() {
        0
    } else {
        count(&only(frame, &keep))
    };
    Some(FrameFolds {
        frame: index,
        turned: n,
        sent: all.len(),
        alone,
        needed,
        countering,
        together,
        around: most_shared_vertex(&all_turned),
    })
}

/// [`explain_frame`] for every frame, in parallel, in frame order.
pub fn explain_all(
    frames: &[FapValues],
    turned: impl Fn(&FapValues) -> Vec<(MeshId, [u32; 3])> + Sync,
) -> Vec<FrameFolds> {
    frames
        .par_iter()
        .enumerate()
        .filter_map(|(i, f)| explain_frame(i, f, &turned))
        .collect()
}

/// The parts ranked by the folding frames that need them (then by their triangle-frames, then
/// in part order): part, frames, triangle-frames.
pub fn ranked(folds: &[FrameFolds]) -> Vec<(Part, usize, usize)> {
    let mut by_part: BTreeMap<Part, (usize, usize)> = BTreeMap::new();
    for f in folds {
        for (p, _) in &f.needed {
            let e = by_part.entry(*p).or_default();
            e.0 += 1;
            e.1 += f.turned;
        }
    }
    let mut out: Vec<(Part, usize, usize)> = by_part
        .into_iter()
        .map(|(p, (frames, tris))| (p, frames, tris))
        .collect();
    out.sort_by_key(|&(p, frames, tris)| (std::cmp::Reverse(frames), std::cmp::Reverse(tris), p));
    out
}

/// The vertex the most triangles of `turned` share (the lowest mesh and number among equals).
pub fn most_shared_vertex(turned: &[(MeshId, [u32; 3])]) -> Option<(MeshId, u32, usize)> {
    let mut count: BTreeMap<(MeshId, u32), usize> = BTreeMap::new();
    for (m, t) in turned {
        for &v in t {
            *count.entry((*m, v)).or_default() += 1;
        }
    }
    // `max_by` keeps the last of equals: compare the keys reversed to keep the first.
    count
        .into_iter()
        .max_by(|a, b| a.1.cmp(&b.1).then(b.0.cmp(&a.0)))
        .map(|((m, v), n)| (m, v, n))
}

/// A stream to play: its name (the file name), frames per second and frames.
pub type Stream = (String, f64, Vec<FapValues>);

/// Parts ranked in a stream's summary.
const RANKED: usize = 12;

/// Frames listed in a stream's summary, the most folded first.
const WORST_FRAMES: usize = 10;

/// Plays each stream (`name`, frames per second, frames) on `compiled`'s tables and counts the
/// skin triangles it turns over frame by frame, as the report counts a range end's (world
/// positions of the tables' deformation, the triangles that close the mouth and the eyes left
/// out), with every folding frame taken apart ([`explain_frame`]).
pub fn measure(model: &FaceModel, compiled: &Compiled, streams: &[Stream]) -> Vec<StreamReport> {
    let ctx = Context::new(model);
    let eval = Evaluator::new(&compiled.tables);
    let skip = metrics::skin_openings(&ctx);
    let neutral = metrics::neutral(&ctx);
    let turned = |f: &FapValues| -> Vec<(MeshId, [u32; 3])> {
        let after = metrics::deform(&ctx, &eval, f);
        metrics::normal_flips(&ctx, &neutral, &after, &skip)
            .into_iter()
            .filter_map(|(m, t)| {
                let g = ctx.mesh(m)?;
                Some((m, *g.triangles.get(t as usize)?))
            })
            .collect()
    };
    streams
        .iter()
        .map(|(name, fps, frames)| {
            let folds = explain_all(frames, turned);
            let mut worst: Vec<&FrameFolds> = folds.iter().collect();
            worst.sort_by_key(|f| (std::cmp::Reverse(f.turned), f.frame));
            worst.truncate(WORST_FRAMES);
            let listed = |v: &[(Part, usize)]| -> Vec<(u8, usize)> {
                v.iter().map(|(p, n)| (p.fap(), *n)).collect()
            };
            StreamReport {
                name: name.clone(),
                fps: *fps,
                frames: frames.len(),
                turned: folds.iter().map(|f| f.turned).sum(),
                folding_frames: folds.len(),
                needed: ranked(&folds)
                    .into_iter()
                    .take(RANKED)
                    .map(|(p, frames, triangle_frames)| StreamPart {
                        fap: p.fap(),
                        name: p.name().to_string(),
                        frames,
                        triangle_frames,
                    })
                    .collect(),
                worst: worst
                    .into_iter()
                    .map(|f| StreamFrame {
                        frame: f.frame,
                        turned: f.turned,
                        alone: listed(&f.alone),
                        needed: listed(&f.needed),
                        countering: listed(&f.countering),
                        together: f.together,
                        around: f
                            .around
                            .and_then(|(m, v, _)| ctx.mesh(m).map(|g| format!("{}:{v}", g.target))),
                    })
                    .collect(),
            }
        })
        .collect()
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn parts_leave_out_zeros_and_keep_the_blends() {
        let mut f = FapValues::new();
        f.set(3, 100.0).set(12, 0.0).set(59, -40.0);
        f.expression = Some(fdt_table::ExpressionBlend {
            select1: 1,
            intensity1: 63.0,
            ..Default::default()
        });
        assert_eq!(
            parts(&f),
            vec![Part::Expression, Part::Fap(3), Part::Fap(59)]
        );
        let o = only(&f, &[Part::Fap(59)]);
        assert_eq!(
            (o.get(59), o.get(3), o.expression),
            (Some(-40.0), None, None)
        );
        assert_eq!(Part::Fap(12).label(), "12 raise_l_cornerlip");
        assert_eq!(Part::Expression.label(), "2 expression");
    }

    #[test]
    fn the_most_shared_vertex_is_the_first_among_equals() {
        let m = MeshId(0);
        let turned = [(m, [4, 5, 6]), (m, [5, 6, 7]), (MeshId(1), [0, 1, 2])];
        // 5 and 6 are both in two triangles: 5 comes first.
        assert_eq!(most_shared_vertex(&turned), Some((m, 5, 2)));
        assert_eq!(most_shared_vertex(&[]), None);
    }

    /// A made-up count: FAPs 12 and 59 fold 3 triangles together (each alone none), FAP 5
    /// folds 4 alone, and FAP 52 holds FAP 5 back to 1; FAP 31 does nothing.
    fn toy(f: &FapValues) -> Vec<(MeshId, [u32; 3])> {
        let on = |n: u8| f.get(n).is_some();
        let mut n = 0;
        if on(12) && on(59) {
            n += 3;
        }
        if on(5) {
            n += if on(52) { 1 } else { 4 };
        }
        (0..n).map(|i| (MeshId(0), [i, i + 1, i + 2])).collect()
    }

    #[test]
    fn a_frame_is_taken_apart_into_alone_needed_countering_and_together() {
        let mut f = FapValues::new();
        f.set(12, -500.0)
            .set(59, -500.0)
            .set(5, -900.0)
            .set(52, -900.0)
            .set(31, 50.0);
        let e = explain_frame(7, &f, toy).unwrap();
        assert_eq!((e.frame, e.turned, e.sent), (7, 4, 5));
        assert_eq!(e.alone, vec![(Part::Fap(5), 4)]);
        // Without 5: 3; without 12 or 59: 1 each. The largest drop first.
        assert_eq!(
            e.needed,
            vec![(Part::Fap(12), 1), (Part::Fap(59), 1), (Part::Fap(5), 3)]
        );
        assert_eq!(e.countering, vec![(Part::Fap(52), 7)]);
        // 12, 59 and 5 without 52: 3 + 4.
        assert_eq!(e.together, 7);
        assert!(explain_frame(0, &FapValues::new(), toy).is_none());
        let r = ranked(&[e.clone(), FrameFolds { frame: 8, ..e }]);
        assert_eq!(r[0], (Part::Fap(5), 2, 8));
    }
}
