//! The realistic sensor suite of a scenario's `[sensors]` table ([docs/sensors.md]):
//! accelerometer, gyroscope, magnetometer and pressure in HIL_SENSOR at every lockstep
//! tick, the DVL's velocity in VISION_SPEED_ESTIMATE, acoustic position fixes in
//! GPS_INPUT. Each sensor has its rate, noise, bias and random walk, latency, dropouts
//! and outliers ([`channel`]), all drawn from the scenario seed: a seed gives the same
//! bytes on every run. Without a `[sensors]` table nothing here runs and plant-sim
//! sends what it always sent.
//!
//! [`Rig`] is what the session holds: pure (simulation time as an argument), it
//! samples the plant at each tick and queues the readings; those of a tick go out when
//! the tick's measurement is first released, before it (the lockstep message last:
//! HIL_SENSOR, or ODOMETRY while `ideal_pose` is on). A resent measurement resends no
//! reading, except the tick's HIL_SENSOR when it is the lockstep message.
//!
//! Sensor numbers (for the RNG streams `2 k + 1`, `2 k + 2` of the seed; stream 0 is
//! the ideal pose's): accel 0, gyro 1, mag 2, pressure 3, DVL 4, fix 5.
//!
//! [docs/sensors.md]: ../../../docs/sensors.md

pub mod channel;
pub mod config;
pub mod dvl;
pub mod fix;
pub mod imu;
pub mod pressure;

use std::collections::VecDeque;

use serde::Serialize;

use model::{State, Vector4};

pub use config::SensorsConfig;
pub use dvl::DvlReading;
pub use fix::FixReading;
pub use imu::HilSample;

use channel::ChannelStats;
use dvl::{Dvl, DvlStats};
use fix::Fix;
use imu::{Hil, HilStats};

/// One reading for the autopilot, as the bridge encodes it.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum Reading {
    /// Accelerometer, gyroscope, magnetometer, pressure: HIL_SENSOR.
    Hil(HilSample),
    /// DVL velocity: VISION_SPEED_ESTIMATE.
    Dvl(DvlReading),
    /// Acoustic fix: GPS_INPUT.
    Fix(FixReading),
}

/// What the suite produced and sent (the exit summary's `sensors`).
#[derive(Debug, Clone, Copy, Default, PartialEq, Serialize)]
pub struct SensorStats {
    /// HIL_SENSOR messages sent (resends included).
    pub hil_sensor_sent: u64,
    /// VISION_SPEED_ESTIMATE messages sent.
    pub vision_speed_estimate_sent: u64,
    /// GPS_INPUT messages sent.
    pub gps_input_sent: u64,
    /// The HIL_SENSOR sensors.
    #[serde(flatten)]
    pub hil: HilStats,
    /// The DVL.
    pub dvl: Option<DvlStats>,
    /// The acoustic fixes.
    pub fix: Option<ChannelStats>,
}

/// The simulated sensors of a session and their output queues.
#[derive(Debug, Clone)]
pub struct Rig {
    ideal_pose: bool,
    hil: Option<Hil>,
    dvl: Option<Dvl>,
    fix: Option<Fix>,
    /// Readings sampled since the last release.
    pending: VecDeque<Reading>,
    /// Readings released, not yet sent.
    out: VecDeque<Reading>,
    /// The HIL_SENSOR of the latest tick.
    current: Option<HilSample>,
    stats: SensorStats,
}

impl Rig {
    /// The sensors of `cfg` (checked) on lockstep tick `tick_us` (us), seed `seed`.
    pub fn new(cfg: &SensorsConfig, tick_us: u64, seed: u64) -> Rig {
        Rig {
            ideal_pose: cfg.ideal_pose.unwrap_or(true),
            hil: Hil::new(cfg, tick_us, seed),
            dvl: cfg.dvl.as_ref().map(|d| Dvl::new(d, tick_us, seed, 4)),
            fix: cfg.fix.as_ref().map(|f| Fix::new(f, tick_us, seed, 5)),
            pending: VecDeque::new(),
            out: VecDeque::new(),
            current: None,
            stats: SensorStats::default(),
        }
    }

    /// Whether the ideal pose (ODOMETRY) is the lockstep message; false: HIL_SENSOR is.
    pub fn ideal_pose(&self) -> bool {
        self.ideal_pose
    }

    /// Samples the tick at `t_us` (us), the plant being in `state`; `accel` gives the
    /// plant's earth-frame acceleration (m/s^2, rad/s^2) at that instant, under the
    /// commands held over the period that ends there (asked only when needed).
    pub fn sample(&mut self, t_us: u64, state: &State, accel: impl FnOnce() -> Vector4) {
        if let Some(r) = self.dvl.as_mut().and_then(|d| d.tick(t_us, &state.nu)) {
            self.pending.push_back(Reading::Dvl(r));
        }
        let (north, east) = (state.eta[0], state.eta[1]);
        if let Some(r) = self.fix.as_mut().and_then(|f| f.tick(t_us, north, east)) {
            self.pending.push_back(Reading::Fix(r));
        }
        if let Some(h) = &mut self.hil {
            let accel = if h.needs_acceleration() {
                accel()
            } else {
                Vector4::zeros()
            };
            let truth = imu::Truth {
                eta: state.eta,
                nu: state.nu,
                accel,
            };
            let s = h.tick(t_us, &truth);
            self.pending.push_back(Reading::Hil(s));
            self.current = Some(s);
        }
    }

