//! Where an item is, and whether the vehicle can fly it: the flat-earth projection
//! of the global frames around the origin, the limits, and the checks at upload.

use serde::{Deserialize, Serialize};

use super::{Command, Frame, Item, MissionResult};

/// Where latitude/longitude 0 of the flat-earth projection is.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct Origin {
    /// Latitude (deg).
    pub lat: f64,
    /// Longitude (deg).
    pub lon: f64,
}

/// WGS-84 equatorial radius (m), for the flat-earth projection around the origin.
const EARTH_RADIUS: f64 = 6_378_137.0;

impl Origin {
    /// North and east (m) of a latitude and longitude (deg), flat earth.
    pub fn to_local(&self, lat: f64, lon: f64) -> (f64, f64) {
        let north = (lat - self.lat).to_radians() * EARTH_RADIUS;
        let east = (lon - self.lon).to_radians() * EARTH_RADIUS * self.lat.to_radians().cos();
        (north, east)
    }

    /// The latitude and longitude (deg) of a point `north` and `east` (m) of the
    /// origin, flat earth (the inverse of [`Origin::to_local`]).
    pub fn to_global(&self, north: f64, east: f64) -> (f64, f64) {
        let lat = self.lat + (north / EARTH_RADIUS).to_degrees();
        let lon = self.lon + (east / (EARTH_RADIUS * self.lat.to_radians().cos())).to_degrees();
        (lat, lon)
    }
}

/// The smallest NAV_LOITER_TURNS radius flown (m): below it the circle is a point.
pub const MIN_RADIUS: f64 = 0.1;

/// The fastest steady speeds (m/s) the vehicle can hold along a leg with the thrust
/// it has now, the caller's estimate (the daemon's: the damping against the
/// achievable wrench, less what the acceleration limits and a reserve need).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Reach {
    /// Horizontally, heading along the track (m/s).
    pub xy: f64,
    /// Climbing (m/s).
    pub up: f64,
    /// Descending (m/s).
    pub down: f64,
}

impl Reach {
    /// No cap beyond the configured speeds.
    pub const UNLIMITED: Reach = Reach {
        xy: f64::INFINITY,
        up: f64::INFINITY,
        down: f64::INFINITY,
    };
}

/// Limits the mission is checked against.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Limits {
    /// Deepest allowed point (m, positive down).
    pub max_depth: f64,
    /// Largest north or east offset from the origin (m): a waypoint farther is a
    /// mistake (a wrong origin, or a local position scaled as degrees).
    pub max_distance: f64,
    /// Origin of the global frames, if known.
    pub origin: Option<Origin>,
    /// How fast the vehicle can fly now: a leg in a direction it cannot move at all
    /// is refused ([`check_reach`]).
    pub reach: Reach,
}

/// Why a mission the items' own checks pass cannot be flown.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Unflyable {
    /// A leg climbs, and no upward thrust is left beyond the weight in water.
    CannotClimb,
    /// A leg descends, and no downward thrust is left.
    CannotDescend,
    /// A leg moves horizontally, and no forward thrust is left.
    CannotTravel,
}

impl std::fmt::Display for Unflyable {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.write_str(match self {
            Unflyable::CannotClimb => "it climbs, and the thrusters left cannot lift the vehicle",
            Unflyable::CannotDescend => "it descends, and the thrusters left cannot push down",
            Unflyable::CannotTravel => "it moves, and the thrusters left cannot push forward",
        })
    }
}

