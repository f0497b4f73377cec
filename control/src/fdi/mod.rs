//! Thruster fault detection, isolation and effectiveness estimation.
//!
//! # What a fault looks like
//! The allocation asks thruster `k` for `f_k` and assumes it delivers `e_hat_k f_k`
//! (`e_hat` = the effectiveness believed so far, 1 when healthy). If it delivers
//! `e_k f_k`, the body wrench falls short by `(e_k - e_hat_k) f_k B_k` (`B_k` = column
//! `k` of the effectiveness matrix), and an extended state observer, which lumps
//! whatever its model does not explain into its disturbance estimate, sees exactly that
//! on top of the external disturbance, filtered by its own dynamics: for a linear ESO
//! with its triple pole at `-w`, the estimate of a disturbance step follows
//! `w^3 / (s + w)^3`.
//!
//! # Detection and isolation: a windowed GLR test
//! A diagnostic ESO of fixed bandwidth runs beside the controller's (the FAESO adapts
//! its bandwidth, which would blur the signature), told the wrench of healthy thrusters
//! (`B f`, with their lag). Its disturbance estimate, as a body wrench, less the faults
//! already known (`B_k F_w[(e_hat_k(t) - 1) f_k]`, each change of a belief from its
//! estimated onset on, so that a declaration leaves no transient behind: see `known`),
//! is the residual `r`. Every `sample_period` the detector takes the last
//! `window` seconds of `r` and of the thrusts and tests, for each thruster `k` and each
//! candidate onset `t0` from `min_lag` to `max_lag` back, the model
//!
//! ```text
//! r_c(t) = P_c(t) + g_c F_w[w_c](t)  +  de_k B_ck u_k(t),   u_k = F_w[f_k(t) H(t - t0)]
//! ```
//!
//! per channel `c` (x, y, z, psi): a background of a polynomial `P_c` (degree
//! `degree`: the external disturbance, smooth over a fraction of a second) and of the
//! wrench the observer was told, `w_c`, through it (a model error proportional to the
//! command, a wrong mass above all, scales the told wrench, known faults or not), plus
//! a change `de_k` of the effectiveness of thruster `k` at `t0`, seen through the
//! observer's filter `F_w` (three first-order stages with a trapezoidal input: within
//! 1 % of the continuous filter up to 4 Hz at the 5 ms test period, where the plain
//! recursion is 5 % off at 1 Hz already; see `glr::Filter3`). With channel weights
//! `1 / sigma_c^2` (sigma the larger of the configured floor and the RMS the background
//! left in recent healthy windows), the least-squares `de_k` and the generalized
//! likelihood ratio `S_k` (twice the log-likelihood ratio: the weighted energy the
//! fault explains beyond the background) have closed forms. A change is declared when
//! the best `S` exceeds `threshold` with `|de| >= min_change` on `confirm` agreeing
//! tests, when its onset is `max_lag` old (the estimate then rests on the longest
//! stretch after it).
//!
//! # On the sensor suite: the IMU's residual
//! Flying on a navigator's fused pose, which steps at every fusion, the residual is
//! built from the IMU's sample given with each step ([`Detector::sense`]) instead:
//! `F_w[a - n - u]`, the same quantity through the same filter, its noise floor the
//! IMU's, and the velocity through the filter a further regressor of the background
//! (the drag's slope in a current); see `inertial`.
//!
//! # The noise of the measurement
//! The observer's disturbance estimate amplifies position noise roughly as `w^3` (its
//! variance per sample is `(3/16) sigma^2 h w^5` for white noise of variance `sigma^2`
//! at period `h`) and colours it in the band where faults show, so a scale learned
//! as a per-sample RMS understates what the test sees. The scale learned from healthy
//! windows is therefore taken along a change's time course (`glr`), and its floor per
//! channel is the larger of the configured `sigma` and `noise_margin` times what the
//! measurement noise, estimated online from the third difference of the pose, puts
//! along that time course through the discrete observer (`noise`, with the
//! derivation). At the paper's noise (1e-5 m) the configured floor is the larger; at
//! 1e-4 m and more the noise's.
//!
//! # The cascade guard
//! Declarations alone never take the vehicle below what it needs to hold station: a
//! loss of a thruster outside the last loss's set within `cascade_time` s of it, or
//! one after which the thrusters in use could no longer span the four degrees of
//! freedom or give the recent mean wrench within their limits, is reported as the
//! detector's fault (`Kind::Inconsistent`) and changes nothing (`guard`).
//!
//! # A change no thruster explains
//! A disturbance may change abruptly too (switched on, a collision, a snagged tether).
//! A thruster's change is only taken as one when its column, at its best onset, explains
//! at least `consistency` of what a change of free direction explains (every channel its
//! own size: with the thruster's time course, or a plain step at the best onset of
//! any), less `threshold` (the free change's extra freedom fits noise too). A
//! significant change that no thruster passes is external: nothing is declared and the
//! window starts over as after a declaration (the controller's reaction to it, through
//! a model error, fades meanwhile). A change along a column (a push along a
//! thruster's line of action) cannot be told from that thruster's fault.
//!
//! # What can and cannot be told apart
//! Only the direction `B_k` (in the weighted metric) distinguishes thrusters. Columns
//! that are parallel cannot be told apart by any residual test: in the 4-DOF model the
//! two vertical thrusters of both shipped frames push along heave alone, with the same
//! column. They form a group, computed from the geometry at start; a fault there is
//! reported as the group ("thruster 5 or 6") and its loss shared equally between them,
//! which is exact for the wrench and for the capacity when their columns and limits are
//! equal; when a member is switched off, the others are tested alone. Beyond the
//! static groups, when another thruster explains the residual almost as well
//! (`S_j > S_best - separation` and `S_j >= ambiguity S_best`), the detector reports
//! the ambiguous set and changes nothing. A thruster that is switched off
//! (dead, removed from the allocation) is never commanded again, so its recovery
//! cannot be observed: `reset` restores it.
//!
//! # Active probing (experimental, off by default)
//! With `probe_amplitude` > 0 the allocation adds a null-space sinusoid (`probe`): a
//! fault then shows whatever its thruster carries, and the thrusters of a group get
//! different signals. A group's fault is still declared for the group by the change
//! test, which leaves the group alone for `resolve_time` while the share test
//! (`share`) names the thruster.
//!
//! Pure code: time, the measurement and the thrusts come in as arguments; no
//! allocation after construction.

