//! Reading semantics files and feature point lists from disk.

use fdt_diag::SourceMap;
use fdt_semantics::{FpId, FpSpec, SemanticsError, load_semantics, parse_feature_point_list};
use std::path::PathBuf;

fn input(name: &str) -> PathBuf {
    PathBuf::from(env!("CARGO_MANIFEST_DIR"))
        .join("../../tests/semantics/list")
        .join(name)
}

#[test]
fn feature_point_file_is_read_relative_to_the_semantics_file() {
    let mut sources = SourceMap::new();
    let (sem, warnings) = load_semantics(&input("semantics.toml"), &mut sources).unwrap();
    assert!(warnings.is_empty());
    assert_eq!(sem.model.name.value, "list-head");
    let ids: Vec<String> = sem
        .feature_points
        .iter()
        .map(|b| b.id.to_string())
        .collect();
    assert_eq!(ids, ["2.1", "2.2", "3.5", "3.6"]);
    let b = sem.feature_point(FpId::new(3, 5)).unwrap();
    match &b.spec {
        FpSpec::Vertex { object, vertex } => {
            assert_eq!(object.value, "face");
            assert_eq!(vertex.value, 20);
            // The span points into the list file, at the vertex cell.
            assert!(sources.name(vertex.at.file).ends_with("fps.tsv"));
            assert_eq!(
                sources.line_col(vertex.at.file, vertex.at.span.start),
                (7, 10)
            );
        }
        other => panic!("{other:?}"),
    }
    assert_eq!(sem.path.as_deref(), Some(input("semantics.toml").as_path()));
}

#[test]
fn duplicates_between_the_file_and_the_list_are_errors() {
    let mut sources = SourceMap::new();
    let err = load_semantics(&input("duplicate.toml"), &mut sources).unwrap_err();
    assert_eq!(err.exit_code(), 1);
    let SemanticsError::Invalid(d) = err else {
        panic!()
    };
    let text = sources.render_all(&d);
    assert!(text.contains("feature point 2.1 is given twice"), "{text}");
    assert!(text.contains("dup.csv:2:3"), "{text}");
    assert!(text.contains("duplicate.toml:10:1"), "{text}");
}

#[test]
fn unreadable_files_are_io_errors() {
    let mut sources = SourceMap::new();
    let err = load_semantics(&input("does-not-exist.toml"), &mut sources).unwrap_err();
    assert!(matches!(err, SemanticsError::Io { .. }));
    assert_eq!(err.exit_code(), 2);
    let err = load_semantics(&input("no-list.toml"), &mut sources).unwrap_err();
    match &err {
        SemanticsError::Io { path, .. } => assert!(path.ends_with("nope.tsv")),
        other => panic!("{other:?}"),
    }
    assert!(err.to_string().starts_with("cannot read "));
}

#[test]
fn list_errors_point_at_the_cell() {
    let mut sources = SourceMap::new();
    let d = parse_feature_point_list(
        "l.tsv",
        "fp\tobject\tvertex\n2.1\tface\tx\n3.99\tface\t2\n2.2\tface\n",
        &mut sources,
    )
    .unwrap_err();
    let text = sources.render_all(&d);
    assert!(text.contains("`x` is not a vertex index"), "{text}");
    assert!(text.contains("l.tsv:2:10"), "{text}");
    assert!(
        text.contains("3.99 is not a feature point of MPEG-4"),
        "{text}"
    );
    assert!(text.contains("this line has too few columns"), "{text}");
    let d = parse_feature_point_list("h.csv", "label,object,vertex\n", &mut sources).unwrap_err();
    assert!(
        sources
            .render_all(&d)
            .contains("the feature point list has no `fp` column")
    );
    let d = parse_feature_point_list("e.csv", "# nothing\n", &mut sources).unwrap_err();
    assert!(
        sources
            .render_all(&d)
            .contains("the feature point list is empty")
    );
    // CRLF line ends and spaces around cells are fine.
    let ok = parse_feature_point_list(
        "ok.csv",
        "fp, object, vertex\r\n2.1, face, 7\r\n",
        &mut sources,
    )
    .unwrap();
    assert_eq!(ok.len(), 1);
}
