//! SET_POSITION_TARGET_LOCAL_NED and MAV_CMD_DO_CHANGE_SPEED: what the ground station
//! asks the reference to do, checked against the vehicle's limits first.

use model::wrap_angle;

use super::core::Autopilot;
use super::denial::Denial;
use super::io::{Setpoint, Severity};
use super::modes::FlightMode;
use super::setpoint_check::{SetpointBounds, check_setpoint};
use guidance::shaper::Target;

impl Autopilot {
    /// MAV_CMD_DO_CHANGE_SPEED: REF_VEL_XY (types 0, 1) or REF_VEL_Z (2, 3), within the
    /// vehicle's top speed; -1 changes nothing.
    pub(super) fn change_speed(&mut self, kind: u32, speed: f64) -> Result<(), Denial> {
        if speed == -1.0 {
            return Ok(());
        }
        let l = &self.settings.limits;
        let (axis, top) = match kind {
            0 | 1 => ("horizontal", l.top_speed_xy),
            2 | 3 => ("vertical", l.top_speed_z),
            k => return Err(Denial::UnknownSpeedType(k)),
        };
        if !(speed.is_finite() && speed >= 1e-3) {
            return Err(Denial::NotASpeed(speed));
        }
        let max = top.min(100.0);
        if speed > max {
            return Err(Denial::AboveTopSpeed { speed, axis, max });
        }
        match kind {
            0 | 1 => self.settings.reference.max_speed_xy = speed,
            _ => self.settings.reference.max_speed_z = speed,
        }
        self.apply_settings();
        Ok(())
    }

    /// What a setpoint is checked against in the current mode.
    fn setpoint_bounds(&self) -> SetpointBounds {
        let (r, l) = (&self.settings.reference, &self.settings.limits);
        SetpointBounds {
            depth: (l.min_depth, l.max_depth),
            max_distance: self.settings.mission.max_distance,
            speed: [r.max_speed_xy, r.max_speed_xy, r.max_speed_z],
            accel: [r.max_accel_xy, r.max_accel_xy, r.max_accel_z],
            yaw_rate: r.max_yaw_rate,
            horizon: (self.mode() == FlightMode::Guided).then_some(self.settings.setpoints.timeout),
        }
    }

    /// SET_POSITION_TARGET_LOCAL_NED in GUIDED (every axis) and ALT_HOLD (z and yaw):
    /// the whole message is checked ([`check_setpoint`]) before any axis changes.
    pub(super) fn handle_setpoint(&mut self, sp: &Setpoint) {
        let axes: [bool; 4] = match self.mode() {
            FlightMode::Guided => [true; 4],
            FlightMode::AltHold => [false, false, true, true],
            _ => return,
        };
        if !sp.local_ned {
            self.say(
                Severity::Warning,
                "Setpoint refused: only MAV_FRAME_LOCAL_NED is supported",
            );
            return;
        }
        let t = self.vehicle_time();
        let u = &sp.used;
        let targets: [Option<Target>; 3] = std::array::from_fn(|i| {
            let now_target = self.guidance.target(i, t)?;
            if !(axes[i] && (u.pos[i] || u.vel[i] || u.acc[i])) {
                return None;
            }
            Some(Target {
                pos: if u.pos[i] { sp.pos[i] } else { now_target[0] },
                vel: if u.vel[i] {
                    sp.vel[i]
                } else if u.pos[i] {
                    0.0
                } else {
                    now_target[1]
                },
                acc: if u.acc[i] { sp.acc[i] } else { 0.0 },
                t0: t,
            })
        });
        if let Err(e) = check_setpoint(sp, &self.setpoint_bounds(), &targets) {
            self.say(Severity::Warning, format!("Setpoint refused: {e}"));
            return;
        }
        if !self.guidance.has_reference() {
            return;
        }
        for (i, target) in targets.into_iter().enumerate() {
            if let Some(target) = target {
                self.guidance.set_target(i, t, target);
            }
        }
        let turn = axes[3] && (u.yaw || u.yaw_rate);
        if let Some([current, ..]) = self.guidance.target(3, t).filter(|_| turn) {
            let target = Target {
                pos: if u.yaw {
                    current + wrap_angle(sp.yaw - current)
                } else {
                    current
                },
                vel: if u.yaw_rate { sp.yaw_rate } else { 0.0 },
                acc: 0.0,
                t0: t,
            };
            self.guidance.set_target(3, t, target);
        }
        if self.mode() == FlightMode::Guided {
            self.guidance.setpoint_applied(t);
        }
    }
}
