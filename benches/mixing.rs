//! Mixing measures: what `stripes mixing` computes at its defaults (both sides of Kac's lemma
//! for three species, no RTD) for the paper's two mixes, and the same with the RTD, as a
//! `mixing` block computes it for its flow.

use criterion::{Criterion, criterion_group, criterion_main};
use std::hint::black_box;
use stripes::flow::Flow;
use stripes::mixing::{Params, analyse};

fn mixing(c: &mut Criterion) {
    let mut g = c.benchmark_group("mixing");
    g.sample_size(10);
    for (name, f) in [("30-70", 0.7), ("50-50", 0.5)] {
        let flow = Flow {
            lambda: 1.5,
            width: 1.85,
            small_fraction: f,
        };
        for (what, rtd) in [("cli", false), ("with-rtd", true)] {
            g.bench_function(format!("{name}/{what}"), |b| {
                b.iter(|| analyse(black_box(&flow), Some(1.5), &Params::default(), rtd).unwrap())
            });
        }
    }
    g.finish();
}

criterion_group!(benches, mixing);
criterion_main!(benches);
