//! Linear extended state observer (eq 12) and the fuzzy adaptive ESO (eq 12-14).
//!
//! # Discretization
//! The observer runs as the *current* discrete ESO of Miklosovic, Radke and Gao,
//! "Discrete implementation and generalization of the extended state observer",
//! ACC 2006: the extended model `x1' = x2, x2' = x3 + f + u, x3' = 0` is integrated
//! exactly over the step with `x3 + f(x_hat) + u` held (zero-order hold; the chain of
//! integrators has the exact transition `[[1, h, h^2/2], [0, 1, h], [0, 0, 1]]`),
//! then corrected with the newest measurement by the gains
//!
//! ```text
//! beta = exp(-w h)
//! l1 = 1 - beta^3,   l2 = 3 (1 - beta)^2 (1 + beta) / (2 h),   l3 = (1 - beta)^3 / h^2
//! ```
//!
//! which place the three error poles at `z = beta = exp(-w h)`, the exact image of the
//! continuous observer's triple pole at `-w` (eq 12 with `L = [3w, 3w^2, w^3]`). The
//! error dynamics are stable for every `w h > 0` and match the continuous observer as
//! `h -> 0` (l1 -> 3wh, l2 -> 3w^2 h, l3 -> w^3 h), whereas forward Euler of eq (12)
//! has poles at `1 - wh`: oscillating for `wh > 1`, unstable for `wh >= 2`. Tests show
//! both and the accuracy against the continuous observer at w = 25.
//!
//! The innovation `e_y = y - y_hat` of eq (13) is the a-priori one (`y_k` minus the
//! prediction), the quantity the continuous observer feeds back.
//!
//! # The rate-extended observer
//! With `rate` on, the chain has a fourth state, the disturbance's rate:
//! `x3' = x4, x4' = 0`, so a disturbance moving at a constant rate (a ramp) is followed
//! with no steady lag, where the third-order observer lags it by `3 d' / w`. The same
//! current discretization (the chain integrated exactly over the step, then corrected)
//! with all four error poles at `beta = exp(-w h)`:
//!
//! ```text
//! l1 = 1 - beta^4,   l2 = (1 - beta)^2 (11 beta^2 + 14 beta + 11) / (6 h),
//! l3 = 2 (1 - beta)^3 (1 + beta) / h^2,   l4 = (1 - beta)^4 / h^3
//! ```
//!
//! from `det(z I - (I - L C) Phi) = (z - beta)^4` (solved symbolically;
//! `eso_tests.rs` checks the poles numerically). As `h -> 0` these tend to the
//! continuous `L = [4w, 6w^2, 4w^3, w^4]`. The price is noise: at one bandwidth the
//! fourth-order observer passes more of the measurement noise into `x3` (its gain
//! from `y` to `x3` peaks higher), so it is judged at its own bandwidth.
//!
//! # Noise-scheduled bandwidth
//! [`Bandwidth::Noise`] sets each channel's bandwidth from the measurement's noise
//! level, estimated online from its third differences; [`crate::noise_level`] has the
//! estimate and the rule's derivation.
//!
//! # FAESO
//! `|e_y|` is low-passed by eq (13), `zeta e_bar' + e_bar = e_y`, taken literally: zeta
//! is a time constant (s), discretized exactly (`e_bar += (1 - exp(-h/zeta)) (e_y -
//! e_bar)`), `e_bar(0) = e_y(0) = 0`. The bandwidth of each channel is then the fuzzy
//! schedule of `|e_bar|` (eq 14).

use model::{Vector4, Vehicle, wrap_angle};

use super::fuzzy::FuzzyScheduler;
use super::noise_level::{NoiseLevel, noise_gain, scheduled};

/// How the observer bandwidth is chosen.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum Bandwidth {
    /// A fixed bandwidth (rad/s) on every channel: FxLESO (5) and FxHESO (20).
    Fixed(f64),
    /// FAESO: bandwidth from the fuzzy schedule of the filtered innovation.
    Fuzzy {
        /// `|e_bar_y|` (m or rad) to bandwidth (rad/s).
        scheduler: FuzzyScheduler,
        /// Time constant zeta of eq (13) (s).
        zeta: f64,
    },
    /// Bandwidth from the measurement's noise level, estimated online
    /// ([`crate::noise_level`]): the highest that keeps the disturbance estimate's
    /// noise within `share` of the frame's capability on each axis
    /// ([`Observer::set_capability`]).
    Noise {
        /// [w_min, w_max] (rad/s).
        range: [f64; 2],
        /// The share kappa of the capability the noise may take (0..1).
        share: f64,
        /// Time constant of the noise estimate (s).
        time: f64,
    },
}

