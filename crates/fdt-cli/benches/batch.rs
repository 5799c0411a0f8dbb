//! A batch of 20 models built with `-j 1` and `-j 2`, and an all-fresh (incremental) rerun.
//!
//! The 20 models are 10 copies each of the small test head (`tests/heads/small-head.wrl`) and of
//! the same head read through an Inline (`tests/batch/inline-head/`), with every FAP and the
//! visemes and expressions, so that a sample takes seconds on a shared 2-core machine.
//! Every iteration rebuilds all 20 (`force`), so the numbers are full builds; the outputs go to
//! a temporary folder. Run with `cargo bench -p fdt-cli --bench batch`.

use criterion::{Criterion, criterion_group, criterion_main};
use fdt_build::Format;
use fdt_build::batch::{RunOptions, run};
use fdt_build::manifest::{Batch, ModelOptions, ModelSpec, OutputSpec};
use std::path::Path;

fn batch_of_20(out: &Path) -> Batch {
    let repo = Path::new(env!("CARGO_MANIFEST_DIR")).join("../..");
    let shipped = [
        (
            "small-head",
            "tests/heads/small-head.wrl",
            "tests/heads/small-head.toml",
        ),
        (
            "inline-head",
            "tests/batch/inline-head/head.wrl",
            "tests/batch/inline-head/semantics.toml",
        ),
    ];
    let models = (0..20)
        .map(|i| {
            let (name, mesh, sem) = shipped[i % 2];
            let name = format!("{name}-{i:02}");
            ModelSpec {
                outputs: vec![OutputSpec {
                    path: out.join(format!("{name}.fdt")),
                    format: Format::Fdt,
                }],
                name,
                mesh: repo.join(mesh),
                semantics: repo.join(sem),
                options: ModelOptions {
                    faps: None,
                    high_level: true,
                },
            }
        })
        .collect();
    Batch {
        models,
        manifest: None,
    }
}

fn bench(c: &mut Criterion) {
    let dir = tempfile::tempdir().expect("a temporary folder");
    let batch = batch_of_20(dir.path());
    let mut g = c.benchmark_group("batch-20-models");
    g.sample_size(10);
    for jobs in [1, 2] {
        let opts = RunOptions {
            jobs,
            force: true,
            fail_fast: false,
        };
        g.bench_function(format!("j{jobs}"), |b| {
            b.iter(|| {
                let report = run(&batch, &opts, &|_| {});
                assert!(report.success());
            })
        });
    }
    let fresh = RunOptions {
        jobs: 2,
        force: false,
        fail_fast: false,
    };
    g.bench_function("j2-all-fresh", |b| b.iter(|| run(&batch, &fresh, &|_| {})));
    g.finish();
}

criterion_group!(benches, bench);
criterion_main!(benches);
