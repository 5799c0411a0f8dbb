//! Playback speed: frames per second with all FAPs active on faces of 5 k, 50 k and 500 k
//! vertices, one thread, against a plain dense evaluation of the same deformation.
//!
//! The tables are synthetic but shaped like compiled ones: 60 low-level FAPs, each moving one
//! contiguous region of 5 % of the vertices over 3 intervals (`[-1000, 0, 500, 1000]`). Each
//! iteration is one frame: decode the frame (hold-last-value) and evaluate every FAP, so
//! criterion's elements/s is frames per second.
//!
//! * `evaluator`: [`fdt_table::Evaluator`] (sparse, one multiply-add per listed vertex).
//! * `dense`: the decode rule on every vertex for every FAP, with each FAP's velocities stored
//!   for all vertices (zeros outside its region) — what a naive player without sparsity does.

use std::hint::black_box;

use criterion::{Criterion, Throughput, criterion_group, criterion_main};
use fdt_fap::{Decoder, FapFrame};
use fdt_table::{Evaluator, FaceDefMesh, FaceDefTables, FapTable, interval_of};

const FAPS: u8 = 60;
const BORDERS: [i32; 4] = [-1000, 0, 500, 1000];
const ZERO: usize = 1;

fn rnd(seed: &mut u32) -> f32 {
    *seed ^= *seed << 13;
    *seed ^= *seed >> 17;
    *seed ^= *seed << 5;
    (*seed as f32 / u32::MAX as f32) * 2e-3 - 1e-3
}

fn tables(vertices: u32) -> FaceDefTables {
    let per_fap = vertices / 20;
    let n = BORDERS.len() - 1;
    let mut seed = 0x2545_f491_u32;
    let tables = (0..FAPS)
        .map(|f| {
            let start = (u32::from(f) * 7919 * 13) % (vertices - per_fap);
            let indices: Vec<u32> = (start..start + per_fap).collect();
            let displacements = (0..indices.len() * n)
                .map(|_| [rnd(&mut seed), rnd(&mut seed), rnd(&mut seed)])
                .collect();
            FapTable {
                fap_id: f + 3,
                high_level_select: 1,
                meshes: vec![FaceDefMesh {
                    target: "skin".into(),
                    borders: BORDERS.to_vec(),
                    indices,
                    displacements,
                }],
                transforms: vec![],
            }
        })
        .collect();
    FaceDefTables { tables }
}

/// Dense velocities: `dense[fap][k][v]` for every vertex.
fn dense(tables: &FaceDefTables, vertices: usize) -> Vec<Vec<Vec<[f32; 3]>>> {
    let n = BORDERS.len() - 1;
    tables
        .tables
        .iter()
        .map(|t| {
            let m = &t.meshes[0];
            (0..n)
                .map(|k| {
                    let mut d = vec![[0.0f32; 3]; vertices];
                    for (i, &v) in m.indices.iter().enumerate() {
                        d[v as usize] = m.displacements[i * n + k];
                    }
                    d
                })
                .collect()
        })
        .collect()
}

/// A frame sending all 60 FAPs at values spread over every interval, both signs.
fn frame(i: u64) -> FapFrame {
    let mut f = FapFrame::empty(i);
    for k in 0..FAPS {
        f.set(k + 3, f64::from(k) * 37.0 - 1100.0 + i as f64);
    }
    f
}

/// The decode rule on every vertex for every FAP, from dense velocities.
fn dense_eval(
    tables: &FaceDefTables,
    dense: &[Vec<Vec<[f32; 3]>>],
    faps: &fdt_table::FapValues,
    out: &mut [[f64; 3]],
) {
    out.fill([0.0; 3]);
    for (t, vel) in tables.tables.iter().zip(dense) {
        let Some(f) = faps.amplitude(t.fap_id, 1) else {
            continue;
        };
        let k = interval_of(&BORDERS, f);
        // Whole intervals between 0 and the interval of f, then the part inside it.
        let (anchor, passed): (usize, Vec<(usize, f64)>) = if k >= ZERO {
            (
                k,
                (ZERO..k)
                    .map(|j| (j, f64::from(BORDERS[j + 1] - BORDERS[j])))
                    .collect(),
            )
        } else {
            (
                k + 1,
                (k + 1..ZERO)
                    .map(|j| (j, f64::from(BORDERS[j] - BORDERS[j + 1])))
                    .collect(),
            )
        };
        let tk = f - f64::from(BORDERS[anchor]);
        for (v, o) in out.iter_mut().enumerate() {
            let d = vel[k][v];
            let mut acc = [
                tk * f64::from(d[0]),
                tk * f64::from(d[1]),
                tk * f64::from(d[2]),
            ];
            for &(j, w) in &passed {
                let dj = vel[j][v];
                for c in 0..3 {
                    acc[c] += w * f64::from(dj[c]);
                }
            }
            for c in 0..3 {
                o[c] += acc[c];
            }
        }
    }
}

fn bench(c: &mut Criterion) {
    for vertices in [5_000u32, 50_000, 500_000] {
        let tables = tables(vertices);
        let ev = Evaluator::new(&tables);
        let dense = dense(&tables, vertices as usize);
        let frames: Vec<FapFrame> = (0..16).map(frame).collect();
        let mut out = vec![[0.0f64; 3]; vertices as usize];
        // The baseline must compute the same deformation as the evaluator.
        {
            let faps = Decoder::new().to_fap_values(&frames[0]);
            let sparse = ev.mesh_offsets("skin", vertices as usize, &faps);
            dense_eval(&tables, &dense, &faps, &mut out);
            let worst = sparse
                .iter()
                .zip(&out)
                .flat_map(|(a, b)| (0..3).map(move |c| (a[c] - b[c]).abs()))
                .fold(0.0f64, f64::max);
            assert!(worst < 1e-6, "dense and sparse differ by {worst}");
        }
        let mut g = c.benchmark_group(format!("play_{}k", vertices / 1000));
        g.sample_size(10);
        g.throughput(Throughput::Elements(1));
        let mut i = 0usize;
        let mut dec = Decoder::new();
        g.bench_function("evaluator", |b| {
            b.iter(|| {
                let faps = dec.to_fap_values(&frames[i % frames.len()]);
                i += 1;
                out.fill([0.0; 3]);
                ev.add_mesh_offsets("skin", black_box(&faps), &mut out);
                black_box(&out);
            })
        });
        g.bench_function("dense", |b| {
            b.iter(|| {
                let faps = dec.to_fap_values(&frames[i % frames.len()]);
                i += 1;
                dense_eval(&tables, &dense, &faps, &mut out);
                black_box(&out);
            })
        });
        g.finish();
    }
}

criterion_group!(benches, bench);
criterion_main!(benches);
