//! [`Guidance`]: what the vehicle is asked to do: the reference shaper (one target per
//! axis x, y, z, psi, shaped within the reference limits), the age of the GUIDED setpoint
//! stream, and the sticks.
//!
//! * The shaper exists once the estimate does (the first step after the observer
//!   started, or a mode entered with an estimate), and is forgotten with the estimate.
//!   While disarmed it follows the estimate at rest; entering a mode restarts it from
//!   the estimate's position and velocity.
//! * The shaper always runs with the latest limits (`Guidance::set_limits`, from the
//!   REF_* parameters).
//! * In GUIDED, a position target is a straight leg ([`guidance::leg`]) from the
//!   reference to it, flown within the reference limits and then held, until another
//!   target replaces it: it needs no stream. The vehicle time (s) of the latest
//!   streamed setpoint (a velocity, acceleration or yaw rate) is kept: when none came
//!   for `SP_TIMEOUT`, every axis holds the current reference. Entering a mode forgets
//!   both.
//! * The sticks count only while fresh (`MAN_TIMEOUT`, wall time): older, they are
//!   neutral. On the axes the mode does not hold they give a body wrench; on those the
//!   STABILIZE, ALT_HOLD and POSHOLD hold, they move the target at a bounded rate
//!   ([`pilot`]), which the shaper then holds where it comes to rest. Entering a mode,
//!   disarming or forgetting the reference gives every axis back to the mode.

// Declared here, not in `daemon/mod.rs` (outside this change's files): a sub-state of
// [`Guidance`], and it names only `crate::` paths, so it can move there unchanged.

use std::time::Duration;

use guidance::Reference;
use guidance::leg::{Leg, LegLimits};
use guidance::shaper::{Limits, Shaper, Target};
use mission::executor::Reach;
use model::Vector4;

use super::config::ReferenceSection;
use super::io::Sticks;
use super::pilot::{DepthLimit, Pilot, PilotLimits};

/// The shaping bandwidth (rad/s) at least, on an axis the sticks move. There the target
/// already is the pilot's ramp, within its rate, acceleration and jerk; what the shaper
/// takes up is each period's change of the ramp's acceleration (its targets are
/// parabolas), and it gives it back at its bandwidth. At the REF_* limits' (0.67 rad/s
/// in depth by default) that came back as a reference 20 % faster than the stick's rate
/// and 3 cm past the point where it then stopped, on a 2 s stick at 25 cm/s; at 10
/// rad/s the reference is the ramp to a fraction of a millimetre, never faster than the
/// rate. Where the ramp's jerk switches, the catching up takes the reference's jerk to
/// 1.4 times REF_JERK for some tens of milliseconds (a shaper limited to REF_JERK there
/// would overshoot the rate instead: the jerk has to come from somewhere).
pub const PILOT_BANDWIDTH: f64 = 10.0;

/// The shaper's limits of the reference settings `r` (REF_*).
pub fn shaper_limits(r: &ReferenceSection) -> Limits {
    Limits {
        bandwidth: r.bandwidth,
        speed: [
            r.max_speed_xy,
            r.max_speed_xy,
            r.max_speed_z,
            r.max_yaw_rate,
        ],
        accel: [
            r.max_accel_xy,
            r.max_accel_xy,
            r.max_accel_z,
            r.max_yaw_accel,
        ],
        jerk: [r.max_jerk, r.max_jerk, r.max_jerk, 2.0 * r.max_yaw_accel],
    }
}

/// The limits of a GUIDED leg of the shaper's `limits`: REF_VEL_XY/Z, REF_ACC_XY/Z,
/// REF_JERK, REF_BW, its speeds within `reach` as a mission leg's are (climbing or
/// not).
fn leg_limits(l: &Limits, reach: &Reach, climbing: bool) -> LegLimits {
    let reach_z = if climbing { reach.up } else { reach.down };
    LegLimits {
        speed_xy: l.speed[0].min(reach.xy),
        speed_z: l.speed[2].min(reach_z),
        accel_xy: l.accel[0],
        accel_z: l.accel[2],
        jerk: l.jerk[0],
        bandwidth: l.bandwidth,
    }
}

