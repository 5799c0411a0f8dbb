//! VRML parse throughput on a generated multi-megabyte IndexedFaceSet, and peak memory per
//! input byte (measured with a counting allocator around one parse).
//!
//! `cargo bench -p fdt-scene --bench vrml_parse`

use criterion::{Criterion, Throughput, criterion_group, criterion_main};
use std::alloc::{GlobalAlloc, Layout, System};
use std::fmt::Write;
use std::hint::black_box;
use std::sync::atomic::{AtomicUsize, Ordering};

/// Tracks live and peak heap bytes.
struct Counting;
static LIVE: AtomicUsize = AtomicUsize::new(0);
static PEAK: AtomicUsize = AtomicUsize::new(0);

unsafe impl GlobalAlloc for Counting {
    unsafe fn alloc(&self, l: Layout) -> *mut u8 {
        let p = unsafe { System.alloc(l) };
        if !p.is_null() {
            let now = LIVE.fetch_add(l.size(), Ordering::Relaxed) + l.size();
            PEAK.fetch_max(now, Ordering::Relaxed);
        }
        p
    }
    unsafe fn dealloc(&self, p: *mut u8, l: Layout) {
        unsafe { System.dealloc(p, l) };
        LIVE.fetch_sub(l.size(), Ordering::Relaxed);
    }
}

#[global_allocator]
static ALLOC: Counting = Counting;

/// A `n`×`n` grid of vertices with pseudo-random heights, as an exporter would write it.
fn grid(n: usize) -> String {
    let mut s = String::from("#VRML V2.0 utf8\nDEF Grid Transform { children Shape {\n");
    s.push_str("  geometry DEF Mesh IndexedFaceSet {\n    coord Coordinate { point [\n");
    let mut seed = 12345u64;
    for y in 0..n {
        for x in 0..n {
            seed = seed
                .wrapping_mul(6364136223846793005)
                .wrapping_add(1442695040888963407);
            let h = (seed >> 40) as f64 / (1u64 << 24) as f64 - 0.5;
            let _ = writeln!(
                s,
                "      {:.6} {:.6} {:.6},",
                x as f64 * 0.01,
                y as f64 * 0.01,
                h
            );
        }
    }
    s.push_str("    ] }\n    coordIndex [\n");
    for y in 0..n - 1 {
        for x in 0..n - 1 {
            let i = y * n + x;
            let _ = writeln!(
                s,
                "      {} {} {} -1, {} {} {} -1,",
                i,
                i + 1,
                i + n,
                i + 1,
                i + n + 1,
                i + n
            );
        }
    }
    s.push_str("    ]\n  }\n} }\n");
    s
}

fn bench(c: &mut Criterion) {
    let text = grid(400);
    let file = fdt_diag::FileId(0);

    let before = LIVE.load(Ordering::Relaxed);
    PEAK.store(before, Ordering::Relaxed);
    let (doc, diags) = fdt_scene::vrml::parse(&text, file);
    assert!(diags.is_empty());
    let parse_peak = PEAK.load(Ordering::Relaxed) - before;
    let (scene, _) = fdt_scene::vrml::to_scene(&doc, &text);
    let total_peak = PEAK.load(Ordering::Relaxed) - before;
    assert_eq!(scene.meshes[0].positions.len(), 400 * 400);
    drop((doc, scene));
    println!(
        "input {:.2} MB; peak heap: parse {:.2} bytes/input byte, parse+to_scene {:.2} bytes/input byte",
        text.len() as f64 / 1e6,
        parse_peak as f64 / text.len() as f64,
        total_peak as f64 / text.len() as f64
    );

    let mut g = c.benchmark_group("vrml");
    g.throughput(Throughput::Bytes(text.len() as u64));
    g.sample_size(10);
    g.bench_function("parse_grid_400", |b| {
        b.iter(|| black_box(fdt_scene::vrml::parse(black_box(&text), file)))
    });
    g.bench_function("parse_and_to_scene_grid_400", |b| {
        b.iter(|| {
            let (doc, _) = fdt_scene::vrml::parse(black_box(&text), file);
            black_box(fdt_scene::vrml::to_scene(&doc, &text))
        })
    });
    g.finish();
}

criterion_group!(benches, bench);
criterion_main!(benches);
