//! [`Sensing`]: the sensor suite's side of the autopilot. It owns the navigation front
//! end (`navigation::Navigator`), feeds it the plant's IMU, magnetometer and pressure
//! (HIL_SENSOR), DVL (VISION_SPEED_ESTIMATE) and acoustic fixes (GPS_INPUT), decides
//! which pose the control loop flies on, and reports the navigator's state. Pure: every
//! time comes in as an argument; nothing here allocates after [`Sensing::new`] but a
//! rebuild of the navigator when the plant link comes back.
//!
//! * Readings are checked before the navigator (`input`: values at the wire; here their
//!   stamps: beyond `navigation::MAX_TIME`, or not after the previous one of their kind)
//!   and counted per kind and reason; the navigator's own refusals are counted too.
//! * Time: the navigator's clock is the plant's stamps in seconds. Its `now` is the
//!   latest HIL_SENSOR's stamp, the newest time known: a fix valid at 7.0 s arriving
//!   with the tick of 7.5 s comes before that tick's HIL_SENSOR, so its `now` is 7.496 s.
//! * Which pose is flown ([`Flying`]), from `[sensing] source`: `ideal` flies ODOMETRY
//!   only; `sensors` flies the fused estimate; `auto` waits for the first tick. Its
//!   HIL_SENSOR comes first; the ODOMETRY of the same tick, if the plant sends one, right
//!   after it. The tick is held unanswered ([`Tick::Wait`]) until an ODOMETRY (the ideal
//!   pose, which is then flown as ever) or a second tick or [`DECIDE_AFTER`] of wall time
//!   (the fused estimate). Answering the HIL_SENSOR at once would answer the plant's
//!   lockstep before its ODOMETRY is read. The choice holds until the plant link is lost
//!   and comes back.
//! * Flying on the fused estimate, every HIL_SENSOR is the tick: it is answered with the
//!   held controls until the navigator is first fit to fly (`Sensing::healthy`:
//!   attitude, depth and position healthy, and every sensor heard from being fused),
//!   then each tick is flown on `estimate(tick)` exactly as an ODOMETRY measurement is:
//!   the same gate, observer and law. Once flown, a tick is flown whatever the health
//!   later says; [`watch`] follows it as episodes (dead reckoning, DVL, position,
//!   depth), says each, and tells which axes may still be closed ([`Sensing::axes`]);
//!   the `Autopilot` acts on them (`step.rs`: FS_EKF_ACTION, FS_DEPTH_ACTION).
//! * `input`: the readings as decoded; `status`: what is reported (ESTIMATOR_STATUS,
//!   SYS_STATUS's bits, the counters of `--stats`).

pub mod actions;
mod correction;
mod fitness;
pub mod input;
mod note;
pub mod status;
pub mod watch;

use std::time::Duration;

use control::fdi::Inertial;
use mission::Origin;
use navigation::{Fix, Kind, KindCounters, MAX_TIME, NavConfig, Navigator, Reason, Verdict};

use super::config::{SensingSection, Source};
use super::io::Measurement;
use input::{DvlInput, FixInput, Part, SensorTick, WireRefusal};
pub use navigation::Correction;
pub use note::Note;
use note::kind_name;
use watch::Watch;

/// How long a first tick waits for an ODOMETRY before the plant is taken to send none
/// (wall time). plant-sim writes a tick's messages back to back: microseconds apart.
pub const DECIDE_AFTER: Duration = Duration::from_millis(100);

/// A refusal keeps its sensor's SYS_STATUS health bit clear this long (s, vehicle
/// time), as the measurement gate does for the ideal pose.
pub const UNHEALTHY_FOR: f64 = 1.0;

/// Which pose the loop flies on.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Flying {
    /// Not known yet (`source = "auto"` before the first tick).
    Undecided,
    /// The plant's ideal pose (ODOMETRY).
    Ideal,
    /// The navigator's fused estimate, HIL_SENSOR the tick.
    Fused,
}

/// What to do with a HIL_SENSOR.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum Tick {
    /// Fly the loop on this measurement (the fused estimate at the tick).
    Fly(Measurement),
    /// Answer with the held controls (refused, or the navigator not healthy yet).
    Hold,
    /// Do not answer yet: the source is being decided ([`Sensing::handle_timeout`]).
    Wait,
    /// Not the tick: the loop flies ODOMETRY, or not the primary IMU.
    Ignore,
}

/// A first tick waiting for the decision.
#[derive(Debug, Clone, Copy)]
struct Pending {
    time_usec: u64,
    since: Duration,
}

