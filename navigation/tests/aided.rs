//! The accelerometer-aided horizontal propagation against the constant-velocity model,
//! on two manoeuvres the constant-velocity model does not admit: a surge acceleration
//! of 0.2 m/s^2 for 5 s (0.5 -> 1.5 m/s), and a turn at 0.3 rad/s at 0.5 m/s. Sensors
//! as the realistic suite (`config/scenarios/realistic.toml`): IMU 250 Hz (accel
//! 0.02 m/s^2 and a [0.05, -0.03, 0.02] m/s^2 bias; gyro 0.001 rad/s and a bias),
//! magnetometer, pressure 25 Hz, DVL 5 Hz (1 cm/s), fixes 1 Hz (0.2 m) 0.5 s late.

use std::collections::VecDeque;

use navigation::{Dvl, Fix, Imu, Kind, NavConfig, Navigator, Pressure, Reason};
use rand::SeedableRng;
use rand_chacha::ChaCha8Rng;
use rand_distr::{Distribution, StandardNormal};

const G: f64 = 9.80665;
const H: f64 = 0.004;
const FIELD: [f64; 3] = [0.25, 0.0, 0.433];

#[derive(Debug, Clone, Copy)]
enum Manoeuvre {
    /// 0.5 m/s, then 0.2 m/s^2 over [20, 25) s, then 1.5 m/s.
    Accelerate,
    /// 0.5 m/s, turning at 0.3 rad/s over [20, 30) s.
    Turn,
}

/// (u, u_dot, r) at `t`.
fn motion(m: Manoeuvre, t: f64) -> (f64, f64, f64) {
    match m {
        Manoeuvre::Accelerate if (20.0..25.0).contains(&t) => (0.5 + 0.2 * (t - 20.0), 0.2, 0.0),
        Manoeuvre::Accelerate if t >= 25.0 => (1.5, 0.0, 0.0),
        Manoeuvre::Turn if (20.0..30.0).contains(&t) => (0.5, 0.0, 0.3),
        _ => (0.5, 0.0, 0.0),
    }
}

#[derive(Debug, Default)]
struct Outcome {
    /// Over [20, 40) s: velocity error RMS (m/s, heading frame), position error RMS (m).
    vel_rms: f64,
    pos_rms: f64,
    /// Mean surge velocity error over [20.5, 25) s (m/s).
    lag: f64,
    /// DVL samples refused by the gate over the whole run.
    dvl_refused: u64,
    /// Fixes refused by the gate over the whole run.
    fix_refused: u64,
}

