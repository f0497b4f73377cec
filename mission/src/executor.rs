//! Flying a mission: item by item, a smooth reference along straight legs.
//!
//! Each leg goes from where the vehicle's reference is to the item's position along
//! the straight line, with the distance covered following a jerk-limited profile
//! ([`guidance::profile`]): the reference starts and ends at rest, its position, velocity
//! and acceleration are continuous, and it never leaves the line, so the cross-track
//! error is the controller's alone. Speed, acceleration and jerk along the leg are the
//! largest that keep the horizontal and vertical components within their limits.
//!
//! An item is reached when the leg is flown, the estimated position is within the
//! acceptance radius, and its hold time has passed. Pure logic: time and the estimate
//! come in as arguments.

use std::collections::VecDeque;

use crate::items::{Command, Item, Mission, Origin};
use guidance::profile::{AxisLimits, Profile};

/// Limits and defaults of mission flight.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct PathLimits {
    /// Horizontal speed (m/s), until a DO_CHANGE_SPEED.
    pub speed_xy: f64,
    /// Vertical speed (m/s).
    pub speed_z: f64,
    /// Horizontal acceleration (m/s^2).
    pub accel_xy: f64,
    /// Vertical acceleration (m/s^2).
    pub accel_z: f64,
    /// Jerk (m/s^3).
    pub jerk: f64,
    /// Profile bandwidth (rad/s).
    pub bandwidth: f64,
    /// Acceptance radius when an item gives none (m).
    pub radius: f64,
}

/// MISSION_STATE.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum State {
    /// Not started yet.
    NotStarted,
    /// Being flown.
    Active,
    /// Interrupted by another mode.
    Paused,
    /// Finished.
    Complete,
}

/// What the executor reports.
#[derive(Debug, Clone, PartialEq)]
pub enum Event {
    /// An item was reached (MISSION_ITEM_REACHED), by stored index.
    Reached(u16),
    /// The current item changed (MISSION_CURRENT), by stored index.
    Current(u16),
    /// The mission ended: hold the last point.
    Finished,
    /// Something worth a STATUSTEXT.
    Text(String),
}

/// The reference the mission asks for now.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Target {
    /// Position (m, NED).
    pub pos: [f64; 3],
    /// Velocity (m/s).
    pub vel: [f64; 3],
    /// Acceleration (m/s^2).
    pub acc: [f64; 3],
    /// Heading to hold (rad), if the mission sets one.
    pub yaw: Option<f64>,
}

#[derive(Debug, Clone, Copy, PartialEq)]
struct Leg {
    from: [f64; 3],
    dir: [f64; 3],
    len: f64,
    s: Profile,
    limits: AxisLimits,
}

impl Leg {
    fn new(from: [f64; 3], to: [f64; 3], speed_xy: f64, l: &PathLimits) -> Leg {
        let d = [to[0] - from[0], to[1] - from[1], to[2] - from[2]];
        let len = (d[0] * d[0] + d[1] * d[1] + d[2] * d[2]).sqrt();
        let dir = if len > 1e-9 {
            d.map(|c| c / len)
        } else {
            [0.0; 3]
        };
        let h = dir[0].hypot(dir[1]);
        let v = dir[2].abs();
        let along = |xy: f64, z: f64| {
            let a = if h > 1e-9 { xy / h } else { f64::INFINITY };
            let b = if v > 1e-9 { z / v } else { f64::INFINITY };
            a.min(b)
        };
        Leg {
            from,
            dir,
            len,
            s: Profile {
                p: -len,
                ..Default::default()
            },
            limits: AxisLimits {
                bandwidth: l.bandwidth,
                speed: along(speed_xy, l.speed_z),
                accel: along(l.accel_xy, l.accel_z),
                jerk: l.jerk,
            },
        }
    }

    fn target(&self) -> ([f64; 3], [f64; 3], [f64; 3]) {
        let s = self.len + self.s.p;
        let f = |k: f64| self.dir.map(|c| c * k);
        let p = f(s);
        (
            [
                self.from[0] + p[0],
                self.from[1] + p[1],
                self.from[2] + p[2],
            ],
            f(self.s.v),
            f(self.s.a),
        )
    }

