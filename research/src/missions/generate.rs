//! Random missions, seeded and deterministic: 3 to 8 waypoints, each leg 2 to 10 m long
//! (3-D), turning by up to 180 deg from the previous leg's heading, changing the depth
//! by up to 2 m (kept within [`MIN_DEPTH`, `MAX_DEPTH`], below the surface), the
//! horizontal speed up to WP_SPEED (a DO_CHANGE_SPEED before some legs). The items face
//! along the track (yaw NaN, as the shipped missions) and take the configured acceptance
//! radius (param2 0).

use mission::Origin;
use mission::items::Item;
use rand::{RngExt, SeedableRng};
use rand_chacha::ChaCha8Rng;

use super::geometry::{Legs, Point, distance};

/// Fewest waypoints of a mission.
pub const MIN_WAYPOINTS: usize = 3;
/// Most waypoints of a mission.
pub const MAX_WAYPOINTS: usize = 8;
/// Shortest leg (m, 3-D).
pub const MIN_LEG: f64 = 2.0;
/// Longest leg (m, 3-D).
pub const MAX_LEG: f64 = 10.0;
/// Largest depth change of a leg (m).
pub const MAX_DEPTH_CHANGE: f64 = 2.0;
/// Shallowest waypoint (m): below the surface.
pub const MIN_DEPTH: f64 = 0.5;
/// Deepest waypoint (m), well within the default depth limits (100 m).
pub const MAX_DEPTH: f64 = 8.0;
/// Shortest horizontal part of a leg (m): longer than the executor's 0.5 m under which
/// a leg keeps the heading, so that every leg turns the vehicle.
pub const MIN_HORIZONTAL: f64 = 1.0;
/// Chance of a DO_CHANGE_SPEED before a leg.
pub const SPEED_CHANGE: f64 = 0.3;
/// Slowest speed a DO_CHANGE_SPEED sets (m/s).
pub const MIN_SPEED: f64 = 0.1;

/// How the items give their positions.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum Frames {
    /// MAV_FRAME_GLOBAL_RELATIVE_ALT (3) about the origin, z = -depth: as the shipped
    /// mission files.
    Global(Origin),
    /// MAV_FRAME_LOCAL_NED (1), metres x 1e4, z = depth.
    Local,
}

/// One leg as drawn.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct LegSpec {
    /// Length (m, 3-D, of the waypoints as stored).
    pub length: f64,
    /// Heading change into the leg (deg, 0..=180).
    pub turn: f64,
    /// Depth change (m, + down).
    pub depth_change: f64,
    /// Horizontal speed asked for (m/s).
    pub speed: f64,
}

/// A random mission.
#[derive(Debug, Clone, PartialEq)]
pub struct RandomMission {
    /// Its number in the campaign.
    pub id: usize,
    /// The seed it was drawn from (also the noise seed of its runs).
    pub seed: u64,
    /// The items, stored form (no home).
    pub items: Vec<Item>,
    /// The waypoints: (stored item index, NED position as the executor reads it).
    pub waypoints: Vec<(u16, Point)>,
    /// Each leg, from the start point.
    pub legs: Vec<LegSpec>,
}

/// What missions are drawn against.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Generator {
    /// Where the vehicle starts (m, NED).
    pub start: Point,
    /// Its heading there (rad).
    pub heading: f64,
    /// WP_SPEED (m/s): the speed until a DO_CHANGE_SPEED, the fastest one sets.
    pub speed: f64,
    /// Item frames.
    pub frames: Frames,
}

/// The seed of mission `id` of a campaign seeded `seed`.
pub fn mission_seed(seed: u64, id: usize) -> u64 {
    seed.wrapping_mul(1_000_003).wrapping_add(id as u64)
}

fn waypoint(frames: Frames, p: &Point) -> Item {
    let (frame, x, y, z) = match frames {
        Frames::Global(o) => {
            let (lat, lon) = o.to_global(p[0], p[1]);
            (3, (lat * 1e7).round(), (lon * 1e7).round(), -p[2])
        }
        Frames::Local => (1, (p[0] * 1e4).round(), (p[1] * 1e4).round(), p[2]),
    };
    Item {
        frame,
        command: 16,
        autocontinue: 1,
        params: [0.0, 0.0, 0.0, f32::NAN],
        x: x as i32,
        y: y as i32,
        z: z as f32,
        ..Default::default()
    }
}

fn change_speed(speed: f64) -> Item {
    Item {
        frame: 2, // MAV_FRAME_MISSION
        command: 178,
        autocontinue: 1,
        params: [1.0, speed as f32, -1.0, 0.0],
        ..Default::default()
    }
}

