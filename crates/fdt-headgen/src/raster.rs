//! A small deterministic orthographic software rasteriser: z-buffered, smooth-shaded
//! triangles with two-sided lighting, an optional section plane, feature-point markers and
//! labels in a built-in bitmap font, written as PNG.

use glam::{DVec2, DVec3};

/// Which way the camera looks.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum ViewDir {
    /// From the front (+z) towards −z; screen right = +x (the face's left).
    Front,
    /// From the face's right (−x) towards +x; screen right = +z (the face looks right).
    RightSide,
}

/// An orthographic view: direction, the world point at the image centre and the scale.
#[derive(Debug, Clone, Copy)]
pub struct View {
    /// Direction.
    pub dir: ViewDir,
    /// World point at the image centre.
    pub center: DVec3,
    /// Pixels per world unit.
    pub scale: f64,
    /// When set, fragments with world x below this are cut away (a section seen from −x).
    pub section_x: Option<f64>,
}

impl View {
    /// Screen position (pixels, y down) and depth (larger = nearer the camera) of a point.
    pub fn project(&self, p: DVec3, w: usize, h: usize) -> (DVec2, f64) {
        let d = p - self.center;
        let (sx, depth) = match self.dir {
            ViewDir::Front => (d.x, d.z),
            ViewDir::RightSide => (d.z, -d.x),
        };
        (
            DVec2::new(
                w as f64 / 2.0 + sx * self.scale,
                h as f64 / 2.0 - d.y * self.scale,
            ),
            depth,
        )
    }

    /// The unit vector from the scene towards the camera.
    pub fn to_camera(&self) -> DVec3 {
        match self.dir {
            ViewDir::Front => DVec3::Z,
            ViewDir::RightSide => -DVec3::X,
        }
    }
}

/// An RGB image with a depth buffer.
#[derive(Debug, Clone)]
pub struct Canvas {
    /// Width in pixels.
    pub width: usize,
    /// Height in pixels.
    pub height: usize,
    /// RGB bytes, row by row.
    pub rgb: Vec<u8>,
    depth: Vec<f64>,
}

/// A mesh to draw: world positions, triangles and one colour per vertex.
#[derive(Debug, Clone, Copy)]
pub struct DrawMesh<'a> {
    /// World positions.
    pub positions: &'a [DVec3],
    /// Triangles.
    pub triangles: &'a [[u32; 3]],
    /// One colour per vertex (components 0..1).
    pub colors: &'a [DVec3],
}

impl Canvas {
    /// A canvas filled with a background colour.
    pub fn new(width: usize, height: usize, background: [u8; 3]) -> Canvas {
        let mut rgb = Vec::with_capacity(width * height * 3);
        for _ in 0..width * height {
            rgb.extend_from_slice(&background);
        }
        Canvas {
            width,
            height,
            rgb,
            depth: vec![f64::NEG_INFINITY; width * height],
        }
    }

    /// The depth buffer at a pixel (−∞ where nothing was drawn).
    pub fn depth_at(&self, x: i64, y: i64) -> f64 {
        if x < 0 || y < 0 || x >= self.width as i64 || y >= self.height as i64 {
            return f64::NEG_INFINITY;
        }
        self.depth[y as usize * self.width + x as usize]
    }

    fn put(&mut self, x: i64, y: i64, c: [u8; 3]) {
        if x < 0 || y < 0 || x >= self.width as i64 || y >= self.height as i64 {
            return;
        }
        let i = (y as usize * self.width + x as usize) * 3;
        self.rgb[i..i + 3].copy_from_slice(&c);
    }

