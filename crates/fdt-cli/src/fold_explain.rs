//! `fdt-build play`'s fold count and `--explain-folds`: which FAPs of a stream's frames turn
//! triangles over.
//!
//! The count is [`FoldCounter`]'s (every mesh of the scene, in its own coordinates); each
//! frame that turns a triangle over is taken apart by [`fdt_report::streams::explain_frame`]
//! with that count (each part alone, the parts needed and countering, the needed ones
//! together, the vertex most of its turned triangles share), and [`render`] writes it as
//! text, with the parts ranked by the number of folding frames that need them.

use std::fmt::Write as _;

use fdt_report::streams::{FrameFolds, Part};
use fdt_scene::{MeshId, Scene};
use fdt_table::{Evaluator, FapValues};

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

    /// Every frame that turns a triangle over taken apart
    /// ([`fdt_report::streams::explain_frame`] with this count), in parallel, in frame order.
    pub fn explain_all(&self, frames: &[FapValues]) -> Vec<FrameFolds> {
        fdt_report::streams::explain_all(frames, |f| self.turned(f))
    }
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
    let ranked = fdt_report::streams::ranked(folds);
    let total: usize = folds.iter().map(|f| f.turned).sum();
    let _ = writeln!(
        s,
        "{} folding frame{}, {total} triangle-frames; needed most often:",
        folds.len(),
        plural(folds.len())
    );
    for (p, frames, tris) in ranked.iter().take(12) {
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
