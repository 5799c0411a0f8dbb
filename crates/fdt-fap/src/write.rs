//! The `.fap` writer.

use std::fmt::Write as _;

use crate::stream::FapStream;

/// Formats a number as the shortest text that reads back to the same `f64` (integers without
/// a decimal point, as FAP streams write them).
fn num(out: &mut String, v: f64) {
    if v.fract() == 0.0 && v.abs() < 1e15 {
        let _ = write!(out, "{}", v as i64);
    } else {
        let _ = write!(out, "{v}");
    }
}

/// Writes `stream` as `.fap` text: the header, then a 68-value mask line and a data line per
/// frame. The header's frame count is the number of frames. An empty or whitespace name is
/// written as `-` so that the header keeps its four fields.
///
/// ```
/// let mut s = fdt_fap::FapStream::new("demo", 25.0);
/// let mut f = fdt_fap::FapFrame::empty(0);
/// f.set(3, 120.0);
/// s.push(f);
/// let text = fdt_fap::write(&s);
/// assert!(text.starts_with("2.1 demo 25 1\n"));
/// assert!(text.ends_with("\n0 120\n"));
/// ```
pub fn write(stream: &FapStream) -> String {
    let mut out = String::new();
    let h = &stream.header;
    let name = if h.name.trim().is_empty() {
        "-"
    } else {
        h.name.as_str()
    };
    let version = if h.version.is_empty() {
        "2.1"
    } else {
        h.version.as_str()
    };
    let _ = write!(out, "{version} {name} ");
    num(&mut out, h.fps);
    let _ = writeln!(out, " {}", stream.frames.len());
    for f in &stream.frames {
        let mask: Vec<&str> = f.mask.iter().map(|&m| if m { "1" } else { "0" }).collect();
        out.push_str(&mask.join(" "));
        out.push('\n');
        let _ = write!(out, "{}", f.index);
        for (i, &m) in f.mask.iter().enumerate() {
            if !m {
                continue;
            }
            match i {
                0 => {
                    let v = f.viseme.unwrap_or_default();
                    let _ = write!(out, " {} {} ", v.select1, v.select2);
                    num(&mut out, v.blend);
                    let _ = write!(out, " {}", v.def);
                }
                1 => {
                    let e = f.expression.unwrap_or_default();
                    let _ = write!(out, " {} ", e.select1);
                    num(&mut out, e.intensity1);
                    let _ = write!(out, " {} ", e.select2);
                    num(&mut out, e.intensity2);
                    let _ = write!(out, " {} {}", e.init_face, e.def);
                }
                _ => {
                    out.push(' ');
                    num(&mut out, f.values[i]);
                }
            }
        }
        out.push('\n');
    }
    out
}