    /// Draws a mesh with smooth (per-vertex normal) two-sided Lambert shading.
    pub fn draw_mesh(&mut self, view: &View, mesh: &DrawMesh<'_>) {
        let n = mesh.positions.len();
        let mut normals = vec![DVec3::ZERO; n];
        for t in mesh.triangles {
            let [a, b, c] = t.map(|i| mesh.positions.get(i as usize).copied().unwrap_or_default());
            let f = (b - a).cross(c - a);
            for &i in t {
                if let Some(nv) = normals.get_mut(i as usize) {
                    *nv += f;
                }
            }
        }
        let light = (view.to_camera() * 2.0 + DVec3::new(-0.6, 0.9, 0.0)).normalize();
        let (w, h) = (self.width, self.height);
        for t in mesh.triangles {
            if t.iter().any(|&i| i as usize >= n) {
                continue;
            }
            let p = t.map(|i| mesh.positions[i as usize]);
            let face_n = (p[1] - p[0]).cross(p[2] - p[0]);
            let s = t.map(|i| view.project(mesh.positions[i as usize], w, h));
            let col = t.map(|i| {
                mesh.colors
                    .get(i as usize)
                    .copied()
                    .unwrap_or(DVec3::splat(0.8))
            });
            let nrm = t.map(|i| normals[i as usize]);
            let (a, b, c) = (s[0].0, s[1].0, s[2].0);
            let area = (b - a).perp_dot(c - a);
            if area.abs() < 1e-12 {
                continue;
            }
            let minx = a.x.min(b.x).min(c.x).floor().max(0.0) as i64;
            let maxx = a.x.max(b.x).max(c.x).ceil().min(w as f64 - 1.0) as i64;
            let miny = a.y.min(b.y).min(c.y).floor().max(0.0) as i64;
            let maxy = a.y.max(b.y).max(c.y).ceil().min(h as f64 - 1.0) as i64;
            for y in miny..=maxy {
                for x in minx..=maxx {
                    let q = DVec2::new(x as f64 + 0.5, y as f64 + 0.5);
                    let w0 = (b - q).perp_dot(c - q) / area;
                    let w1 = (c - q).perp_dot(a - q) / area;
                    let w2 = 1.0 - w0 - w1;
                    if w0 < 0.0 || w1 < 0.0 || w2 < 0.0 {
                        continue;
                    }
                    let depth = w0 * s[0].1 + w1 * s[1].1 + w2 * s[2].1;
                    if let Some(cut) = view.section_x {
                        let wx = w0 * p[0].x + w1 * p[1].x + w2 * p[2].x;
                        if wx < cut {
                            continue;
                        }
                    }
                    let idx = y as usize * w + x as usize;
                    if depth <= self.depth[idx] {
                        continue;
                    }
                    let mut nn = w0 * nrm[0] + w1 * nrm[1] + w2 * nrm[2];
                    if nn.length_squared() < 1e-24 {
                        nn = face_n;
                    }
                    let nn = nn.normalize_or_zero();
                    let lit = 0.28 + 0.72 * nn.dot(light).abs();
                    let cc = (w0 * col[0] + w1 * col[1] + w2 * col[2]) * lit;
                    self.depth[idx] = depth;
                    let px = [cc.x, cc.y, cc.z].map(|v| (v.clamp(0.0, 1.0) * 255.0).round() as u8);
                    self.put(x, y, px);
                }
            }
        }
    }

    /// A filled disc (`fill`) with a ring of `ring` colour; `fill = None` draws only the ring.
    pub fn marker(&mut self, at: DVec2, radius: f64, fill: Option<[u8; 3]>, ring: [u8; 3]) {
        let r = radius.ceil() as i64 + 2;
        let (cx, cy) = (at.x.floor() as i64, at.y.floor() as i64);
        for y in cy - r..=cy + r {
            for x in cx - r..=cx + r {
                let d = DVec2::new(x as f64 + 0.5, y as f64 + 0.5).distance(at);
                if d <= radius - 1.2 {
                    if let Some(f) = fill {
                        self.put(x, y, f);
                    }
                } else if d <= radius + 0.6 {
                    self.put(x, y, ring);
                }
            }
        }
    }

    /// A one-pixel line.
    pub fn line(&mut self, a: DVec2, b: DVec2, c: [u8; 3]) {
        let n = (b - a).abs().max_element().ceil().max(1.0) as usize;
        for k in 0..=n {
            let p = a.lerp(b, k as f64 / n as f64);
            self.put(p.x.floor() as i64, p.y.floor() as i64, c);
        }
    }

    /// Text in the built-in font at `scale` pixels per font pixel, top-left at `at`, with a
    /// one-pixel halo of `halo` colour so it reads on any background.
    pub fn text(&mut self, at: DVec2, s: &str, scale: i64, ink: [u8; 3], halo: [u8; 3]) {
        let (x0, y0) = (at.x.round() as i64, at.y.round() as i64);
        for pass in 0..2 {
            let mut x = x0;
            for ch in s.chars() {
                let (gw, rows) = glyph(ch);
                for (ry, row) in rows.iter().enumerate() {
                    for rx in 0..gw {
                        if row >> (gw - 1 - rx) & 1 == 0 {
                            continue;
                        }
                        for dy in 0..scale {
                            for dx in 0..scale {
                                let (px, py) =
                                    (x + rx as i64 * scale + dx, y0 + ry as i64 * scale + dy);
                                if pass == 0 {
                                    for (hx, hy) in [
                                        (-1, 0),
                                        (1, 0),
                                        (0, -1),
                                        (0, 1),
                                        (-1, -1),
                                        (1, 1),
                                        (-1, 1),
                                        (1, -1),
                                    ] {
                                        self.put(px + hx, py + hy, halo);
                                    }
                                } else {
                                    self.put(px, py, ink);
                                }
                            }
                        }
                    }
                }
                x += (gw as i64 + 1) * scale;
            }
        }
    }

