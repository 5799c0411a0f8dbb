//! The scaling benchmarks of fdt-build: how each stage's cost grows with the mesh.
//!
//! # Concepts
//!
//! * **Benchmark faces.** The shipped MediaPipe face (`models/mediapipe-face/`, 468 vertices,
//!   898 triangles) with every triangle split into `k²` by a `k`-segment edge split
//!   ([`subdivide`]). `k` is chosen so the sizes land near 5 k, 30 k, 50 k, 500 k and 2 M
//!   vertices ([`face::SIZES`]). The 468 original vertices keep their numbers, so the shipped
//!   `semantics.toml` applies to every size unchanged ([`face`]). The faces are generated in
//!   each benchmark's set-up and never committed; [`files`] writes them as OBJ and VRML97 for
//!   the benchmarks that parse and for the peak-memory run.
//! * **Stages** ([`stages`]): parse (OBJ, VRML), load (parse + semantics + resolve), compile,
//!   write (`.fdt`, MPEG-4 VRML, glTF), read `.fdt`, evaluate: exactly the library calls of the
//!   `fdt-build` binary.
//! * **Floors** ([`floors`]): the I/O floor (read the input file's bytes, write the output's
//!   bytes) and the memory floor (copy the bytes an evaluation touches) are measured in the
//!   same runs, so every stage is reported as a multiple of what no implementation can avoid.
//! * **Baseline of evaluation** ([`dense`]): a plain dense evaluation of the same deformation,
//!   every vertex for every FAP; [`frames`] makes FAP vectors with every FAP active.
//! * **Peak memory** ([`alloc`]): a counting global allocator for the `fdt-bench-peak` binary.
//!
//! # Running
//!
//! ```text
//! cargo bench -p fdt-bench --bench stages      # parse, compile, write, read; 5k … 2M
//! cargo bench -p fdt-bench --bench evaluate    # frames per second, dense baseline, memory floor
//! cargo run -p fdt-bench --release --bin fdt-bench-peak -- 2M   # every stage once + heap peaks
//! cargo run -p fdt-bench --release --bin fdt-bench-faces -- DIR 2M  # files for /usr/bin/time
//! ```
//!
//! `FDT_BENCH_SIZES=5k,50k` restricts the sizes of the criterion benches;
//! `FDT_BENCH_COMPILE_MAX` and `FDT_BENCH_TABLES_MAX` (vertex counts) bound the faces whose
//! compile is sampled and whose outputs are written and read (see the `stages` bench). Results
//! and their reading are in `docs/performance.md`.
//!
//! # Example
//!
//! ```no_run
//! let base = fdt_bench::face::BaseFace::load()?;
//! let face = base.near("50k", 50_000)?;
//! assert_eq!(face.segments, 11);
//! let compiled = fdt_model::compile(&face.model, &fdt_bench::stages::compile_options(Some(1)));
//! assert!(!compiled.tables.tables.is_empty());
//! # Ok::<(), fdt_bench::face::FaceError>(())
//! ```

#![warn(missing_docs)]

pub mod alloc;
pub mod dense;
pub mod face;
pub mod files;
pub mod floors;
pub mod frames;
pub mod stages;
pub mod subdivide;

/// The sizes selected by `FDT_BENCH_SIZES` (comma-separated labels of [`face::SIZES`]), or
/// `default` when it is unset; unknown labels are ignored.
///
/// ```
/// let sizes = fdt_bench::selected_sizes(&["5k", "50k"]);
/// assert!(sizes.iter().all(|(label, _)| !label.is_empty()));
/// ```
pub fn selected_sizes(default: &[&str]) -> Vec<(&'static str, u64)> {
    let wanted: Vec<String> = match std::env::var("FDT_BENCH_SIZES") {
        Ok(list) => list.split(',').map(|s| s.trim().to_string()).collect(),
        Err(_) => default.iter().map(|s| s.to_string()).collect(),
    };
    face::SIZES
        .iter()
        .copied()
        .filter(|(label, _)| wanted.iter().any(|w| w.eq_ignore_ascii_case(label)))
        .collect()
}