    fn end(&self) -> [f64; 3] {
        let f = self.dir.map(|c| c * self.len);
        [
            self.from[0] + f[0],
            self.from[1] + f[1],
            self.from[2] + f[2],
        ]
    }
}

/// What follows a leg or a hold.
#[derive(Debug, Clone, Copy, PartialEq)]
enum Then {
    /// Hold that long (s) at the end, then the item is reached.
    Hold(f64),
    /// Hold forever (LOITER_UNLIM): reached on arrival.
    Forever,
    /// RTL's second leg: surface at the start point.
    Surface,
    /// The mission is over once there.
    Finish,
}

#[derive(Debug, Clone, Copy, PartialEq)]
enum Phase {
    Idle,
    Travel(Leg, Then),
    /// At `pos`, since `arrived` (None until within the radius), then `then`.
    Hold {
        pos: [f64; 3],
        arrived: Option<f64>,
        then: Then,
    },
    Done([f64; 3]),
}

/// The mission executor.
#[derive(Debug, Clone)]
pub struct Executor {
    items: Vec<Item>,
    origin: Option<Origin>,
    limits: PathLimits,
    current: usize,
    jumps: Vec<Option<i32>>,
    phase: Phase,
    state: State,
    speed_xy: f64,
    yaw: Option<f64>,
    yaw_locked: bool,
    home: Option<[f64; 3]>,
    radius: f64,
    t: f64,
    events: VecDeque<Event>,
}

fn dist(a: &[f64; 3], b: &[f64; 3]) -> f64 {
    ((a[0] - b[0]).powi(2) + (a[1] - b[1]).powi(2) + (a[2] - b[2]).powi(2)).sqrt()
}

impl Executor {
    /// An executor for `mission` (checked at upload) about `origin`.
    pub fn new(mission: &Mission, origin: Option<Origin>, limits: PathLimits) -> Self {
        Executor {
            jumps: mission
                .items
                .iter()
                .map(|it| (it.kind() == Some(Command::Jump)).then_some(it.params[1] as i32))
                .collect(),
            items: mission.items.clone(),
            origin,
            limits,
            current: 0,
            phase: Phase::Idle,
            state: State::NotStarted,
            speed_xy: limits.speed_xy,
            yaw: None,
            yaw_locked: false,
            home: None,
            radius: limits.radius,
            t: 0.0,
            events: VecDeque::new(),
        }
    }

    /// An executor without items flying one return from the reference position `pos`
    /// (m, NED) at `t` (s), as a NAV_RETURN_TO_LAUNCH item does: a leg to `home` (m),
    /// facing it when it is farther than 0.5 m, then up to the surface (z = 0) there,
    /// then a hold. Its only event is [`Event::Finished`], once within the acceptance
    /// radius of the surface point; its state is [`State::Complete`] from then on.
    pub fn return_home(t: f64, pos: [f64; 3], home: [f64; 3], limits: PathLimits) -> Self {
        let mut e = Executor::new(&Mission::default(), None, limits);
        e.t = t;
        e.state = State::Active;
        // Room for the arrival's event now, so that the step that arrives does not
        // allocate.
        e.events.reserve(1);
        e.travel_home(pos, home);
        e
    }

    /// Number of items.
    pub fn total(&self) -> u16 {
        self.items.len() as u16
    }

    /// The current item.
    pub fn current(&self) -> u16 {
        self.current as u16
    }

    /// Mission state.
    pub fn state(&self) -> State {
        self.state
    }

    /// Changes the limits (takes effect on the next leg).
    pub fn set_limits(&mut self, limits: PathLimits) {
        self.limits = limits;
    }

    /// Makes `seq` the current item (MISSION_SET_CURRENT); flown from there on the next
    /// start, or at once if active.
    pub fn set_current(&mut self, seq: u16, t: f64, pos: [f64; 3]) -> bool {
        if seq as usize >= self.items.len() {
            return false;
        }
        self.current = seq as usize;
        self.events.push_back(Event::Current(seq));
        if self.state == State::Active {
            self.begin(t, pos);
        } else if self.state == State::Complete {
            self.state = State::Paused;
        }
        true
    }