// Index loops over samples, channels and thrusters mirror the equations.
#![allow(clippy::needless_range_loop)]

use std::collections::VecDeque;

use model::{DOF, Effectiveness, Frame, THRUSTERS, Vector4, Vector6, Vehicle, earth_to_body};

use crate::{Bandwidth, Observer};

mod config;
mod decide;
mod diagnosis;
mod glr;
mod guard;
mod inertial;
mod inertial_noise;
mod known;
mod noise;
mod probe;
mod share;

pub use config::FdiConfig;
use decide::Candidate;
pub use decide::Test;
pub use diagnosis::{Diagnosis, Kind, names};
use glr::{Filter3, basis};
pub use inertial::Inertial;
pub use probe::Probe;

/// Largest window (samples).
pub const MAX_SAMPLES: usize = 128;

/// Per channel, the background's regressors beside the polynomial, each made
/// orthonormal to the polynomial and to the ones before it (zero when it adds
/// nothing): `[0]` the told wrench through the observer's filter (the model-error
/// term), `[1]` on the inertial residual the velocity through it (the disturbance's
/// slope against the velocity, `inertial`), zero on the pose's.
type Regressors = [[[f64; DOF]; MAX_SAMPLES]; 2];

/// The detector.
///
/// The window is a ring of `MAX_SAMPLES` slots, one per test sample
/// (`sample_period` apart); the newest is at `next_slot - 1`, and a test reads the
/// newest `window_len` of them (see `Detector::at`).
#[derive(Debug, Clone)]
pub struct Detector {
    /// The settings.
    config: FdiConfig,
    /// The frame's nominal effectiveness matrix `B`: body wrench (N, N, N, N m) per N
    /// of each thruster's thrust.
    effectiveness_matrix: Effectiveness,
    /// Per thruster, the thrusters whose columns are parallel to its own (bit mask,
    /// itself included): they cannot be told apart.
    groups: [u8; THRUSTERS],
    /// The test's weight per channel, `1 / variance` of the residual scale in use
    /// (1/N^2, 1/N^2, 1/N^2, 1/(N m)^2).
    channel_weight: Vector4,
    /// The residual variance along a change's time course learned from healthy
    /// windows (N^2, N^2, N^2, (N m)^2; zero until the first).
    learned_variance: Vector4,
    /// The nominal model the diagnostic observer runs on.
    vehicle: Vehicle,
    /// The diagnostic observer (ESO of fixed bandwidth, told the healthy wrench).
    observer: Observer,
    /// The measurement noise, estimated online.
    noise: noise::Noise,
    /// The residual from the IMU (`inertial`), in use while each step brings a sample.
    inertial: inertial::Residual,
    /// The IMU's sample for the next step ([`Detector::sense`]).
    pending_inertial: Option<Inertial>,
    /// Whether the residual in the window is the inertial one.
    inertial_in_use: bool,
    /// Ring: the inertial residual's velocity, body frame (m/s, rad/s; zero on the
    /// pose's).
    velocities: [[f64; DOF]; MAX_SAMPLES],
    /// The thrusters at a limit in the last allocation (bit mask), and per ring slot.
    saturated_now: u8,
    saturation: [u8; MAX_SAMPLES],
    /// An allocator for the guard's check that the thrusters left can hold station.
    allocator: crate::alloc::Allocator,
    /// The last loss declared or refused: when (s) and the thrusters it named, with
    /// those of the losses within `cascade_time` before it (bit mask).
    last_loss: Option<(f64, u8)>,
    /// The thrusts commanded after the last step (they act until the next
    /// measurement) and those produced, through each thruster's lag (N).
    lag: crate::lag::ThrusterLag,
    /// Per thruster, the state of `F_w[(e_hat - 1) f]` (N), each change of the belief
    /// from its onset on: times the thruster's column, what its known fault puts in
    /// the residual.
    known_fault_filter: [Filter3; THRUSTERS],
    /// Per thruster, the state of `F_w[f]`, the thrust through the observer's filter
    /// since start (N).
    thrust_filter: [Filter3; THRUSTERS],
    /// The effectiveness believed for each thruster (`e_hat` in the equations; 0..1,
    /// 1 = healthy, 0 = switched off).
    belief: Vector6,
    /// The estimated onset of the last change of each thruster's belief (s; -inf =
    /// none).
    belief_onset: [f64; THRUSTERS],
    /// The null-space probe in use.
    probe: Probe,
    /// The share test's result waiting for confirmation.
    pending_share: Option<share::Share>,
    /// Vehicle time of the last measurement (s).
    now: f64,
    /// Until when (s) the share test sorts out a group's loss (-inf = no group).
    resolving_until: f64,
    /// The group's declaration being sorted out: its change if one thruster had lost it
    /// all, and its statistic. The loss moved onto one thruster is known no better than
    /// that declaration measured it (see `take_share`).
    resolving_change: (f64, f64),
    /// Samples in a test's window.
    window_len: usize,
    /// Samples in the ring so far (up to `MAX_SAMPLES`).
    buffered: usize,
    /// The ring slot the next sample goes to.
    next_slot: usize,
    /// Ring: the diagnostic observer's disturbance estimate as a body wrench, the
    /// known faults still in it (N, N, N, N m).
    residuals: [[f64; DOF]; MAX_SAMPLES],
    /// Ring: the wrench the observer was told, `B f` with the lagged thrusts
    /// (N, N, N, N m).
    told_wrenches: [[f64; DOF]; MAX_SAMPLES],
    /// Ring: the lagged thrust of each thruster (N).
    thrusts: [[f64; THRUSTERS]; MAX_SAMPLES],
    /// Ring: what the known faults put in the residual, `B F_w[(e_hat - 1) f]`
    /// (N, N, N, N m).
    known_residuals: [[f64; DOF]; MAX_SAMPLES],
    /// Ring: each thruster's thrust through the observer's filter, `F_w[f]` (N).
    filtered_thrusts: [[f64; THRUSTERS]; MAX_SAMPLES],
    /// Ring: the vehicle time of each sample (s).
    sample_times: [f64; MAX_SAMPLES],
    /// The polynomial background over the window: column `m` the orthonormal
    /// polynomial of degree `m` at each window sample (0 = oldest; dimensionless,
    /// columns beyond `degree` zero). Indexed by window sample, not by ring slot.
    background_basis: [[f64; 4]; MAX_SAMPLES],
    /// When the next sample is due (s; -inf = start over).
    next_sample: f64,
    /// No test before this plus `window` (s): after start, arming, a declaration.
    test_after: f64,
    /// The significant change waiting for confirmation.
    pending_change: Option<Candidate>,
    /// The last test's best explanation.
    last_test: Test,
    /// Declarations not yet polled (allocated once, at most 16).
    events: VecDeque<Diagnosis>,
}