/// The observer's estimate.
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub struct Estimate {
    /// `x1_hat`: pose (m, rad).
    pub pos: Vector4,
    /// `x2_hat`: earth-frame velocity (m/s, rad/s).
    pub vel: Vector4,
    /// `x3_hat = d_hat`: lumped disturbance as an acceleration (m/s^2, rad/s^2).
    pub disturbance: Vector4,
    /// Bandwidth in use on each channel (rad/s).
    pub bandwidth: Vector4,
    /// Filtered innovation `e_bar_y` (m, rad).
    pub innovation: Vector4,
    /// `x4_hat`: the disturbance's rate (m/s^3, rad/s^3); zero unless the observer
    /// estimates it.
    pub disturbance_rate: Vector4,
}

/// One ESO per channel (x, y, z, psi), sharing the nominal model `f(x_hat)` of eq (9).
#[derive(Debug, Clone)]
pub struct Observer {
    vehicle: Vehicle,
    policy: Bandwidth,
    /// The fourth state, the disturbance's rate, is estimated.
    rate: bool,
    est: Estimate,
    started: bool,
    /// The measurement's noise level, for [`Bandwidth::Noise`].
    noise: NoiseLevel,
    /// The frame's capability per axis, as an acceleration (m/s^2, rad/s^2; infinite
    /// until told).
    capability: Vector4,
    /// The highest bandwidth [`Bandwidth::Noise`] may choose (rad/s; infinite until
    /// told).
    ceiling: f64,
}

impl Observer {
    /// An observer with the nominal model `vehicle`.
    pub fn new(vehicle: Vehicle, policy: Bandwidth) -> Self {
        Observer {
            vehicle,
            policy,
            rate: false,
            est: Estimate::default(),
            started: false,
            noise: NoiseLevel::default(),
            capability: Vector4::repeat(f64::INFINITY),
            ceiling: f64::INFINITY,
        }
    }

    /// With `rate`, the disturbance's rate is a fourth state; without, it is dropped.
    pub fn set_rate(&mut self, rate: bool) {
        self.rate = rate;
        if !rate {
            self.est.disturbance_rate = Vector4::zeros();
        }
    }

    /// The frame's capability per axis (m/s^2, rad/s^2): the largest acceleration its
    /// thrusters give on the axis alone, for [`Bandwidth::Noise`].
    pub fn set_capability(&mut self, capability: &Vector4) {
        self.capability = *capability;
    }

    /// The highest bandwidth [`Bandwidth::Noise`] may choose (rad/s; infinite: its
    /// range's own, and never below the range's lower end). The control loop lowers it
    /// while the fault detector's probe runs (`ControlLoop`, "The probe's band").
    pub fn set_ceiling(&mut self, ceiling: f64) {
        self.ceiling = ceiling;
    }

    /// Whether the disturbance's rate is estimated.
    pub fn estimates_rate(&self) -> bool {
        self.rate
    }

    /// The bandwidth policy.
    pub fn policy(&self) -> &Bandwidth {
        &self.policy
    }

    /// Changes the bandwidth policy, keeping the estimate.
    pub fn set_policy(&mut self, policy: Bandwidth) {
        self.policy = policy;
    }

    /// Forgets the state; the next measurement re-initializes it.
    pub fn reset(&mut self) {
        self.started = false;
        self.est = Estimate::default();
        self.noise.reset();
    }

    /// The current estimate.
    #[inline]
    pub fn estimate(&self) -> &Estimate {
        &self.est
    }

    /// Whether a measurement has been taken in.
    pub fn started(&self) -> bool {
        self.started
    }

    /// `f(x_hat)` of eq (9) at the current estimate (m/s^2, rad/s^2).
    #[inline]
    pub fn drift(&self) -> Vector4 {
        self.vehicle.earth_drift(self.est.pos[3], &self.est.vel)
    }

    /// The measurement expected `dt` (s) after the last update under the earth-frame
    /// acceleration `u` (m/s^2, rad/s^2): the a-priori `y_hat` the next update compares
    /// with (the last estimate before the first measurement).
    #[inline]
    pub fn predict(&self, u: &Vector4, dt: f64) -> Vector4 {
        let e = &self.est;
        if !self.started {
            return e.pos;
        }
        let acc = e.disturbance + self.vehicle.earth_drift(e.pos[3], &e.vel) + u;
        e.pos + e.vel * dt + acc * (0.5 * dt * dt) + e.disturbance_rate * (dt * dt * dt / 6.0)
    }

    /// Moves the position estimate by `d` (m, rad), keeping velocity and disturbance:
    /// the sensor's frame moved for good.
    pub fn shift(&mut self, d: &Vector4) {
        self.est.pos += d;
    }

