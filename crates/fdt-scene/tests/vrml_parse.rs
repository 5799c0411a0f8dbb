//! Behaviour of the VRML97 parser and scene conversion, rule by rule.

mod common;

use fdt_diag::{Diagnostics, FileId};
use fdt_scene::vrml::ast::{Document, FieldValue};
use fdt_scene::vrml::{parse, parser, to_scene};
use fdt_scene::{GroupKind, NodeKind};
use glam::DVec3;

const H: &str = "#VRML V2.0 utf8\n";

fn p(body: &str) -> (Document, Diagnostics, String) {
    let text = format!("{H}{body}");
    let (d, g) = parse(&text, FileId(0));
    (d, g, text)
}

fn codes(d: &Diagnostics) -> Vec<&str> {
    d.iter().filter_map(|x| x.code.as_deref()).collect()
}

#[test]
fn recovers_and_reports_every_independent_error() {
    let (doc, diags, _) = p("Transform { translation 1 x 3 scale 2 2 2 }\n\
         Group { childen [ ] }\n\
         Shape { geometry IndexedFaceSet { coordIndex [ 0 1 2.5 ] solid FALSE } }\n\
         DEF Ok Group { }\n");
    assert_eq!(
        codes(&diags),
        vec!["vrml::type", "vrml::unknown-field", "vrml::number"]
    );
    // Everything around the errors is still there.
    assert_eq!(doc.roots.len(), 4);
    let t = doc.node(doc.roots[0].id);
    assert_eq!(
        t.value("scale"),
        Some(&FieldValue::SFVec3f(DVec3::splat(2.0)))
    );
    let ifs = doc.node(
        doc.node(doc.roots[2].id)
            .value("geometry")
            .unwrap()
            .as_node()
            .unwrap()
            .id,
    );
    assert_eq!(ifs.value("solid"), Some(&FieldValue::SFBool(false)));
    assert!(doc.find_def("Ok").is_some());
}

#[test]
fn use_is_the_defd_node() {
    let (doc, diags, _) = p("DEF A Group { } Transform { children [ USE A USE A ] }");
    assert!(diags.is_empty());
    let a = doc.roots[0];
    assert!(!a.is_use());
    let kids = doc
        .node(doc.roots[1].id)
        .value("children")
        .unwrap()
        .as_nodes();
    assert!(kids.iter().all(|k| k.id == a.id && k.is_use()));
    assert_eq!(kids[0].use_span.unwrap().start, (H.len() + 39) as u32);
}

#[test]
fn a_node_cannot_use_itself() {
    let (doc, diags, _) = p("DEF A Group { children USE A }");
    assert_eq!(codes(&diags), vec!["vrml::undefined-use"]);
    assert!(
        doc.node(doc.roots[0].id)
            .value("children")
            .unwrap()
            .as_nodes()
            .is_empty()
    );
}

#[test]
fn later_def_rebinds_the_name() {
    let (doc, _, _) = p("DEF A Group { } DEF A Transform { } Group { children USE A }");
    let used = doc
        .node(doc.roots[2].id)
        .value("children")
        .unwrap()
        .as_nodes()[0];
    assert_eq!(doc.node(used.id).type_name, "Transform");
}

#[test]
fn nested_proto_is_chains_substitute() {
    let (doc, diags, text) = p(
        "PROTO A [ field SFVec3f p 0 0 0 ] { Transform { translation IS p } }\n\
         PROTO B [ field SFVec3f q 0 0 0 ] { Group { children A { p IS q } } }\n\
         B { q 1 2 3 } B { }",
    );
    assert!(diags.is_empty(), "{diags:?}");
    let (scene, d) = to_scene(&doc, &text);
    assert!(d.is_empty());
    let t: Vec<_> = scene
        .nodes
        .iter()
        .filter_map(|n| match &n.kind {
            NodeKind::Transform(t) => Some(t.translation),
            _ => None,
        })
        .collect();
    assert_eq!(t, vec![DVec3::new(1.0, 2.0, 3.0), DVec3::ZERO]);
    // The template itself is not part of the scene.
    assert_eq!(scene.roots.len(), 2);
}

