//! The content of the telemetry streams (when they go out is `telemetry::Scheduler`'s).

use guidance::Reference;

use super::core::Autopilot;
use super::io::{Dest, Out};
use super::telemetry::Stream;

impl Autopilot {
    /// The thruster commands of the last step.
    pub fn last_commands(&self) -> [f64; 6] {
        self.nav.last_commands()
    }

    pub(super) fn stream(&mut self, s: Stream) {
        let t_ms = self.t_ms();
        let est = self
            .nav
            .last_output()
            .map(|o| o.estimate)
            .unwrap_or_default();
        let out = match s {
            Stream::Heartbeat => {
                let hb = Out::Heartbeat {
                    mode: self.mode(),
                    armed: self.failsafes.armed(),
                    state: self.state(),
                };
                self.send(Dest::AllGcs, hb);
                // The Standard Modes protocol's current mode, at the HEARTBEAT's rate.
                Out::CurrentMode {
                    mode: self.mode(),
                    intended: Some(self.intended_mode()),
                }
            }
            Stream::SysStatus => Out::SysStatus {
                sensor_ok: self.nav.sensor_healthy() && !self.failsafes.plant_lost(),
                motors_ok: !self.nav.fault_active(),
                load: self.load(),
                prearm_ok: self.failsafes.armed() || self.prearm_check().is_ok(),
                battery: self.services.battery(),
                sensors: self.suite_health(),
            },
            Stream::EstimatorStatus => match self.sensing.estimator_report() {
                Some(r) => Out::EstimatorStatus(r),
                None => return,
            },
            Stream::Attitude => Out::Attitude {
                t_ms,
                yaw: est.pos[3],
                yaw_rate: est.vel[3],
            },
            Stream::LocalPosition => Out::LocalPosition {
                t_ms,
                pos: [est.pos[0], est.pos[1], est.pos[2]],
                vel: [est.vel[0], est.vel[1], est.vel[2]],
            },
            Stream::VfrHud => Out::VfrHud {
                speed: est.vel[0].hypot(est.vel[1]),
                depth: est.pos[2],
                climb: -est.vel[2],
                yaw: est.pos[3],
                throttle: (self
                    .last_commands()
                    .iter()
                    .fold(0.0f64, |m, c| m.max(c.abs()))
                    * 100.0) as u16,
            },
            Stream::ServoOutput => Out::ServoOutput {
                t_us: self.nav.time_usec(),
                commands: self.last_commands(),
            },
            Stream::PositionTarget => Out::PositionTarget {
                t_ms,
                reference: self
                    .guidance
                    .current()
                    .unwrap_or_else(|| Reference::hold(est.pos)),
            },
            Stream::MissionCurrent => Out::MissionCurrent(self.mission_progress()),
            Stream::GlobalPosition => match self.global_position() {
                Some(out) => out,
                None => return,
            },
            Stream::ExtendedSysState => Out::ExtendedSysState {
                armed: self.failsafes.armed(),
            },
            Stream::SystemTime => self.system_time(self.now),
            Stream::Battery => match self.services.battery() {
                Some((b, _)) => Out::Battery(b),
                None => return,
            },
            Stream::Home => {
                self.send_home(Dest::AllGcs);
                return;
            }
            Stream::Named => {
                self.named(t_ms);
                return;
            }
        };
        self.send(Dest::AllGcs, out);
    }

    /// SYS_STATUS's sensor bits: the sensing side's, none healthy while the plant
    /// link is lost (its clock, and so every age, stopped with it).
    fn suite_health(&self) -> super::io::SuiteHealth {
        let mut h = self.sensing.suite_health();
        if self.failsafes.plant_lost() {
            for b in [
                &mut h.gyro,
                &mut h.accel,
                &mut h.mag,
                &mut h.pressure,
                &mut h.fix,
                &mut h.ahrs,
            ] {
                b.healthy = false;
            }
        }
        h
    }

    pub(super) fn load(&self) -> u16 {
        let period_us = 1e6 / self.settings.control_rate_hz;
        ((self.stats.latency.quantile(0.5) / period_us) * 1000.0).min(1000.0) as u16
    }

    pub(super) fn named(&mut self, t_ms: u32) {
        let out = self.nav.last_output().unwrap_or_default();
        let psi = out.estimate.pos[3];
        let dist = self
            .vehicle
            .earth_force_of_accel(psi, &out.estimate.disturbance);
        const BW: [&str; 4] = ["BW_X", "BW_Y", "BW_Z", "BW_PSI"];
        const RHO: [&str; 4] = ["RHO_X", "RHO_Y", "RHO_Z", "RHO_PSI"];
        const DIST: [&str; 4] = ["DIST_X", "DIST_Y", "DIST_Z", "DIST_PSI"];
        for i in 0..4 {
            for (name, value) in [
                (BW[i], out.estimate.bandwidth[i]),
                (RHO[i], out.rho[i]),
                (DIST[i], dist[i]),
            ] {
                self.send(Dest::AllGcs, Out::Named { t_ms, name, value });
            }
        }
        const EFF: [&str; 6] = ["EFF_1", "EFF_2", "EFF_3", "EFF_4", "EFF_5", "EFF_6"];
        let e = self.nav.effectiveness();
        for (name, value) in EFF.iter().zip(e.iter()) {
            self.send(
                Dest::AllGcs,
                Out::Named {
                    t_ms,
                    name,
                    value: *value,
                },
            );
        }
        let r = self.stats.report();
        for (name, value) in [
            ("NAV_REJ", self.nav.rejected() as f64),
            ("JIT_P99", r.jitter.p99_us),
            ("LAT_P99", r.latency.p99_us),
            ("LAT_P50", r.latency.p50_us),
            ("LATE_P99", r.lateness.p99_us),
            ("MISSED", r.missed_deadlines as f64),
        ] {
            self.send(Dest::AllGcs, Out::Named { t_ms, name, value });
        }
    }

    /// Sends one telemetry message now (MAV_CMD_REQUEST_MESSAGE).
    pub(super) fn stream_now(&mut self, s: Stream) {
        self.stream(s);
    }
}
