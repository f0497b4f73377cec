//! The whole `paper` reproduction: 21 closed-loop simulations of 100 s at 1 kHz (plant
//! RK4, noise, controller, allocation, metrics), on every available core, without
//! writing files. Target (issue 2): under 2 s of wall time.

use criterion::{Criterion, criterion_group, criterion_main};
use research::paper::{self, Inputs, Options};

fn bench(c: &mut Criterion) {
    let inputs = Inputs::embedded().unwrap();
    let jobs = paper::jobs(&inputs).unwrap();
    let threads = std::thread::available_parallelism().map_or(1, |n| n.get());
    let mut group = c.benchmark_group("paper");
    group.sample_size(10);
    for (name, threads, record_every) in [
        ("21 runs x 100 s, all cores", threads, 0),
        ("21 runs x 100 s, all cores, recording 10 Hz", threads, 100),
        ("21 runs x 100 s, one core", 1, 0),
    ] {
        let opts = Options {
            seed: 1,
            duration: 100.0,
            record_every,
            threads,
        };
        group.bench_function(name, |b| {
            b.iter(|| paper::run_all(&jobs, &opts, &|_| {}).unwrap())
        });
    }
    group.finish();
}

criterion_group!(benches, bench);
criterion_main!(benches);
