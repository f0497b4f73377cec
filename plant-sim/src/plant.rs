//! The plant: true-parameter dynamics, thruster lag and faults, disturbance.

use model::{Frame, State, Vector4, Vector6, Vehicle, rk4_step, rotation_dot};

use crate::{Disturbance, Fault, Scenario};

/// Ground truth at the plant's current time. Never sent to the autopilot.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Truth {
    /// Simulation time (s).
    pub t: f64,
    /// Pose and body velocity.
    pub state: State,
    /// Earth-frame velocity (m/s, rad/s).
    pub eta_dot: Vector4,
    /// Thrust each thruster produces now, after lag and faults (N).
    pub thrust: Vector6,
    /// Earth-frame external disturbance force (N, N m).
    pub disturbance: Vector4,
}

/// The simulated vehicle.
#[derive(Debug, Clone)]
pub struct Plant {
    vehicle: Vehicle,
    frame: Frame,
    disturbance: Disturbance,
    faults: Vec<Fault>,
    step: f64,
    t: f64,
    state: State,
    /// Thrust delivered by each thruster before faults (N); follows the command with lag.
    thrust: Vector6,
    /// Per-thruster lag factor `exp(-h/T)` for the integration step h (0 for T = 0).
    lag: Vector6,
    /// Mean earth-frame acceleration over the last `advance` (m/s^2, rad/s^2).
    mean_accel: Vector4,
}

impl Plant {
    /// A plant in the initial state of the scenario, at t = 0.
    pub fn new(scenario: &Scenario) -> Self {
        let mut plant = Plant {
            vehicle: scenario.vehicle_true,
            frame: scenario.frame.clone(),
            disturbance: scenario.disturbance,
            faults: scenario.faults.clone(),
            step: scenario.step,
            t: 0.0,
            state: scenario.initial,
            thrust: Vector6::zeros(),
            mean_accel: Vector4::zeros(),
            lag: Vector6::zeros(),
        };
        plant.set_step(scenario.step);
        plant
    }

    fn set_step(&mut self, h: f64) {
        self.step = h;
        let tc = self.frame.time_constant;
        self.lag = Vector6::from_fn(|k, _| if tc[k] > 0.0 { (-h / tc[k]).exp() } else { 0.0 });
    }

    /// Simulation time (s).
    pub fn time(&self) -> f64 {
        self.t
    }

    /// True state.
    pub fn state(&self) -> &State {
        &self.state
    }

    /// The true parameters in use.
    pub fn vehicle(&self) -> &Vehicle {
        &self.vehicle
    }

    /// The thruster frame.
    pub fn frame(&self) -> &Frame {
        &self.frame
    }

    /// The integration step (s).
    pub fn step(&self) -> f64 {
        self.step
    }

    /// The thrust (N) delivered at time `t` by thrusters asked for `f`: faults applied,
    /// within the limits.
    #[inline]
    pub fn faulty(&self, t: f64, f: &Vector6) -> Vector6 {
        if self.faults.is_empty() {
            return *f;
        }
        let mut out = *f;
        crate::fault::apply_all(&self.faults, t, &mut out);
        self.frame.clamp(&out)
    }

    /// The faults in effect or to come.
    pub fn faults(&self) -> &[Fault] {
        &self.faults
    }

    /// Adds a fault (injected at run time).
    pub fn inject(&mut self, fault: Fault) {
        self.faults.push(fault);
    }

    /// Ends every fault of thruster `index` (0-based; None = all) at time `t`.
    pub fn clear_faults(&mut self, index: Option<usize>, t: f64) {
        for f in &mut self.faults {
            if index.is_none_or(|i| i == f.index) && f.end > t {
                f.end = t.max(f.start);
            }
        }
    }