#[test]
fn proto_defaults_and_events_in_is() {
    let (doc, diags, _) = p(
        "PROTO M [ eventIn SFVec3f move exposedField SFVec3f at 1 1 1 ] \
         { Transform { set_translation IS move translation IS at } } M { }",
    );
    assert!(diags.is_empty(), "{diags:?}");
    let inst = doc.node(doc.roots[0].id);
    let exp = doc.node(inst.proto.unwrap().expansion.unwrap().id);
    assert_eq!(
        exp.value("translation"),
        Some(&FieldValue::SFVec3f(DVec3::ONE))
    );
    assert!(exp.value("set_translation").is_none());
    assert_eq!(exp.template_of, None);
}

#[test]
fn externproto_instances_are_typed_but_not_expanded() {
    let (doc, diags, text) = p(
        "EXTERNPROTO Ext [ field SFFloat size exposedField MFNode kids ] \
         [ \"lib.wrl#Ext\" \"http://x.invalid/lib.wrl#Ext\" ]\n\
         Ext { size 2 kids [ Group { } ] }",
    );
    assert!(diags.is_empty(), "{diags:?}");
    assert_eq!(doc.protos[0].urls.len(), 2);
    let inst = doc.node(doc.roots[0].id);
    assert_eq!(inst.value("size"), Some(&FieldValue::SFFloat(2.0)));
    assert_eq!(inst.proto.unwrap().expansion, None);
    let (scene, d) = to_scene(&doc, &text);
    assert_eq!(codes(&d), vec!["vrml::externproto"]);
    assert!(
        matches!(&scene.node(scene.roots[0]).kind, NodeKind::Other { type_name } if type_name == "Ext")
    );
}

#[test]
fn extension_types_in_interfaces() {
    let (doc, diags, _) = p(
        "PROTO X [ field MFBool b [ TRUE FALSE ] field SFDouble d 1.5 \
         field MFDouble md [ 1 2 ] field SF3DNode n NULL field MFFaceDefMeshNode m [ ] ] { Group { } }",
    );
    assert!(diags.is_empty(), "{diags:?}");
    let pr = &doc.protos[0];
    assert_eq!(
        pr.decl("b").unwrap().default,
        Some(FieldValue::MFBool(vec![true, false]))
    );
    assert_eq!(
        pr.decl("d").unwrap().default,
        Some(FieldValue::SFDouble(1.5))
    );
    assert_eq!(
        pr.decl("md").unwrap().default,
        Some(FieldValue::MFDouble(vec![1.0, 2.0]))
    );
    assert_eq!(
        pr.decl("n").unwrap().default,
        Some(FieldValue::SFNode(None))
    );
    assert_eq!(
        pr.decl("m").unwrap().default,
        Some(FieldValue::MFNode(vec![]))
    );
}

#[test]
fn script_declarations_are_fields() {
    let (doc, diags, _) = p(
        "Script { url \"javascript: function f(){}\" field SFInt32 count 3 \
         eventIn SFTime tick eventOut SFBool done directOutput TRUE }",
    );
    assert!(diags.is_empty(), "{diags:?}");
    let s = doc.node(doc.roots[0].id);
    assert_eq!(s.value("count"), Some(&FieldValue::SFInt32(3)));
    assert_eq!(s.value("directOutput"), Some(&FieldValue::SFBool(true)));
}

#[test]
fn tight_tokens_comments_and_commas() {
    let (doc, diags, text) = p(
        "Group{children[Shape{geometry IndexedFaceSet{coord Coordinate{point[0,0,0,,1,0,0#c\n0,1,0]}coordIndex[0,1,2,-1]}}]}",
    );
    assert!(diags.is_empty(), "{diags:?}");
    let (s, _) = to_scene(&doc, &text);
    assert_eq!(s.meshes[0].positions.len(), 3);
    assert_eq!(s.meshes[0].polygons.len(), 1);
}