impl Generator {
    /// Mission `id` of the campaign seeded `seed`.
    pub fn mission(&self, seed: u64, id: usize) -> RandomMission {
        let seed = mission_seed(seed, id);
        let mut rng = ChaCha8Rng::seed_from_u64(seed);
        let n = rng.random_range(MIN_WAYPOINTS..=MAX_WAYPOINTS);
        let (mut at, mut heading, mut speed) = (self.start, self.heading, self.speed);
        let mut items = Vec::new();
        let mut speeds = Vec::new();
        for _ in 0..n {
            if rng.random_bool(SPEED_CHANGE) {
                speed = rng.random_range(MIN_SPEED..=self.speed);
                items.push(change_speed(speed));
            }
            speeds.push(speed);
            let turn = rng.random_range(-180.0f64..=180.0).to_radians();
            // A change that would leave the depth range is made the other way (then
            // clamped): clamping alone would make many legs level at the limits.
            let mut dz = rng.random_range(-MAX_DEPTH_CHANGE..=MAX_DEPTH_CHANGE);
            if !(MIN_DEPTH..=MAX_DEPTH).contains(&(at[2] + dz)) {
                dz = -dz;
            }
            let depth = (at[2] + dz).clamp(MIN_DEPTH, MAX_DEPTH);
            let dz = depth - at[2];
            let length = rng.random_range(MIN_LEG.max(dz.hypot(MIN_HORIZONTAL))..=MAX_LEG);
            let h = (length * length - dz * dz).sqrt();
            heading += turn;
            let to = [at[0] + h * heading.cos(), at[1] + h * heading.sin(), depth];
            items.push(waypoint(self.frames, &to));
            at = to;
        }
        let origin = match self.frames {
            Frames::Global(o) => Some(o),
            Frames::Local => None,
        };
        // The positions as stored (rounded to the item's units), which the executor flies.
        let waypoints: Vec<(u16, Point)> = items
            .iter()
            .enumerate()
            .filter_map(|(i, it)| Some((i as u16, it.local_position(origin)?)))
            .collect();
        let legs = Legs::new(self.start, waypoints.clone());
        let legs = (0..legs.len())
            .map(|k| {
                let (a, b) = legs.segment(k);
                LegSpec {
                    length: distance(&a, &b),
                    turn: legs.turn_into(k, self.heading).to_degrees(),
                    depth_change: b[2] - a[2],
                    speed: speeds[k],
                }
            })
            .collect();
        RandomMission {
            id,
            seed,
            items,
            waypoints,
            legs,
        }
    }

    /// Missions `0..count` of the campaign seeded `seed`.
    pub fn missions(&self, seed: u64, count: usize) -> Vec<RandomMission> {
        (0..count).map(|id| self.mission(seed, id)).collect()
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    const ORIGIN: Origin = Origin {
        lat: 43.295,
        lon: 5.37,
    };

    fn generator(frames: Frames) -> Generator {
        Generator {
            start: [0.0; 3],
            heading: 0.0,
            speed: 0.5,
            frames,
        }
    }

    #[test]
    fn the_same_seed_draws_the_same_missions() {
        let g = generator(Frames::Global(ORIGIN));
        let a = g.missions(1, 30);
        assert_eq!(a, g.missions(1, 30));
        assert_eq!(
            a[7],
            g.mission(1, 7),
            "a mission does not depend on the others"
        );
        let b = g.missions(2, 30);
        assert!(a.iter().zip(&b).all(|(x, y)| x.items != y.items));
        assert_ne!(a[0].items, a[1].items);
    }

    #[test]
    fn missions_keep_to_the_ranges() {
        for frames in [Frames::Global(ORIGIN), Frames::Local] {
            let g = generator(frames);
            let (mut sharp, mut slow) = (0, 0);
            for m in g.missions(3, 200) {
                let n = m.waypoints.len();
                assert!((MIN_WAYPOINTS..=MAX_WAYPOINTS).contains(&n), "{n}");
                assert_eq!(m.legs.len(), n);
                for (l, (_, p)) in m.legs.iter().zip(&m.waypoints) {
                    // Rounding of the stored positions: 1e-7 deg is about 1 cm.
                    assert!(
                        l.length > MIN_LEG - 0.02 && l.length < MAX_LEG + 0.02,
                        "{l:?}"
                    );
                    assert!(l.depth_change.abs() <= MAX_DEPTH_CHANGE + 1e-6, "{l:?}");
                    assert!((0.0..=180.0).contains(&l.turn), "{l:?}");
                    assert!((MIN_SPEED..=0.5).contains(&l.speed), "{l:?}");
                    assert!(
                        (MIN_DEPTH - 1e-6..=MAX_DEPTH + 1e-6).contains(&p[2]),
                        "{p:?}"
                    );
                    sharp += usize::from(l.turn >= 150.0);
                    slow += usize::from(l.speed < 0.5);
                }
                for it in &m.items {
                    assert!(it.check(m.items.len(), &limits()).is_ok(), "{it:?}");
                }
            }
            assert!(
                sharp > 50 && slow > 50,
                "{sharp} sharp turns, {slow} slower legs"
            );
        }
    }

    fn limits() -> mission::items::Limits {
        mission::items::Limits {
            max_depth: 100.0,
            max_distance: 1000.0,
            origin: Some(ORIGIN),
            reach: mission::items::Reach::UNLIMITED,
        }
    }
}
