//! The rasteriser: orthographic projection, z-buffer, Lambert shading with interpolated vertex
//! normals, 2×2 supersampling.

use fdt_scene::{MeshId, NodeKind, Scene};
use glam::DVec3;

use crate::image::{BACKGROUND, Image};
use crate::pose::mesh_triangles;

/// Supersampling factor per axis (the picture is drawn this much larger, then averaged).
const SS: u32 = 2;

/// The colour of a vertex [`ColoredMesh`] gives none.
const GREY: [f64; 3] = [0.8, 0.8, 0.8];

/// An orthographic view: screen axes in world coordinates and the mapping to pixels.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct View {
    /// World direction of the screen's +x.
    pub right: DVec3,
    /// World direction of the screen's +y (up).
    pub up: DVec3,
    /// World point at the centre of the picture.
    pub center: DVec3,
    /// Pixels per world unit.
    pub scale: f64,
    /// Picture width in pixels.
    pub width: u32,
    /// Picture height in pixels.
    pub height: u32,
}

impl View {
    /// The front view (looking down −z, +y up: the VRML and glTF convention for faces) that
    /// fits `points` into a `height`-pixel-high picture with a 5 % margin; the width follows
    /// the points' aspect ratio.
    pub fn fit_front<'a>(points: impl IntoIterator<Item = &'a DVec3>, height: u32) -> View {
        View::fit(points, DVec3::X, DVec3::Y, height)
    }

    /// Like [`View::fit_front`] with the screen axes `right` and `up` (made orthonormal).
    pub fn fit<'a>(
        points: impl IntoIterator<Item = &'a DVec3>,
        right: DVec3,
        up: DVec3,
        height: u32,
    ) -> View {
        let right = right.try_normalize().unwrap_or(DVec3::X);
        let up = (up - right * up.dot(right))
            .try_normalize()
            .unwrap_or(DVec3::Y);
        let (mut lo, mut hi) = ([f64::INFINITY; 2], [f64::NEG_INFINITY; 2]);
        let mut depth = 0.0;
        let mut n = 0usize;
        let toward = right.cross(up);
        for p in points {
            if !p.is_finite() {
                continue;
            }
            let (x, y) = (p.dot(right), p.dot(up));
            lo = [lo[0].min(x), lo[1].min(y)];
            hi = [hi[0].max(x), hi[1].max(y)];
            depth += p.dot(toward);
            n += 1;
        }
        let height = height.max(8);
        if n == 0 {
            return View {
                right,
                up,
                center: DVec3::ZERO,
                scale: 1.0,
                width: height,
                height,
            };
        }
        let (w, h) = ((hi[0] - lo[0]).max(1e-12), (hi[1] - lo[1]).max(1e-12));
        let scale = f64::from(height) * 0.9 / h;
        let width = ((w * scale / 0.9).ceil() as u32).clamp(8, height * 4);
        let scale = scale.min(f64::from(width) * 0.9 / w);
        let center =
            right * (lo[0] + hi[0]) / 2.0 + up * (lo[1] + hi[1]) / 2.0 + toward * depth / n as f64;
        View {
            right,
            up,
            center,
            scale,
            width,
            height,
        }
    }

    /// The direction from the scene towards the viewer.
    pub fn toward(&self) -> DVec3 {
        self.right.cross(self.up)
    }
}

/// One mesh to draw: world positions, outward triangles and a diffuse colour (0..1).
#[derive(Debug, Clone)]
pub struct DrawMesh<'a> {
    /// World positions.
    pub positions: &'a [DVec3],
    /// Triangles (indices into `positions`; out-of-range ones are skipped).
    pub triangles: &'a [[u32; 3]],
    /// Diffuse colour, linear 0..1.
    pub color: [f64; 3],
}

/// The diffuse colour of a mesh's material, light grey without one.
pub fn mesh_color(scene: &Scene, mesh: MeshId) -> [f64; 3] {
    let m = scene.meshes.get(mesh.0 as usize).and_then(|m| m.node);
    let mat = m
        .and_then(|n| scene.nodes.get(n.0 as usize))
        .and_then(|n| match &n.kind {
            NodeKind::Shape { appearance, .. } => appearance.material,
            _ => None,
        })
        .and_then(|id| scene.materials.get(id.0 as usize));
    mat.map_or([0.8, 0.8, 0.8], |m| m.diffuse_color.to_array())
}

