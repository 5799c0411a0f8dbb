//! Evaluation speed on a 500 k-vertex face, all 60 FAPs active.

mod common;

use std::hint::black_box;

use criterion::{Criterion, Throughput, criterion_group, criterion_main};
use fdt_table::{Evaluator, eval_mesh_table};

fn evaluate(c: &mut Criterion) {
    let tables = common::tables();
    let faps = common::all_active();
    let entries: u64 = tables
        .tables
        .iter()
        .flat_map(|t| &t.meshes)
        .map(|m| m.indices.len() as u64)
        .sum();
    let mut g = c.benchmark_group("evaluate_500k");
    g.sample_size(20);
    g.bench_function("prepare", |b| b.iter(|| Evaluator::new(black_box(&tables))));

    let ev = Evaluator::new(&tables);
    let mut out = vec![[0.0f64; 3]; common::VERTICES as usize];
    // Throughput in table entries (vertex × FAP pairs) evaluated per second.
    g.throughput(Throughput::Elements(entries));
    g.bench_function("evaluator_60_faps", |b| {
        b.iter(|| {
            out.fill([0.0; 3]);
            ev.add_mesh_offsets("skin", black_box(&faps), &mut out);
            black_box(&out);
        })
    });
    g.bench_function("plain_rule_60_faps", |b| {
        b.iter(|| {
            out.fill([0.0; 3]);
            for t in &tables.tables {
                let f = faps.amplitude(t.fap_id, t.high_level_select).unwrap_or(0.0);
                for m in &t.meshes {
                    let _ = eval_mesh_table(m, f, &mut out);
                }
            }
            black_box(&out);
        })
    });
    g.finish();
}

criterion_group!(benches, evaluate);
criterion_main!(benches);
