//! A seeded truth generator for the tests: a 4-DOF vehicle (roll = pitch = 0) moving
//! at about 0.5 m/s with turns and depth changes, and its sensors: IMU 250 Hz (gyro
//! noise and bias, accelerometer noise, magnetometer noise), pressure 25 Hz, DVL 5 Hz,
//! acoustic fixes 1 Hz valid at one instant and delivered `latency` later.
//! Allocation-free once built (the fix queue is preallocated).

#![allow(dead_code)]

use std::collections::VecDeque;
use std::f64::consts::TAU;

use navigation::{Dvl, Fix, Imu, Pressure};
use rand::SeedableRng;
use rand_chacha::ChaCha8Rng;
use rand_distr::{Distribution, StandardNormal};

pub const G: f64 = 9.80665;
pub const RHO: f64 = 1025.0;
pub const P_ATM: f64 = 101_325.0;
/// Earth field, NED (gauss): 0.2 horizontal, inclination 63 deg.
pub const FIELD: [f64; 3] = [0.2, 0.0, 0.4];

/// The sensor set-up.
#[derive(Debug, Clone, Copy)]
pub struct Setup {
    pub seed: u64,
    /// IMU period (s).
    pub dt: f64,
    /// Gyro noise per sample (rad/s) and bias (rad/s).
    pub gyro_sigma: f64,
    pub gyro_bias: [f64; 3],
    /// Accelerometer noise per sample (m/s^2).
    pub accel_sigma: f64,
    /// Magnetometer noise per axis and sample (gauss).
    pub mag_sigma: f64,
    /// Pressure every this many IMU ticks; depth noise (m).
    pub pressure_every: u64,
    pub depth_sigma: f64,
    /// DVL every this many ticks; noise (m/s).
    pub dvl_every: u64,
    pub dvl_sigma: f64,
    /// Fix every this many ticks, valid at tick `fix_offset` of the period.
    pub fix_every: u64,
    pub fix_offset: u64,
    pub fix_sigma: f64,
    /// Fix latency (s).
    pub latency: f64,
    /// Every `n`-th fix gets a 5 m spike in a random direction.
    pub spike_every: Option<u64>,
    /// No fixes valid in [t0, t1) (s).
    pub fix_dropout: Option<(f64, f64)>,
    /// DVL reports "lost" in [t0, t1) (s).
    pub dvl_dropout: Option<(f64, f64)>,
    /// From this time on (s), fixes are offset by this much (m): a genuine jump.
    pub fix_jump: Option<(f64, [f64; 2])>,
}

impl Default for Setup {
    fn default() -> Self {
        Setup {
            seed: 1,
            dt: 0.004,
            gyro_sigma: 0.003,
            gyro_bias: [0.01, -0.008, 0.005],
            accel_sigma: 0.02,
            mag_sigma: 0.003,
            pressure_every: 10,
            depth_sigma: 0.01,
            dvl_every: 50,
            dvl_sigma: 0.01,
            fix_every: 250,
            fix_offset: 3,
            fix_sigma: 0.2,
            latency: 0.5,
            spike_every: None,
            fix_dropout: None,
            dvl_dropout: None,
            fix_jump: None,
        }
    }
}

/// The true state at one instant.
#[derive(Debug, Clone, Copy, Default)]
pub struct Truth {
    pub t: f64,
    pub n: f64,
    pub e: f64,
    pub z: f64,
    pub psi: f64,
    pub u: f64,
    pub v: f64,
    pub w: f64,
    pub r: f64,
}

/// What happens at one IMU tick.
#[derive(Debug, Clone, Copy)]
pub struct Tick {
    pub truth: Truth,
    pub imu: Imu,
    pub pressure: Option<Pressure>,
    pub dvl: Option<Dvl>,
    /// A fix delivered at this tick (valid `latency` earlier), and whether it is a spike.
    pub fix: Option<(Fix, bool)>,
}

pub struct Sim {
    pub setup: Setup,
    rng: ChaCha8Rng,
    k: u64,
    n: f64,
    e: f64,
    fixes: u64,
    queue: VecDeque<(u64, Fix, bool)>,
}

// The motion, analytic: psi(t), u(t), v(t), z(t) and their derivatives.
const R0: f64 = 0.01;
const A1: f64 = 0.1;
const W1: f64 = TAU / 50.0;
const A2: f64 = 0.03;
const W2: f64 = TAU / 13.0;

fn psi(t: f64) -> f64 {
    0.3 + R0 * t + A1 * (1.0 - (W1 * t).cos()) / W1 + A2 * (1.0 - (W2 * t).cos()) / W2
}
fn r(t: f64) -> f64 {
    R0 + A1 * (W1 * t).sin() + A2 * (W2 * t).sin()
}
fn u(t: f64) -> (f64, f64) {
    let w = TAU / 30.0;
    (0.5 + 0.05 * (w * t).sin(), 0.05 * w * (w * t).cos())
}
fn v(t: f64) -> (f64, f64) {
    let w = TAU / 17.0;
    (0.03 * (w * t).sin(), 0.03 * w * (w * t).cos())
}
/// (z, z_dot, z_ddot).
fn depth(t: f64) -> (f64, f64, f64) {
    let w = TAU / 80.0;
    (
        10.0 + 2.0 * (w * t).sin(),
        2.0 * w * (w * t).cos(),
        -2.0 * w * w * (w * t).sin(),
    )
}
fn ned_rate(t: f64) -> (f64, f64) {
    let (s, c) = psi(t).sin_cos();
    let (uu, vv) = (u(t).0, v(t).0);
    (c * uu - s * vv, s * uu + c * vv)
}