/// The reference shaper, the GUIDED leg, the setpoint stream's age, the sticks and the
/// targets they move.
#[derive(Debug)]
pub struct Guidance {
    /// The limits every shaper runs with.
    limits: Limits,
    shaper: Option<Shaper>,
    /// The GUIDED position target's leg and the vehicle time (s) it was last advanced
    /// to; kept once flown (it then holds its end).
    leg: Option<(Leg, f64)>,
    /// Vehicle time (s) of the latest GUIDED setpoint applied.
    setpoint_at: Option<f64>,
    sticks: Sticks,
    /// Wall time (since start) the sticks came.
    sticks_at: Option<Duration>,
    /// The targets the sticks move in the hold modes.
    pilot: Pilot,
    /// What the thrust holds: a GUIDED leg's speeds stay within it.
    reach: Reach,
}

impl Guidance {
    /// No reference yet, sticks neutral.
    pub(super) fn new(limits: Limits) -> Self {
        Guidance {
            limits,
            shaper: None,
            leg: None,
            setpoint_at: None,
            sticks: Sticks::default(),
            sticks_at: None,
            pilot: Pilot::default(),
            reach: Reach::UNLIMITED,
        }
    }

    /// New limits, for the shaper too.
    pub(super) fn set_limits(&mut self, limits: Limits) {
        self.limits = limits;
        self.reshape();
        self.relimit_leg();
    }

    /// A new reach (new settings, a fault declared or cleared), for the GUIDED leg in
    /// progress too.
    pub(super) fn set_reach(&mut self, reach: Reach) {
        self.reach = reach;
        self.relimit_leg();
    }

    fn relimit_leg(&mut self) {
        if let Some((leg, _)) = &mut self.leg {
            leg.set_limits(&leg_limits(&self.limits, &self.reach, leg.climbs()));
        }
    }

    /// The limits the shaper runs with: the REF_* ones, but on an axis the sticks move
    /// a bandwidth of at least [`PILOT_BANDWIDTH`] (its acceleration and jerk limits
    /// raised to allow it; the global bandwidth too, which changes another axis only
    /// where a REF_BW below its REF_ACC / REF_VEL and REF_JERK / (3 REF_ACC) binds).
    fn shaping(&self) -> Limits {
        let active = self.pilot.active();
        let mut l = self.limits;
        if active.contains(&true) {
            l.bandwidth = l.bandwidth.max(PILOT_BANDWIDTH);
            for i in (0..4).filter(|i| active[*i]) {
                l.accel[i] = l.accel[i].max(PILOT_BANDWIDTH * l.speed[i]);
                l.jerk[i] = l.jerk[i].max(3.0 * PILOT_BANDWIDTH * l.accel[i]);
            }
        }
        l
    }

    /// The shaper takes the limits of [`Self::shaping`].
    fn reshape(&mut self) {
        let limits = self.shaping();
        if let Some(s) = &mut self.shaper {
            s.set_limits(limits);
        }
    }

    /// GUIDED: a leg from the current reference to `to` (m, NED) from `t` (s), within
    /// the reference limits, starting with the reference's motion along it, facing
    /// `yaw` (rad) when given; the setpoint stream is forgotten (a position target
    /// needs none). The leg in progress is kept when `to` is its end. Nothing without a
    /// reference.
    pub(super) fn go_to(&mut self, t: f64, to: [f64; 3], yaw: Option<f64>) {
        let Some(r) = self.current() else { return };
        // The same target again (a ground station repeating it) keeps the leg.
        let same = self
            .goal()
            .is_some_and(|g| (0..3).all(|i| (g[i] - to[i]).abs() < 1e-6));
        if !same {
            let three = |v: &Vector4| [v[0], v[1], v[2]];
            let (from, vel, acc) = (three(&r.pos), three(&r.vel), three(&r.acc));
            let limits = leg_limits(&self.limits, &self.reach, to[2] < from[2]);
            let leg = Leg::moving(from, to, vel, acc, &limits);
            self.leg = Some((leg, t));
        }
        self.setpoint_at = None;
        if let (Some(yaw), Some([current, ..])) = (yaw, self.target(3, t)) {
            let wanted = current + model::wrap_angle(yaw - current);
            self.set_target(3, t, Target::hold(wanted, t));
        }
    }

