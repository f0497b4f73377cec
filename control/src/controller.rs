//! The [`Controller`]: one observer and one law, chosen by a validated
//! [`ControllerSpec`], stepped at each measurement.

use crate::config::{ControllerSpec, Feedback, LawSpec};
use crate::eso::{Estimate, Observer};

use guidance::Reference;
use model::{Vector4, Vehicle, body_to_earth, earth_to_body, wrap_angle};

use crate::dsc::Dsc;
use crate::pd::Pd;
use crate::smc::SuperTwisting;

/// Why a step was refused. The controller state is left untouched.
#[derive(Debug, Clone, Copy, PartialEq, Eq, thiserror::Error)]
pub enum StepError {
    /// A measurement component is NaN or infinite.
    #[error("measurement is not finite")]
    Measurement,
    /// A reference component is NaN or infinite.
    #[error("reference is not finite")]
    Reference,
    /// The time step is not a positive finite number.
    #[error("time step is not positive")]
    TimeStep,
}

/// What a step produces.
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub struct Output {
    /// Earth-frame generalized force `tau` (N, N m).
    pub force: Vector4,
    /// The same as a body wrench `[X, Y, Z, N]`, rotated with the measured yaw.
    pub body: Vector4,
    /// Observer estimate after taking in the measurement.
    pub estimate: Estimate,
    /// DSC filter bandwidth rho per channel (1/s); zero for laws without that filter.
    pub rho: Vector4,
}

#[derive(Debug, Clone)]
enum Law {
    Dsc(Dsc),
    Pd(Pd),
    SuperTwisting(SuperTwisting),
}

/// A controller scheme: observer plus law, on the nominal vehicle model.
#[derive(Debug, Clone)]
pub struct Controller {
    name: String,
    vehicle: Vehicle,
    observer: Observer,
    law: Law,
    /// Earth-frame force applied since the last step (N, N m).
    applied: Vector4,
    /// Earth-frame force the last step commanded (N, N m).
    commanded: Vector4,
    /// Per axis, the sign of commanded minus achieved force where the thrusters could
    /// not give the last command (0 where they could): the laws do not integrate
    /// further into a limit ([`crate::smc`]'s anti-windup).
    limited: Vector4,
    /// Yaw used to rotate the last output to the body frame (rad).
    psi_out: f64,
    /// The position the dynamic surface law's first surface is taken on.
    feedback: Feedback,
    /// The observer's input models the thrusters' lag ([`Controller::input`]).
    lag: bool,
}

impl Controller {
    /// A controller for `spec` using the nominal model `vehicle`.
    pub fn new(spec: &ControllerSpec, vehicle: Vehicle) -> Self {
        let law = match spec.law {
            LawSpec::Dsc { k1, k2, filter, .. } => Law::Dsc(Dsc::new(k1, k2, filter)),
            LawSpec::Pd { kp, kd } => Law::Pd(Pd::new(kp, kd)),
            LawSpec::SuperTwisting { k1, k2, k3, adapt } => Law::SuperTwisting(match adapt {
                None => SuperTwisting::fixed(k1, k2, k3),
                Some(a) => SuperTwisting::adaptive(k1, k2[0], a),
            }),
        };
        Controller {
            name: spec.name.clone(),
            vehicle,
            observer: {
                let mut o = Observer::new(vehicle, spec.observer);
                o.set_rate(spec.observer_rate);
                o
            },
            law,
            applied: Vector4::zeros(),
            commanded: Vector4::zeros(),
            limited: Vector4::zeros(),
            psi_out: 0.0,
            feedback: feedback_of(&spec.law),
            lag: spec.observer_lag,
        }
    }

    /// Whether the observer's input should be the thrusters' lagged thrust
    /// ([`Controller::input`]), as the scheme asks.
    pub fn models_lag(&self) -> bool {
        self.lag
    }

    /// The frame's capability per earth axis (N, N m): the largest force its thrusters
    /// give on each axis alone. The noise-scheduled observer's budget is a share of it
    /// ([`crate::eso::Bandwidth::Noise`]).
    pub fn set_capability(&mut self, force: &Vector4) {
        let a = force.component_div(&self.vehicle.inertia);
        self.observer.set_capability(&a);
    }

