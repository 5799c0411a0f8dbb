//! Parsing and resolving a complete semantics file (84 feature points) against a small head.

#[path = "../tests/common/mod.rs"]
mod common;

use criterion::{Criterion, criterion_group, criterion_main};
use fdt_diag::SourceMap;
use std::hint::black_box;

fn bench(c: &mut Criterion) {
    let text = common::semantics_text(&[], "");
    c.bench_function("parse_semantics (84 FPs)", |b| {
        b.iter(|| {
            let mut sources = SourceMap::new();
            black_box(
                fdt_semantics::parse_semantics("b.toml", black_box(&text), &mut sources).is_ok(),
            )
        })
    });
    let mut sources = SourceMap::new();
    let (sem, _) = fdt_semantics::parse_semantics("b.toml", &text, &mut sources).unwrap();
    let scene = common::head();
    c.bench_function("resolve + summary (test head)", |b| {
        b.iter(|| {
            let (m, d) = fdt_semantics::resolve(scene.clone(), &sem, &sources).unwrap();
            black_box(fdt_semantics::summary(&m, &d).supported_faps)
        })
    });
}

criterion_group!(benches, bench);
criterion_main!(benches);