    /// Starts or resumes at the current item, from the reference position `pos`.
    pub fn start(&mut self, t: f64, pos: [f64; 3]) {
        self.t = t;
        if self.home.is_none() {
            self.home = Some(pos);
        }
        if self.state == State::Complete {
            self.current = 0;
            self.jumps = self
                .items
                .iter()
                .map(|it| (it.kind() == Some(Command::Jump)).then_some(it.params[1] as i32))
                .collect();
        }
        self.state = State::Active;
        self.events.push_back(Event::Current(self.current as u16));
        self.begin(t, pos);
    }

    /// Interrupted by another mode: the current item is kept for a resume.
    pub fn pause(&mut self) {
        if self.state == State::Active {
            self.state = State::Paused;
        }
        self.phase = Phase::Idle;
    }

    /// The next event.
    pub fn poll_event(&mut self) -> Option<Event> {
        self.events.pop_front()
    }

    fn finish(&mut self, pos: [f64; 3]) {
        self.phase = Phase::Done(pos);
        self.state = State::Complete;
        self.events.push_back(Event::Finished);
    }

    fn reached(&mut self, t: f64, pos: [f64; 3]) {
        self.events.push_back(Event::Reached(self.current as u16));
        self.current += 1;
        if self.current >= self.items.len() {
            self.finish(pos);
            return;
        }
        self.events.push_back(Event::Current(self.current as u16));
        self.begin(t, pos);
    }

    /// Starts the current item from `pos`, running the instantaneous ones at once.
    fn begin(&mut self, t: f64, pos: [f64; 3]) {
        for _ in 0..=self.items.len() * 4 {
            let Some(item) = self.items.get(self.current).copied() else {
                self.finish(pos);
                return;
            };
            let seq = self.current as u16;
            let p = item.params;
            let radius = if p[1] > 0.0 && item.kind() == Some(Command::Waypoint) {
                f64::from(p[1])
            } else {
                self.limits.radius
            };
            self.radius = radius;
            match item.kind() {
                Some(Command::ChangeSpeed) if p[1] > 0.0 => self.speed_xy = f64::from(p[1]),
                Some(Command::ChangeSpeed) => {}
                Some(Command::ConditionYaw) => {
                    let a = f64::from(p[0]).to_radians();
                    let base = self.yaw.unwrap_or(0.0);
                    self.yaw = Some(if p[3] >= 0.5 {
                        base + if p[2] < 0.0 { -a.abs() } else { a.abs() }
                    } else {
                        a
                    });
                    self.yaw_locked = true;
                }
                Some(Command::Jump) => {
                    let left = self.jumps[self.current].unwrap_or(0);
                    if left != 0 {
                        if left > 0 {
                            self.jumps[self.current] = Some(left - 1);
                        }
                        self.events.push_back(Event::Reached(seq));
                        self.current = p[0] as usize;
                        self.events.push_back(Event::Current(self.current as u16));
                        continue;
                    }
                }
                Some(Command::Delay) => {
                    self.phase = Phase::Hold {
                        pos,
                        arrived: Some(t),
                        then: Then::Hold(f64::from(p[0])),
                    };
                    return;
                }
                Some(Command::Waypoint | Command::LoiterTime | Command::LoiterUnlim) => {
                    let Some(to) = item.local_position(self.origin) else {
                        // Texts number items as ground stations do (home 0).
                        let n = crate::home::wire_seq(seq);
                        self.events
                            .push_back(Event::Text(format!("Item {n}: no position, skipped")));
                        self.current += 1;
                        continue;
                    };
                    let then = match item.kind() {
                        Some(Command::LoiterUnlim) => Then::Forever,
                        _ => Then::Hold(f64::from(p[0]).max(0.0)),
                    };
                    if item.kind() == Some(Command::Waypoint) && p[3].is_finite() {
                        self.yaw = Some(f64::from(p[3]).to_radians());
                        self.yaw_locked = false;
                    } else if !self.yaw_locked && (to[0] - pos[0]).hypot(to[1] - pos[1]) > 0.5 {
                        self.yaw = Some((to[1] - pos[1]).atan2(to[0] - pos[0]));
                    }
                    self.travel(pos, to, then);
                    return;
                }
                Some(Command::Land) => {
                    self.travel(pos, [pos[0], pos[1], 0.0], Then::Hold(0.0));
                    return;
                }
                Some(Command::ReturnToLaunch) => {
                    self.travel_home(pos, self.home.unwrap_or(pos));
                    return;
                }
                None => {}
            }
            // Instantaneous item done.
            self.events.push_back(Event::Reached(seq));
            self.current += 1;
            if self.current >= self.items.len() {
                self.finish(pos);
                return;
            }
            self.events.push_back(Event::Current(self.current as u16));
        }
        self.events
            .push_back(Event::Text("Mission loops without moving: stopped".into()));
        self.finish(pos);
    }

