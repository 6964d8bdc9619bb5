//! Encoding a large answer: the 13 MB sweep answer of issue 19 (200 DOFs ×
//! 1000 frequencies, amplitude and phase). The JSON answer path
//! (`render::json`: one pass, the finite-number guard folded into the
//! write) against its parts and against the two passes it replaced (the
//! guard's walk, then serde_json into a buffer); and the Arrow IPC form of
//! the same answer (the guard, the columns moved out, the rest as JSON,
//! the stream written). All in bytes of JSON per second so that they
//! compare.

use std::hint::black_box;

use criterion::{BatchSize, Criterion, Throughput, criterion_group, criterion_main};
use vibration_service::api::common::QuantityInput;
use vibration_service::api::mdof::frequency_sweep::{DofSweep, MdofSweepResponse};
use vibration_service::api::render::{self, Columnar};
use vibration_service::http::{arrow, finite, finite_json};

/// A sweep answer of `dofs` × `n` points with realistic doubles.
fn answer(dofs: usize, n: usize) -> MdofSweepResponse {
    let w: Vec<f64> = (0..n).map(|i| 0.1 + 0.0173 * i as f64).collect();
    MdofSweepResponse {
        quantity: QuantityInput::Displacement,
        method: "modal superposition".into(),
        frequency_hz: w.iter().map(|w| w / std::f64::consts::TAU).collect(),
        frequency_rad_s: w.clone(),
        responses: (0..dofs)
            .map(|d| DofSweep {
                dof: d,
                amplitude: w
                    .iter()
                    .map(|w| Some(1.0 / (1.0 + (w - d as f64 * 0.01).powi(2))))
                    .collect(),
                phase_rad: w
                    .iter()
                    .map(|w| Some(-(w * 0.7 + d as f64).sin().abs()))
                    .collect(),
            })
            .collect(),
        resonances: Some(Vec::new()),
        antiresonances: Some(Vec::new()),
        warnings: Vec::new(),
    }
}

fn encode(c: &mut Criterion) {
    let value = answer(200, 1000);
    let bytes = serde_json::to_vec(&value).unwrap().len();
    let mut g = c.benchmark_group("encode sweep 200x1000");
    g.sample_size(10);
    g.throughput(Throughput::Bytes(bytes as u64));
    g.bench_function("finite guard", |b| {
        b.iter(|| finite::check(black_box(&value)).unwrap())
    });
    g.bench_function("serde_json to_writer", |b| {
        b.iter(|| {
            let mut out = Vec::with_capacity(bytes);
            serde_json::to_writer(&mut out, black_box(&value)).unwrap();
            out
        })
    });
    g.bench_function("guard walk, then write (two passes)", |b| {
        b.iter(|| {
            finite::check(black_box(&value)).unwrap();
            let mut out = Vec::with_capacity(bytes);
            serde_json::to_writer(&mut out, black_box(&value)).unwrap();
            out
        })
    });
    g.bench_function("guarded write (one pass)", |b| {
        b.iter(|| {
            let mut out = Vec::with_capacity(bytes);
            finite_json::to_writer(&mut out, black_box(&value)).unwrap();
            out
        })
    });
    g.bench_function("render::json (the answer path)", |b| {
        b.iter(|| render::json(black_box(&value), false, usize::MAX).unwrap())
    });
    g.bench_function("guard and Arrow stream (the Arrow answer path)", |b| {
        b.iter_batched(
            || answer(200, 1000),
            |mut v| {
                finite::check(&v).unwrap();
                let table = v.take_columns();
                let rest = serde_json::to_string(&v).unwrap();
                arrow::encode(table, rest).unwrap()
            },
            BatchSize::LargeInput,
        )
    });
    g.finish();
}

criterion_group!(benches, encode);
criterion_main!(benches);