fn bits(mask: u8) -> impl Iterator<Item = usize> {
    (0..THRUSTERS).filter(move |k| mask & (1 << k) != 0)
}

impl Detector {
    /// A detector for `frame` on the nominal model `vehicle`.
    pub fn new(cfg: FdiConfig, frame: &Frame, vehicle: Vehicle) -> Self {
        let n = cfg.samples().clamp(8, MAX_SAMPLES);
        let weight = Vector4::from_fn(|c, _| 1.0 / (cfg.sigma[c] * cfg.sigma[c]));
        let b = frame.effectiveness;
        // Groups: columns parallel in the weighted metric.
        let col = |k: usize| Vector4::from_fn(|c, _| b[(c, k)] * weight[c].sqrt());
        let groups = std::array::from_fn(|k| {
            (0..THRUSTERS)
                .filter(|&j| {
                    let (a, c) = (col(k), col(j));
                    let d = a.norm() * c.norm();
                    d > 0.0 && (a.dot(&c) / d).abs() > 0.999
                })
                .fold(0u8, |m, j| m | (1 << j))
        });
        let mut det = Detector {
            config: cfg,
            effectiveness_matrix: b,
            groups,
            channel_weight: weight,
            learned_variance: Vector4::zeros(),
            vehicle,
            observer: Observer::new(vehicle, Bandwidth::Fixed(cfg.observer_bandwidth)),
            noise: noise::Noise::new(),
            inertial: inertial::Residual::default(),
            pending_inertial: None,
            inertial_in_use: false,
            velocities: [[0.0; DOF]; MAX_SAMPLES],
            saturated_now: 0,
            saturation: [0; MAX_SAMPLES],
            allocator: crate::alloc::Allocator::new(frame),
            last_loss: None,
            lag: crate::lag::ThrusterLag::new(frame.time_constant),
            known_fault_filter: [Filter3::default(); THRUSTERS],
            thrust_filter: [Filter3::default(); THRUSTERS],
            belief: Vector6::repeat(1.0),
            belief_onset: [f64::NEG_INFINITY; THRUSTERS],
            probe: Probe::new(&b, &Vector6::zeros(), 0.0, 1.0),
            pending_share: None,
            now: f64::NEG_INFINITY,
            resolving_until: f64::NEG_INFINITY,
            resolving_change: (0.0, 0.0),
            window_len: n,
            buffered: 0,
            next_slot: 0,
            residuals: [[0.0; DOF]; MAX_SAMPLES],
            told_wrenches: [[0.0; DOF]; MAX_SAMPLES],
            thrusts: [[0.0; THRUSTERS]; MAX_SAMPLES],
            known_residuals: [[0.0; DOF]; MAX_SAMPLES],
            filtered_thrusts: [[0.0; THRUSTERS]; MAX_SAMPLES],
            sample_times: [0.0; MAX_SAMPLES],
            background_basis: [[0.0; 4]; MAX_SAMPLES],
            next_sample: f64::NEG_INFINITY,
            test_after: f64::NEG_INFINITY,
            pending_change: None,
            last_test: Test::default(),
            events: VecDeque::with_capacity(16),
        };
        det.background_basis = basis(n, cfg.degree);
        det.update_probe();
        det
    }