    /// Where the GUIDED leg goes (m, NED), if there is one.
    pub(super) fn goal(&self) -> Option<[f64; 3]> {
        self.leg.as_ref().map(|(leg, _)| leg.end())
    }

    /// GUIDED at `t` (s): the leg advanced and its point set as x, y, z's target (with
    /// its velocity and acceleration). No allocation.
    pub(super) fn leg_step(&mut self, t: f64) {
        let Some((leg, at)) = &mut self.leg else {
            return;
        };
        leg.advance(t - *at);
        *at = t;
        let (pos, vel, acc) = leg.target();
        for i in 0..3 {
            let target = Target {
                pos: pos[i],
                vel: vel[i],
                acc: acc[i],
                t0: t,
            };
            self.set_target(i, t, target);
        }
    }

    /// A streamed setpoint at `t` (s) replaces the GUIDED leg: x, y, z hold their
    /// target's position (the setpoint then sets the axes it gives), so an axis it does
    /// not give keeps no velocity of the leg's.
    pub(super) fn drop_leg(&mut self, t: f64) {
        if self.leg.take().is_some() {
            for i in 0..3 {
                if let Some([p, ..]) = self.target(i, t) {
                    self.set_target(i, t, Target::hold(p, t));
                }
            }
        }
    }

    /// Whether there is a reference (the shaper exists).
    pub(super) fn has_reference(&self) -> bool {
        self.shaper.is_some()
    }

    /// The current reference, once there is one.
    pub(super) fn current(&self) -> Option<Reference> {
        self.shaper.as_ref().map(|s| *s.current())
    }

    /// Axis `axis`'s target evaluated at `t` (s): position, velocity, acceleration.
    pub(super) fn target(&self, axis: usize, t: f64) -> Option<[f64; 3]> {
        self.shaper.as_ref().map(|s| s.target(axis).at(t))
    }

    /// Every axis's target position at `t` (s) (m, rad).
    pub(super) fn target_positions(&self, t: f64) -> Option<[f64; 4]> {
        let s = self.shaper.as_ref()?;
        Some(std::array::from_fn(|i| s.target(i).at(t)[0]))
    }

    /// Sets axis `axis`'s target from `t` (s); nothing without a reference.
    pub(super) fn set_target(&mut self, axis: usize, t: f64, target: Target) {
        if let Some(s) = &mut self.shaper {
            s.set_target(axis, t, target);
        }
    }

    /// Every axis holds `pos` (m, rad) from `t` (s); nothing without a reference.
    pub(super) fn hold_at(&mut self, t: f64, pos: [f64; 4]) {
        for (i, p) in pos.into_iter().enumerate() {
            self.set_target(i, t, Target::hold(p, t));
        }
    }

    /// Every axis holds the current reference's position from `t` (s).
    pub(super) fn hold_current(&mut self, t: f64) {
        if let Some(r) = self.current() {
            self.hold_at(t, std::array::from_fn(|i| r.pos[i]));
        }
    }

    /// A mode entered at `t` (s): with an estimate `(pos, vel)` (m, rad; m/s, rad/s) the
    /// reference restarts from it, rising to the surface (z = 0) when `surface`; the
    /// setpoint stream is forgotten.
    pub(super) fn enter(&mut self, t: f64, est: Option<(Vector4, Vector4)>, surface: bool) {
        if let Some((pos, vel)) = est {
            let limits = self.limits;
            let shaper = self
                .shaper
                .get_or_insert_with(|| Shaper::new(limits, t, pos));
            shaper.start_from(t, &pos, &vel);
            if surface {
                shaper.set_target(2, t, Target::hold(0.0, t));
            }
        }
        self.leg = None;
        self.setpoint_at = None;
        self.pilot.reset();
        self.reshape();
    }

