//! One snapshot per kind of semantics error: every file in `tests/semantics/errors/` is parsed
//! (and, when it parses, resolved against the test head), and the rendered diagnostics are
//! compared with the committed snapshot. Each must carry file:line:col, the line, a caret and a
//! hint.

mod common;

use fdt_diag::SourceMap;

#[test]
fn every_error_kind_is_reported_with_a_location_and_a_hint() {
    insta::glob!("../../../tests/semantics/errors", "*.toml", |path| {
        let text = std::fs::read_to_string(path).unwrap();
        let name = format!("errors/{}", path.file_name().unwrap().to_string_lossy());
        let mut sources = SourceMap::new();
        let diags = match fdt_semantics::parse_semantics(&name, &text, &mut sources) {
            Err(d) => d,
            Ok((sem, mut warnings)) => match fdt_semantics::resolve(common::head(), &sem, &sources)
            {
                Err(d) => {
                    warnings.extend(d);
                    warnings
                }
                Ok(_) => panic!("{name} has no error"),
            },
        };
        assert!(diags.has_errors(), "{name}");
        for d in diags.iter() {
            assert!(
                !d.labels.is_empty(),
                "{name}: `{}` has no location",
                d.message
            );
            assert!(d.help.is_some(), "{name}: `{}` has no hint", d.message);
            assert!(d.code.is_some(), "{name}: `{}` has no code", d.message);
        }
        let rendered = sources.render_all(&diags);
        assert!(rendered.contains(&format!("┌─ {name}:")), "{rendered}");
        insta::assert_snapshot!(rendered);
    });
}