#[test]
fn spans_point_at_the_text() {
    let (doc, _, text) = p("DEF N Transform { translation 1 2 3 }");
    let n = doc.node(doc.roots[0].id);
    assert_eq!(
        &text[n.span.range()],
        "DEF N Transform { translation 1 2 3 }"
    );
    assert_eq!(&text[n.type_span.range()], "Transform");
    assert_eq!(&text[n.def_span.unwrap().range()], "N");
    let f = n.field("translation").unwrap();
    assert_eq!(&text[f.name_span.range()], "translation");
    assert_eq!(&text[f.value_span.range()], "1 2 3");
}

#[test]
fn lod_keeps_levels_and_empty_polygons_are_dropped() {
    let (doc, diags, text) = p(
        "DEF L LOD { range [ 10 ] level [ Shape { geometry IndexedFaceSet { \
         coord Coordinate { point [ 0 0 0, 1 0 0, 0 1 0 ] } coordIndex [ 0 1 2 -1 -1 0 1 ] } } Group { } ] }",
    );
    assert!(diags.is_empty());
    let (s, d) = to_scene(&doc, &text);
    assert_eq!(codes(&d), vec!["vrml::degenerate-polygon"]);
    let l = s.find_node("L").unwrap();
    assert_eq!(s.node(l).kind, NodeKind::Group(GroupKind::Lod));
    assert_eq!(s.node(l).children.len(), 2);
    assert_eq!(s.meshes[0].polygons.len(), 2);
    assert_eq!(s.meshes[0].polygons.polygon(1), &[0, 1]);
    assert_eq!(s.meshes[0].triangles.len(), 1);
}

#[test]
fn inline_is_left_empty_without_a_file_system() {
    let (doc, _, text) = p("Inline { url \"x.wrl\" }");
    let (s, d) = to_scene(&doc, &text);
    assert_eq!(codes(&d), vec!["vrml::inline-unresolved"]);
    assert_eq!(
        s.node(s.roots[0]).kind,
        NodeKind::Group(GroupKind::Inline {
            url: "x.wrl".into()
        })
    );
}

#[test]
fn remote_inline_and_missing_inline() {
    let dir = tempfile::tempdir().unwrap();
    let a = dir.path().join("a.wrl");
    std::fs::write(
        &a,
        format!("{H}Inline {{ url \"http://example.invalid/b.wrl\" }}"),
    )
    .unwrap();
    let mut src = fdt_diag::SourceMap::new();
    let (_, d) = fdt_scene::vrml::read(&a, &mut src).unwrap();
    assert_eq!(codes(&d), vec!["vrml::inline-remote"]);
    std::fs::write(&a, format!("{H}Inline {{ url \"missing.wrl\" }}")).unwrap();
    match fdt_scene::vrml::read(&a, &mut src) {
        Err(fdt_scene::LoadError::Io { path, .. }) => assert!(path.ends_with("missing.wrl")),
        other => panic!("{other:?}"),
    }
}

#[test]
fn deep_nesting_is_an_error_not_a_crash() {
    let n = 20_000;
    let body = "Group { children [ ".repeat(n) + &" ] }".repeat(n);
    let (_, diags, _) = p(&body);
    assert_eq!(codes(&diags), vec!["vrml::too-deep"]);
    let brackets = "[".repeat(50_000);
    let (_, diags, _) = p(&format!("WorldInfo {{ info {brackets} }}"));
    assert!(diags.has_errors());
}

#[test]
fn error_count_is_capped() {
    let body = "Transform { translation a b c }\n".repeat(500);
    let (_, diags, _) = p(&body);
    assert_eq!(diags.error_count(), parser::MAX_ERRORS + 1);
    assert_eq!(
        diags.0.last().unwrap().code.as_deref(),
        Some("vrml::too-many-errors")
    );
}

#[test]
fn exponential_proto_expansion_is_bounded() {
    let mut body = String::from("PROTO P0 [ ] { Group { } }\n");
    for i in 1..9 {
        let kids = format!("P{} {{ }} ", i - 1).repeat(10);
        body.push_str(&format!(
            "PROTO P{i} [ ] {{ Group {{ children [ {kids}] }} }}\n"
        ));
    }
    body.push_str("P8 { }\n");
    let (doc, diags, _) = p(&body);
    assert_eq!(codes(&diags), vec!["vrml::too-large"]);
    assert!(doc.nodes.len() <= parser::MAX_NODES);
}