/// The sensor suite's sub-state (see the module header).
#[derive(Debug, Clone)]
pub struct Sensing {
    config: NavConfig,
    navigator: Navigator,
    source: Source,
    /// `[sensing] correct_observer`.
    correct_observer: bool,
    flying: Flying,
    pending: Option<Pending>,
    /// The navigator was healthy once since start (or the last restart).
    ready: bool,
    /// A sample reached the navigator since it was built.
    fed: bool,
    /// Stamps (us) of the last tick, DVL sample and fix that passed the checks.
    last_usec: [Option<u64>; 3],
    /// The latest tick's time (s): the navigator's `now`.
    t: f64,
    time_usec: u64,
    /// Wire refusals, [kind][reason] in `Kind::ALL` and `WireRefusal::ALL` order.
    wire: [[u64; 6]; 5],
    /// The navigator's counters before its last rebuild.
    past: [KindCounters; 5],
    /// IMU samples whose accelerometer clipped, of the navigators before this one.
    past_clipped: u64,
    no_fix: u64,
    seen: [bool; 5],
    /// Vehicle time (s) of each kind's latest refusal, wire or navigator.
    refused_at: [f64; 5],
    mag_fused_at: f64,
    fix_glitch: bool,
    ticks_flown: u64,
    /// The IMU's part of the last tick flown (`correction.rs`).
    flown_inertial: Option<Inertial>,
    ticks_held: u64,
    odometry_not_flown: u64,
    notes: [Option<Note>; 8],
    watch: Watch,
    /// FS_EKF_THRESH (m).
    threshold: f64,
}

const TICK: usize = 0;
const DVL: usize = 1;
const FIX: usize = 2;

fn initial(source: Source) -> Flying {
    match source {
        Source::Auto => Flying::Undecided,
        Source::Ideal => Flying::Ideal,
        Source::Sensors => Flying::Fused,
    }
}

impl Sensing {
    /// The sub-state of a validated `[sensing]` section (the configuration check
    /// validates its navigator configuration), nothing heard yet.
    pub fn new(cfg: &SensingSection) -> Self {
        let config = cfg.nav_config();
        Sensing {
            navigator: Navigator::new(&config).expect("checked with the configuration"),
            config,
            source: cfg.source,
            correct_observer: cfg.correct_observer,
            flying: initial(cfg.source),
            pending: None,
            ready: false,
            fed: false,
            last_usec: [None; 3],
            t: 0.0,
            time_usec: 0,
            wire: [[0; 6]; 5],
            past: [KindCounters::default(); 5],
            past_clipped: 0,
            no_fix: 0,
            seen: [false; 5],
            refused_at: [f64::NEG_INFINITY; 5],
            mag_fused_at: f64::NEG_INFINITY,
            fix_glitch: false,
            ticks_flown: 0,
            flown_inertial: None,
            ticks_held: 0,
            odometry_not_flown: 0,
            notes: [None; 8],
            watch: Watch::default(),
            threshold: 1.0,
        }
    }

    /// Which pose the loop flies on.
    pub fn flying(&self) -> Flying {
        self.flying
    }

    /// An ODOMETRY came: whether the loop flies it (the first one decides `auto`).
    pub fn odometry(&mut self) -> bool {
        match self.flying {
            Flying::Undecided => {
                self.flying = Flying::Ideal;
                self.pending = None;
                true
            }
            Flying::Ideal => true,
            Flying::Fused => {
                self.odometry_not_flown += 1;
                false
            }
        }
    }

    /// A HIL_SENSOR at wall time `now`: fed to the navigator, then what to answer.
    pub fn tick(&mut self, s: &SensorTick, now: Duration) -> Tick {
        if !s.primary {
            self.refuse_tick(s, WireRefusal::NotPrimary);
            return Tick::Ignore;
        }
        let t = s.time_usec as f64 * 1e-6;
        let refusal = if t > MAX_TIME {
            Some(WireRefusal::OutOfRange)
        } else if self.last_usec[TICK].is_some_and(|l| s.time_usec <= l) {
            Some(WireRefusal::OutOfOrder)
        } else {
            None
        };
        match refusal {
            Some(r) => self.refuse_tick(s, r),
            None => {
                self.last_usec[TICK] = Some(s.time_usec);
                (self.t, self.time_usec) = (t, s.time_usec);
                self.feed_tick(s);
            }
        }
        if self.flying == Flying::Undecided {
            if self.pending.take().is_none() {
                self.pending = Some(Pending {
                    time_usec: s.time_usec,
                    since: now,
                });
                return Tick::Wait;
            }
            self.decide_fused();
        }
        match (self.flying, refusal) {
            (Flying::Fused, None) => self.flight(s.time_usec),
            (Flying::Fused, Some(_)) => {
                self.ticks_held += 1;
                Tick::Hold
            }
            _ => Tick::Ignore,
        }
    }

