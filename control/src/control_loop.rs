//! The control loop: observer, law, fault detector, null-space probe and allocation in
//! one pure step. The daemon, the paper reproduction, the fault-detection campaign and
//! every in-process test step this type and nothing else, so every figure is made by
//! the loop the vehicle flies.
//!
//! One [`ControlLoop::step`], at the instant `t` (s) of a measurement `y` (m, rad)
//! taken `dt` (s) after the previous one, with the reference `r`:
//! 1. the [`Controller`] (observer, then law) gives an earth-frame force; axes the
//!    caller flies by hand ([`Manual`]) take the caller's force instead;
//! 2. the fault detector takes in `y`; a declaration that changes the believed
//!    effectiveness reallocates at once (when reallocation is on), and waits in
//!    [`ControlLoop::poll_event`];
//! 3. the allocation turns the body wrench `J(psi_y)^T tau` into six thrusts within
//!    their limits, and the detector's probe is added within the limits left;
//! 4. the wrench actually achieved goes back to the law (where the thrusters fell short)
//!    and the thrusts to the detector. The observer's input over the next interval is
//!    the achieved wrench; for a scheme that models the thrusters' lag
//!    (`observer_lag`) on a frame whose thrusters lag, it is instead the wrench of
//!    the lag model's thrusts ([`crate::lag`]), their mean over the interval, told at
//!    the next step.
//!
//! # The probe's band
//! While the detector's probe runs, a fault makes the probe leak a wrench at its
//! frequency, and that leak is the evidence that tells a thruster from its twin. An
//! observer fast enough to follow it has the law cancel it, and the evidence with it
//! (the commands then carry the leak's image, which the detector's model-error term
//! absorbs). So the noise-scheduled observer's bandwidth is kept at or below
//! `2 pi f_probe / PROBE_SEPARATION` while the probe runs: its disturbance estimate,
//! `(4 w^3 s + w^4) / (s + w)^4` with the rate state, then passes 3 % of the leak.
//! The other observers are as configured.
//!
//! No heap allocation per step; the detector's declarations wait in a queue allocated
//! once.

use guidance::Reference;
use model::{Frame, Vector4, Vector6, Vehicle, earth_to_body};

use crate::alloc::{Allocation, Allocator};
use crate::eso::Estimate;
use crate::fdi::{Detector, Diagnosis, FdiConfig, Inertial};
use crate::{Controller, ControllerSpec, Output, StepError};

/// How the loop uses its fault detector.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct Detection {
    /// The detector runs (its tests, declarations and probe).
    pub enabled: bool,
    /// The allocation follows the detector's effectiveness estimates (otherwise it
    /// assumes every thruster healthy).
    pub reallocate: bool,
}

/// Axes flown by hand: where `manual[i]` is set, the earth-frame force `force[i]`
/// (N, N m) replaces the law's.
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub struct Manual {
    /// Which axes (x, y, z, psi) are manual.
    pub manual: [bool; 4],
    /// Their force, earth frame (N, N m).
    pub force: Vector4,
}

/// What one step gives the thrusters.
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub struct Step {
    /// The controller's output (law force, estimate, filter bandwidth).
    pub output: Output,
    /// Thrust per thruster, within limits, probe included (N).
    pub thrust: Vector6,
    /// Body wrench those thrusts achieve (N, N m).
    pub achieved: Vector4,
    /// Bit k set when thruster k was at a limit in the allocation.
    pub saturated: u8,
}

/// How far below the probe's angular frequency a noise-scheduled observer's bandwidth
/// stays while the probe runs (see the module header, "The probe's band").
pub const PROBE_SEPARATION: f64 = 5.0;

/// The highest bandwidth a noise-scheduled observer may have while a probe of
/// `frequency` (Hz) runs: `2 pi frequency / PROBE_SEPARATION` (rad/s).
pub fn probe_ceiling(frequency: f64) -> f64 {
    std::f64::consts::TAU * frequency / PROBE_SEPARATION
}

/// Observer, law, fault detector, probe and allocation.
#[derive(Debug, Clone)]
pub struct ControlLoop {
    controller: Controller,
    allocator: Allocator,
    detector: Option<Detector>,
    detection: Detection,
    /// The thrusters' lag, for the observer's input of a scheme that models it.
    lag: crate::lag::ThrusterLag,
}

impl ControlLoop {
    /// A loop flying `spec` on `frame`, its model the `vehicle` nominal parameters, with
    /// a fault detector when `fdi` is given.
    pub fn new(
        spec: &ControllerSpec,
        vehicle: Vehicle,
        frame: &Frame,
        fdi: Option<(FdiConfig, Detection)>,
    ) -> Self {
        let (detector, detection) = match fdi {
            Some((cfg, d)) => (Some(Detector::new(cfg, frame, vehicle)), d),
            None => (
                None,
                Detection {
                    enabled: false,
                    reallocate: false,
                },
            ),
        };
        let mut l = ControlLoop {
            controller: Controller::new(spec, vehicle),
            allocator: Allocator::new(frame),
            detector,
            detection,
            lag: crate::lag::ThrusterLag::new(frame.time_constant),
        };
        l.tell_capability();
        l.tell_ceiling();
        l
    }

