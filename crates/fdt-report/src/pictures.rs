//! The report's pictures, drawn with the project's software rasteriser ([`fdt_render`]):
//! every FAP's region as a heat map of its weight (front and side), the feature points on
//! the neutral face, and every viseme and expression at full intensity with the triangles
//! that fold over in red.
//!
//! Pictures are PNG bytes; the HTML page embeds them as `data:` URIs.

use crate::collect::high_level_values;
use fdt_model::{Compiled, Context, Why, metrics};
use fdt_render::image::Image;
use fdt_render::raster::{ColoredMesh, View, render_colored};
use fdt_scene::MeshId;
use fdt_semantics::FaceModel;
use fdt_semantics::fap_impl::MoveKind;
use fdt_table::Evaluator;
use glam::DVec3;
use rayon::prelude::*;
use std::collections::{BTreeMap, BTreeSet};

/// Picture sizes.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct PictureOptions {
    /// Height of each FAP's heat-map tiles and of each expression/viseme picture.
    pub tile_height: u32,
    /// Height of the feature-point pictures.
    pub large_height: u32,
    /// Height of each posed expression and viseme.
    pub pose_height: u32,
}

impl Default for PictureOptions {
    fn default() -> PictureOptions {
        PictureOptions {
            tile_height: 120,
            large_height: 440,
            pose_height: 170,
        }
    }
}

/// One PNG picture.
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct Png {
    /// The encoded file.
    pub bytes: Vec<u8>,
    /// Width in pixels.
    pub width: u32,
    /// Height in pixels.
    pub height: u32,
}

/// A feature point's place in the two large pictures.
#[derive(Debug, Clone, PartialEq)]
pub struct Marker {
    /// Its label.
    pub fp: String,
    /// Pixel position in the front picture.
    pub front: (f64, f64),
    /// Pixel position in the side picture.
    pub side: (f64, f64),
    /// False when the side picture shows it from behind the surface (drawn hollow).
    pub side_visible: bool,
}

/// Every picture of a report.
#[derive(Debug, Clone, PartialEq, Default)]
pub struct Pictures {
    /// Per low-level FAP: (front, side) heat maps of its weight.
    pub faps: BTreeMap<u8, (Png, Png)>,
    /// Per (fap, select) of the visemes and expressions: the posed face from the front.
    pub high_level: BTreeMap<(u8, u8), Png>,
    /// The neutral face from the front and the side, large, for the FP markers.
    pub neutral: Option<(Png, Png)>,
    /// Where each FP lands in `neutral`.
    pub markers: Vec<Marker>,
    /// The skin from the front and the side with the vertices no low-level FAP moves marked.
    pub unmoved: Option<(Png, Png)>,
}

/// The skin, where no FAP acts.
const SKIN: [f64; 3] = [0.80, 0.78, 0.76];

/// Heat ramp for weights in (0, 1]: blue (little) through cyan and yellow to red (full).
pub fn heat(w: f64) -> [f64; 3] {
    const STOPS: [[f64; 3]; 5] = [
        [0.20, 0.30, 0.85],
        [0.10, 0.70, 0.85],
        [0.45, 0.85, 0.35],
        [0.98, 0.78, 0.15],
        [0.85, 0.10, 0.08],
    ];
    let w = if w.is_nan() { 0.0 } else { w };
    let t = w.clamp(0.0, 1.0) * (STOPS.len() - 1) as f64;
    let i = (t.floor() as usize).min(STOPS.len() - 2);
    let f = t - i as f64;
    [0, 1, 2].map(|k| STOPS[i][k] * (1.0 - f) + STOPS[i + 1][k] * f)
}

fn png(img: &Image) -> Png {
    Png {
        bytes: img.to_png().unwrap_or_default(),
        width: img.width,
        height: img.height,
    }
}

/// The two views every picture uses: front and the face's right side (nose to the right),
/// fitted to the skin.
fn views(ctx: &Context, height: u32) -> (View, View) {
    let skin = ctx.role_meshes("skin");
    let pts: Vec<DVec3> = if skin.is_empty() {
        ctx.meshes.iter().flat_map(|g| g.world.clone()).collect()
    } else {
        skin.iter()
            .filter_map(|&m| ctx.mesh(m))
            .flat_map(|g| g.world.clone())
            .collect()
    };
    let f = &ctx.frame;
    (
        View::fit(&pts, f.x, f.y, height),
        View::fit(&pts, f.z, f.y, height),
    )
}

/// The side view from the face's left (+x), nose to the left.
fn left_view(ctx: &Context, height: u32) -> View {
    let (_, right) = views(ctx, height);
    let f = &ctx.frame;
    View {
        right: -f.z,
        ..right
    }
}