    /// The tick stamped `time_usec` (us) on the fused estimate: flown once the
    /// navigator has been healthy, held before.
    pub fn flight(&mut self, time_usec: u64) -> Tick {
        let e = self.navigator.estimate(time_usec as f64 * 1e-6);
        if !self.ready {
            if !self.healthy(&e.health) {
                self.ticks_held += 1;
                return Tick::Hold;
            }
            self.ready = true;
            self.note(Note::Ready);
        }
        self.watch_tick(&e);
        self.ticks_flown += 1;
        self.flown_inertial = Some(Inertial {
            accel: e.accel,
            rates: e.eta_dot,
        });
        Tick::Fly(Measurement {
            time_usec,
            pos: [e.eta[0], e.eta[1], e.eta[2]],
            yaw: e.eta[3],
        })
    }

    /// When [`Sensing::handle_timeout`] is due (wall time).
    pub fn poll_timeout(&self) -> Option<Duration> {
        self.pending.map(|p| p.since + DECIDE_AFTER)
    }

    /// At wall time `now`: a first tick that waited [`DECIDE_AFTER`] without an
    /// ODOMETRY decides for the fused estimate; returns its stamp, to be answered.
    pub fn handle_timeout(&mut self, now: Duration) -> Option<u64> {
        let p = self.pending?;
        if now < p.since + DECIDE_AFTER {
            return None;
        }
        self.pending = None;
        self.decide_fused();
        Some(p.time_usec)
    }

    fn decide_fused(&mut self) {
        self.flying = Flying::Fused;
        self.note(Note::Fused);
    }

    /// A VISION_SPEED_ESTIMATE.
    pub fn dvl(&mut self, d: &DvlInput) {
        self.seen[Kind::Dvl as usize] = true;
        let s = match d.sample {
            Ok(s) => s,
            Err(r) => return self.wire_refuse(Kind::Dvl, r),
        };
        if let Err(r) = self.check_stamp(DVL, d.time_usec) {
            return self.wire_refuse(Kind::Dvl, r);
        }
        let now = self.now_for(s.t);
        let v = self.navigator.handle_dvl(&s, now);
        self.fed = true;
        self.verdict(Kind::Dvl, v);
    }

    /// A GPS_INPUT, placed about `origin` (flat earth, `mission::Origin::to_local`).
    /// A fix fused (or re-acquired) corrects the estimate's past back to its time of
    /// validity; its change of the estimate now waits in [`Sensing::take_correction`],
    /// for the observer to take as a correction of its own state.
    pub fn fix(&mut self, f: &FixInput, origin: Option<Origin>) {
        self.seen[Kind::Fix as usize] = true;
        let g = match f.fix {
            Ok(Some(g)) => g,
            Ok(None) => {
                self.no_fix += 1;
                return;
            }
            Err(r) => {
                self.wire_refuse(Kind::Fix, r);
                return;
            }
        };
        if let Err(r) = self.check_stamp(FIX, f.time_usec) {
            self.wire_refuse(Kind::Fix, r);
            return;
        }
        let Some(origin) = origin else {
            self.wire_refuse(Kind::Fix, WireRefusal::NoOrigin);
            return;
        };
        let (north, east) = origin.to_local(g.lat, g.lon);
        let t_valid = f.time_usec as f64 * 1e-6;
        let fix = Fix {
            t_valid,
            north,
            east,
            sigma: g.sigma,
        };
        let now = self.now_for(t_valid);
        let gap = self.watch.dead_reckoning().then(|| {
            let q = self.navigator.quality(now);
            q.since_fix.map_or(0.0, |a| a - (now - t_valid))
        });
        let v = self.navigator.handle_fix(&fix, now);
        self.fed = true;
        self.fix_glitch = v == Verdict::Refused(Reason::Innovation);
        self.verdict(Kind::Fix, v);
        if !matches!(v, Verdict::Accepted | Verdict::Reacquired) {
            return;
        }
        let Some(c) = self.navigator.last_correction() else {
            return;
        };
        if let Some(gap) = gap {
            let drift = c.d_pos[0].hypot(c.d_pos[1]);
            if let Some(c) = self.watch.fix_back(gap, drift) {
                self.note(Note::Watch(c));
            }
        }
    }