impl Sim {
    pub fn new(setup: Setup) -> Self {
        Sim {
            setup,
            rng: ChaCha8Rng::seed_from_u64(setup.seed),
            k: 0,
            n: 0.0,
            e: 0.0,
            fixes: 0,
            queue: VecDeque::with_capacity(16),
        }
    }

    fn gauss(&mut self) -> f64 {
        StandardNormal.sample(&mut self.rng)
    }

    pub fn truth_at(&self, t: f64) -> Truth {
        let (z, w, _) = depth(t);
        Truth {
            t,
            n: self.n,
            e: self.e,
            z,
            psi: model::wrap_angle(psi(t)),
            u: u(t).0,
            v: v(t).0,
            w,
            r: r(t),
        }
    }

    /// Time of the next tick (s).
    pub fn next_time(&self) -> f64 {
        (self.k + 1) as f64 * self.setup.dt
    }

    /// Advances one IMU period.
    pub fn next(&mut self) -> Tick {
        let s = self.setup;
        let t0 = self.k as f64 * s.dt;
        self.k += 1;
        let t = self.k as f64 * s.dt;
        // Simpson over the tick for the position.
        let (a, m, b) = (ned_rate(t0), ned_rate((t0 + t) / 2.0), ned_rate(t));
        self.n += s.dt / 6.0 * (a.0 + 4.0 * m.0 + b.0);
        self.e += s.dt / 6.0 * (a.1 + 4.0 * m.1 + b.1);
        let truth = self.truth_at(t);

        let (uu, ud) = u(t);
        let (vv, vd) = v(t);
        let rr = r(t);
        let (_, _, zdd) = depth(t);
        let noise = |sig: f64, me: &mut Self| sig * me.gauss();
        let gyro = [
            s.gyro_bias[0] + noise(s.gyro_sigma, self),
            s.gyro_bias[1] + noise(s.gyro_sigma, self),
            rr + s.gyro_bias[2] + noise(s.gyro_sigma, self),
        ];
        let accel = [
            ud - rr * vv + noise(s.accel_sigma, self),
            vd + rr * uu + noise(s.accel_sigma, self),
            zdd - G + noise(s.accel_sigma, self),
        ];
        let (sp, cp) = truth.psi.sin_cos();
        let mag = [
            cp * FIELD[0] + sp * FIELD[1] + noise(s.mag_sigma, self),
            -sp * FIELD[0] + cp * FIELD[1] + noise(s.mag_sigma, self),
            FIELD[2] + noise(s.mag_sigma, self),
        ];
        let imu = Imu {
            t,
            gyro,
            accel,
            mag: Some(mag),
        };

        let pressure = (self.k % s.pressure_every == 0).then(|| Pressure {
            t,
            pascal: P_ATM + RHO * G * (truth.z + s.depth_sigma * self.gauss()),
        });

        let dvl = if self.k % s.dvl_every == 0 {
            let lost = s.dvl_dropout.is_some_and(|(a, b)| t >= a && t < b);
            let vel = [
                truth.u + s.dvl_sigma * self.gauss(),
                truth.v + s.dvl_sigma * self.gauss(),
                truth.w + s.dvl_sigma * self.gauss(),
            ];
            Some(Dvl {
                t,
                vel_body: (!lost).then_some(vel),
            })
        } else {
            None
        };

        if self.k % s.fix_every == s.fix_offset
            && !s.fix_dropout.is_some_and(|(a, b)| t >= a && t < b)
        {
            self.fixes += 1;
            let mut north = truth.n + s.fix_sigma * self.gauss();
            let mut east = truth.e + s.fix_sigma * self.gauss();
            if let Some((_, d)) = s.fix_jump.filter(|&(from, _)| t >= from) {
                north += d[0];
                east += d[1];
            }
            let spike = s.spike_every.is_some_and(|n| self.fixes % n == 0);
            if spike {
                let a: f64 = rand::RngExt::random_range(&mut self.rng, 0.0..TAU);
                north += 5.0 * a.cos();
                east += 5.0 * a.sin();
            }
            let fix = Fix {
                t_valid: t,
                north,
                east,
                sigma: s.fix_sigma,
            };
            let due = self.k + (s.latency / s.dt).round() as u64;
            self.queue.push_back((due, fix, spike));
        }
        let fix = match self.queue.front() {
            Some(&(due, f, spike)) if due <= self.k => {
                self.queue.pop_front();
                Some((f, spike))
            }
            _ => None,
        };
        Tick {
            truth,
            imu,
            pressure,
            dvl,
            fix,
        }
    }
}

/// Feeds one tick to the navigator, every sample arriving at the tick's time.
pub fn feed(nav: &mut navigation::Navigator, tick: &Tick) {
    let now = tick.imu.t;
    nav.handle_imu(&tick.imu, now);
    if let Some(p) = &tick.pressure {
        nav.handle_pressure(p, now);
    }
    if let Some(d) = &tick.dvl {
        nav.handle_dvl(d, now);
    }
    if let Some((f, _)) = &tick.fix {
        nav.handle_fix(f, now);
    }
}

/// Root mean square.
#[derive(Debug, Default, Clone, Copy)]
pub struct Rms {
    sum: f64,
    n: u64,
}

impl Rms {
    pub fn add(&mut self, e: f64) {
        self.sum += e * e;
        self.n += 1;
    }
    pub fn value(&self) -> f64 {
        (self.sum / self.n.max(1) as f64).sqrt()
    }
}
