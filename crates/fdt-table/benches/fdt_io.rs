//! Writing and loading the `.fdt` of the 500 k-vertex face, in MB/s.

mod common;

use std::hint::black_box;

use criterion::{Criterion, Throughput, criterion_group, criterion_main};
use fdt_table::{FdtMeta, read_fdt, read_fdt_header, write_fdt};

fn io(c: &mut Criterion) {
    let tables = common::tables();
    let counts = [("skin", common::VERTICES)];
    let meta = FdtMeta {
        input_hash: [0xab; 32],
        tool_version: "bench",
        model_name: "synthetic-500k",
        vertex_counts: &counts,
    };
    let bytes = write_fdt(&tables, &meta).expect("valid tables");
    let mut g = c.benchmark_group("fdt_500k");
    g.sample_size(10);
    g.throughput(Throughput::Bytes(bytes.len() as u64));
    g.bench_function("write", |b| b.iter(|| write_fdt(black_box(&tables), &meta)));
    g.bench_function("read", |b| b.iter(|| read_fdt(black_box(&bytes))));
    g.throughput(Throughput::Bytes(96));
    g.bench_function("read_header", |b| {
        b.iter(|| read_fdt_header(black_box(&bytes)))
    });
    g.finish();
}

criterion_group!(benches, io);
criterion_main!(benches);
