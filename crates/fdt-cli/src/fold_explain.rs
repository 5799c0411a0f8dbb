//! `fdt-build play --explain-folds`: which FAPs of a stream's frames turn triangles over.
//!
//! The tables are linear in each FAP but a frame sends many at once, and a fold is often made
//! by several together that each fold nothing alone (the inner and outer lip corner FAPs, both
//! moving the same corner). For every frame that turns a triangle over this takes the frame
//! apart with the same evaluation and the same flip test as the count `play` prints:
//!
//! - **alone**: each part of the frame (a low-level FAP, the viseme blend, the expression
//!   blend) sent by itself, at its value in the frame;
//! - **needed**: the parts without which the frame turns fewer triangles (the count without
//!   each), the largest drop first;
//! - **together**: the needed parts sent alone, at their values: what the group does without
//!   the rest of the frame;
//! - **countering**: the parts without which the frame turns *more* triangles over (they hold
//!   the needed ones back, as the outer lip FAPs move the lip band with the inner ones);
//! - **around**: the vertex that most of the turned triangles share, to look up with
//!   `fdt-build explain --vertex`.
//!
//! A summary ranks the parts by the number of folding frames that need them.

use std::collections::BTreeMap;
use std::fmt::Write as _;

use fdt_formats::gltf_out::FAP_NAMES;
use fdt_scene::{MeshId, Scene};
use fdt_table::{Evaluator, FapValues};
use rayon::prelude::*;

/// One part of a frame: what can be sent or left out on its own.
#[derive(Debug, Clone, Copy, PartialEq, Eq, PartialOrd, Ord)]
pub enum Part {
    /// A low-level FAP (3..=68).
    Fap(u8),
    /// FAP 1, the viseme blend.
    Viseme,
    /// FAP 2, the expression blend.
    Expression,
}

impl Part {
    /// The number and the standard's name: `12 raise_l_cornerlip`, `1 viseme`.
    pub fn label(self) -> String {
        match self {
            Part::Fap(n) => {
                let name = FAP_NAMES.get(usize::from(n) - 1).copied().unwrap_or("?");
                format!("{n} {name}")
            }
            Part::Viseme => "1 viseme".to_string(),
            Part::Expression => "2 expression".to_string(),
        }
    }
}

/// The parts a frame sends (a low-level FAP at 0 moves nothing and is not one).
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
    /// The parts that turn triangles over by themselves, with how many.
    pub alone: Vec<(Part, usize)>,
    /// The parts without which the frame turns fewer triangles, with the count without each;
    /// the largest drop first (then in part order).
    pub needed: Vec<(Part, usize)>,
    /// The parts without which the frame turns more triangles over (they hold others back: the
    /// outer lip FAPs, whose band moves with the inner ones), with the count without each; the
    /// largest rise first.
    pub countering: Vec<(Part, usize)>,
    /// Triangles the needed parts turn over sent alone, at their values in the frame (more
    /// than the frame's own where countering parts are left out).
    pub together: usize,
    /// The vertex most of the frame's turned triangles share: mesh, vertex, how many.
    pub around: Option<(MeshId, u32, usize)>,
}

/// Poses a scene for frames and counts the triangles turned over, as `play` counts them.
///
/// A triangle is turned over when its normal turns by more than 90° from its neutral normal
/// ([`fdt_render::pose::flipped_triangles`]), measured in its mesh's own coordinates: the
/// tables deform a mesh there, and the Transforms above it (the head's pitch, yaw and roll, an
/// eyeball's turn) move it rigidly, which turns nothing over. Measured in the world, a head
/// pitch of a quarter of a degree would count a triangle the lips had turned by 89.9°.
pub struct FoldCounter<'a> {
    scene: &'a Scene,
    ev: &'a Evaluator,
    tris: Vec<Vec<[u32; 3]>>,
}

impl<'a> FoldCounter<'a> {
    /// The counter of `scene` animated by `ev`.
    pub fn new(scene: &'a Scene, ev: &'a Evaluator) -> Self {
        FoldCounter {
            scene,
            ev,
            tris: (0..scene.meshes.len())
                .map(|i| fdt_render::pose::mesh_triangles(scene, MeshId(i as u32)))
                .collect(),
        }
    }

    /// The triangles `frame` turns over, mesh by mesh, in mesh and triangle order.
    pub fn turned(&self, frame: &FapValues) -> Vec<(MeshId, [u32; 3])> {
        let posed = fdt_render::pose::posed_scene(self.scene, self.ev, frame);
        let mut out = Vec::new();
        for (m, (neutral, posed)) in self.scene.meshes.iter().zip(&posed.meshes).enumerate() {
            out.extend(
                fdt_render::pose::flipped_triangles(
                    &neutral.positions,
                    &posed.positions,
                    &self.tris[m],
                )
                .map(|t| (MeshId(m as u32), t)),
            );
        }
        out
    }

    /// How many triangles `frame` turns over.
    pub fn count(&self, frame: &FapValues) -> usize {
        self.turned(frame).len()
    }

