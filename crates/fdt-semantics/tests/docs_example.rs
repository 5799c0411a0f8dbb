//! The example in docs/semantics.md is a valid semantics file.

use fdt_diag::SourceMap;

#[test]
fn the_documented_example_parses() {
    let doc = std::fs::read_to_string(concat!(
        env!("CARGO_MANIFEST_DIR"),
        "/../../docs/semantics.md"
    ))
    .expect("docs/semantics.md");
    let start = doc.find("```toml\n").expect("a toml example") + "```toml\n".len();
    let end = start + doc[start..].find("```").expect("end of the example");
    let mut sources = SourceMap::new();
    let (sem, warnings) =
        match fdt_semantics::parse_semantics("semantics.md", &doc[start..end], &mut sources) {
            Ok(x) => x,
            Err(d) => panic!("{}", sources.render_all(&d)),
        };
    assert!(warnings.is_empty(), "{}", sources.render_all(&warnings));
    assert_eq!(sem.model.name.value, "mediapipe-face");
    assert_eq!(sem.objects.len(), 8);
    assert_eq!(sem.feature_points.len(), 3);
    assert_eq!(
        sem.feature_point_file.as_ref().unwrap().value,
        "head.fps.tsv"
    );
    assert!(sem.frame.is_some());
    assert_eq!(sem.fapu.len(), 1);
    assert_eq!(sem.faps[0].fap, 19);
}