    /// Whether a fused fix's correction goes to the observer (`[sensing]
    /// correct_observer`).
    pub fn corrects_observer(&self) -> bool {
        self.correct_observer
    }

    /// The plant link came back: a new navigator (the plant's clock may have
    /// restarted), the source decided again. Counters are kept.
    pub fn restart(&mut self) {
        if self.fed {
            let q = self.navigator.quality(self.t);
            for k in Kind::ALL {
                add(&mut self.past[k as usize], q.counters.of(k));
            }
            self.past_clipped += q.counters.clipped;
            self.navigator = Navigator::new(&self.config).expect("built once already");
            self.fed = false;
        }
        self.flying = initial(self.source);
        self.pending = None;
        self.ready = false;
        self.last_usec = [None; 3];
        self.watch.restart();
    }

    /// The next note for a STATUSTEXT (the sub-state's, then the navigator's events).
    pub fn poll_note(&mut self) -> Option<Note> {
        if let Some(n) = self.notes.iter_mut().find_map(Option::take) {
            return Some(n);
        }
        self.navigator.poll_event().map(Note::Navigator)
    }

    fn note(&mut self, n: Note) {
        if let Some(slot) = self.notes.iter_mut().find(|s| s.is_none()) {
            *slot = Some(n);
        }
    }

    fn now_for(&self, t: f64) -> f64 {
        if self.last_usec[TICK].is_some() {
            self.t
        } else {
            t
        }
    }

    fn check_stamp(&mut self, which: usize, time_usec: u64) -> Result<(), WireRefusal> {
        if time_usec as f64 * 1e-6 > MAX_TIME {
            return Err(WireRefusal::OutOfRange);
        }
        if self.last_usec[which].is_some_and(|l| time_usec <= l) {
            return Err(WireRefusal::OutOfOrder);
        }
        self.last_usec[which] = Some(time_usec);
        Ok(())
    }

    fn wire_refuse(&mut self, k: Kind, r: WireRefusal) {
        let i = WireRefusal::ALL.iter().position(|x| *x == r).unwrap_or(0);
        self.wire[k as usize][i] += 1;
        self.seen[k as usize] = true;
        self.refused_at[k as usize] = self.t;
    }

    fn verdict(&mut self, k: Kind, v: Verdict) {
        if matches!(v, Verdict::Refused(_)) {
            self.refused_at[k as usize] = self.t;
        }
    }

    /// Every part of a tick refused for `r`.
    fn refuse_tick(&mut self, s: &SensorTick, r: WireRefusal) {
        if !matches!(s.imu, Part::Absent) {
            self.wire_refuse(Kind::Imu, r);
            if matches!(s.imu, Part::Sample(i) if i.mag.is_some()) {
                self.wire_refuse(Kind::Mag, r);
            }
        }
        if !matches!(s.pressure, Part::Absent) {
            self.wire_refuse(Kind::Pressure, r);
        }
    }

    /// The IMU (with its field), then the pressure of a tick whose stamp passed.
    fn feed_tick(&mut self, s: &SensorTick) {
        let t = self.t;
        if let Some(r) = s.mag_refused {
            self.wire_refuse(Kind::Mag, r);
        }
        match s.imu {
            Part::Sample(imu) => {
                self.seen[Kind::Imu as usize] = true;
                let mag = imu.mag.is_some();
                let before = *self.navigator.quality(t).counters.of(Kind::Mag);
                let v = self.navigator.handle_imu(&imu, t);
                self.fed = true;
                self.verdict(Kind::Imu, v);
                if mag {
                    self.seen[Kind::Mag as usize] = true;
                    let after = *self.navigator.quality(t).counters.of(Kind::Mag);
                    if after.refused_total() > before.refused_total() {
                        self.refused_at[Kind::Mag as usize] = t;
                    }
                    if after.accepted > before.accepted {
                        self.mag_fused_at = t;
                    }
                }
            }
            Part::Refused(r) => self.wire_refuse(Kind::Imu, r),
            Part::Absent => {}
        }
        match s.pressure {
            Part::Sample(p) => {
                self.seen[Kind::Pressure as usize] = true;
                let v = self.navigator.handle_pressure(&p, t);
                self.fed = true;
                self.verdict(Kind::Pressure, v);
            }
            Part::Refused(r) => self.wire_refuse(Kind::Pressure, r),
            Part::Absent => {}
        }
    }
}

fn add(into: &mut KindCounters, c: &KindCounters) {
    into.accepted += c.accepted;
    into.reacquired += c.reacquired;
    into.lost += c.lost;
    for (a, b) in into.refused.iter_mut().zip(c.refused) {
        *a += b;
    }
}
