//! Pictures of the shipped models with their feature points marked and labelled: front, right
//! side and lower face of each, and a midline section of the multi-object heads.
//!
//! Each model is read with this crate's own readers ([`crate::obj`], [`crate::vrml_read`]), its
//! feature points resolved with [`crate::semantics`], and drawn with [`crate::raster`]. The
//! output is deterministic: `fdt-headgen-pictures` writes the same PNG bytes on every run.

use crate::raster::{Canvas, DrawMesh, View, ViewDir, text_width};
use crate::semantics::{Fp, Resolved, object_meshes, resolve, scene_from_obj, standard_fps};
use fdt_scene::{NodeKind, Scene};
use glam::{DVec2, DVec3};
use std::path::Path;

/// One model to draw: a name for the pictures, its mesh and semantics (paths from the repository
/// root) and whether it gets a midline section.
#[derive(Debug, Clone, Copy)]
pub struct ModelSpec {
    /// Prefix of the picture files.
    pub name: &'static str,
    /// The mesh file.
    pub mesh: &'static str,
    /// Its semantics file.
    pub semantics: &'static str,
    /// Whether to draw a midline section (models with inner objects).
    pub section: bool,
}

/// The models the documentation shows.
pub const MODELS: [ModelSpec; 3] = [
    ModelSpec {
        name: "mediapipe-face",
        mesh: "models/mediapipe-face/mediapipe-face.obj",
        semantics: "models/mediapipe-face/semantics.toml",
        section: false,
    },
    ModelSpec {
        name: "reference-head",
        mesh: "models/reference-head/reference-head.wrl",
        semantics: "models/reference-head/semantics.toml",
        section: true,
    },
    ModelSpec {
        name: "small-head",
        mesh: "tests/heads/small-head.wrl",
        semantics: "tests/heads/small-head.toml",
        section: true,
    },
];

/// A file as text, with its path in the error.
fn read(p: &Path) -> Result<String, String> {
    std::fs::read_to_string(p).map_err(|e| format!("cannot read {}: {e}", p.display()))
}

/// Renders every picture of every model in [`MODELS`]; returns (file name, PNG bytes) pairs in a
/// fixed order. `root` is the repository root.
pub fn render_all(root: &Path) -> Result<Vec<(String, Vec<u8>)>, String> {
    let mut files = Vec::new();
    let standard = standard_fps(&read(&root.join("semantics/mpeg4/feature_points.toml"))?)?;
    for m in &MODELS {
        let mesh_path = root.join(m.mesh);
        let text = read(&mesh_path)?;
        let (scene, colors) = if m.mesh.ends_with(".obj") {
            let obj = crate::obj::read_obj(&text).map_err(|e| format!("{}: {e}", m.mesh))?;
            let stem = mesh_path
                .file_stem()
                .and_then(|s| s.to_str())
                .unwrap_or("mesh");
            (scene_from_obj(stem, &obj), vec![Vec::new()])
        } else {
            let v = crate::vrml_read::read_vrml(&text).map_err(|e| format!("{}: {e}", m.mesh))?;
            (v.scene, v.colors)
        };
        let sem = resolve(&read(&root.join(m.semantics))?, &scene, &standard)
            .map_err(|e| format!("{}:\n  {}", m.semantics, e.join("\n  ")))?;
        // name suffix, direction, section, zoom on the mouth
        let mut views = vec![
            ("front", ViewDir::Front, false, false),
            ("side", ViewDir::RightSide, false, false),
            ("mouth", ViewDir::Front, false, true),
        ];
        if m.section {
            views.push(("section", ViewDir::RightSide, true, false));
        }
        for (suffix, dir, section, zoom) in views {
            let png = picture(&scene, &colors, &sem, dir, section, zoom)?;
            files.push((format!("{}-{suffix}.png", m.name), png));
        }
    }
    Ok(files)
}

/// Marker colour per FP group.
fn group_color(g: u8) -> [u8; 3] {
    match g {
        2 => [220, 30, 30],
        3 => [30, 90, 230],
        4 => [150, 80, 20],
        5 => [20, 160, 60],
        6 => [210, 40, 200],
        7 => [0, 0, 0],
        8 => [255, 140, 0],
        9 => [130, 40, 200],
        10 => [0, 150, 150],
        _ => [90, 90, 90],
    }
}

