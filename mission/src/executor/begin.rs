//! What each item does when it becomes current: the instantaneous ones (speed, yaw,
//! jumps) run at once, the others start their leg, hold or circle.

use super::circle::Circle;
use super::{Event, Executor, Phase, Then};
use crate::items::Command;

impl Executor {
    /// Starts the current item from `pos`, running the instantaneous ones at once.
    pub(super) fn begin(&mut self, t: f64, pos: [f64; 3]) {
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
                    let before = self.yaw;
                    if item.kind() == Some(Command::Waypoint) && p[3].is_finite() {
                        self.yaw = Some(f64::from(p[3]).to_radians());
                        self.yaw_locked = false;
                    } else if !self.yaw_locked && (to[0] - pos[0]).hypot(to[1] - pos[1]) > 0.5 {
                        self.yaw = Some((to[1] - pos[1]).atan2(to[0] - pos[0]));
                    }
                    self.turn_then_travel(t, before, pos, to, then);
                    return;
                }
                Some(Command::Land) => {
                    // With a position (not 0, 0): there first, level, then up.
                    match item.land_position(self.origin) {
                        Some([x, y]) => self.travel(pos, [x, y, pos[2]], Then::Land),
                        None => self.travel(pos, [pos[0], pos[1], 0.0], Then::Hold(0.0)),
                    }
                    return;
                }
                Some(Command::LoiterTurns) => {
                    let Some(center) = item.local_position(self.origin) else {
                        let n = crate::home::wire_seq(seq);
                        self.events
                            .push_back(Event::Text(format!("Item {n}: no position, skipped")));
                        self.current += 1;
                        continue;
                    };
                    let (turns, radius) = (f64::from(p[0]), f64::from(p[2]));
                    // From the point of the circle nearest the vehicle (north of the
                    // centre when over it), as ArduPilot's circle starts at its edge.
                    let (dn, de) = (pos[0] - center[0], pos[1] - center[1]);
                    let start = if dn.hypot(de) > 1e-6 {
                        de.atan2(dn)
                    } else {
                        0.0
                    };
                    let edge = Circle::point(center, radius, start);
                    let limits = self.limits.leg(self.speed_xy, self.speed_z, false);
                    let circle = Circle::new(center, radius, start, turns, &limits);
                    let before = self.yaw;
                    if !self.yaw_locked && (edge[0] - pos[0]).hypot(edge[1] - pos[1]) > 0.5 {
                        self.yaw = Some((edge[1] - pos[1]).atan2(edge[0] - pos[0]));
                    }
                    self.turn_then_travel(t, before, pos, edge, Then::Circle(circle));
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
}
