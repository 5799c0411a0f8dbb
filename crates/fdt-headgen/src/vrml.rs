//! The VRML97 writer of the generated head: one node per line of structure, one point or
//! triangle per line, every number on a fixed grid of 10⁻⁶ printed shortest-round-trip.

use crate::scene::{HeadScene, Item, Material, Shape, TriMesh};
use glam::{DVec2, DVec3};
use std::fmt::Write;

/// A number rounded to 10⁻⁶ and printed with the fewest digits that read back to the same
/// double (Rust's `Display` for `f64`); `-0` and tiny values print as `0`.
///
/// ```
/// use fdt_headgen::vrml::fmt_num;
/// assert_eq!(fmt_num(2.0), "2");
/// assert_eq!(fmt_num(-3.1771864), "-3.177186");
/// ```
pub fn fmt_num(v: f64) -> String {
    let r = (v * 1e6).round() / 1e6;
    if r == 0.0 || !r.is_finite() {
        "0".to_string()
    } else {
        format!("{r}")
    }
}

/// Rounds a point to the grid [`fmt_num`] prints, so what the generator computes with equals
/// what a reader gets back.
pub fn snap(p: DVec3) -> DVec3 {
    let s = |v: f64| {
        let r = (v * 1e6).round() / 1e6;
        if r == 0.0 { 0.0 } else { r }
    };
    DVec3::new(s(p.x), s(p.y), s(p.z))
}

fn v3(p: DVec3) -> String {
    format!("{} {} {}", fmt_num(p.x), fmt_num(p.y), fmt_num(p.z))
}

fn v2(p: DVec2) -> String {
    format!("{} {}", fmt_num(p.x), fmt_num(p.y))
}

/// A VRML string literal.
fn string(s: &str) -> String {
    let mut out = String::from("\"");
    for c in s.chars() {
        if c == '"' || c == '\\' {
            out.push('\\');
        }
        out.push(c);
    }
    out.push('"');
    out
}

/// The whole scene as VRML97 text (`#VRML V2.0 utf8`).
pub fn write_vrml(scene: &HeadScene) -> String {
    let mut out = String::from("#VRML V2.0 utf8\n");
    for c in &scene.comments {
        if c.is_empty() {
            out.push_str("#\n");
        } else {
            let _ = writeln!(out, "# {c}");
        }
    }
    out.push('\n');
    let _ = writeln!(
        out,
        "WorldInfo {{\n  title {}\n  info [",
        string(&scene.title)
    );
    for i in &scene.info {
        let _ = writeln!(out, "    {}", string(i));
    }
    out.push_str("  ]\n}\n");
    out.push_str("NavigationInfo { type [ \"EXAMINE\" \"ANY\" ] }\n");
    for (desc, pos, axis, angle) in &scene.viewpoints {
        let _ = writeln!(
            out,
            "Viewpoint {{ position {} orientation {} {} description {} }}",
            v3(*pos),
            v3(*axis),
            fmt_num(*angle),
            string(desc)
        );
    }
    for item in &scene.roots {
        out.push('\n');
        write_item(&mut out, item, 0);
    }
    out
}

fn write_item(out: &mut String, item: &Item, depth: usize) {
    let ind = "  ".repeat(depth);
    match item {
        Item::Group { def, children } => {
            let _ = writeln!(out, "{ind}DEF {def} Group {{\n{ind}  children [");
            for c in children {
                write_item(out, c, depth + 2);
            }
            let _ = writeln!(out, "{ind}  ]\n{ind}}}");
        }
        Item::Transform {
            def,
            center,
            children,
        } => {
            let _ = writeln!(
                out,
                "{ind}DEF {def} Transform {{\n{ind}  center {}\n{ind}  children [",
                v3(*center)
            );
            for c in children {
                write_item(out, c, depth + 2);
            }
            let _ = writeln!(out, "{ind}  ]\n{ind}}}");
        }
        Item::Shape(s) => write_shape(out, s, depth),
    }
}

