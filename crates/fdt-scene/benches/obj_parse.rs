//! OBJ front-end throughput and peak heap on generated grids of about 50 k and 500 k vertices,
//! against the VRML97 front end on the same mesh (the reference the OBJ reader should stay
//! within about twice of) and against `tobj` reading the whole OBJ text by itself.
//!
//! `cargo bench -p fdt-scene --bench obj_parse` (`FDT_OBJ_BENCH_SIZES=224,707` picks the grid
//! sides; the default is both).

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

/// Heights of an `n`×`n` grid, pseudo-random, as a scan would give.
fn heights(n: usize) -> Vec<f64> {
    let mut seed = 12345u64;
    (0..n * n)
        .map(|_| {
            seed = seed
                .wrapping_mul(6364136223846793005)
                .wrapping_add(1442695040888963407);
            (seed >> 40) as f64 / (1u64 << 24) as f64 - 0.5
        })
        .collect()
}

/// The grid's two triangles per cell, 0-based.
fn cells(n: usize) -> impl Iterator<Item = [usize; 6]> {
    (0..n - 1).flat_map(move |y| {
        (0..n - 1).map(move |x| {
            let i = y * n + x;
            [i, i + 1, i + n, i + 1, i + n + 1, i + n]
        })
    })
}

/// The grid as an exporter writes OBJ: six decimals, one object, triangles.
fn grid_obj(n: usize) -> String {
    let mut s = String::from("# generated grid\no Grid\n");
    for (i, h) in heights(n).into_iter().enumerate() {
        let (x, y) = (i % n, i / n);
        let _ = writeln!(
            s,
            "v {:.6} {:.6} {:.6}",
            x as f64 * 0.01,
            y as f64 * 0.01,
            h
        );
    }
    for [a, b, c, d, e, f] in cells(n) {
        let _ = writeln!(s, "f {} {} {}", a + 1, b + 1, c + 1);
        let _ = writeln!(s, "f {} {} {}", d + 1, e + 1, f + 1);
    }
    s
}

/// The same grid as a VRML97 IndexedFaceSet.
fn grid_vrml(n: usize) -> String {
    let mut s = String::from("#VRML V2.0 utf8\nDEF Grid Transform { children Shape {\n");
    s.push_str("  geometry DEF Mesh IndexedFaceSet {\n    coord Coordinate { point [\n");
    for (i, h) in heights(n).into_iter().enumerate() {
        let (x, y) = (i % n, i / n);
        let _ = writeln!(
            s,
            "      {:.6} {:.6} {:.6},",
            x as f64 * 0.01,
            y as f64 * 0.01,
            h
        );
    }
    s.push_str("    ] }\n    coordIndex [\n");
    for [a, b, c, d, e, f] in cells(n) {
        let _ = writeln!(s, "      {a} {b} {c} -1, {d} {e} {f} -1,");
    }
    s.push_str("    ]\n  }\n} }\n");
    s
}

/// Runs `f` once and returns the most heap live during it above what was live before.
fn heap_peak<T>(f: impl FnOnce() -> T) -> usize {
    let before = LIVE.load(Ordering::Relaxed);
    PEAK.store(before, Ordering::Relaxed);
    drop(black_box(f()));
    PEAK.load(Ordering::Relaxed) - before
}

fn parse_obj(text: &str) -> fdt_scene::Scene {
    let file = fdt_diag::FileId(0);
    let (scene, diags) = fdt_scene::obj::parse(text, file, "grid", None).expect("the grid parses");
    assert!(diags.is_empty());
    scene
}

fn parse_vrml(text: &str) -> fdt_scene::Scene {
    let (doc, diags) = fdt_scene::vrml::parse(text, fdt_diag::FileId(0));
    assert!(diags.is_empty());
    fdt_scene::vrml::to_scene(&doc, text).0
}

fn tobj_alone(text: &str) -> usize {
    let options = tobj::LoadOptions {
        triangulate: false,
        single_index: false,
        ignore_points: true,
        ignore_lines: true,
    };
    let (models, _) = tobj::load_obj_buf(&mut text.as_bytes(), &options, |_| {
        Err(tobj::LoadError::OpenFileFailed)
    })
    .expect("tobj reads the grid");
    models.iter().map(|m| m.mesh.indices.len()).sum()
}

fn bench(c: &mut Criterion) {
    let sides: Vec<usize> = std::env::var("FDT_OBJ_BENCH_SIZES")
        .ok()
        .map(|s| s.split(',').filter_map(|w| w.trim().parse().ok()).collect())
        .unwrap_or_else(|| vec![224, 707]);
    for n in sides {
        let obj = grid_obj(n);
        let wrl = grid_vrml(n);
        let scene = parse_obj(&obj);
        assert_eq!(scene.meshes[0].positions.len(), n * n);
        assert_eq!(scene.meshes[0].triangles.len(), 2 * (n - 1) * (n - 1));
        drop(scene);
        let label = format!("{}k", n * n / 1000);
        let mb = |b: usize| b as f64 / 1e6;
        println!(
            "grid {label} ({} vertices): OBJ {:.1} MB, VRML {:.1} MB; heap peak: OBJ parse {:.1} MB \
             ({:.2}× input), VRML parse + to_scene {:.1} MB ({:.2}× input), tobj alone {:.1} MB",
            n * n,
            mb(obj.len()),
            mb(wrl.len()),
            mb(heap_peak(|| parse_obj(&obj))),
            heap_peak(|| parse_obj(&obj)) as f64 / obj.len() as f64,
            mb(heap_peak(|| parse_vrml(&wrl))),
            heap_peak(|| parse_vrml(&wrl)) as f64 / wrl.len() as f64,
            mb(heap_peak(|| tobj_alone(&obj))),
        );

        let mut g = c.benchmark_group(format!("obj_{label}"));
        g.sample_size(10);
        g.throughput(Throughput::Bytes(obj.len() as u64));
        g.bench_function("obj_parse", |b| b.iter(|| parse_obj(black_box(&obj))));
        g.bench_function("tobj_alone", |b| b.iter(|| tobj_alone(black_box(&obj))));
        g.throughput(Throughput::Bytes(wrl.len() as u64));
        g.bench_function("vrml_parse_and_to_scene", |b| {
            b.iter(|| parse_vrml(black_box(&wrl)))
        });
        g.finish();
    }
}

criterion_group!(benches, bench);
criterion_main!(benches);
