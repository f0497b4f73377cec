//! The realistic sensing chain of one run: plant-sim's own sensor models
//! (`plant_sim::sensors::Rig`, the suite of a scenario's `[sensors]` table, at their
//! rates, latencies, noise, dropouts and outliers) sampled at every lockstep tick,
//! their readings converted to the `navigation` crate's samples in the order the
//! bridge sends them (VISION_SPEED_ESTIMATE, GPS_INPUT, HIL_SENSOR), fused by
//! `navigation::Navigator`, and the estimate at the tick returned for the control loop.

use model::{State, Vector4};
use navigation::{Correction, Dvl, Estimate, Fix, Imu, NavConfig, Navigator, Pressure, Verdict};
use plant_sim::sensors::fix::to_local;
use plant_sim::sensors::{Reading, Rig, SensorsConfig};

/// A fix offset injected into the readings before they reach the navigator (a wiring
/// check: a spike that must not move the estimate).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Spike {
    /// The fix whose time of validity is this (s) is moved ...
    pub t_valid: f64,
    /// ... by this much north (m).
    pub north: f64,
}

/// What the chain counted.
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub struct ChainStats {
    /// Fixes delivered valid to the navigator.
    pub fixes: u64,
    /// Fixes the navigator refused (gate, age, order).
    pub fixes_refused: u64,
    /// "No fix" readings (dropouts).
    pub fixes_missing: u64,
    /// DVL readings without bottom lock.
    pub dvl_unlocked: u64,
    /// DVL readings the navigator refused.
    pub dvl_refused: u64,
    /// Pressure samples the navigator refused.
    pub pressure_refused: u64,
    /// Fixes re-acquired after a consistent run of refusals.
    pub reacquired: u64,
}

/// Sensors and navigation of one run.
#[derive(Debug, Clone)]
pub struct Chain {
    rig: Rig,
    nav: Navigator,
    origin: [f64; 2],
    spike: Option<Spike>,
    /// Depth of the run's origin below the surface (m): the sensors see the truth this
    /// much deeper, and the estimate is returned about the origin.
    datum: f64,
    stats: ChainStats,
}

/// The fix origin of a suite (the default origin when the table has none).
fn origin_of(cfg: &SensorsConfig) -> [f64; 2] {
    cfg.fix
        .as_ref()
        .and_then(|f| f.origin)
        .unwrap_or(plant_sim::sensors::config::ORIGIN)
}

fn counted(v: Verdict, refused: &mut u64, reacquired: &mut u64) {
    match v {
        Verdict::Refused(_) => *refused += 1,
        Verdict::Reacquired => *reacquired += 1,
        _ => {}
    }
}

impl Chain {
    /// The suite `cfg` on ticks of `tick_us` (us) with noise seed `seed`, fused by a
    /// navigator on `nav` (the daemon's defaults: `NavConfig::default()`).
    pub fn new(cfg: &SensorsConfig, nav: &NavConfig, tick_us: u64, seed: u64) -> Chain {
        Chain {
            rig: Rig::new(cfg, tick_us, seed),
            nav: Navigator::new(nav).expect("a valid navigation configuration"),
            origin: origin_of(cfg),
            spike: None,
            datum: 0.0,
            stats: ChainStats::default(),
        }
    }

    /// Injects `spike` into the readings.
    pub fn with_spike(mut self, spike: Spike) -> Chain {
        self.spike = Some(spike);
        self
    }

    /// Places the run's origin `depth` (m) below the surface. Eq (34)'s depth reference
    /// spans [-3, 2.1] m about the origin: with the origin at the surface half of the
    /// trajectory is in the air, where a pressure sensor reads the atmosphere. The plant
    /// of the paper's scenarios has no surface (nothing in it depends on depth), so
    /// moving the origin down changes nothing but what the pressure sensor sees.
    pub fn with_datum(mut self, depth: f64) -> Chain {
        self.datum = depth;
        self
    }

    /// The tick at `t_us`: the plant in `state`, `accel` its earth-frame acceleration
    /// under the thrust held over the period that ends here. Samples the suite, feeds
    /// the navigator every reading due and returns the estimate at the tick.
    pub fn tick(&mut self, t_us: u64, state: &State, accel: impl FnOnce() -> Vector4) -> Estimate {
        let now = t_us as f64 * 1e-6;
        let mut sensed = *state;
        sensed.eta[2] += self.datum;
        self.rig.sample(t_us, &sensed, accel);
        self.rig.release(true);
        while let Some(r) = self.rig.poll() {
            self.feed(r, now);
        }
        let mut e = self.nav.estimate(now);
        e.eta[2] -= self.datum;
        e
    }

    fn feed(&mut self, r: Reading, now: f64) {
        let s = &mut self.stats;
        match r {
            Reading::Dvl(d) => {
                if !d.locked {
                    s.dvl_unlocked += 1;
                }
                let sample = Dvl {
                    t: d.time_usec as f64 * 1e-6,
                    vel_body: d.locked.then_some(d.velocity),
                };
                let v = self.nav.handle_dvl(&sample, now);
                if matches!(v, Verdict::Refused(_)) && d.locked {
                    s.dvl_refused += 1;
                }
            }
            Reading::Fix(f) => {
                if !f.valid {
                    s.fixes_missing += 1;
                    return;
                }
                let (mut north, east) = to_local(self.origin, f.lat, f.lon);
                let t_valid = f.time_usec as f64 * 1e-6;
                if let Some(sp) = self.spike.filter(|sp| (sp.t_valid - t_valid).abs() < 1e-9) {
                    north += sp.north;
                }
                s.fixes += 1;
                let fix = Fix {
                    t_valid,
                    north,
                    east,
                    sigma: f.sigma,
                };
                let v = self.nav.handle_fix(&fix, now);
                counted(v, &mut s.fixes_refused, &mut s.reacquired);
            }
            Reading::Hil(h) => {
                let t = h.time_usec as f64 * 1e-6;
                let imu = Imu {
                    t,
                    gyro: h.gyro,
                    accel: h.accel,
                    mag: h.updated[2].then_some(h.mag),
                };
                let _ = self.nav.handle_imu(&imu, now);
                if h.updated[3] {
                    let p = Pressure {
                        t,
                        pascal: h.pressure_pa,
                    };
                    let v = self.nav.handle_pressure(&p, now);
                    if matches!(v, Verdict::Refused(_)) {
                        self.stats.pressure_refused += 1;
                    }
                }
            }
        }
    }

    /// How the fixes, DVL velocities and pressures fused since the last call changed
    /// the estimate (`navigation::Navigator::take_correction`), for the loop's
    /// observers.
    pub fn take_correction(&mut self) -> Option<Correction> {
        self.nav.take_correction()
    }

    /// What the chain counted.
    pub fn stats(&self) -> ChainStats {
        self.stats
    }

    /// The navigator.
    pub fn navigator(&self) -> &Navigator {
        &self.nav
    }

    /// The suite.
    pub fn rig(&self) -> &Rig {
        &self.rig
    }
}