    /// Takes in a correction of the measurement's past, as a navigation filter makes when
    /// a delayed position fix arrives: the measurements since the fix's time of
    /// validity were off by `d_pos` (m, rad) growing at `d_vel` (m/s, rad/s), and
    /// from now on they are not. The position and velocity estimates move by the
    /// correction; the disturbance estimate and the filtered innovation stay.
    ///
    /// This is the observer's delayed-measurement form for a correction of that shape
    /// (docs/navigation.md, "The observer and delayed fixes"): the error dynamics are
    /// linear in the measurement and the extended chain follows an offset and a ramp
    /// with no steady error, so an observer fed the corrected measurements would hold
    /// exactly this state once its transient is over (`w (t - t_valid) >> 1`).
    /// Fed as a new measurement instead, the step would go through the error dynamics
    /// into the disturbance estimate, `w^2 d_pos` at its peak: a force the vehicle does
    /// not feel.
    pub fn correct(&mut self, d_pos: &Vector4, d_vel: &Vector4) {
        if !self.started {
            return;
        }
        self.est.pos += d_pos;
        self.est.vel += d_vel;
    }

    /// Takes in the measurement `y` (m, rad) made `dt` (s) after the previous one;
    /// `u` is the earth-frame acceleration `M_eta^-1 tau` of the force applied over
    /// that interval (the `u` of eq 9 and 12).
    ///
    /// The first measurement initializes `x1_hat = y`, `x2_hat = x3_hat = 0`.
    #[inline]
    pub fn update(&mut self, y: &Vector4, u: &Vector4, dt: f64) {
        if let Bandwidth::Noise { time, .. } = self.policy {
            self.noise.push(y, dt, time);
        }
        if !self.started {
            self.est = Estimate {
                pos: *y,
                bandwidth: Vector4::repeat(self.initial_bandwidth()),
                ..Default::default()
            };
            self.started = true;
            return;
        }
        let h = dt;
        let e = &mut self.est;
        let acc = e.disturbance + self.vehicle.earth_drift(e.pos[3], &e.vel) + u;
        let j = e.disturbance_rate;
        let pos = e.pos + e.vel * h + acc * (0.5 * h * h) + j * (h * h * h / 6.0);
        let vel = e.vel + acc * h + j * (0.5 * h * h);
        let mut innov = y - pos;
        innov[3] = wrap_angle(innov[3]);
        match self.policy {
            Bandwidth::Fixed(w) => e.bandwidth = Vector4::repeat(w),
            Bandwidth::Fuzzy { scheduler, zeta } => {
                let a = 1.0 - (-h / zeta).exp();
                e.innovation += (innov - e.innovation) * a;
                for i in 0..4 {
                    e.bandwidth[i] = scheduler.eval(e.innovation[i].abs());
                }
            }
            Bandwidth::Noise { range, share, .. } => {
                let c = noise_gain(self.rate);
                let range = [range[0], range[1].min(self.ceiling).max(range[0])];
                e.bandwidth = if self.noise.ready() {
                    let sigma = self.noise.sigma();
                    Vector4::from_fn(|i, _| {
                        scheduled(sigma[i], share * self.capability[i], c, h, range)
                    })
                } else {
                    Vector4::repeat(range[0])
                }
            }
        }
        if self.rate {
            e.disturbance += j * h;
            for i in 0..4 {
                let [l1, l2, l3, l4] = rate_gains(e.bandwidth[i], h);
                e.pos[i] = pos[i] + l1 * innov[i];
                e.vel[i] = vel[i] + l2 * innov[i];
                e.disturbance[i] += l3 * innov[i];
                e.disturbance_rate[i] += l4 * innov[i];
            }
            return;
        }
        for i in 0..4 {
            let [l1, l2, l3] = gains(e.bandwidth[i], h);
            e.pos[i] = pos[i] + l1 * innov[i];
            e.vel[i] = vel[i] + l2 * innov[i];
            e.disturbance[i] += l3 * innov[i];
        }
    }

    fn initial_bandwidth(&self) -> f64 {
        match self.policy {
            Bandwidth::Fixed(w) => w,
            Bandwidth::Fuzzy { scheduler, .. } => scheduler.eval(0.0),
            Bandwidth::Noise { range, .. } => range[0],
        }
    }
}

/// Current-estimator gains placing the triple error pole at `exp(-w h)`.
#[inline]
pub fn gains(w: f64, h: f64) -> [f64; 3] {
    let beta = (-w * h).exp();
    let q = 1.0 - beta;
    [
        1.0 - beta * beta * beta,
        1.5 * q * q * (1.0 + beta) / h,
        q * q * q / (h * h),
    ]
}

/// Current-estimator gains of the rate-extended observer, the four error poles at
/// `exp(-w h)`.
#[inline]
pub fn rate_gains(w: f64, h: f64) -> [f64; 4] {
    let beta = (-w * h).exp();
    let q = 1.0 - beta;
    let b2 = beta * beta;
    [
        1.0 - b2 * b2,
        q * q * (11.0 * b2 + 14.0 * beta + 11.0) / (6.0 * h),
        2.0 * q * q * q * (1.0 + beta) / (h * h),
        q * q * q * q / (h * h * h),
    ]
}

#[cfg(test)]
#[path = "eso_tests.rs"]
mod tests;