    /// Back to all healthy (an operator's reset), the observer and the window kept:
    /// as if every thruster recovered now (the known faults fade from the residual
    /// through the observer's filter), so a fault still there shows again as a new
    /// one.
    pub fn reset(&mut self) {
        self.belief = Vector6::repeat(1.0);
        self.pending_change = None;
        self.pending_share = None;
        self.last_loss = None;
        self.update_probe();
    }

    /// Starts over after a pause (arming, a gap): the window refills and the warm-up
    /// passes before the next test; the effectiveness is kept.
    pub fn restart(&mut self, t: f64) {
        self.next_sample = t;
        self.restart_window(t);
        self.test_after = t + self.config.warmup;
    }

    fn restart_window(&mut self, t: f64) {
        self.buffered = 0;
        self.pending_change = None;
        self.pending_share = None;
        self.test_after = t + self.config.settle;
    }

    /// The next declared change.
    pub fn poll_event(&mut self) -> Option<Diagnosis> {
        self.events.pop_front()
    }

    /// Reports the thrusts commanded after the last step (N); they act until the next
    /// measurement.
    pub fn applied(&mut self, thrust: &Vector6) {
        self.lag.command(thrust);
    }

    /// The IMU's sample for the next [`Detector::step`]: that step's residual is the
    /// inertial one (`inertial`), not the diagnostic observer's. A step without a
    /// sample takes the observer's; each change of residual restarts the window.
    pub fn sense(&mut self, s: &Inertial) {
        self.pending_inertial = Some(*s);
    }

