//! Writing and loading a `.fdt` file that a build already wrote: `FDT_BENCH_FDT=FILE` (for
//! example the 500k face's, from `fdt-build mediapipe-face-500k.wrl semantics.toml -o FILE`;
//! its compile takes minutes, so it is not repeated here). In the same run, the I/O floors:
//! `std::fs::read` of the file and `std::fs::write` of its bytes.
//!
//! - `read_fdt`: the checked reader (magic, version, counts, bounds, CRC-32 of every section)
//!   on the bytes in memory, to the table IR;
//! - `write_fdt`: the writer from that IR (validation, string table, sections, checksums) to
//!   bytes in memory;
//! - `write_file`: the writer and the atomic file write of `fdt-build` (temporary file, rename).
//!
//! `FDT_BENCH_FDT=out.fdt cargo bench -p fdt-bench --bench fdt_file`

use criterion::{Criterion, SamplingMode, Throughput, criterion_group, criterion_main};
use fdt_table::read_fdt;
use std::hint::black_box;
use std::time::Duration;

fn bench(c: &mut Criterion) {
    let Some(path) = std::env::var_os("FDT_BENCH_FDT") else {
        eprintln!("fdt_file: set FDT_BENCH_FDT to a .fdt file; nothing to measure");
        return;
    };
    let bytes = std::fs::read(&path).expect("FDT_BENCH_FDT is readable");
    let file = read_fdt(&bytes).expect("FDT_BENCH_FDT is a valid .fdt");
    let again = file.write_back().expect("writes back");
    assert_eq!(again, bytes, "the writer reproduces the file byte for byte");
    eprintln!(
        "fdt_file: {} bytes, {} tables",
        bytes.len(),
        file.tables.tables.len()
    );
    let dir = tempfile::tempdir().expect("temporary folder");
    let out = dir.path().join("out.fdt");

    let mut g = c.benchmark_group("fdt_file");
    g.sampling_mode(SamplingMode::Flat)
        .sample_size(10)
        .warm_up_time(Duration::from_millis(1))
        .measurement_time(Duration::from_secs(1));
    g.throughput(Throughput::Bytes(bytes.len() as u64));
    g.bench_function("io_read", |b| {
        b.iter(|| black_box(std::fs::read(&path).expect("reads")))
    });
    g.bench_function("read_fdt", |b| {
        b.iter(|| black_box(read_fdt(black_box(&bytes)).expect("reads back")))
    });
    g.bench_function("io_write", |b| {
        b.iter(|| std::fs::write(&out, &bytes).expect("writes"))
    });
    g.bench_function("write_fdt", |b| {
        b.iter(|| black_box(black_box(&file).write_back().expect("writes")))
    });
    g.bench_function("write_file", |b| {
        b.iter(|| {
            let bytes = file.write_back().expect("writes");
            let tmp = dir.path().join(".out.fdt.tmp");
            std::fs::write(&tmp, &bytes).expect("writes");
            std::fs::rename(&tmp, &out).expect("renames");
        })
    });
    g.finish();
}

criterion_group!(benches, bench);
criterion_main!(benches);