    /// Advances by `dt` (s) holding the thrust command `cmd` (N; clamped to the limits),
    /// in RK4 sub-steps no longer than the scenario's integration step.
    pub fn advance(&mut self, dt: f64, cmd: &Vector6) {
        let cmd = self.frame.clamp(cmd);
        let n = ((dt / self.step).round() as usize).max(1);
        let h = dt / n as f64;
        if (h - self.step).abs() > 1e-15 {
            self.set_step(h);
        }
        let before = self.state.eta_dot();
        for _ in 0..n {
            self.substep(h, &cmd);
        }
        self.mean_accel = (self.state.eta_dot() - before) / (h * n as f64);
    }

    /// The mean earth-frame acceleration `eta_ddot` (m/s^2, rad/s^2) over the last
    /// [`Plant::advance`]: the velocity's change over it, per second. This is what an
    /// IMU sample stands for (its delta velocity over the sample interval, or its
    /// anti-alias filter's average), where the acceleration at one instant
    /// ([`Plant::earth_acceleration`]) can differ a lot from it: at 3 m/s of heave the
    /// paper vehicle's quadratic damping changes the acceleration by about 1000 m/s^3,
    /// 2 m/s^2 over half a 4 ms tick.
    pub fn mean_acceleration(&self) -> Vector4 {
        self.mean_accel
    }

    #[inline]
    fn substep(&mut self, h: f64, cmd: &Vector6) {
        let t0 = self.t;
        let f0 = self.thrust;
        let tc = self.frame.time_constant;
        let lag = self.lag;
        // Thrust at offset tau into the step: exact solution of T f' + f = cmd.
        let thrust_at = |tau: f64| -> Vector6 {
            Vector6::from_fn(|k, _| {
                if tc[k] > 0.0 {
                    cmd[k] + (f0[k] - cmd[k]) * (-tau / tc[k]).exp()
                } else {
                    cmd[k]
                }
            })
        };
        let b = self.frame.effectiveness;
        // The three distinct stage times of RK4 and their disturbance and thrust.
        let stages = [0.0, 0.5 * h, h].map(|tau| {
            let t = t0 + tau;
            let f = self.faulty(t, &thrust_at(tau));
            (t, b * f, self.disturbance.force(t))
        });
        let current = self.disturbance.current();
        self.state = rk4_step(&self.vehicle, &self.state, t0, h, &current, |t, s| {
            let (_, thrusters, dist) = if t == t0 {
                &stages[0]
            } else if t == t0 + h {
                &stages[2]
            } else {
                &stages[1]
            };
            thrusters + model::earth_to_body(s.eta[3], dist)
        });
        self.thrust = Vector6::from_fn(|k, _| cmd[k] + (f0[k] - cmd[k]) * lag[k]);
        self.t = t0 + h;
    }

    /// Thrust each thruster produces at the current time (after faults), N.
    pub fn produced_thrust(&self) -> Vector6 {
        self.faulty(self.t, &self.thrust)
    }

    /// Ground truth at the current time.
    pub fn truth(&self) -> Truth {
        Truth {
            t: self.t,
            state: self.state,
            eta_dot: self.state.eta_dot(),
            thrust: self.produced_thrust(),
            disturbance: self.disturbance.force(self.t),
        }
    }

    /// True earth-frame acceleration `eta_ddot` (m/s^2, rad/s^2) at the start of a step
    /// commanded with `cmd` (N): the quantity an observer's model is compared against.
    pub fn earth_acceleration(&self, cmd: &Vector6) -> Vector4 {
        let cmd = self.frame.clamp(cmd);
        let tc = self.frame.time_constant;
        let f = self.faulty(
            self.t,
            &Vector6::from_fn(|k, _| if tc[k] > 0.0 { self.thrust[k] } else { cmd[k] }),
        );
        let psi = self.state.eta[3];
        let tau =
            self.frame.wrench(&f) + model::earth_to_body(psi, &self.disturbance.force(self.t));
        let d = self
            .vehicle
            .derivative(&self.state, &tau, &self.disturbance.current());
        rotation_dot(psi, self.state.nu[3]) * self.state.nu + model::body_to_earth(psi, &d.nu)
    }
}