/// Checks the legs between the items' positions against the reach: the first item
/// whose leg from the previous position goes where the vehicle cannot move at all
/// (its reach that way is zero: after thruster faults), with the reason. The leg from
/// wherever the vehicle is to the first position is not known at upload and is not
/// checked; a return or a landing climbs to the surface at its end.
pub fn check_reach(items: &[Item], limits: &Limits) -> Result<(), (u16, Unflyable)> {
    let r = &limits.reach;
    let mut last: Option<[f64; 3]> = None;
    for (i, it) in items.iter().enumerate() {
        let surfaces = matches!(it.kind(), Some(Command::ReturnToLaunch | Command::Land));
        if surfaces && r.up <= 0.0 {
            return Err((i as u16, Unflyable::CannotClimb));
        }
        let Some(mut p) = it
            .local_position(limits.origin)
            .filter(|_| has_position(it))
        else {
            continue;
        };
        if it.kind() == Some(Command::Land) {
            // Flown level: its own altitude is not a target.
            p[2] = last.map_or(p[2], |q| q[2]);
        }
        if let Some(q) = last {
            let dz = p[2] - q[2];
            let dxy = (p[0] - q[0]).hypot(p[1] - q[1]);
            let why = if dz < -1e-3 && r.up <= 0.0 {
                Some(Unflyable::CannotClimb)
            } else if dz > 1e-3 && r.down <= 0.0 {
                Some(Unflyable::CannotDescend)
            } else if dxy > 1e-3 && r.xy <= 0.0 {
                Some(Unflyable::CannotTravel)
            } else {
                None
            };
            if let Some(why) = why {
                return Err((i as u16, why));
            }
        }
        last = Some(p);
    }
    Ok(())
}

/// Whether the item flies to its position (waypoints, loiters, a landing's place).
fn has_position(it: &Item) -> bool {
    match it.kind() {
        Some(
            Command::Waypoint | Command::LoiterUnlim | Command::LoiterTime | Command::LoiterTurns,
        ) => true,
        Some(Command::Land) => it.x != 0 || it.y != 0,
        _ => false,
    }
}

impl Item {
    /// The item's position in the local NED frame (m), for items that have one.
    pub fn local_position(&self, origin: Option<Origin>) -> Option<[f64; 3]> {
        match Frame::from_id(self.frame)? {
            Frame::LocalNed => Some([
                f64::from(self.x) * 1e-4,
                f64::from(self.y) * 1e-4,
                f64::from(self.z),
            ]),
            Frame::Mission => None,
            _ => {
                let (n, e) = origin?.to_local(f64::from(self.x) * 1e-7, f64::from(self.y) * 1e-7);
                Some([n, e, -f64::from(self.z)])
            }
        }
    }

    /// A NAV_LAND's north and east (m) when it gives a place: x and y not both 0 (0, 0
    /// is "where the vehicle is", ArduPilot's convention for a location), in a frame
    /// with a position (the global ones need the origin).
    pub fn land_position(&self, origin: Option<Origin>) -> Option<[f64; 2]> {
        if self.x == 0 && self.y == 0 {
            return None;
        }
        let [n, e, _] = self.local_position(origin)?;
        Some([n, e])
    }