/// Draws `meshes` in `view`: nearest surface wins, shaded `0.25 + 0.75·|n·l|` with a light
/// from the upper left front; both sides of a triangle are lit (mouth interiors show).
pub fn render(view: &View, meshes: &[DrawMesh<'_>]) -> Image {
    let layers: Vec<Layer<'_>> = meshes
        .iter()
        .map(|m| Layer {
            positions: m.positions,
            triangles: m.triangles,
            color: Paint::Uniform(m.color),
        })
        .collect();
    draw(view, &layers)
}

/// One mesh to draw with a colour per vertex (a weight heat map, highlighted vertices).
#[derive(Debug, Clone)]
pub struct ColoredMesh<'a> {
    /// World positions.
    pub positions: &'a [DVec3],
    /// Triangles (indices into `positions`; out-of-range ones are skipped).
    pub triangles: &'a [[u32; 3]],
    /// Diffuse colour of each vertex, linear 0..1, interpolated across triangles; a vertex
    /// without one is light grey.
    pub colors: &'a [[f64; 3]],
}

/// Like [`render`], with colours interpolated from the vertices.
///
/// ```
/// use fdt_render::raster::{ColoredMesh, View, render_colored};
/// use glam::DVec3;
/// let p = [DVec3::new(0., 0., 0.), DVec3::new(1., 0., 0.), DVec3::new(0., 1., 0.)];
/// let c = [[1., 0., 0.], [0., 1., 0.], [0., 0., 1.]];
/// let img = render_colored(&View::fit_front(&p, 32), &[ColoredMesh { positions: &p, triangles: &[[0, 1, 2]], colors: &c }]);
/// assert!(img.pixels.iter().any(|px| px[0] > px[2]) && img.pixels.iter().any(|px| px[2] > px[0]));
/// ```
pub fn render_colored(view: &View, meshes: &[ColoredMesh<'_>]) -> Image {
    let layers: Vec<Layer<'_>> = meshes
        .iter()
        .map(|m| Layer {
            positions: m.positions,
            triangles: m.triangles,
            color: Paint::PerVertex(m.colors),
        })
        .collect();
    draw(view, &layers)
}

/// How a mesh is coloured.
enum Paint<'a> {
    /// One colour (the original [`render`]: the exact same arithmetic as before).
    Uniform([f64; 3]),
    /// A colour per vertex.
    PerVertex(&'a [[f64; 3]]),
}

struct Layer<'a> {
    positions: &'a [DVec3],
    triangles: &'a [[u32; 3]],
    color: Paint<'a>,
}

impl View {
    /// The pixel position of a world point (x right, y down, in picture pixels).
    pub fn project(&self, p: DVec3) -> (f64, f64) {
        let (cx, cy) = (self.center.dot(self.right), self.center.dot(self.up));
        (
            (p.dot(self.right) - cx) * self.scale + f64::from(self.width) / 2.0,
            f64::from(self.height) / 2.0 - (p.dot(self.up) - cy) * self.scale,
        )
    }
}