    /// Keeps a noise-scheduled observer below the probe's band while the probe runs
    /// (see the module header).
    fn tell_ceiling(&mut self) {
        let ceiling = self
            .probing()
            .map_or(f64::INFINITY, |d| probe_ceiling(d.config().probe_frequency));
        self.controller.set_bandwidth_ceiling(ceiling);
    }

    /// The detector, when its probe runs (detection on, a probe amplitude above 0).
    fn probing(&self) -> Option<&Detector> {
        self.detector
            .as_ref()
            .filter(|d| self.detection.enabled && d.config().probe_amplitude > 0.0)
    }

    /// Tells the controller the thrusters' capability per axis under the allocation's
    /// current effectiveness ([`Allocator::pure_axis_capability`]), the horizontal
    /// axes' smaller for both earth horizontal axes (the body turns under them).
    /// Only a scheme whose observer uses it ([`Controller::uses_capability`]) is told:
    /// the bisection costs 0.3-0.5 ms, in the step of a declaration.
    fn tell_capability(&mut self) {
        if !self.controller.uses_capability() {
            return;
        }
        let mut cap = self.allocator.pure_axis_capability();
        let horizontal = cap[0].min(cap[1]);
        cap[0] = horizontal;
        cap[1] = horizontal;
        self.controller.set_capability(&cap);
    }

    /// The controller (observer and law).
    pub fn controller(&self) -> &Controller {
        &self.controller
    }

    /// The observer's current estimate.
    pub fn estimate(&self) -> &Estimate {
        self.controller.estimate()
    }

    /// The allocator, with the effectiveness it currently assumes.
    pub fn allocator(&self) -> &Allocator {
        &self.allocator
    }

    /// Chooses what the allocation gives up first when the thrusters cannot give the
    /// whole wrench ([`crate::alloc::Mode`]; axis priorities by default).
    pub fn set_allocation_mode(&mut self, mode: crate::alloc::Mode) {
        self.allocator.set_mode(mode);
    }

    /// The fault detector, when the loop has one.
    pub fn detector(&self) -> Option<&Detector> {
        self.detector.as_ref()
    }

    /// How the detector is used.
    pub fn detection(&self) -> Detection {
        self.detection
    }

    /// One control step (see the module header). A refused step (non-finite `y` or
    /// `r`, `dt <= 0`) changes nothing.
    #[inline]
    pub fn step(
        &mut self,
        t: f64,
        y: &Vector4,
        r: &Reference,
        dt: f64,
        manual: &Manual,
    ) -> Result<Step, StepError> {
        crate::controller::check(y, Some(r), dt)?;
        self.tell_lagged(dt);
        let output = self.controller.step(y, r, dt)?;
        let mut force = output.force;
        for i in 0..4 {
            if manual.manual[i] {
                force[i] = manual.force[i];
            }
        }
        self.detect(t, y, dt);
        let a = self.allocator.allocate(&earth_to_body(y[3], &force));
        let a = self.with_probe(t, a);
        if let Some(d) = &mut self.detector {
            d.saturated(a.saturated);
        }
        self.controller.applied(&a.achieved);
        self.lag.command(&a.thrust);
        if let Some(d) = &mut self.detector {
            d.applied(&a.thrust);
        }
        Ok(Step {
            output,
            thrust: a.thrust,
            achieved: a.achieved,
            saturated: a.saturated,
        })
    }

    /// A step with the thrusters off (disarmed): the detector is told nothing was
    /// commanded, then takes in `y`; the observer runs with no force applied.
    pub fn observe(&mut self, t: f64, y: &Vector4, dt: f64) -> Result<Estimate, StepError> {
        crate::controller::check(y, None, dt)?;
        self.tell_lagged(dt);
        self.lag.command(&Vector6::zeros());
        if let Some(d) = &mut self.detector {
            d.applied(&Vector6::zeros());
            d.saturated(0);
        }
        self.detect(t, y, dt);
        self.controller.observe(y, dt)
    }

    /// Runs the observer only, keeping the applied force: for measurements between two
    /// control steps when the control rate is below the sensor rate.
    pub fn observe_held(&mut self, y: &Vector4, dt: f64) -> Result<Estimate, StepError> {
        self.controller.observe_held(y, dt)
    }

    /// The measurement (m, rad) the observer expects `dt` (s) after its last update.
    pub fn predicted(&self, dt: f64) -> Vector4 {
        self.controller.predicted(dt)
    }

