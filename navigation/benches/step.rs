//! Cost of the front end's entry points, on a navigator warmed by 30 s of the tests'
//! seeded simulation (`tests/sim`): one IMU step (attitude, depth and horizontal
//! propagation; a filter step closes every 5th), one fix 0.5 s late (split, gate and
//! replay of the history), one DVL sample, one pressure sample, one estimate.
//! Target (issue 12): <= 2 us per IMU step.
//! `cargo bench -p navigation --bench step`

#[path = "../tests/sim/mod.rs"]
mod sim;

use std::hint::black_box;
use std::time::Duration;

use criterion::{BatchSize, Criterion, criterion_group, criterion_main};
use navigation::{Dvl, Fix, Imu, NavConfig, Navigator, Pressure, Verdict};
use sim::{Setup, Sim, Truth, feed};

/// A navigator after `seconds` of simulation, and the truth 0.5 s before the end.
fn warmed(seconds: f64) -> (Navigator, Truth, f64) {
    let mut sim = Sim::new(Setup::default());
    let mut nav = Navigator::new(&NavConfig::default()).unwrap();
    let mut past = Truth::default();
    let mut now = 0.0;
    while sim.next_time() <= seconds {
        let tick = sim.next();
        feed(&mut nav, &tick);
        now = tick.imu.t;
        if (now - (seconds - 0.5 + 0.001)).abs() < 0.002 {
            past = tick.truth;
        }
    }
    (nav, past, now)
}

fn bench(c: &mut Criterion) {
    let mut g = c.benchmark_group("navigation");
    let (nav0, past, now) = warmed(30.0);

    let mut nav = nav0.clone();
    let mut t = now;
    g.bench_function("imu step (250 Hz, magnetometer on)", |b| {
        b.iter(|| {
            t += 0.004;
            let imu = Imu {
                t,
                gyro: [0.01, -0.008, 0.015],
                accel: [0.0, 0.005, -9.80665],
                mag: Some([0.19, -0.06, 0.4]),
            };
            black_box(nav.handle_imu(black_box(&imu), t))
        })
    });

    let fix = Fix {
        t_valid: past.t,
        north: past.n,
        east: past.e,
        sigma: 0.2,
    };
    assert_eq!(nav0.clone().handle_fix(&fix, now), Verdict::Accepted);
    g.bench_function("fix 0.5 s late (gate, split, replay)", |b| {
        b.iter_batched_ref(
            || nav0.clone(),
            |nav| black_box(nav.handle_fix(black_box(&fix), now)),
            BatchSize::SmallInput,
        )
    });

    let dvl = Dvl {
        t: now + 0.001,
        vel_body: Some([past.u, past.v, past.w]),
    };
    assert_eq!(
        nav0.clone().handle_dvl(&dvl, now + 0.001),
        Verdict::Accepted
    );
    g.bench_function("dvl sample", |b| {
        b.iter_batched_ref(
            || nav0.clone(),
            |nav| black_box(nav.handle_dvl(black_box(&dvl), now)),
            BatchSize::SmallInput,
        )
    });

    let mut nav = nav0.clone();
    let mut tp = now;
    let z = nav0.estimate(now).eta[2];
    let pressure = |t: f64| Pressure {
        t,
        pascal: 101_325.0 + 1025.0 * 9.80665 * (z + 0.005 * (t * 7.0).sin()),
    };
    assert_eq!(
        nav0.clone()
            .handle_pressure(&pressure(now + 0.01), now + 0.01),
        Verdict::Accepted
    );
    g.bench_function("pressure sample (no IMU between)", |b| {
        b.iter(|| {
            tp += 1e-4;
            black_box(nav.handle_pressure(black_box(&pressure(tp)), tp))
        })
    });

    g.bench_function("estimate", |b| {
        b.iter(|| black_box(nav0.estimate(black_box(now + 0.002))))
    });
    g.finish();
}

criterion_group! {
    name = benches;
    config = Criterion::default()
        .warm_up_time(Duration::from_secs(1))
        .measurement_time(Duration::from_secs(3));
    targets = bench
}
criterion_main!(benches);