    /// The highest bandwidth a noise-scheduled observer may choose (rad/s; infinite:
    /// its own range's). Other observers ignore it.
    pub fn set_bandwidth_ceiling(&mut self, ceiling: f64) {
        self.observer.set_ceiling(ceiling);
    }

    /// Whether the observer's bandwidth depends on the frame's capability
    /// ([`Controller::set_capability`]).
    pub fn uses_capability(&self) -> bool {
        matches!(self.observer.policy(), crate::eso::Bandwidth::Noise { .. })
    }

    /// Scheme name.
    pub fn name(&self) -> &str {
        &self.name
    }

    /// The nominal model in use.
    pub fn vehicle(&self) -> &Vehicle {
        &self.vehicle
    }

    /// The observer's current estimate.
    pub fn estimate(&self) -> &Estimate {
        self.observer.estimate()
    }

    /// Forgets observer and law state (e.g. after a link loss).
    pub fn reset(&mut self) {
        self.observer.reset();
        match &mut self.law {
            Law::Dsc(d) => d.reset(),
            Law::Pd(_) => {}
            Law::SuperTwisting(s) => s.reset(),
        }
        self.applied = Vector4::zeros();
        self.limited = Vector4::zeros();
    }

    /// Restarts the law (filters, integrals, adaptive gains) but keeps the estimate:
    /// used when arming, so the law starts from the converged observer.
    pub fn reset_law(&mut self) {
        match &mut self.law {
            Law::Dsc(d) => d.reset(),
            Law::Pd(_) => {}
            Law::SuperTwisting(s) => s.reset(),
        }
    }

    /// Applies new gains, ranges or bandwidth policy of the same kind of scheme without
    /// losing the estimate or the law's state; a scheme of another kind replaces the law.
    pub fn retune(&mut self, spec: &ControllerSpec) {
        self.observer.set_policy(spec.observer);
        self.observer.set_rate(spec.observer_rate);
        self.name = spec.name.clone();
        self.feedback = feedback_of(&spec.law);
        self.lag = spec.observer_lag;
        match (&mut self.law, spec.law) {
            (Law::Dsc(d), LawSpec::Dsc { k1, k2, filter, .. }) => d.set_gains(k1, k2, filter),
            (Law::Pd(p), LawSpec::Pd { kp, kd }) => *p = Pd::new(kp, kd),
            (Law::SuperTwisting(s), LawSpec::SuperTwisting { k1, k2, k3, adapt })
                if s.is_adaptive() == adapt.is_some() =>
            {
                s.set_gains(k1, k2, k3, adapt)
            }
            _ => {
                let fresh = Controller::new(spec, self.vehicle);
                self.law = fresh.law;
            }
        }
    }

    /// The measurement (m, rad) the observer expects `dt` (s) after its last update,
    /// under the force applied since.
    pub fn predicted(&self, dt: f64) -> Vector4 {
        let psi = self.observer.estimate().pos[3];
        let u = self.vehicle.earth_accel_of_force(psi, &self.applied);
        self.observer.predict(&u, dt)
    }

    /// Moves the position estimate by `d` (m, rad): the sensor's frame moved for good.
    pub fn shift(&mut self, d: &Vector4) {
        self.observer.shift(d);
    }

    /// A correction of the measurement's past (see [`Observer::correct`]), taken by
    /// the observer and by the dynamic surface law's filter ([`Dsc::correct`]); the
    /// other laws hold no state of the measurement's derivative.
    pub fn correct(&mut self, d_pos: &Vector4, d_vel: &Vector4) {
        self.observer.correct(d_pos, d_vel);
        if let Law::Dsc(d) = &mut self.law {
            d.correct(d_pos);
        }
    }

    /// Runs the observer only, keeping the applied force: for measurements between two
    /// control steps when the control rate is below the sensor rate.
    pub fn observe_held(&mut self, y: &Vector4, dt: f64) -> Result<Estimate, StepError> {
        check(y, None, dt)?;
        self.advance_observer(y, dt);
        Ok(*self.observer.estimate())
    }