    /// The IMU's sample for the next step or observation: the fault detector builds
    /// that step's residual from it rather than from the pose (`fdi::Inertial`).
    /// Flying on a fused estimate, give one before every step.
    pub fn sense(&mut self, s: &Inertial) {
        if let Some(d) = &mut self.detector {
            d.sense(s);
        }
    }

    /// On a frame with lag, advances its model over the `dt` (s) that just ended and
    /// tells the observer the mean wrench the thrusters produced over it.
    fn tell_lagged(&mut self, dt: f64) {
        if self.lag.lags() && self.controller.models_lag() {
            let mean = self.lag.advance(dt);
            let body = self.allocator.effectiveness() * mean;
            self.controller.input(&body);
        }
    }

    /// The next declaration of the fault detector.
    pub fn poll_event(&mut self) -> Option<Diagnosis> {
        self.detector.as_mut().and_then(Detector::poll_event)
    }

    /// Forgets the estimate and the law's state (e.g. after a link loss).
    pub fn reset(&mut self) {
        self.controller.reset();
    }

    /// Restarts the law (filters, integrals, adaptive gains), the estimate kept, and the
    /// detector's window from `t` (s): at arming.
    pub fn restart_law(&mut self, t: f64) {
        if let Some(d) = &mut self.detector {
            d.restart(t);
        }
        self.controller.reset_law();
    }

    /// The sensor's frame moved for good by `d` (m, rad): the estimate follows and the
    /// detector's window restarts at `t` (s).
    pub fn shift(&mut self, t: f64, d: &Vector4) {
        self.controller.shift(d);
        if let Some(det) = &mut self.detector {
            det.restart(t);
        }
    }

    /// The navigation filter corrected its estimate of the past (a fix, DVL velocity or
    /// pressure fused): the measurements were off by `d_pos` (m, rad) growing at
    /// `d_vel` (m/s, rad/s). The observer's state and the law's filter take the
    /// correction ([`crate::eso::Observer::correct`], [`crate::dsc::Dsc::correct`]), so
    /// the disturbance estimate does not see it. The fault detector needs none: given
    /// the IMU's sample ([`ControlLoop::sense`]), its residual is the IMU's, which no
    /// fusion moves (docs/fault-detection.md, "On the sensor suite"). Call it between
    /// steps, with the estimate's change across the fusions at the same time.
    pub fn correct(&mut self, d_pos: &Vector4, d_vel: &Vector4) {
        self.controller.correct(d_pos, d_vel);
    }

    /// New gains of the same scheme (or a new scheme), the estimate kept.
    pub fn retune(&mut self, spec: &ControllerSpec) {
        self.controller.retune(spec);
        self.tell_capability();
    }

    /// New detector settings: its threshold and probe amplitude, whether it runs and
    /// whether the allocation follows it. Returns whether the allocation changed.
    pub fn set_detection(&mut self, detection: Detection, threshold: f64, probe: f64) -> bool {
        self.detection = detection;
        if let Some(d) = &mut self.detector {
            d.set_threshold(threshold);
            if d.config().probe_amplitude != probe {
                d.set_probe_amplitude(probe);
            }
        }
        self.tell_ceiling();
        self.follow_effectiveness()
    }

    /// Every thruster healthy again (an operator's reset). Returns whether the
    /// allocation changed.
    pub fn reset_faults(&mut self) -> bool {
        if let Some(d) = &mut self.detector {
            d.reset();
        }
        self.follow_effectiveness()
    }

    /// Whether a thruster is believed faulty.
    pub fn fault_active(&self) -> bool {
        self.detector
            .as_ref()
            .is_some_and(|d| d.effectiveness().iter().any(|e| *e < 1.0))
    }

    /// The effectiveness believed for each thruster (0..1; all 1 without a detector).
    pub fn effectiveness(&self) -> Vector6 {
        self.detector
            .as_ref()
            .map_or(Vector6::repeat(1.0), |d| *d.effectiveness())
    }

    fn detect(&mut self, t: f64, y: &Vector4, dt: f64) {
        if !self.detection.enabled {
            return;
        }
        if let Some(d) = &mut self.detector {
            d.step(t, y, dt);
        }
        self.follow_effectiveness();
    }

    /// The allocation assumes the detector's estimates when reallocation is on, every
    /// thruster healthy otherwise. Returns whether that changed.
    fn follow_effectiveness(&mut self) -> bool {
        let e = if self.detection.reallocate {
            self.effectiveness()
        } else {
            Vector6::repeat(1.0)
        };
        if *self.allocator.effectiveness_scale() == e {
            return false;
        }
        self.allocator.set_effectiveness(&e);
        self.tell_capability();
        true
    }

    fn with_probe(&self, t: f64, a: Allocation) -> Allocation {
        match self.probing() {
            Some(d) => self.allocator.add_within_limits(&a, &d.probe(t)),
            None => a,
        }
    }
}