fn draw(view: &View, meshes: &[Layer<'_>]) -> Image {
    let (w, h) = (view.width * SS, view.height * SS);
    let mut color = vec![
        [
            BACKGROUND[0] as f32,
            BACKGROUND[1] as f32,
            BACKGROUND[2] as f32
        ];
        (w * h) as usize
    ];
    let mut zbuf = vec![f64::NEG_INFINITY; (w * h) as usize];
    let toward = view.toward();
    let light = (toward * 0.85 + view.up * 0.45 - view.right * 0.3).normalize();
    let s = view.scale * f64::from(SS);
    let (cx, cy) = (view.center.dot(view.right), view.center.dot(view.up));
    for m in meshes {
        let n = m.positions.len();
        // Area-weighted vertex normals, for smooth shading.
        let mut normals = vec![DVec3::ZERO; n];
        for t in m.triangles {
            if t.iter().any(|&i| i as usize >= n) {
                continue;
            }
            let [a, b, c] = t.map(|i| m.positions[i as usize]);
            let fnorm = (b - a).cross(c - a);
            for &i in t {
                normals[i as usize] += fnorm;
            }
        }
        let screen: Vec<[f64; 3]> = m
            .positions
            .iter()
            .map(|p| {
                [
                    (p.dot(view.right) - cx) * s + f64::from(w) / 2.0,
                    f64::from(h) / 2.0 - (p.dot(view.up) - cy) * s,
                    p.dot(toward),
                ]
            })
            .collect();
        for t in m.triangles {
            if t.iter().any(|&i| i as usize >= n) {
                continue;
            }
            let [a, b, c] = t.map(|i| screen[i as usize]);
            if !(a.iter().chain(&b).chain(&c).all(|v| v.is_finite())) {
                continue;
            }
            let area = (b[0] - a[0]) * (c[1] - a[1]) - (b[1] - a[1]) * (c[0] - a[0]);
            if area.abs() < 1e-12 {
                continue;
            }
            let [na, nb, nc] = t.map(|i| normals[i as usize]);
            let x0 = a[0].min(b[0]).min(c[0]).floor().max(0.0) as u32;
            let x1 = (a[0].max(b[0]).max(c[0]).ceil().min(f64::from(w))) as u32;
            let y0 = a[1].min(b[1]).min(c[1]).floor().max(0.0) as u32;
            let y1 = (a[1].max(b[1]).max(c[1]).ceil().min(f64::from(h))) as u32;
            for y in y0..y1 {
                let py = f64::from(y) + 0.5;
                for x in x0..x1 {
                    let px = f64::from(x) + 0.5;
                    let wa = ((b[0] - px) * (c[1] - py) - (b[1] - py) * (c[0] - px)) / area;
                    let wb = ((c[0] - px) * (a[1] - py) - (c[1] - py) * (a[0] - px)) / area;
                    let wc = 1.0 - wa - wb;
                    // A little slack, so that pixels on a shared edge are not lost to rounding.
                    if wa < -1e-9 || wb < -1e-9 || wc < -1e-9 {
                        continue;
                    }
                    let z = wa * a[2] + wb * b[2] + wc * c[2];
                    let i = (y * w + x) as usize;
                    if z <= zbuf[i] {
                        continue;
                    }
                    zbuf[i] = z;
                    let nrm = (na * wa + nb * wb + nc * wc)
                        .try_normalize()
                        .unwrap_or(toward);
                    let shade = 0.25 + 0.75 * nrm.dot(light).abs();
                    let base = match m.color {
                        Paint::Uniform(c) => c,
                        Paint::PerVertex(cs) => {
                            let get = |k: usize| cs.get(t[k] as usize).copied().unwrap_or(GREY);
                            let [ca, cb, cc] = [get(0), get(1), get(2)];
                            [0, 1, 2].map(|k| ca[k] * wa + cb[k] * wb + cc[k] * wc)
                        }
                    };
                    color[i] = base.map(|c| (c * shade * 255.0).clamp(0.0, 255.0) as f32);
                }
            }
        }
    }
    // Average each SS×SS block.
    let mut img = Image::new(view.width, view.height, BACKGROUND);
    for y in 0..view.height {
        for x in 0..view.width {
            let mut acc = [0.0f32; 3];
            for dy in 0..SS {
                for dx in 0..SS {
                    let c = color[((y * SS + dy) * w + x * SS + dx) as usize];
                    for k in 0..3 {
                        acc[k] += c[k];
                    }
                }
            }
            let n = (SS * SS) as f32;
            img.pixels[(y * view.width + x) as usize] = acc.map(|v| (v / n).round() as u8);
        }
    }
    img
}

/// Draws every mesh of `scene` (its current positions, in world coordinates) in `view`.
pub fn render_scene(scene: &Scene, view: &View) -> Image {
    let positions = crate::pose::world_positions(scene);
    let tris: Vec<Vec<[u32; 3]>> = (0..scene.meshes.len())
        .map(|i| mesh_triangles(scene, MeshId(i as u32)))
        .collect();
    let meshes: Vec<DrawMesh<'_>> = (0..scene.meshes.len())
        .map(|i| DrawMesh {
            positions: &positions[i],
            triangles: &tris[i],
            color: mesh_color(scene, MeshId(i as u32)),
        })
        .collect();
    render(view, &meshes)
}