fn run(m: Manoeuvre, cfg: &NavConfig, seed: u64) -> Outcome {
    let mut rng = ChaCha8Rng::seed_from_u64(seed);
    let mut gauss = move || -> f64 { StandardNormal.sample(&mut rng) };
    let mut nav = Navigator::new(cfg).unwrap();
    let (mut n, mut e, mut psi) = (0.0, 0.0, 0.2_f64);
    let mut queue: VecDeque<(f64, Fix)> = VecDeque::new();
    let (mut v2, mut p2, mut count) = (0.0, 0.0, 0.0);
    let (mut lag, mut lag_n) = (0.0, 0.0);
    let accel_bias = [0.05, -0.03, 0.02];
    let gyro_bias = [0.001, -0.0015, 0.002];
    for k in 1..=10_000u64 {
        let t = k as f64 * H;
        // Truth over the tick: mid-point heading and speed.
        let (u_mid, _, r) = motion(m, t - H / 2.0);
        let psi_mid = psi + r * H / 2.0;
        n += u_mid * psi_mid.cos() * H;
        e += u_mid * psi_mid.sin() * H;
        psi += r * H;
        let (u, u_dot, r) = motion(m, t - 1e-9);
        let accel = [
            u_dot + accel_bias[0] + 0.02 * gauss(),
            r * u + accel_bias[1] + 0.02 * gauss(),
            -G + accel_bias[2] + 0.02 * gauss(),
        ];
        let (sp, cp) = psi.sin_cos();
        let mag = (k % 5 == 0).then(|| {
            [
                cp * FIELD[0] + sp * FIELD[1] + 0.002 * gauss(),
                -sp * FIELD[0] + cp * FIELD[1] + 0.002 * gauss(),
                FIELD[2] + 0.002 * gauss(),
            ]
        });
        let imu = Imu {
            t,
            gyro: [
                gyro_bias[0] + 0.001 * gauss(),
                gyro_bias[1] + 0.001 * gauss(),
                r + gyro_bias[2] + 0.001 * gauss(),
            ],
            accel,
            mag,
        };
        nav.handle_imu(&imu, t);
        if k % 10 == 0 {
            let pascal = 101_325.0 + 1025.0 * G * (10.0 + 0.01 * gauss());
            nav.handle_pressure(&Pressure { t, pascal }, t);
        }
        if k % 50 == 0 {
            let vel = [u + 0.01 * gauss(), 0.01 * gauss(), 0.01 * gauss()];
            nav.handle_dvl(
                &Dvl {
                    t,
                    vel_body: Some(vel),
                },
                t,
            );
        }
        if k % 250 == 3 {
            let fix = Fix {
                t_valid: t,
                north: n + 0.2 * gauss(),
                east: e + 0.2 * gauss(),
                sigma: 0.2,
            };
            queue.push_back((t + 0.5, fix));
        }
        if queue.front().is_some_and(|(due, _)| *due <= t + 1e-9) {
            let (_, fix) = queue.pop_front().unwrap();
            nav.handle_fix(&fix, t);
        }
        if (20.0..40.0).contains(&t) {
            let est = nav.estimate(t);
            v2 += (est.nu[0] - u).powi(2) + est.nu[1].powi(2);
            p2 += (est.eta[0] - n).powi(2) + (est.eta[1] - e).powi(2);
            count += 1.0;
            if (20.5..25.0).contains(&t) {
                lag += est.nu[0] - u;
                lag_n += 1.0;
            }
        }
    }
    let q = nav.quality(40.0);
    let refused = |kind: Kind| q.counters.of(kind).refused[Reason::Innovation as usize];
    Outcome {
        vel_rms: (v2 / count).sqrt(),
        lag: lag / lag_n,
        pos_rms: (p2 / count).sqrt(),
        dvl_refused: refused(Kind::Dvl),
        fix_refused: refused(Kind::Fix),
    }
}

fn constant_velocity(velocity_noise: f64) -> NavConfig {
    let mut cfg = NavConfig::default();
    cfg.horizontal.accel_aided = false;
    cfg.horizontal.velocity_noise = velocity_noise;
    cfg
}

#[test]
fn an_acceleration_is_followed_without_a_dvl_refusal() {
    for seed in 1..=3 {
        let aided = run(Manoeuvre::Accelerate, &NavConfig::default(), seed);
        let cv = run(Manoeuvre::Accelerate, &constant_velocity(1e-3), seed);
        println!("accelerate, seed {seed}: aided {aided:?}\n  constant velocity {cv:?}");
        assert_eq!(aided.dvl_refused, 0, "{aided:?}");
        assert_eq!(aided.fix_refused, 0, "{aided:?}");
        // The DVL's noise is 0.01 m/s per axis.
        assert!(aided.vel_rms < 0.02, "{aided:?}");
        // What lags is the attitude's: the DVL-derived acceleration that keeps the
        // tilt from taking the ramp's onset, low-passed over 0.5 s.
        assert!(aided.lag.abs() < 0.01, "{aided:?}");
        assert!(aided.pos_rms < 0.12, "{aided:?}");
        // The constant-velocity filter lags the ramp, and more so with less noise.
        assert!(cv.lag < -3.0 * aided.lag.abs(), "{cv:?} vs {aided:?}");
        assert!(cv.vel_rms > 1.5 * aided.vel_rms, "{cv:?} vs {aided:?}");
    }
}

#[test]
fn a_turn_is_followed() {
    for seed in 1..=3 {
        let aided = run(Manoeuvre::Turn, &NavConfig::default(), seed);
        println!("turn, seed {seed}: aided {aided:?}");
        assert_eq!(aided.dvl_refused, 0, "{aided:?}");
        assert_eq!(aided.fix_refused, 0, "{aided:?}");
        assert!(aided.vel_rms < 0.02, "{aided:?}");
        assert!(aided.pos_rms < 0.1, "{aided:?}");
    }
}