    /// The tick's measurement is released: for the first time (`first`: every reading
    /// sampled since goes out), or again (a resend: only the tick's HIL_SENSOR, when it
    /// is the lockstep message).
    pub fn release(&mut self, first: bool) {
        if first {
            self.out.extend(self.pending.drain(..));
        } else if let Some(h) = self.current.filter(|_| !self.ideal_pose) {
            self.out.push_back(Reading::Hil(h));
        }
    }

    /// The client went away: what was released and not sent is lost with the link.
    pub fn disconnect(&mut self) {
        self.out.clear();
    }

    /// The next reading to send.
    pub fn poll(&mut self) -> Option<Reading> {
        let r = self.out.pop_front()?;
        match r {
            Reading::Hil(_) => self.stats.hil_sensor_sent += 1,
            Reading::Dvl(_) => self.stats.vision_speed_estimate_sent += 1,
            Reading::Fix(_) => self.stats.gps_input_sent += 1,
        }
        Some(r)
    }

    /// What the suite produced and sent.
    pub fn stats(&self) -> SensorStats {
        SensorStats {
            hil: self.hil.as_ref().map(Hil::stats).unwrap_or_default(),
            dvl: self.dvl.as_ref().map(Dvl::stats),
            fix: self.fix.as_ref().map(Fix::stats),
            ..self.stats
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn rig(text: &str, seed: u64) -> Rig {
        let cfg: SensorsConfig =
            model::config::parse_toml(text, std::path::Path::new("t.toml")).unwrap();
        Rig::new(&cfg, 4000, seed)
    }

    const SUITE: &str = "[accel]\n[gyro]\n[mag]\nrate_hz = 50.0\n[pressure]\nrate_hz = 50.0\n\
        [dvl]\nlock_loss_probability = 0.1\n[fix]\noutlier_probability = 0.1\n\
        outlier_magnitude = 5.0\ndropout_probability = 0.1\n";

    fn state(k: u64) -> State {
        let t = k as f64 * 0.004;
        State {
            eta: Vector4::new(t.sin(), 0.5 * t, 1.0 + 0.1 * t, 0.2 * t),
            nu: Vector4::new(0.3, 0.1 * t.cos(), 0.0, 0.2),
        }
    }

    /// Ten seconds of readings, in the order they go out.
    fn run(r: &mut Rig) -> Vec<Reading> {
        let mut out = vec![];
        for k in 0..2500u64 {
            r.sample(k * 4000, &state(k), || Vector4::new(0.1, 0.0, 0.0, 0.0));
            r.release(true);
            out.extend(std::iter::from_fn(|| r.poll()));
        }
        out
    }

    #[test]
    fn one_seed_one_stream_of_readings() {
        let a = run(&mut rig(SUITE, 7));
        // Debug formatting shows every bit of every f64 (NaN included).
        assert_eq!(format!("{a:?}"), format!("{:?}", run(&mut rig(SUITE, 7))));
        assert_ne!(format!("{a:?}"), format!("{:?}", run(&mut rig(SUITE, 8))));
        let count = |f: fn(&Reading) -> bool| a.iter().filter(|r| f(r)).count();
        assert_eq!(count(|r| matches!(r, Reading::Hil(_))), 2500);
        assert_eq!(count(|r| matches!(r, Reading::Dvl(_))), 50);
        // 10 fixes, 0.5 s late: those of 0 to 9 s.
        assert_eq!(count(|r| matches!(r, Reading::Fix(_))), 10);
    }

    #[test]
    fn one_sensor_does_not_change_the_others() {
        // The DVL's numbers are the same with or without the other sensors.
        let dvl = |text: &str| {
            run(&mut rig(text, 3))
                .into_iter()
                .filter(|r| matches!(r, Reading::Dvl(_)))
                .map(|r| format!("{r:?}"))
                .collect::<Vec<_>>()
        };
        assert_eq!(dvl(SUITE), dvl("[dvl]\nlock_loss_probability = 0.1\n"));
    }

    #[test]
    fn a_tick_goes_out_once_and_the_hil_sensor_again_when_it_is_the_lockstep_message() {
        for (ideal, resent) in [(true, 0), (false, 1)] {
            let text = format!("ideal_pose = {ideal}\n[gyro]\n[dvl]\nrate_hz = 250.0\n");
            let mut r = rig(&text, 1);
            r.sample(0, &state(0), Vector4::zeros);
            r.release(true);
            let first: Vec<_> = std::iter::from_fn(|| r.poll()).collect();
            assert!(matches!(first[..], [Reading::Dvl(_), Reading::Hil(_)]));
            r.release(false);
            let again: Vec<_> = std::iter::from_fn(|| r.poll()).collect();
            assert_eq!(again.len(), resent);
            assert!(again.iter().all(|x| *x == first[1]));
        }
    }
}
