//! A reader for the Wavefront OBJ subset the MediaPipe face uses: `v`, `vt` and triangle or
//! polygon `f` lines with `v`, `v/vt`, `v//vn` or `v/vt/vn` corners.

use glam::{DVec2, DVec3};

/// A face mesh as read: vertex positions in file order, one texture coordinate per vertex
/// and triangles (polygons are split as fans).
#[derive(Debug, Clone, Default, PartialEq)]
pub struct ObjMesh {
    /// Positions, in the file's order (vertex `i` is the `i+1`-th `v` line).
    pub positions: Vec<DVec3>,
    /// For each vertex, the texture coordinate its first face corner refers to ((0, 0) when none).
    pub tex_coords: Vec<DVec2>,
    /// Triangles as 0-based vertex indices, in file order.
    pub triangles: Vec<[u32; 3]>,
}

/// Why an OBJ file could not be read: the 1-based line and what is wrong there.
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct ObjError {
    /// 1-based line number.
    pub line: usize,
    /// What is wrong.
    pub message: String,
}

impl std::fmt::Display for ObjError {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        write!(f, "line {}: {}", self.line, self.message)
    }
}

impl std::error::Error for ObjError {}

/// Parses OBJ text. Vertex references are checked; negative (relative) references are allowed.
///
/// ```
/// let m = fdt_headgen::obj::read_obj("v 0 0 0\nv 1 0 0\nv 0 1 0\nvt 0.5 0.5\nf 1/1 2/1 3/1\n").unwrap();
/// assert_eq!(m.triangles, vec![[0, 1, 2]]);
/// assert_eq!(m.tex_coords[2], glam::DVec2::new(0.5, 0.5));
/// ```
pub fn read_obj(text: &str) -> Result<ObjMesh, ObjError> {
    let mut positions = Vec::new();
    let mut vts: Vec<DVec2> = Vec::new();
    let mut corner_vt: Vec<Option<usize>> = Vec::new();
    let mut triangles = Vec::new();
    for (ln, line) in text.lines().enumerate() {
        let line_no = ln + 1;
        let err = |message: String| ObjError {
            line: line_no,
            message,
        };
        let mut words = line.split_whitespace();
        match words.next() {
            Some("v") => {
                let c = numbers(words, 3).map_err(err)?;
                positions.push(DVec3::new(c[0], c[1], c[2]));
                corner_vt.push(None);
            }
            Some("vt") => {
                let c = numbers(words, 2).map_err(err)?;
                vts.push(DVec2::new(c[0], c[1]));
            }
            Some("f") => {
                let mut corners = Vec::new();
                for w in words {
                    let mut parts = w.split('/');
                    let v = resolve(parts.next().unwrap_or(""), positions.len()).map_err(err)?;
                    let t = match parts.next() {
                        Some(s) if !s.is_empty() => Some(resolve(s, vts.len()).map_err(err)?),
                        _ => None,
                    };
                    if corner_vt[v].is_none() {
                        corner_vt[v] = t;
                    }
                    corners.push(v as u32);
                }
                if corners.len() < 3 {
                    return Err(err(format!(
                        "a face needs at least 3 corners, this one has {}",
                        corners.len()
                    )));
                }
                for k in 1..corners.len() - 1 {
                    triangles.push([corners[0], corners[k], corners[k + 1]]);
                }
            }
            _ => {}
        }
    }
    let tex_coords = corner_vt
        .iter()
        .map(|t| t.map_or(DVec2::ZERO, |i| vts[i]))
        .collect();
    Ok(ObjMesh {
        positions,
        tex_coords,
        triangles,
    })
}

/// The first `n` words as finite numbers.
fn numbers<'a>(words: impl Iterator<Item = &'a str>, n: usize) -> Result<Vec<f64>, String> {
    let v: Vec<f64> = words
        .take(n)
        .map(|w| {
            w.parse::<f64>()
                .ok()
                .filter(|x| x.is_finite())
                .ok_or_else(|| format!("`{w}` is not a number"))
        })
        .collect::<Result<_, _>>()?;
    if v.len() < n {
        return Err(format!("expected {n} numbers, found {}", v.len()));
    }
    Ok(v)
}

/// A 1-based (or negative, relative) OBJ reference as a 0-based index below `count`.
fn resolve(word: &str, count: usize) -> Result<usize, String> {
    let r: i64 = word
        .parse()
        .map_err(|_| format!("`{word}` is not a vertex reference"))?;
    let idx = if r > 0 { r - 1 } else { count as i64 + r };
    if r == 0 || idx < 0 || idx >= count as i64 {
        return Err(format!(
            "reference {r} is outside the {count} elements defined so far"
        ));
    }
    Ok(idx as usize)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn quads_become_fans_and_negative_references_resolve() {
        let m = read_obj("v 0 0 0\nv 1 0 0\nv 1 1 0\nv 0 1 0\nf -4 -3 -2 -1\n").unwrap();
        assert_eq!(m.triangles, vec![[0, 1, 2], [0, 2, 3]]);
    }

    #[test]
    fn bad_reference_names_the_line() {
        let e = read_obj("v 0 0 0\n\nf 1 2 3\n").unwrap_err();
        assert_eq!(e.line, 3);
        assert!(e.message.contains("outside"), "{e}");
    }

    #[test]
    fn bad_number_is_an_error() {
        let e = read_obj("v 0 x 0\n").unwrap_err();
        assert_eq!(e.line, 1);
        assert!(e.message.contains("`x`"));
    }

    #[test]
    fn short_face_is_an_error() {
        assert!(read_obj("v 0 0 0\nv 1 0 0\nf 1 2\n").is_err());
    }
}