/// Draws all meshes at `positions` with per-vertex colours.
fn draw_mesh_set(
    ctx: &Context,
    view: &View,
    positions: &[Vec<DVec3>],
    colors: &[Vec<[f64; 3]>],
) -> Image {
    let meshes: Vec<ColoredMesh<'_>> = ctx
        .meshes
        .iter()
        .enumerate()
        .filter_map(|(i, g)| {
            Some(ColoredMesh {
                positions: positions.get(i)?,
                triangles: &g.triangles,
                colors: colors.get(i)?,
            })
        })
        .collect();
    render_colored(view, &meshes)
}

/// The resting colour of every vertex: the skin grey, other objects their material.
fn base_colors(ctx: &Context) -> Vec<Vec<[f64; 3]>> {
    let skin: BTreeSet<MeshId> = ctx.role_meshes("skin").into_iter().collect();
    ctx.meshes
        .iter()
        .map(|g| {
            let c = if skin.contains(&g.id) {
                SKIN
            } else {
                fdt_render::raster::mesh_color(&ctx.model.scene, g.id).map(|c| 0.35 + 0.5 * c)
            };
            vec![c; g.world.len()]
        })
        .collect()
}

/// Draws every picture of a report.
pub fn draw(model: &FaceModel, compiled: &Compiled, opts: &PictureOptions) -> Pictures {
    let ctx = Context::new(model);
    let eval = Evaluator::new(&compiled.tables);
    let (front, side) = views(&ctx, opts.tile_height);
    let left = left_view(&ctx, opts.tile_height);
    let (pose_front, _) = views(&ctx, opts.pose_height);
    let neutral = metrics::neutral(&ctx);
    let base = base_colors(&ctx);
    let index: BTreeMap<&str, MeshId> = ctx
        .meshes
        .iter()
        .map(|g| (g.target.as_str(), g.id))
        .collect();

    let low: Vec<u8> = compiled
        .tables
        .tables
        .iter()
        .filter(|t| t.fap_id >= 3 && t.high_level_select == 1)
        .map(|t| t.fap_id)
        .collect();
    let faps: BTreeMap<u8, (Png, Png)> = low
        .par_iter()
        .map(|&n| {
            let mut colors = base.clone();
            let weights = fap_weights(&ctx, &eval, compiled, n, &index, &neutral);
            // Show the side the FAP acts on: the weighted mean of its vertices' face x.
            let (mut wx, mut ws) = (0.0, 0.0);
            for ((m, v), w) in &weights {
                if let Some(q) = ctx.mesh(*m).and_then(|g| g.face.get(*v as usize)) {
                    wx += w * q.x;
                    ws += w;
                }
            }
            let side = if ws > 0.0 && wx / ws > 1e-9 {
                &left
            } else {
                &side
            };
            for ((m, v), w) in weights {
                if let Some(c) = colors
                    .get_mut(m.0 as usize)
                    .and_then(|c| c.get_mut(v as usize))
                {
                    *c = heat(w);
                }
            }
            let a = png(&draw_mesh_set(&ctx, &front, &neutral, &colors));
            let b = png(&draw_mesh_set(&ctx, side, &neutral, &colors));
            (n, (a, b))
        })
        .collect::<Vec<_>>()
        .into_iter()
        .collect();

    let skip = metrics::skin_openings(&ctx);
    let hl: Vec<(u8, u8)> = compiled
        .tables
        .tables
        .iter()
        .filter(|t| t.fap_id <= 2)
        .map(|t| (t.fap_id, t.high_level_select))
        .collect();
    let high_level: BTreeMap<(u8, u8), Png> = hl
        .par_iter()
        .map(|&(f, s)| {
            let after = metrics::deform(&ctx, &eval, &high_level_values(f, s));
            let mut colors = base.clone();
            for (m, t) in metrics::normal_flips(&ctx, &neutral, &after, &skip) {
                let Some(g) = ctx.mesh(m) else { continue };
                if let Some(tri) = g.triangles.get(t as usize) {
                    for &v in tri {
                        if let Some(c) = colors[m.0 as usize].get_mut(v as usize) {
                            *c = [0.9, 0.05, 0.05];
                        }
                    }
                }
            }
            (
                (f, s),
                png(&draw_mesh_set(&ctx, &pose_front, &after, &colors)),
            )
        })
        .collect::<Vec<_>>()
        .into_iter()
        .collect();

    let (bf, bs) = views(&ctx, opts.large_height);
    let nf = png(&draw_mesh_set(&ctx, &bf, &neutral, &base));
    let ns = png(&draw_mesh_set(&ctx, &bs, &neutral, &base));
    // The side camera sees the near half of the head; FPs beyond the midline (the far cheek)
    // are drawn hollow.
    let toward_side = bs.toward();
    let span = ctx.face_scale();
    let origin = ctx.frame.origin;
    let markers = model
        .feature_points
        .values()
        .map(|fp| Marker {
            fp: fp.id.to_string(),
            front: bf.project(fp.position),
            side: bs.project(fp.position),
            side_visible: (fp.position - origin).dot(toward_side) >= -0.1 * span,
        })
        .collect();
    // Skin vertices in no low-level table: the parts of the face nothing animates.
    let skin = ctx.role_meshes("skin");
    let mut moved: BTreeSet<(MeshId, u32)> = BTreeSet::new();
    for t in compiled.tables.tables.iter().filter(|t| t.fap_id >= 3) {
        for m in &t.meshes {
            if let Some(&id) = index.get(m.target.as_str()) {
                moved.extend(m.indices.iter().map(|&v| (id, v)));
            }
        }
    }
    let mut colors = base.clone();
    for &m in &skin {
        if let Some(c) = colors.get_mut(m.0 as usize) {
            for (v, col) in c.iter_mut().enumerate() {
                if !moved.contains(&(m, v as u32)) {
                    *col = [0.75, 0.15, 0.65];
                }
            }
        }
    }
    let (uf, us) = views(&ctx, opts.pose_height);
    let unmoved = Some((
        png(&draw_mesh_set(&ctx, &uf, &neutral, &colors)),
        png(&draw_mesh_set(&ctx, &us, &neutral, &colors)),
    ));
    Pictures {
        faps,
        high_level,
        neutral: Some((nf, ns)),
        markers,
        unmoved,
    }
}