    /// Runs the observer only (e.g. while disarmed): takes in `y` (m, rad) measured
    /// `dt` (s) after the previous one, with no force applied from now on.
    pub fn observe(&mut self, y: &Vector4, dt: f64) -> Result<Estimate, StepError> {
        check(y, None, dt)?;
        self.advance_observer(y, dt);
        self.applied = Vector4::zeros();
        Ok(*self.observer.estimate())
    }

    #[inline]
    fn advance_observer(&mut self, y: &Vector4, dt: f64) {
        let psi = self.observer.estimate().pos[3];
        let u = self.vehicle.earth_accel_of_force(psi, &self.applied);
        self.observer.update(y, &u, dt);
    }

    /// One control step for the measurement `y` (m, rad) taken `dt` (s) after the
    /// previous one and the reference `r`.
    #[inline]
    pub fn step(&mut self, y: &Vector4, r: &Reference, dt: f64) -> Result<Output, StepError> {
        check(y, Some(r), dt)?;
        self.advance_observer(y, dt);
        let est = *self.observer.estimate();
        let f_hat = self.observer.drift();
        let position = match self.feedback {
            Feedback::Measurement => y,
            Feedback::Estimate => &est.pos,
        };
        let mut e1 = position - r.pos;
        e1[3] = wrap_angle(e1[3]);
        let psi_hat = est.pos[3];
        let (force, rho) = match &mut self.law {
            Law::Dsc(d) => {
                let u = d.accel(&e1, r, &est, &f_hat, dt);
                (self.vehicle.earth_force_of_accel(psi_hat, &u), d.rho())
            }
            Law::SuperTwisting(s) => {
                let u = s.accel(&e1, r, &est, &f_hat, dt, &self.limited);
                (
                    self.vehicle.earth_force_of_accel(psi_hat, &u),
                    Vector4::zeros(),
                )
            }
            Law::Pd(p) => (p.force(&e1, r, &est), Vector4::zeros()),
        };
        self.psi_out = y[3];
        // Until the caller reports what was achieved, assume the command was.
        self.applied = force;
        self.commanded = force;
        self.limited = Vector4::zeros();
        Ok(Output {
            force,
            body: earth_to_body(self.psi_out, &force),
            estimate: est,
            rho,
        })
    }

    /// Reports the body wrench (N, N m) actually achieved by the allocation for the last
    /// output; the observer uses it as its input until the next step.
    #[inline]
    pub fn applied(&mut self, body: &Vector4) {
        self.applied = body_to_earth(self.psi_out, body);
        for i in 0..4 {
            let short = self.commanded[i] - self.applied[i];
            self.limited[i] = if short.abs() > 1e-6 * (1.0 + self.commanded[i].abs()) {
                short.signum()
            } else {
                0.0
            };
        }
    }

    /// Replaces the observer's input since the last step by the body wrench (N, N m)
    /// the thrusters produced over it: on a frame whose thrusters lag, the mean of
    /// their lagged thrusts ([`crate::lag`]), which the achieved wrench is not. The
    /// law's view of the limits ([`Controller::limited`]) stays the achieved one.
    #[inline]
    pub fn input(&mut self, body: &Vector4) {
        self.applied = body_to_earth(self.psi_out, body);
    }

    /// Per axis, the sign of commanded minus achieved force of the last step where the
    /// thrusters could not give it, else 0.
    pub fn limited(&self) -> &Vector4 {
        &self.limited
    }
}

fn feedback_of(law: &LawSpec) -> Feedback {
    match law {
        LawSpec::Dsc { feedback, .. } => *feedback,
        _ => Feedback::Measurement,
    }
}

/// Refuses a non-finite measurement or reference, or a non-positive time step.
pub(crate) fn check(y: &Vector4, r: Option<&Reference>, dt: f64) -> Result<(), StepError> {
    if !y.iter().all(|v| v.is_finite()) {
        return Err(StepError::Measurement);
    }
    if let Some(r) = r {
        if r.check_finite().is_err() {
            return Err(StepError::Reference);
        }
    }
    if !(dt.is_finite() && dt > 0.0) {
        return Err(StepError::TimeStep);
    }
    Ok(())
}