    /// Takes in the measurement `y` (m, rad) at vehicle time `t` (s), `dt` (s) after
    /// the previous one; tests when a sample is due.
    ///
    /// The diagnostic observer is told the wrench of healthy thrusters (`B f`, the
    /// thrusts with their lag): its residual holds every fault, known or not, as
    /// `(e_k - 1) f_k B_k`; the known part is taken out at test time. With an IMU
    /// sample ([`Detector::sense`]) the residual is the inertial one, which holds the
    /// same.
    pub fn step(&mut self, t: f64, y: &Vector4, dt: f64) {
        self.now = t;
        // The thrust the thrusters produced over the last `dt` (commanded after the
        // previous measurement) follows the command with their lag: its value at the
        // end of the interval, and its mean over it (what an IMU sample, a mean
        // acceleration over the interval, saw).
        let mean_thrust = self.lag.advance(dt);
        let sample = self.pending_inertial.take();
        if sample.is_some() != self.inertial_in_use {
            self.inertial_in_use = sample.is_some();
            self.inertial.reset();
            if self.next_sample != f64::NEG_INFINITY {
                self.restart_window(t);
            }
        }
        let psi = match sample {
            Some(_) => y[3],
            None => self.observer.estimate().pos[3],
        };
        let body = self.effectiveness_matrix * self.lag.thrust();
        let earth = model::body_to_earth(psi, &body);
        let u = self.vehicle.earth_accel_of_force(psi, &earth);
        self.observer.update(y, &u, dt);
        let inertial = sample.map(|s| {
            let a = (-self.config.observer_bandwidth * dt).exp();
            let mean = model::body_to_earth(psi, &(self.effectiveness_matrix * mean_thrust));
            let u = self.vehicle.earth_accel_of_force(psi, &mean);
            let time = self.config.noise_time;
            self.inertial.push(&self.vehicle, &s, psi, &u, dt, a, time)
        });
        // The noise of the residual in use: the pose's (a fused pose's third
        // differences are its fusions' steps, not the inertial residual's noise) or
        // the IMU's.
        let (first, last) = self.onsets();
        let shape = noise::Shape {
            w: self.config.observer_bandwidth,
            period: self.config.sample_period,
            n: self.window_len,
            q: &self.background_basis,
            first,
            last,
        };
        if inertial.is_none() {
            self.noise.push(y, dt, self.config.noise_time);
            self.noise.update_gain(dt, &shape);
        } else {
            self.inertial.noise.update_gain(dt, &shape);
        }
        if t < self.next_sample {
            return;
        }
        if self.next_sample == f64::NEG_INFINITY || t - self.next_sample > self.config.window {
            // First sample or a gap: start over.
            self.restart(t);
        }
        self.next_sample += self.config.sample_period;
        let est = self.observer.estimate();
        let (disturbance, psi) = match inertial {
            Some(d) => (d, y[3]),
            None => (est.disturbance, est.pos[3]),
        };
        let earth = self.vehicle.earth_force_of_accel(psi, &disturbance);
        let body = earth_to_body(y[3], &earth);
        // The wrench the observer was told (healthy thrusters): a model error, a wrong
        // mass above all, scales what the observer is told, so this is its regressor,
        // known faults or not.
        let told = self.effectiveness_matrix * self.lag.thrust();
        let i = self.next_slot;
        for c in 0..DOF {
            self.residuals[i][c] = body[c];
            self.told_wrenches[i][c] = told[c];
        }
        // What the known faults put in the residual, `B F_w[(e_hat(t) - 1) f]`, each
        // change of `e_hat` from its estimated onset on (see `declare`).
        let a = (-self.config.observer_bandwidth * self.config.sample_period).exp();
        self.known_residuals[i] = [0.0; DOF];
        for k in 0..THRUSTERS {
            let v = self.lag.thrust()[k];
            let s = self.known_fault_filter[k].push((self.belief[k] - 1.0) * v, a);
            self.thrusts[i][k] = v;
            self.filtered_thrusts[i][k] = self.thrust_filter[k].push(v, a);
            for c in 0..DOF {
                self.known_residuals[i][c] += self.effectiveness_matrix[(c, k)] * s;
            }
        }
        self.sample_times[i] = t;
        self.saturation[i] = self.saturated_now;
        let v = match inertial {
            Some(_) => earth_to_body(y[3], &self.inertial.velocity()),
            None => Vector4::zeros(),
        };
        self.velocities[i] = v.into();
        self.next_slot = (i + 1) % MAX_SAMPLES;
        self.buffered = (self.buffered + 1).min(MAX_SAMPLES);
        if self.buffered >= self.window_len
            && t >= self.test_after + self.config.window
            && !self.baseline_saturated()
        {
            self.test(t);
        }
    }
}