/// The weight of every vertex a FAP moves: from the provenance (the FP and rigid objects 1,
/// region vertices their weight), or, for object transforms, the vertex's displacement at the
/// range end relative to the largest.
fn fap_weights(
    ctx: &Context,
    eval: &Evaluator,
    compiled: &Compiled,
    n: u8,
    index: &BTreeMap<&str, MeshId>,
    neutral: &[Vec<DVec3>],
) -> Vec<((MeshId, u32), f64)> {
    let prov = compiled
        .provenance
        .faps
        .iter()
        .find(|p| p.fap == n && p.high_level_select == 1);
    let mut out = Vec::new();
    if let Some(p) = prov {
        for v in &p.vertices {
            let Some(&m) = index.get(v.target.as_str()) else {
                continue;
            };
            let w = match &v.why {
                Why::FeaturePoint { .. } | Why::Rigid { .. } => 1.0,
                Why::Weighted { weight, .. } | Why::Rotated { weight } => *weight,
                Why::Combined { .. } | Why::Opening => 1.0,
            };
            out.push(((m, v.vertex), w));
        }
    }
    let transform = ctx
        .model
        .fap_table
        .get(n)
        .is_some_and(|e| e.kind == MoveKind::Transform);
    if out.is_empty() && transform {
        out = transform_weights(ctx, eval, compiled, n, neutral);
    }
    out
}

/// Displacement magnitudes of an object transform at its range end, normalised.
fn transform_weights(
    ctx: &Context,
    eval: &Evaluator,
    compiled: &Compiled,
    n: u8,
    neutral: &[Vec<DVec3>],
) -> Vec<((MeshId, u32), f64)> {
    let Some(entry) = ctx.model.fap_table.get(n) else {
        return Vec::new();
    };
    let f = if entry.range[1].abs() >= entry.range[0].abs() {
        entry.range[1]
    } else {
        entry.range[0]
    };
    let mut scene = ctx.model.scene.clone();
    if fdt_model::pivot::insert_pivots(&mut scene, &compiled.added_pivots).is_err() {
        return Vec::new();
    }
    let posed = fdt_render::pose::posed_scene(&scene, eval, &metrics::single(n, f64::from(f)));
    let after = fdt_render::pose::world_positions(&posed);
    let mut d: Vec<((MeshId, u32), f64)> = Vec::new();
    for (i, (b, a)) in neutral.iter().zip(&after).enumerate() {
        for (v, (p, q)) in b.iter().zip(a).enumerate() {
            let x = p.distance(*q);
            if x > 0.0 {
                d.push(((MeshId(i as u32), v as u32), x));
            }
        }
    }
    let max = d.iter().map(|x| x.1).fold(0.0, f64::max);
    if max > 0.0 {
        for x in &mut d {
            // Even the pivot's neighbourhood shows: a floor keeps small motions visible.
            x.1 = 0.15 + 0.85 * x.1 / max;
        }
    }
    d
}

#[cfg(test)]
mod tests {
    use super::heat;

    #[test]
    fn the_ramp_runs_from_blue_to_red() {
        let lo = heat(0.0);
        let hi = heat(1.0);
        assert!(lo[2] > lo[0]);
        assert!(hi[0] > hi[2]);
        assert_eq!(heat(2.0), hi);
        assert_eq!(heat(f64::NAN), lo);
    }
}
