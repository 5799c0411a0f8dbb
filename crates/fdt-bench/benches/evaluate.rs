//! Evaluation: frames per second with every FAP active on the compiled 5 k, 30 k and 50 k
//! faces, one thread; in the same run the dense baseline (every vertex, every FAP) and the
//! memory floor (one copy of the bytes the evaluation touches). `FDT_BENCH_SIZES=500k` adds
//! the 500 k face when its compile (tens of minutes today, see `docs/performance.md`) is
//! affordable.
//!
//! Each iteration is one frame (criterion's elements/s is frames per second): the offsets of
//! the skin for a FAP vector with all low-level FAPs, two visemes and two expressions set.
//! `cargo bench -p fdt-bench --bench evaluate`

use criterion::{Criterion, Throughput, criterion_group, criterion_main};
use fdt_bench::dense::DenseEvaluator;
use fdt_bench::face::{BaseFace, SKIN};
use fdt_bench::floors::{MemoryFloor, touched_bytes};
use fdt_bench::frames;
use fdt_table::Evaluator;
use std::hint::black_box;

/// Dense tables beyond this are not built (the machine is shared).
const DENSE_LIMIT: usize = 4 << 30;

fn bench(c: &mut Criterion) {
    let base = BaseFace::load().expect("the shipped MediaPipe face loads");
    for (label, target) in fdt_bench::selected_sizes(&["5k", "30k", "50k"]) {
        let face = base.near(label, target).expect("the face subdivides");
        let v = face.vertex_count();
        let compiled = fdt_build::compile(&face.model, &fdt_bench::stages::compile_options(None));
        let tables = &compiled.tables;
        let ev = Evaluator::new(tables);
        let ranges = frames::fap_ranges(tables);
        let stream: Vec<_> = (0..16).map(|i| frames::frame(&ranges, i)).collect();
        let mut out = vec![[0.0f64; 3]; v];
        let touched = touched_bytes(tables, SKIN, v, &stream[0]);
        let entries: usize = tables
            .tables
            .iter()
            .flat_map(|t| &t.meshes)
            .map(|m| m.indices.len())
            .sum();
        eprintln!(
            "{label}: {v} vertices, {} tables, {entries} table entries, {:.2} MB touched per frame",
            tables.tables.len(),
            touched as f64 / 1e6
        );
        let dense_bytes = DenseEvaluator::bytes_needed(tables, SKIN, v);
        let dense = (dense_bytes <= DENSE_LIMIT).then(|| DenseEvaluator::new(tables, SKIN, v));
        if let Some(d) = &dense {
            // The baseline must compute the same deformation as the evaluator.
            let sparse = ev.mesh_offsets(SKIN, v, &stream[0]);
            d.add_offsets(&stream[0], &mut out);
            let worst = sparse
                .iter()
                .zip(&out)
                .flat_map(|(a, b)| (0..3).map(move |c| (a[c] - b[c]).abs()))
                .fold(0.0f64, f64::max);
            assert!(worst < 1e-6, "dense and sparse differ by {worst}");
        } else {
            eprintln!("{label}: dense tables would take {dense_bytes} bytes; baseline skipped");
        }
        let mut floor = MemoryFloor::new(touched);

        let mut g = c.benchmark_group(format!("evaluate/{label}"));
        g.sample_size(10);
        g.throughput(Throughput::Elements(1));
        let mut i = 0usize;
        g.bench_function("evaluator", |b| {
            b.iter(|| {
                let faps = &stream[i % stream.len()];
                i += 1;
                out.fill([0.0; 3]);
                ev.add_mesh_offsets(SKIN, black_box(faps), &mut out);
                black_box(&out);
            })
        });
        if let Some(d) = &dense {
            g.bench_function("dense", |b| {
                b.iter(|| {
                    let faps = &stream[i % stream.len()];
                    i += 1;
                    out.fill([0.0; 3]);
                    d.add_offsets(black_box(faps), &mut out);
                    black_box(&out);
                })
            });
        }
        g.bench_function("memory_floor", |b| b.iter(|| black_box(floor.copy())));
        g.bench_function("prepare", |b| b.iter(|| black_box(Evaluator::new(tables))));
        g.finish();
    }
}

criterion_group!(benches, bench);
criterion_main!(benches);
