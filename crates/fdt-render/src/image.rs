//! RGB images: pixels, text, PNG encoding and contact sheets.

use crate::font::{GLYPH_H, GLYPH_W, glyph, text_width};

/// An 8-bit RGB image, rows top to bottom.
#[derive(Debug, Clone, PartialEq)]
pub struct Image {
    /// Width in pixels.
    pub width: u32,
    /// Height in pixels.
    pub height: u32,
    /// `pixels[y * width + x]`.
    pub pixels: Vec<[u8; 3]>,
}

impl Image {
    /// An image filled with `color`.
    pub fn new(width: u32, height: u32, color: [u8; 3]) -> Image {
        Image {
            width,
            height,
            pixels: vec![color; width as usize * height as usize],
        }
    }

    /// The pixel at `(x, y)`, if inside.
    pub fn get(&self, x: u32, y: u32) -> Option<[u8; 3]> {
        (x < self.width && y < self.height).then(|| self.pixels[(y * self.width + x) as usize])
    }

    /// Sets the pixel at `(x, y)`; outside is ignored.
    pub fn set(&mut self, x: i64, y: i64, c: [u8; 3]) {
        if x >= 0
            && y >= 0
            && (x as u64) < u64::from(self.width)
            && (y as u64) < u64::from(self.height)
        {
            self.pixels[y as usize * self.width as usize + x as usize] = c;
        }
    }

    /// Copies `src` with its top-left corner at `(x, y)`, clipped.
    pub fn blit(&mut self, src: &Image, x: i64, y: i64) {
        for sy in 0..src.height {
            for sx in 0..src.width {
                self.set(
                    x + i64::from(sx),
                    y + i64::from(sy),
                    src.pixels[(sy * src.width + sx) as usize],
                );
            }
        }
    }

    /// Draws `text` with its top-left corner at `(x, y)`, each font pixel `scale`² pixels.
    pub fn draw_text(&mut self, text: &str, x: i64, y: i64, scale: u32, c: [u8; 3]) {
        let s = i64::from(scale.max(1));
        for (i, ch) in text.chars().enumerate() {
            let gx = x + i as i64 * i64::from(GLYPH_W + 1) * s;
            for (row, bits) in glyph(ch).iter().enumerate() {
                for col in 0..GLYPH_W {
                    if bits & (1 << (GLYPH_W - 1 - col)) != 0 {
                        for dy in 0..s {
                            for dx in 0..s {
                                self.set(gx + i64::from(col) * s + dx, y + row as i64 * s + dy, c);
                            }
                        }
                    }
                }
            }
        }
    }

    /// Encodes the image as PNG (8-bit RGB).
    pub fn to_png(&self) -> Result<Vec<u8>, png::EncodingError> {
        let mut out = Vec::new();
        {
            let mut enc = png::Encoder::new(&mut out, self.width, self.height);
            enc.set_color(png::ColorType::Rgb);
            enc.set_depth(png::BitDepth::Eight);
            let mut w = enc.write_header()?;
            let data: Vec<u8> = self.pixels.iter().flatten().copied().collect();
            w.write_image_data(&data)?;
        }
        Ok(out)
    }
}

/// Background of sheets and pictures.
pub const BACKGROUND: [u8; 3] = [255, 255, 255];
const INK: [u8; 3] = [20, 20, 20];

/// A contact sheet (montage): the tiles in rows of `columns`, each with its label centred
/// below it, and an optional title on top. Tiles may differ in size; each cell is as large as
/// the largest tile.
pub fn contact_sheet(tiles: &[(Image, String)], columns: usize, title: Option<&str>) -> Image {
    let columns = columns.max(1);
    let cw = tiles.iter().map(|t| t.0.width).max().unwrap_or(0);
    let ch = tiles.iter().map(|t| t.0.height).max().unwrap_or(0);
    let scale = if ch >= 200 { 2 } else { 1 };
    let label_h = GLYPH_H * scale + 6;
    let pad = 6u32;
    let title_h = title.map_or(0, |_| GLYPH_H * 2 + 12);
    let rows = tiles.len().div_ceil(columns) as u32;
    let cols = columns.min(tiles.len().max(1)) as u32;
    let width = cols * (cw + pad) + pad;
    let height = title_h + rows * (ch + label_h + pad) + pad;
    let mut img = Image::new(width.max(1), height.max(1), BACKGROUND);
    if let Some(t) = title {
        let w = i64::from(text_width(t) * 2);
        img.draw_text(t, (i64::from(width) - w) / 2, 6, 2, INK);
    }
    for (i, (tile, label)) in tiles.iter().enumerate() {
        let (c, r) = ((i % columns) as u32, (i / columns) as u32);
        let x = pad + c * (cw + pad);
        let y = title_h + pad + r * (ch + label_h + pad);
        img.blit(tile, i64::from(x + (cw - tile.width) / 2), i64::from(y));
        let lw = text_width(label) * scale;
        img.draw_text(
            label,
            i64::from(x) + (i64::from(cw) - i64::from(lw)) / 2,
            i64::from(y + ch + 3),
            scale,
            INK,
        );
    }
    img
}