/// Draws one picture. `zoom` frames the mouth (the lip corners 8.3/8.4) three times larger.
fn picture(
    scene: &Scene,
    colors: &[Vec<DVec3>],
    sem: &Resolved,
    dir: ViewDir,
    section: bool,
    zoom: bool,
) -> Result<Vec<u8>, String> {
    let (w, h) = (1000usize, 1200usize);
    // Frame the skin.
    let skin = sem.roles.get("skin").ok_or("no skin role")?;
    let mut lo = DVec3::splat(f64::INFINITY);
    let mut hi = DVec3::splat(f64::NEG_INFINITY);
    for m in object_meshes(scene, skin) {
        for p in scene.world_positions(m) {
            lo = lo.min(p);
            hi = hi.max(p);
        }
    }
    let size = hi - lo;
    let (sw, sh) = match dir {
        ViewDir::Front => (size.x, size.y),
        ViewDir::RightSide => (size.z, size.y),
    };
    let mut scale = (w as f64 / (sw * 1.25)).min(h as f64 / (sh * 1.25));
    let mut center = (lo + hi) * 0.5;
    if zoom {
        let corner = |l: &str| {
            l.parse()
                .ok()
                .and_then(|f: Fp| sem.points.get(&f))
                .map(|r| r.position)
        };
        if let (Some(a), Some(b)) = (corner("8.3"), corner("8.4")) {
            center = (a + b) * 0.5;
            scale = w as f64 / ((a - b).length() * 2.6);
        }
    }
    let view = View {
        dir,
        center,
        scale,
        section_x: section.then_some(-0.02),
    };
    let mut canvas = Canvas::new(w, h, [236, 238, 242]);
    for (mi, mesh) in scene.meshes.iter().enumerate() {
        let pos = scene.world_positions(fdt_scene::MeshId(mi as u32));
        let own = colors.get(mi).filter(|c| c.len() == pos.len());
        let cols: Vec<DVec3> = match own {
            Some(c) => c.clone(),
            None => {
                let mat = mesh
                    .node
                    .and_then(|n| match &scene.node(n).kind {
                        NodeKind::Shape { appearance, .. } => appearance.material,
                        _ => None,
                    })
                    .map(|id| scene.materials[id.0 as usize].diffuse_color)
                    .unwrap_or(DVec3::new(0.87, 0.68, 0.56));
                vec![mat; pos.len()]
            }
        };
        canvas.draw_mesh(
            &view,
            &DrawMesh {
                positions: &pos,
                triangles: &mesh.triangles,
                colors: &cols,
            },
        );
    }
    // Markers first (all), then labels placed to avoid each other and the markers.
    let mut shown: Vec<(Fp, DVec2, bool)> = Vec::new();
    for (fp, r) in &sem.points {
        let p = r.position;
        let keep = match (dir, section) {
            (ViewDir::Front, _) => true,
            (ViewDir::RightSide, false) => p.x <= 0.3,
            (ViewDir::RightSide, true) => p.x.abs() <= 0.5,
        };
        if !keep {
            continue;
        }
        let (s, depth) = view.project(p, w, h);
        if s.x < 0.0 || s.y < 0.0 || s.x >= w as f64 || s.y >= h as f64 {
            continue;
        }
        let tol = 0.15;
        let visible = canvas.depth_at(s.x.floor() as i64, s.y.floor() as i64) <= depth + tol;
        // From the side, hidden points would sit on top of visible ones: leave them out.
        if !visible && dir == ViewDir::RightSide && !section {
            continue;
        }
        shown.push((*fp, s, visible));
    }
    for &(fp, s, visible) in &shown {
        let c = group_color(fp.0);
        if visible {
            canvas.marker(s, 4.5, Some(c), [0, 0, 0]);
        } else {
            canvas.marker(s, 4.5, None, c);
        }
    }
    let mut boxes: Vec<(i64, i64, i64, i64)> = shown
        .iter()
        .map(|(_, s, _)| {
            (
                s.x as i64 - 5,
                s.y as i64 - 5,
                s.x as i64 + 5,
                s.y as i64 + 5,
            )
        })
        .collect();
    let fscale = 2;
    let offsets: Vec<DVec2> = [8.0f64, 18.0, 30.0, 44.0]
        .iter()
        .flat_map(|&r| {
            (0..8).map(move |k| {
                let a = std::f64::consts::TAU * k as f64 / 8.0 - std::f64::consts::FRAC_PI_4;
                DVec2::new(a.cos(), a.sin()) * r
            })
        })
        .collect();
    for &(fp, s, visible) in &shown {
        let label = fp.to_string();
        let (tw, th) = (text_width(&label, fscale), 7 * fscale);
        let rect_at = |o: DVec2| {
            // Put the label on the side of the offset so it grows away from the marker.
            let x = if o.x >= 0.0 {
                s.x + o.x
            } else {
                s.x + o.x - tw as f64
            };
            let y = if o.y >= 0.0 {
                s.y + o.y
            } else {
                s.y + o.y - th as f64
            };
            (x as i64, y as i64, x as i64 + tw, y as i64 + th)
        };
        let free = |r: (i64, i64, i64, i64), boxes: &[(i64, i64, i64, i64)]| {
            r.0 >= 0
                && r.1 >= 0
                && r.2 < w as i64
                && r.3 < h as i64
                && boxes
                    .iter()
                    .all(|b| r.2 + 1 < b.0 || b.2 + 1 < r.0 || r.3 + 1 < b.1 || b.3 + 1 < r.1)
        };
        let chosen = offsets
            .iter()
            .map(|&o| (o, rect_at(o)))
            .find(|&(_, r)| free(r, &boxes));
        let (o, r) = chosen.unwrap_or((offsets[0], rect_at(offsets[0])));
        if o.length() > 10.0 {
            let anchor = DVec2::new(
                if o.x >= 0.0 { r.0 as f64 } else { r.2 as f64 },
                (r.1 + r.3) as f64 / 2.0,
            );
            canvas.line(s + o.normalize() * 5.0, anchor, [60, 60, 60]);
        }
        let ink = if visible { [0, 0, 0] } else { [110, 110, 110] };
        canvas.text(
            DVec2::new(r.0 as f64, r.1 as f64),
            &label,
            fscale,
            ink,
            [255, 255, 255],
        );
        boxes.push(r);
    }
    canvas.to_png()
}
