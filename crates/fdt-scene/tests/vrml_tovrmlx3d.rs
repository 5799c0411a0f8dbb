//! Cross-check with an independent VRML97 parser: `tovrmlx3d` (Castle Game Engine, Debian
//! package `view3dscene`) must read every valid corpus file without a word on stderr, and the
//! file it writes back must have the same node and vertex counts as ours when we read both.
//!
//! Without `tovrmlx3d` the test passes with a visible SKIPPED line, except under `CI=true`.

mod common;

use fdt_diag::FileId;
use fdt_scene::vrml::ast::Document;
use fdt_testkit::tool::{self, TOVRMLX3D};
use fdt_testkit::validators::tovrmlx3d;
use std::collections::BTreeMap;

/// Node-type counts and IndexedFaceSet point counts, per occurrence (a `USE` counts again:
/// tovrmlx3d sometimes writes a USE back as a copy). PROTO instances count by their own fields,
/// not their expansions, since tovrmlx3d writes instances back as instances.
#[derive(Debug, Default, PartialEq, Eq)]
struct Counts {
    nodes: BTreeMap<String, usize>,
    ifs_points: usize,
    scene_vertices: usize,
    meshes_drawn: usize,
}

fn counts(text: &str) -> Counts {
    let (doc, diags) = fdt_scene::vrml::parse(text, FileId(0));
    assert!(!diags.has_errors(), "{diags:?}");
    let mut c = Counts::default();
    fn walk(doc: &Document, id: fdt_scene::vrml::ast::NodeId, c: &mut Counts, depth: usize) {
        assert!(depth < 200);
        let n = doc.node(id);
        *c.nodes.entry(n.type_name.clone()).or_default() += 1;
        if n.type_name == "Coordinate" {
            c.ifs_points += n
                .value("point")
                .and_then(|v| v.as_vec3s())
                .map_or(0, <[_]>::len);
        }
        for f in &n.fields {
            for r in f.value.as_nodes() {
                walk(doc, r.id, c, depth + 1);
            }
        }
    }
    for r in &doc.roots {
        walk(&doc, r.id, &mut c, 0);
    }
    let (scene, _) = fdt_scene::vrml::to_scene(&doc, text);
    c.scene_vertices = common::world_vertices(&scene).len();
    c.meshes_drawn = common::instances(&scene).len();
    c
}

#[test]
fn tovrmlx3d_reads_the_valid_corpus_like_we_do() {
    if !tool::require(&TOVRMLX3D, "the cross-check of the VRML corpus") {
        return;
    }
    let mut checked = 0;
    for path in common::files("valid")
        .into_iter()
        .chain(common::files("valid/parts"))
    {
        let out = tovrmlx3d(&path);
        out.assert_silent(&path.display().to_string());
        let theirs = String::from_utf8(out.stdout).expect("UTF-8 output");
        let bytes = std::fs::read(&path).unwrap();
        let (ours, _) = fdt_scene::vrml::input::decode(&bytes).unwrap();
        let (a, b) = (counts(&ours), counts(&theirs));
        assert!(
            a.ifs_points > 0 || a.nodes.contains_key("Inline"),
            "{}",
            path.display()
        );
        assert_eq!(a, b, "{}: ours vs tovrmlx3d's rewrite", path.display());
        checked += 1;
    }
    assert!(checked >= 13);
}