fn write_material(out: &mut String, m: &Material, ind: &str) {
    let _ = writeln!(
        out,
        "{ind}  appearance Appearance {{ material Material {{ diffuseColor {} specularColor {} shininess {} }} }}",
        v3(m.diffuse),
        v3(m.specular),
        fmt_num(m.shininess)
    );
}

fn write_shape(out: &mut String, s: &Shape, depth: usize) {
    let ind = "  ".repeat(depth);
    let _ = writeln!(out, "{ind}DEF {} Shape {{", s.def);
    write_material(out, &s.material, &ind);
    let _ = writeln!(
        out,
        "{ind}  geometry DEF {} IndexedFaceSet {{",
        s.geometry_def
    );
    write_mesh(out, &s.mesh, &format!("{ind}    "));
    let _ = writeln!(out, "{ind}  }}\n{ind}}}");
}

fn write_mesh(out: &mut String, m: &TriMesh, ind: &str) {
    let _ = writeln!(
        out,
        "{ind}solid FALSE\n{ind}creaseAngle {}",
        fmt_num(m.crease_angle)
    );
    let _ = writeln!(out, "{ind}coord Coordinate {{ point [");
    for p in &m.positions {
        let _ = writeln!(out, "{ind}  {},", v3(*p));
    }
    let _ = writeln!(out, "{ind}] }}\n{ind}coordIndex [");
    for t in &m.triangles {
        let _ = writeln!(out, "{ind}  {} {} {} -1,", t[0], t[1], t[2]);
    }
    let _ = writeln!(out, "{ind}]");
    if let Some(tc) = &m.tex_coords {
        let _ = writeln!(out, "{ind}texCoord TextureCoordinate {{ point [");
        for p in tc {
            let _ = writeln!(out, "{ind}  {},", v2(*p));
        }
        let _ = writeln!(out, "{ind}] }}");
    }
    if let Some(cs) = &m.colors {
        let _ = writeln!(out, "{ind}color Color {{ color [");
        for c in cs {
            let _ = writeln!(out, "{ind}  {},", v3(*c));
        }
        let _ = writeln!(out, "{ind}] }}");
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn numbers_are_rounded_to_the_grid() {
        assert_eq!(fmt_num(0.1 + 0.2), "0.3");
        assert_eq!(fmt_num(1e-7), "0");
        assert_eq!(fmt_num(-1.5), "-1.5");
        assert_eq!(fmt_num(123456.0000004), "123456");
        assert_eq!(
            snap(DVec3::new(-1e-9, 0.12345649, 2.0)),
            DVec3::new(0.0, 0.123456, 2.0)
        );
    }

    #[test]
    fn strings_are_escaped() {
        assert_eq!(string("a\"b\\c"), "\"a\\\"b\\\\c\"");
    }

    #[test]
    fn a_shape_is_written_with_its_fields() {
        let scene = HeadScene {
            title: "t".into(),
            roots: vec![Item::Transform {
                def: "T".into(),
                center: DVec3::new(1.0, 2.0, 3.0),
                children: vec![Item::Shape(Shape {
                    def: "S".into(),
                    geometry_def: "SMesh".into(),
                    material: Material::matte(1.0, 0.5, 0.25),
                    mesh: TriMesh {
                        positions: vec![DVec3::ZERO, DVec3::X, DVec3::Y],
                        triangles: vec![[0, 1, 2]],
                        tex_coords: None,
                        colors: None,
                        crease_angle: 0.5,
                    },
                })],
            }],
            ..Default::default()
        };
        let text = write_vrml(&scene);
        assert!(text.starts_with("#VRML V2.0 utf8\n"));
        assert!(text.contains("DEF T Transform {\n  center 1 2 3\n"));
        assert!(text.contains("geometry DEF SMesh IndexedFaceSet {"));
        assert!(text.contains("      1 0 0,\n"));
        assert!(text.contains("      0 1 2 -1,\n"));
        assert!(text.contains("diffuseColor 1 0.5 0.25"));
    }
}