    /// Takes one frame apart (see the module); `None` when it turns nothing over.
    pub fn explain(&self, index: usize, frame: &FapValues) -> Option<FrameFolds> {
        let turned = self.turned(frame);
        if turned.is_empty() {
            return None;
        }
        let all = parts(frame);
        let alone: Vec<(Part, usize)> = all
            .iter()
            .map(|&p| (p, self.count(&only(frame, &[p]))))
            .filter(|(_, n)| *n > 0)
            .collect();
        let without: Vec<(Part, usize)> = all
            .iter()
            .map(|&p| {
                let rest: Vec<Part> = all.iter().copied().filter(|&q| q != p).collect();
                (p, self.count(&only(frame, &rest)))
            })
            .collect();
        let mut needed: Vec<(Part, usize)> = without
            .iter()
            .copied()
            .filter(|(_, n)| *n < turned.len())
            .collect();
        needed.sort_by_key(|&(p, n)| (n, p));
        let mut countering: Vec<(Part, usize)> = without
            .into_iter()
            .filter(|(_, n)| *n > turned.len())
            .collect();
        countering.sort_by_key(|&(p, n)| (std::cmp::Reverse(n), p));
        let keep: Vec<Part> = needed.iter().map(|(p, _)| *p).collect();
        let together = if keep.is_empty() {
            0
        } else {
            self.count(&only(frame, &keep))
        };
        Some(FrameFolds {
            frame: index,
            turned: turned.len(),
            sent: all.len(),
            alone,
            needed,
            countering,
            together,
            around: most_shared_vertex(&turned),
        })
    }

    /// [`FoldCounter::explain`] for every frame, in parallel, in frame order.
    pub fn explain_all(&self, frames: &[FapValues]) -> Vec<FrameFolds> {
        frames
            .par_iter()
            .enumerate()
            .filter_map(|(i, f)| self.explain(i, f))
            .collect()
    }
}

/// The vertex the most triangles of `turned` share (the lowest mesh and number among equals).
fn most_shared_vertex(turned: &[(MeshId, [u32; 3])]) -> Option<(MeshId, u32, usize)> {
    let mut count: BTreeMap<(MeshId, u32), usize> = BTreeMap::new();
    for (m, t) in turned {
        for &v in t {
            *count.entry((*m, v)).or_default() += 1;
        }
    }
    // The first of the most shared in key order: `max_by_key` keeps the last, so compare
    // keys reversed.
    count
        .into_iter()
        .max_by(|a, b| a.1.cmp(&b.1).then(b.0.cmp(&a.0)))
        .map(|((m, v), n)| (m, v, n))
}

/// The explanation as text: one block per folding frame, then the parts ranked by the
/// folding frames that need them. `fps` dates the frames; `mesh_label` names a mesh as
/// `explain --vertex` takes it.
pub fn render(folds: &[FrameFolds], fps: f64, mesh_label: impl Fn(MeshId) -> String) -> String {
    let mut s = String::new();
    if folds.is_empty() {
        s.push_str("no frame turns a triangle over\n");
        return s;
    }
    let list = |parts: &[(Part, usize)]| -> String {
        parts
            .iter()
            .map(|(p, n)| format!("{} ({n})", p.label()))
            .collect::<Vec<_>>()
            .join(", ")
    };
    for f in folds {
        let at = if fps > 0.0 {
            format!(" at {:.3} s", f.frame as f64 / fps)
        } else {
            String::new()
        };
        let _ = writeln!(
            s,
            "frame {}{at}: {} triangle{} turned over, {} part{} sent",
            f.frame,
            f.turned,
            plural(f.turned),
            f.sent,
            plural(f.sent)
        );
        if f.alone.is_empty() {
            let _ = writeln!(s, "  alone: none turns a triangle over");
        } else {
            let _ = writeln!(s, "  alone (triangles): {}", list(&f.alone));
        }
        if f.needed.is_empty() {
            let _ = writeln!(
                s,
                "  needed: none (leaving any one part out turns as many over)"
            );
        } else {
            let _ = writeln!(s, "  needed (triangles without it): {}", list(&f.needed));
            let _ = writeln!(
                s,
                "  together: the needed parts alone turn {} over",
                f.together
            );
        }
        if !f.countering.is_empty() {
            let _ = writeln!(
                s,
                "  countering (triangles without it): {}",
                list(&f.countering)
            );
        }
        if let Some((m, v, n)) = f.around {
            let _ = writeln!(
                s,
                "  around: {n} of them share vertex {}:{v} (`fdt-build explain MODEL SEMANTICS --vertex {}:{v}`)",
                mesh_label(m),
                mesh_label(m)
            );
        }
    }
    let mut by_part: BTreeMap<Part, (usize, usize)> = BTreeMap::new();
    for f in folds {
        for (p, _) in &f.needed {
            let e = by_part.entry(*p).or_default();
            e.0 += 1;
            e.1 += f.turned;
        }
    }
    let mut ranked: Vec<(Part, (usize, usize))> = by_part.into_iter().collect();
    ranked.sort_by_key(|&(p, (frames, tris))| {
        (std::cmp::Reverse(frames), std::cmp::Reverse(tris), p)
    });
    let total: usize = folds.iter().map(|f| f.turned).sum();
    let _ = writeln!(
        s,
        "{} folding frame{}, {total} triangle-frames; needed most often:",
        folds.len(),
        plural(folds.len())
    );
    for (p, (frames, tris)) in ranked.iter().take(12) {
        let _ = writeln!(
            s,
            "  {}: in {frames} frame{} ({tris} triangle-frames)",
            p.label(),
            plural(*frames)
        );
    }
    s
}

fn plural(n: usize) -> &'static str {
    if n == 1 { "" } else { "s" }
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
    }

    #[test]
    fn the_most_shared_vertex_is_the_first_among_equals() {
        let m = MeshId(0);
        let turned = [(m, [4, 5, 6]), (m, [5, 6, 7]), (MeshId(1), [0, 1, 2])];
        // 5 and 6 are both in two triangles: 5 comes first.
        assert_eq!(most_shared_vertex(&turned), Some((m, 5, 2)));
        assert_eq!(most_shared_vertex(&[]), None);
    }
}
