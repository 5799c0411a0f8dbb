//! Benchmark of a batch build (placeholder being written).
fn main() {}
