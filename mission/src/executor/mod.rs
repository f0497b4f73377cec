//! Flying a mission: item by item, a smooth reference along straight legs.
//!
//! Each leg goes from where the vehicle's reference is to the item's position along
//! the straight line ([`guidance::leg`]), with the distance covered following a
//! jerk-limited profile: the reference starts and ends at rest, its position, velocity
//! and acceleration are continuous, and it never leaves the line, so the cross-track
//! error is the controller's alone. Speed, acceleration and jerk along the leg are the
//! largest that keep the horizontal and vertical components within their limits.
//! A NAV_LOITER_TURNS flies a leg to its circle's nearest point, then the circle
//! ([`circle`]), the arc length following the same kind of profile.
//!
//! A leg whose heading (along its track) differs from the heading the vehicle has by
//! more than [`PathLimits::turn_first`] starts with a turn in place at its start: the
//! position held, the heading turned, then the leg. A frame such as a BlueROV2's on
//! T200s cannot turn hard and translate at once (the thrusters saturate), and the
//! allocation then gives heading up to keep the path, so the heading would arrive late
//! and the leg be flown sideways; turning first gives the turn every thruster. The
//! turn lasts as long as the yaw limits need for it ([`turn_time`]), plus
//! [`TURN_SETTLE`].
//!
//! An item is reached when the leg is flown, the estimated position is within the
//! acceptance radius, and its hold time has passed. Pure logic: time and the estimate
//! come in as arguments.
//!
//! * here: the types, the executor's state and its stepping;
//! * [`begin`]: what each item does when it becomes current;
//! * [`circle`]: the circles of a NAV_LOITER_TURNS;
//! * `turn`: the turn in place before a leg.

use std::collections::VecDeque;

use crate::items::{Command, Item, Mission, Origin};
use guidance::leg::Leg;

mod begin;
pub mod circle;
mod limits;
mod turn;

pub use limits::{PathLimits, Reach};
pub use turn::{TURN_SETTLE, turn_time};

use circle::Circle;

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
    /// NAV_LAND's first leg, to its position: then up to the surface there, and the
    /// item is reached.
    Land,
    /// NAV_LOITER_TURNS's leg to its circle: then the circle, and the item is reached
    /// at its end.
    Circle(Circle),
}

#[derive(Debug, Clone, Copy, PartialEq)]
enum Phase {
    Idle,
    /// Turning in place at `pos` until `until` (s), then the leg.
    Turn {
        pos: [f64; 3],
        until: f64,
        leg: Leg,
        then: Then,
    },
    Travel(Leg, Then),
    /// Flying a NAV_LOITER_TURNS's circles.
    Circle(Circle),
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
    /// Vertical speed (m/s) a DO_CHANGE_SPEED command set, instead of the limits'.
    speed_z: Option<f64>,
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
            speed_xy: limits.leg.speed_xy,
            speed_z: None,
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

    /// Changes the limits, the leg in progress's included (its profile goes on from
    /// where it is, continuous). A DO_CHANGE_SPEED's speeds stay.
    pub fn set_limits(&mut self, limits: PathLimits) {
        self.limits = limits;
        self.relimit();
    }

    /// MAV_CMD_DO_CHANGE_SPEED during the mission: the horizontal speed (m/s; or the
    /// vertical one with `vertical`) of the leg in progress, from now on, and of every
    /// later leg, as a DO_CHANGE_SPEED item does (ArduPilot's `set_speed_NE` changes the
    /// leg being flown too). Checked against the vehicle's limits by the caller.
    pub fn set_speed(&mut self, speed: f64, vertical: bool) {
        if vertical {
            self.speed_z = Some(speed);
        } else {
            self.speed_xy = speed;
        }
        self.relimit();
    }

    /// The leg or circle in progress takes the speeds of now.
    fn relimit(&mut self) {
        let (l, xy, z) = (self.limits, self.speed_xy, self.speed_z);
        match &mut self.phase {
            Phase::Travel(leg, _) | Phase::Turn { leg, .. } => {
                leg.set_limits(&l.leg(xy, z, leg.climbs()))
            }
            Phase::Circle(c) => c.set_limits(&l.leg(xy, z, false)),
            _ => {}
        }
    }

    /// The horizontal speed the mission flies at now (m/s).
    pub fn speed(&self) -> f64 {
        self.speed_xy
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
        let limits = self
            .limits
            .leg(self.speed_xy, self.speed_z, to[2] < from[2]);
        self.phase = Phase::Travel(Leg::new(from, to, &limits), then);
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
            Phase::Turn {
                pos,
                until,
                leg,
                then,
            } => {
                if t < until {
                    return Some(hold(pos, self.yaw));
                }
                self.phase = Phase::Travel(leg, then);
                self.step(t, est)
            }
            Phase::Travel(mut leg, then) => {
                leg.advance(dt);
                let (pos, vel, acc) = leg.target();
                if leg.flown() {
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
            Phase::Circle(mut c) => {
                c.advance(dt);
                let (pos, vel, acc) = c.target();
                if c.flown() {
                    self.phase = Phase::Hold {
                        pos: c.end(),
                        arrived: None,
                        then: Then::Hold(0.0),
                    };
                    return self.step(t, est);
                }
                self.phase = Phase::Circle(c);
                // Facing along the circle (surge, the strongest thrust) unless a
                // CONDITION_YAW holds the heading.
                if !self.yaw_locked && vel[0].hypot(vel[1]) > 0.05 {
                    self.yaw = Some(vel[1].atan2(vel[0]));
                }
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
                        Then::Land => self.travel(pos, [pos[0], pos[1], 0.0], Then::Hold(0.0)),
                        Then::Circle(mut c) => {
                            c.set_limits(&self.limits.leg(self.speed_xy, self.speed_z, false));
                            self.phase = Phase::Circle(c);
                        }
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