    /// Checks one item on its own; `count` is the size of the mission (for DO_JUMP).
    pub fn check(&self, count: usize, limits: &Limits) -> Result<(), MissionResult> {
        let Some(cmd) = self.kind() else {
            return Err(MissionResult::Unsupported);
        };
        let Some(frame) = Frame::from_id(self.frame) else {
            return Err(MissionResult::UnsupportedFrame);
        };
        let p = self.params;
        let finite = |v: f32, e| if v.is_finite() { Ok(()) } else { Err(e) };
        if cmd.has_position() {
            if frame == Frame::Mission {
                return Err(MissionResult::UnsupportedFrame);
            }
            if frame.is_global() && limits.origin.is_none() {
                return Err(MissionResult::UnsupportedFrame);
            }
            finite(self.z, MissionResult::InvalidParam7)?;
            if frame.is_global() && !(-90e7..=90e7).contains(&(self.x as f64)) {
                return Err(MissionResult::InvalidParam5X);
            }
            if let Some(p) = self.local_position(limits.origin) {
                if p[0].abs() > limits.max_distance {
                    return Err(MissionResult::InvalidParam5X);
                }
                if p[1].abs() > limits.max_distance {
                    return Err(MissionResult::InvalidParam6Y);
                }
            }
            let depth = if frame == Frame::LocalNed {
                f64::from(self.z)
            } else {
                -f64::from(self.z)
            };
            if !(0.0..=limits.max_depth).contains(&depth) {
                return Err(MissionResult::InvalidParam7);
            }
        }
        match cmd {
            Command::Waypoint => {
                finite(p[0], MissionResult::InvalidParam1)?;
                if p[0] < 0.0 {
                    return Err(MissionResult::InvalidParam1);
                }
                finite(p[1], MissionResult::InvalidParam2)?;
                if p[1] < 0.0 {
                    return Err(MissionResult::InvalidParam2);
                }
                // param4 NaN means "face along track".
                if p[3].is_infinite() {
                    return Err(MissionResult::InvalidParam4);
                }
            }
            Command::LoiterTime | Command::Delay => {
                finite(p[0], MissionResult::InvalidParam1)?;
                if p[0] < 0.0 {
                    return Err(MissionResult::InvalidParam1);
                }
            }
            Command::ConditionYaw => finite(p[0], MissionResult::InvalidParam1)?,
            Command::ChangeSpeed => {
                finite(p[1], MissionResult::InvalidParam2)?;
                if !(p[1] > 0.0 || p[1] == -1.0) {
                    return Err(MissionResult::InvalidParam2);
                }
            }
            Command::Jump => {
                finite(p[0], MissionResult::InvalidParam1)?;
                if p[0] < 0.0 || p[0] as usize >= count || p[0].fract() != 0.0 {
                    return Err(MissionResult::InvalidParam1);
                }
                finite(p[1], MissionResult::InvalidParam2)?;
                if p[1] < -1.0 || p[1].fract() != 0.0 {
                    return Err(MissionResult::InvalidParam2);
                }
            }
            Command::LoiterTurns => {
                finite(p[0], MissionResult::InvalidParam1)?;
                if p[0] <= 0.0 {
                    return Err(MissionResult::InvalidParam1);
                }
                finite(p[2], MissionResult::InvalidParam3)?;
                if f64::from(p[2].abs()) < MIN_RADIUS {
                    return Err(MissionResult::InvalidParam3);
                }
                // The whole circle within MIS_MAX_DIST.
                if let Some(c) = self.local_position(limits.origin) {
                    let reach = |v: f64| v.abs() + f64::from(p[2].abs());
                    if reach(c[0]) > limits.max_distance {
                        return Err(MissionResult::InvalidParam5X);
                    }
                    if reach(c[1]) > limits.max_distance {
                        return Err(MissionResult::InvalidParam6Y);
                    }
                }
            }
            Command::Land if !(self.x == 0 && self.y == 0) => {
                // A place to go to first: a frame with a position, within MIS_MAX_DIST
                // (its altitude is not used: NAV_LAND ends on the surface).
                if frame == Frame::Mission || (frame.is_global() && limits.origin.is_none()) {
                    return Err(MissionResult::UnsupportedFrame);
                }
                if frame.is_global() && !(-90e7..=90e7).contains(&(self.x as f64)) {
                    return Err(MissionResult::InvalidParam5X);
                }
                if let Some([n, e]) = self.land_position(limits.origin) {
                    if n.abs() > limits.max_distance {
                        return Err(MissionResult::InvalidParam5X);
                    }
                    if e.abs() > limits.max_distance {
                        return Err(MissionResult::InvalidParam6Y);
                    }
                }
            }
            Command::LoiterUnlim | Command::ReturnToLaunch | Command::Land => {}
        }
        Ok(())
    }
}