    /// Disarmed at `t` (s): the reference rests at the estimated position `pos` (m,
    /// rad); it is created once the observer has `started`.
    pub(super) fn rest_at(&mut self, t: f64, pos: &Vector4, started: bool) {
        if self.shaper.is_none() && started {
            self.shaper = Some(Shaper::new(self.limits, t, *pos));
        }
        if let Some(s) = &mut self.shaper {
            s.start_from(t, pos, &Vector4::zeros());
        }
        let piloting = self.pilot.active().contains(&true);
        self.pilot.reset();
        if piloting {
            self.reshape();
        }
    }

    /// The reference at `t` (s), starting at the estimated position `pos` (m, rad) when
    /// there was none.
    pub(super) fn step(&mut self, t: f64, pos: &Vector4) -> Reference {
        let limits = self.limits;
        self.shaper
            .get_or_insert_with(|| Shaper::new(limits, t, *pos))
            .step(t)
    }

    /// Forgets the reference (with the estimate), and the leg with it.
    pub(super) fn forget(&mut self) {
        self.shaper = None;
        self.leg = None;
        self.pilot.reset();
    }

    /// A streamed GUIDED setpoint (a velocity, acceleration or yaw rate) was applied
    /// at `t` (s).
    pub(super) fn setpoint_applied(&mut self, t: f64) {
        self.setpoint_at = Some(t);
    }

    /// At `t` (s): when the latest streamed GUIDED setpoint is older than `timeout`
    /// (s), every axis holds the current reference and the stream is forgotten. Returns
    /// whether it was stale.
    pub(super) fn setpoint_stale(&mut self, t: f64, timeout: f64) -> bool {
        match self.setpoint_at {
            Some(at) if t - at > timeout => {
                self.setpoint_at = None;
                self.hold_current(t);
                true
            }
            _ => false,
        }
    }

    /// MANUAL_CONTROL at wall time `now`.
    pub(super) fn sticks(&mut self, s: Sticks, now: Duration) {
        self.sticks = s;
        self.sticks_at = Some(now);
    }

    /// The sticks' deflections (surge, sway, heave down, yaw; -1..1) at wall time
    /// `now`: zero when older than `timeout` (s), or for an axis marked invalid.
    fn deflections(&self, now: Duration, timeout: f64) -> [f64; 4] {
        let fresh = self
            .sticks_at
            .is_some_and(|at| now.saturating_sub(at).as_secs_f64() <= timeout);
        if !fresh {
            return [0.0; 4];
        }
        let s = &self.sticks;
        [s.x, s.y, s.z, s.r].map(|v| v.unwrap_or(0.0))
    }

    /// The body wrench (N, N m) the sticks ask for at wall time `now`: each axis `gain`
    /// times its deflection (-1..1) of the achievable wrench `limits` on that side;
    /// neutral when the sticks are older than `timeout` (s).
    pub(super) fn manual_wrench(
        &self,
        now: Duration,
        timeout: f64,
        gain: f64,
        limits: &[(f64, f64); 4],
    ) -> Vector4 {
        let s = self.deflections(now, timeout);
        Vector4::from_fn(|i, _| {
            let (lo, hi) = limits[i];
            gain * if s[i] >= 0.0 { s[i] * hi } else { -s[i] * lo }
        })
    }

    /// At `t` (s) and wall time `now`: the sticks (neutral when older than `timeout`,
    /// s) move the targets of the `piloted` axes within `limits`, the horizontal ones
    /// turned by `heading` (rad); see [`pilot`]. Returns a depth limit the throttle has
    /// just been stopped at. Nothing without a reference; no allocation.
    pub(super) fn pilot_step(
        &mut self,
        t: f64,
        now: Duration,
        timeout: f64,
        piloted: [bool; 4],
        heading: f64,
        limits: &PilotLimits,
    ) -> Option<DepthLimit> {
        let sticks = self.deflections(now, timeout);
        let shaper = self.shaper.as_mut()?;
        let r = shaper.step(t);
        let (targets, reached) = self.pilot.step(t, piloted, sticks, heading, &r, limits);
        for (i, target) in targets.into_iter().enumerate() {
            if let Some(target) = target {
                shaper.set_target(i, t, target);
            }
        }
        self.reshape();
        reached
    }
}