    /// Encodes the image as an 8-bit RGB PNG.
    pub fn to_png(&self) -> Result<Vec<u8>, String> {
        let mut out = Vec::new();
        {
            let mut enc = png::Encoder::new(&mut out, self.width as u32, self.height as u32);
            enc.set_color(png::ColorType::Rgb);
            enc.set_depth(png::BitDepth::Eight);
            let mut wr = enc.write_header().map_err(|e| e.to_string())?;
            wr.write_image_data(&self.rgb).map_err(|e| e.to_string())?;
        }
        Ok(out)
    }
}

/// Width in pixels and rows (7, most significant bit left) of a character of the font.
fn glyph(c: char) -> (usize, [u8; 7]) {
    match c {
        '0' => (
            5,
            [
                0b01110, 0b10001, 0b10011, 0b10101, 0b11001, 0b10001, 0b01110,
            ],
        ),
        '1' => (
            5,
            [
                0b00100, 0b01100, 0b00100, 0b00100, 0b00100, 0b00100, 0b01110,
            ],
        ),
        '2' => (
            5,
            [
                0b01110, 0b10001, 0b00001, 0b00010, 0b00100, 0b01000, 0b11111,
            ],
        ),
        '3' => (
            5,
            [
                0b11111, 0b00010, 0b00100, 0b00010, 0b00001, 0b10001, 0b01110,
            ],
        ),
        '4' => (
            5,
            [
                0b00010, 0b00110, 0b01010, 0b10010, 0b11111, 0b00010, 0b00010,
            ],
        ),
        '5' => (
            5,
            [
                0b11111, 0b10000, 0b11110, 0b00001, 0b00001, 0b10001, 0b01110,
            ],
        ),
        '6' => (
            5,
            [
                0b00110, 0b01000, 0b10000, 0b11110, 0b10001, 0b10001, 0b01110,
            ],
        ),
        '7' => (
            5,
            [
                0b11111, 0b00001, 0b00010, 0b00100, 0b01000, 0b01000, 0b01000,
            ],
        ),
        '8' => (
            5,
            [
                0b01110, 0b10001, 0b10001, 0b01110, 0b10001, 0b10001, 0b01110,
            ],
        ),
        '9' => (
            5,
            [
                0b01110, 0b10001, 0b10001, 0b01111, 0b00001, 0b00010, 0b01100,
            ],
        ),
        '.' => (2, [0, 0, 0, 0, 0, 0b11, 0b11]),
        '-' => (5, [0, 0, 0, 0b11111, 0, 0, 0]),
        ' ' => (3, [0; 7]),
        _ => (
            5,
            [
                0b11111, 0b10001, 0b10001, 0b10001, 0b10001, 0b10001, 0b11111,
            ],
        ),
    }
}

/// Width in pixels of `s` drawn at `scale`.
pub fn text_width(s: &str, scale: i64) -> i64 {
    s.chars()
        .map(|c| (glyph(c).0 as i64 + 1) * scale)
        .sum::<i64>()
        - scale
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn nearer_triangle_wins() {
        let mut c = Canvas::new(20, 20, [0, 0, 0]);
        let v = View {
            dir: ViewDir::Front,
            center: DVec3::ZERO,
            scale: 1.0,
            section_x: None,
        };
        let far = [
            DVec3::new(-9.0, -9.0, 0.0),
            DVec3::new(9.0, -9.0, 0.0),
            DVec3::new(0.0, 9.0, 0.0),
        ];
        let near: Vec<DVec3> = far.iter().map(|p| *p + DVec3::Z).collect();
        let tri = [[0u32, 1, 2]];
        c.draw_mesh(
            &v,
            &DrawMesh {
                positions: &near,
                triangles: &tri,
                colors: &[DVec3::X; 3],
            },
        );
        c.draw_mesh(
            &v,
            &DrawMesh {
                positions: &far,
                triangles: &tri,
                colors: &[DVec3::Y; 3],
            },
        );
        let i = (10 * 20 + 10) * 3;
        assert!(c.rgb[i] > 0 && c.rgb[i + 1] == 0, "{:?}", &c.rgb[i..i + 3]);
        assert_eq!(c.depth_at(10, 10), 1.0);
    }

    #[test]
    fn side_view_puts_the_face_front_on_the_right() {
        let v = View {
            dir: ViewDir::RightSide,
            center: DVec3::ZERO,
            scale: 10.0,
            section_x: None,
        };
        let (p, d) = v.project(DVec3::new(-1.0, 0.0, 2.0), 100, 100);
        assert_eq!(p, DVec2::new(70.0, 50.0));
        assert_eq!(d, 1.0);
    }

    #[test]
    fn text_and_png() {
        let mut c = Canvas::new(40, 12, [255, 255, 255]);
        c.text(DVec2::new(1.0, 1.0), "2.10", 1, [0, 0, 0], [255, 255, 255]);
        assert!(c.rgb.contains(&0));
        assert_eq!(text_width("2.1", 1), 5 + 1 + 2 + 1 + 5);
        let png = c.to_png().unwrap();
        assert_eq!(&png[1..4], b"PNG");
    }
}