/// Checks a whole mission (every item, and DO_JUMP targets that are not themselves).
pub fn check_mission(items: &[Item], limits: &Limits) -> Result<(), (u16, MissionResult)> {
    for (i, it) in items.iter().enumerate() {
        it.check(items.len(), limits).map_err(|e| (i as u16, e))?;
        if it.kind() == Some(Command::Jump) && it.params[0] as usize == i {
            return Err((i as u16, MissionResult::InvalidParam1));
        }
    }
    Ok(())
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::items::wp;

    const LIMITS: Limits = Limits {
        max_depth: 50.0,
        max_distance: 1000.0,
        origin: Some(Origin {
            lat: 43.0,
            lon: 5.0,
        }),
        reach: Reach::UNLIMITED,
    };

    #[test]
    fn validation_names_the_offending_field() {
        assert_eq!(wp(1.0, 2.0, 3.0).check(1, &LIMITS), Ok(()));
        assert_eq!(
            wp(1.0, 2.0, 60.0).check(1, &LIMITS),
            Err(MissionResult::InvalidParam7)
        );
        assert_eq!(
            wp(1.0, 2.0, -0.5).check(1, &LIMITS),
            Err(MissionResult::InvalidParam7),
            "above the surface"
        );
        assert_eq!(
            wp(1.0, 2.0, f32::NAN).check(1, &LIMITS),
            Err(MissionResult::InvalidParam7)
        );
        let mut it = wp(0.0, 0.0, 1.0);
        it.params[0] = f32::NAN;
        assert_eq!(it.check(1, &LIMITS), Err(MissionResult::InvalidParam1));
        it = wp(0.0, 0.0, 1.0);
        it.frame = 8; // MAV_FRAME_BODY_NED
        assert_eq!(it.check(1, &LIMITS), Err(MissionResult::UnsupportedFrame));
        it.command = 22; // NAV_TAKEOFF
        assert_eq!(it.check(1, &LIMITS), Err(MissionResult::Unsupported));
        // Global frame: altitude -4 m is 4 m deep.
        let g = Item {
            frame: 6,
            command: 16,
            x: 430_000_900,
            y: 50_001_000,
            z: -4.0,
            ..Default::default()
        };
        assert_eq!(g.check(1, &LIMITS), Ok(()));
        let p = g.local_position(LIMITS.origin).unwrap();
        assert!(
            (p[0] - 10.02).abs() < 0.01 && (p[2] - 4.0).abs() < 1e-9,
            "{p:?}"
        );
        assert_eq!(
            g.check(
                1,
                &Limits {
                    origin: None,
                    ..LIMITS
                }
            ),
            Err(MissionResult::UnsupportedFrame)
        );
        // DO_JUMP to itself or beyond the end.
        let jump = |to: f32| Item {
            frame: 2,
            command: 177,
            params: [to, 2.0, 0.0, 0.0],
            ..Default::default()
        };
        assert_eq!(
            check_mission(&[wp(0.0, 0.0, 1.0), jump(0.0)], &LIMITS),
            Ok(())
        );
        assert_eq!(
            check_mission(&[wp(0.0, 0.0, 1.0), jump(1.0)], &LIMITS),
            Err((1, MissionResult::InvalidParam1))
        );
        assert_eq!(
            check_mission(&[wp(0.0, 0.0, 1.0), jump(5.0)], &LIMITS),
            Err((1, MissionResult::InvalidParam1))
        );
    }

    #[test]
    fn a_leg_where_the_vehicle_cannot_move_is_unflyable() {
        // Local NED items (wp's frame 1): z is the depth.
        let dive = [wp(0.0, 0.0, 2.0), wp(3.0, 0.0, 4.0), wp(3.0, 0.0, 1.0)];
        assert_eq!(check_reach(&dive, &LIMITS), Ok(()));
        let no_climb = Limits {
            reach: Reach {
                up: 0.0,
                ..Reach::UNLIMITED
            },
            ..LIMITS
        };
        assert_eq!(
            check_reach(&dive, &no_climb),
            Err((2, Unflyable::CannotClimb))
        );
        // Level and descending legs are still flown without upward thrust.
        assert_eq!(check_reach(&dive[..2], &no_climb), Ok(()));
        let rtl = Item {
            command: 20,
            ..Default::default()
        };
        assert_eq!(
            check_reach(&[wp(0.0, 0.0, 2.0), rtl], &no_climb),
            Err((1, Unflyable::CannotClimb))
        );
        let no_travel = Limits {
            reach: Reach {
                xy: 0.0,
                ..Reach::UNLIMITED
            },
            ..LIMITS
        };
        assert_eq!(
            check_reach(&dive, &no_travel),
            Err((1, Unflyable::CannotTravel))
        );
        let no_descent = Limits {
            reach: Reach {
                down: 0.0,
                ..Reach::UNLIMITED
            },
            ..LIMITS
        };
        assert_eq!(
            check_reach(&dive, &no_descent),
            Err((1, Unflyable::CannotDescend))
        );
    }
}