    /// A return's first leg, from `pos` to `home` (m), facing home when it is farther
    /// than 0.5 m horizontally (unless a CONDITION_YAW holds the heading); the surface
    /// at its end follows.
    fn travel_home(&mut self, pos: [f64; 3], home: [f64; 3]) {
        if !self.yaw_locked && (home[0] - pos[0]).hypot(home[1] - pos[1]) > 0.5 {
            self.yaw = Some((home[1] - pos[1]).atan2(home[0] - pos[0]));
        }
        self.travel(pos, home, Then::Surface);
    }

    fn travel(&mut self, from: [f64; 3], to: [f64; 3], then: Then) {
        self.phase = Phase::Travel(Leg::new(from, to, self.speed_xy, &self.limits), then);
    }

    /// Advances to time `t` (s, vehicle clock) with the estimated position `est`.
    pub fn step(&mut self, t: f64, est: &[f64; 3]) -> Option<Target> {
        let dt = (t - self.t).max(0.0);
        self.t = t;
        let hold = |pos: [f64; 3], yaw| Target {
            pos,
            vel: [0.0; 3],
            acc: [0.0; 3],
            yaw,
        };
        match self.phase {
            Phase::Idle => None,
            Phase::Done(pos) => Some(hold(pos, self.yaw)),
            Phase::Travel(mut leg, then) => {
                leg.s.advance(dt, &leg.limits);
                let (pos, vel, acc) = leg.target();
                if leg.s.settled(1e-4) {
                    let end = leg.end();
                    self.phase = Phase::Hold {
                        pos: end,
                        arrived: None,
                        then,
                    };
                    return self.step(t, est);
                }
                self.phase = Phase::Travel(leg, then);
                Some(Target {
                    pos,
                    vel,
                    acc,
                    yaw: self.yaw,
                })
            }
            Phase::Hold { pos, arrived, then } => {
                let within = dist(est, &pos) <= self.radius;
                let arrived = match arrived {
                    Some(a) => Some(a),
                    None if within => Some(t),
                    None => None,
                };
                self.phase = Phase::Hold { pos, arrived, then };
                if let Some(a) = arrived {
                    match then {
                        Then::Hold(secs) if t - a >= secs && within => self.reached(t, pos),
                        Then::Forever => {
                            self.events.push_back(Event::Reached(self.current as u16));
                            self.phase = Phase::Hold {
                                pos,
                                arrived: Some(f64::INFINITY),
                                then: Then::Hold(f64::INFINITY),
                            };
                        }
                        Then::Surface => self.travel(pos, [pos[0], pos[1], 0.0], Then::Finish),
                        Then::Finish => {
                            // A return outside the items (`return_home`) reaches none.
                            if self.current < self.items.len() {
                                self.events.push_back(Event::Reached(self.current as u16));
                            }
                            self.finish(pos);
                        }
                        Then::Hold(_) => {}
                    }
                }
                Some(hold(pos, self.yaw))
            }
        }
    }
}
