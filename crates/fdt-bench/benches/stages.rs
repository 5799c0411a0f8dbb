//! Every stage of a build on the MediaPipe face subdivided to 5 k, 30 k, 50 k, 500 k and 2 M
//! vertices (`FDT_BENCH_SIZES=5k,50k` picks some), with the I/O floors in the same run:
//! reading the input file's bytes and writing each output's bytes.
//!
//! Byte stages report MB/s (criterion throughput in bytes); `compile` reports vertices/s.
//! The compile is sampled on faces up to `FDT_BENCH_COMPILE_MAX` vertices (default 10 000);
//! the writes and the read of the outputs on faces up to `FDT_BENCH_TABLES_MAX` (default
//! 60 000), compiled once in the set-up; larger faces get the parse stages and the read floors
//! only. Beyond those sizes a compile takes minutes (see `docs/performance.md`), and
//! `fdt-bench-peak` times every stage once instead. `FDT_BENCH_FORMATS=fdt` limits the
//! writes to some of `fdt,wrl,glb` (the 500k face's `.wrl` would be ~7 GB and its `.glb`
//! exceeds glTF's 4 GiB).
//! `cargo bench -p fdt-bench --bench stages`

use criterion::{Criterion, SamplingMode, Throughput, criterion_group, criterion_main};
use fdt_bench::face::BaseFace;
use fdt_bench::stages;
use fdt_build::Format;
use std::hint::black_box;
use std::time::Duration;

/// Whether output `name` is benchmarked (`FDT_BENCH_FORMATS`, default all).
fn wanted(name: &str) -> bool {
    std::env::var("FDT_BENCH_FORMATS").map_or(true, |v| v.split(',').any(|f| f.trim() == name))
}

/// A vertex-count limit from the environment.
fn limit(var: &str, default: usize) -> usize {
    std::env::var(var)
        .ok()
        .and_then(|v| v.parse().ok())
        .unwrap_or(default)
}

fn bench(c: &mut Criterion) {
    let base = BaseFace::load().expect("the shipped MediaPipe face loads");
    let dir = tempfile::tempdir().expect("a temporary folder");
    for (label, target) in fdt_bench::selected_sizes(&["5k", "30k", "50k", "500k", "2M"]) {
        let face = base.near(label, target).expect("the face subdivides");
        let files = face
            .write_files(dir.path())
            .expect("the face files are written");
        let v = face.vertex_count();
        let size = |p: &std::path::Path| std::fs::metadata(p).map_or(0, |m| m.len());
        let (obj_len, wrl_len) = (size(&files.obj), size(&files.wrl));
        let mut g = c.benchmark_group(format!("stages/{label}"));
        g.sample_size(10);
        g.sampling_mode(SamplingMode::Flat);
        g.warm_up_time(Duration::from_millis(if v > 100_000 { 100 } else { 500 }));
        g.measurement_time(Duration::from_secs(if v > 100_000 { 5 } else { 3 }));

        g.throughput(Throughput::Bytes(obj_len));
        g.bench_function("io_read_obj", |b| {
            b.iter(|| black_box(std::fs::read(&files.obj).expect("reads")))
        });
        g.bench_function("parse_obj", |b| {
            b.iter(|| black_box(stages::parse(&files.obj).expect("parses")))
        });
        g.bench_function("load_obj_semantics", |b| {
            b.iter(|| black_box(stages::load(&files.obj, &files.semantics).expect("loads")))
        });
        g.throughput(Throughput::Bytes(wrl_len));
        g.bench_function("io_read_wrl", |b| {
            b.iter(|| black_box(std::fs::read(&files.wrl).expect("reads")))
        });
        g.bench_function("parse_wrl", |b| {
            b.iter(|| black_box(stages::parse(&files.wrl).expect("parses")))
        });

        if v > limit("FDT_BENCH_TABLES_MAX", 60_000) {
            eprintln!("{label}: {v} vertices > FDT_BENCH_TABLES_MAX; parse stages only");
            g.finish();
            continue;
        }
        let opts = stages::compile_options(None);
        let compiled = fdt_build::compile(&face.model, &opts);
        let fdt = stages::render(&face.model, &compiled, Format::Fdt).expect("writes .fdt");
        let other = |name: &str, format: Format| -> Vec<u8> {
            if wanted(name) {
                stages::render(&face.model, &compiled, format).expect("writes")
            } else {
                Vec::new()
            }
        };
        let wrl = other("wrl", Format::Wrl);
        let glb = other("glb", Format::Glb);
        eprintln!(
            "{label}: {v} vertices, {} triangles; obj {:.2} MB, wrl in {:.2} MB; \
             out: fdt {:.2} MB, wrl {:.2} MB, glb {:.2} MB; {} tables",
            face.triangle_count(),
            obj_len as f64 / 1e6,
            wrl_len as f64 / 1e6,
            fdt.len() as f64 / 1e6,
            wrl.len() as f64 / 1e6,
            glb.len() as f64 / 1e6,
            compiled.tables.tables.len()
        );

        // Compile: vertices per second, so time per vertex reads off directly.
        if v <= limit("FDT_BENCH_COMPILE_MAX", 10_000) {
            g.throughput(Throughput::Elements(v as u64));
            g.bench_function("compile", |b| {
                b.iter(|| black_box(fdt_build::compile(&face.model, &opts)))
            });
        }

        let out = dir.path().join("out.bin");
        for (name, format, bytes) in [
            ("fdt", Format::Fdt, &fdt),
            ("wrl", Format::Wrl, &wrl),
            ("glb", Format::Glb, &glb),
        ] {
            if !wanted(name) {
                continue;
            }
            g.throughput(Throughput::Bytes(bytes.len() as u64));
            g.bench_function(format!("write_{name}"), |b| {
                b.iter(|| black_box(stages::render(&face.model, &compiled, format).expect("w")))
            });
            g.bench_function(format!("io_write_{name}"), |b| {
                b.iter(|| std::fs::write(&out, bytes).expect("writes"))
            });
        }
        g.throughput(Throughput::Bytes(fdt.len() as u64));
        g.bench_function("read_fdt", |b| {
            b.iter(|| black_box(fdt_table::read_fdt(black_box(&fdt)).expect("reads back")))
        });
        g.finish();
    }
}

criterion_group!(benches, bench);
criterion_main!(benches);