#[test]
fn header_variants() {
    let (_, d) = parse("#VRML V2.0 utf8 exported by X\nGroup { }", FileId(0));
    assert!(d.is_empty());
    let (_, d) = parse("\u{feff}#VRML V2.0 utf8\nGroup { }", FileId(0));
    assert!(d.is_empty());
    let (_, d) = parse("#VRML V2.0 ascii\nGroup { }", FileId(0));
    assert_eq!(codes(&d), vec!["vrml::header"]);
    let (doc, d) = parse("#VRML V1.0 ascii\nSeparator { }", FileId(0));
    assert_eq!(codes(&d), vec!["vrml::version"]);
    assert!(doc.roots.is_empty());
}

#[test]
fn wrong_node_types_in_node_fields() {
    let (doc, _, text) = p("Shape { appearance Material { } geometry Group { } }");
    let (_, d) = to_scene(&doc, &text);
    assert_eq!(codes(&d), vec!["vrml::node-type", "vrml::node-type"]);
}

#[test]
fn texcoords_without_index_must_cover_points() {
    let (doc, _, text) = p(
        "Shape { geometry IndexedFaceSet { coord Coordinate { point [ 0 0 0, 1 0 0, 0 1 0 ] } \
         coordIndex [ 0 1 2 ] texCoord TextureCoordinate { point [ 0 0 ] } } }",
    );
    let (_, d) = to_scene(&doc, &text);
    assert_eq!(codes(&d), vec!["vrml::texcoord-count"]);
}

#[test]
fn field_defaults_come_from_the_built_in_table() {
    let (doc, _, _) = p("Transform { } FaceDefTables { fapID 3 }");
    let t = doc.node(doc.roots[0].id);
    assert_eq!(
        doc.field(t, "scale"),
        Some(&FieldValue::SFVec3f(DVec3::ONE))
    );
    assert_eq!(doc.field(t, "nonsense"), None);
    let f = doc.node(doc.roots[1].id);
    assert_eq!(
        doc.field(f, "highLevelSelect"),
        Some(&FieldValue::SFInt32(1))
    );
}

#[test]
fn deep_proto_expansion_is_an_error_not_a_crash() {
    // Each PROTO nests 90 Groups around an instance of the previous one: the expansion of P7
    // is 720 nodes deep although no PROTO body is deeper than 91.
    let wrap = |inner: &str| "Group { children [ ".repeat(90) + inner + &" ] }".repeat(90);
    let mut body = format!("PROTO P0 [ ] {{ {} }}\n", wrap("Shape { }"));
    for i in 1..8 {
        body.push_str(&format!(
            "PROTO P{i} [ ] {{ {} }}\n",
            wrap(&format!("P{} {{ }}", i - 1))
        ));
    }
    body.push_str("P7 { }\n");
    let (doc, diags, text) = p(&body);
    assert!(diags.is_empty(), "{:?}", codes(&diags));
    let (_, d) = to_scene(&doc, &text);
    assert_eq!(codes(&d), vec!["vrml::too-deep"]);
}

#[test]
fn face_fdp_may_be_declared_mfnode() {
    let (doc, diags, text) = p(
        "PROTO FDP [ exposedField MFNode faceSceneGraph [ ] ] { Group { children IS faceSceneGraph } }\n\
         PROTO Face [ exposedField MFNode fdp [ ] ] { Group { children IS fdp } }\n\
         Face { fdp [ FDP { faceSceneGraph [ DEF Skin Group { } ] } ] }",
    );
    assert!(diags.is_empty(), "{diags:?}");
    let (s, d) = to_scene(&doc, &text);
    assert!(d.is_empty(), "{d:?}");
    assert_eq!(s.roots, vec![s.find_node("Skin").unwrap()]);
}
