//! The geometry of the campaign: the cross-track error of a point to a leg, and the
//! bookkeeping of which leg is being flown.
//!
//! A leg is the straight segment from the previous waypoint (for the first, the start
//! point: where the executor starts the mission from, the reference position on entering
//! AUTO) to the current waypoint; positions are NED (m), z the depth. Today's executor
//! flies every leg from the end of the previous one, so these are its own lines.

/// A NED position (m).
pub type Point = [f64; 3];

/// The distance (m) of `p` from the segment `a`-`b` (the nearest point of the segment,
/// its ends included; a segment of zero length is the point `a`).
pub fn cross_track(a: &Point, b: &Point, p: &Point) -> f64 {
    let d = [b[0] - a[0], b[1] - a[1], b[2] - a[2]];
    let w = [p[0] - a[0], p[1] - a[1], p[2] - a[2]];
    let len2 = d[0] * d[0] + d[1] * d[1] + d[2] * d[2];
    let s = if len2 > 0.0 {
        ((w[0] * d[0] + w[1] * d[1] + w[2] * d[2]) / len2).clamp(0.0, 1.0)
    } else {
        0.0
    };
    let e = [w[0] - s * d[0], w[1] - s * d[1], w[2] - s * d[2]];
    (e[0] * e[0] + e[1] * e[1] + e[2] * e[2]).sqrt()
}

/// The distance (m) from `a` to `b`.
pub fn distance(a: &Point, b: &Point) -> f64 {
    ((b[0] - a[0]).powi(2) + (b[1] - a[1]).powi(2) + (b[2] - a[2]).powi(2)).sqrt()
}

/// The heading (rad, from north towards east) of the horizontal part of `a`-`b`.
pub fn heading(a: &Point, b: &Point) -> f64 {
    (b[1] - a[1]).atan2(b[0] - a[0])
}

/// The absolute heading change (rad, 0..=pi) from heading `from` to heading `to`.
pub fn turn(from: f64, to: f64) -> f64 {
    let d = (to - from).rem_euclid(std::f64::consts::TAU);
    d.min(std::f64::consts::TAU - d)
}

/// Which leg is flown: the waypoints of a mission by stored item index, and how many
/// have been reached.
#[derive(Debug, Clone, PartialEq)]
pub struct Legs {
    start: Point,
    /// (stored item index, position) of each item with a position, in order.
    waypoints: Vec<(u16, Point)>,
    reached: usize,
}

impl Legs {
    /// The legs from `start` through `waypoints` ((stored item index, position), in
    /// mission order).
    pub fn new(start: Point, waypoints: Vec<(u16, Point)>) -> Legs {
        Legs {
            start,
            waypoints,
            reached: 0,
        }
    }

    /// Item `index` (stored) was reached (MISSION_ITEM_REACHED): when it is the current
    /// waypoint the next leg begins; items without a position (DO_CHANGE_SPEED) and
    /// repeats change nothing.
    pub fn reached(&mut self, index: u16) {
        if self
            .waypoints
            .get(self.reached)
            .is_some_and(|(i, _)| *i == index)
        {
            self.reached += 1;
        }
    }

    /// The leg being flown (0-based), None once every waypoint is reached.
    pub fn current(&self) -> Option<usize> {
        (self.reached < self.waypoints.len()).then_some(self.reached)
    }

    /// Number of legs.
    pub fn len(&self) -> usize {
        self.waypoints.len()
    }

    /// No legs.
    pub fn is_empty(&self) -> bool {
        self.waypoints.is_empty()
    }

    /// The ends of leg `k` (m).
    pub fn segment(&self, k: usize) -> (Point, Point) {
        let from = match k {
            0 => self.start,
            _ => self.waypoints[k - 1].1,
        };
        (from, self.waypoints[k].1)
    }

    /// The cross-track error (m) of `p` from the leg being flown; after the last
    /// waypoint, from the last leg (the vehicle holds its end).
    pub fn error(&self, p: &Point) -> f64 {
        match self.waypoints.len() {
            0 => 0.0,
            n => {
                let (a, b) = self.segment(self.current().unwrap_or(n - 1));
                cross_track(&a, &b, p)
            }
        }
    }

    /// The heading change (rad, 0..=pi) into leg `k` from the leg before it (for the
    /// first, from `initial`, the vehicle's heading at the start); legs of less than
    /// 0.5 m horizontally keep the heading (as the executor does) and count as no turn.
    pub fn turn_into(&self, k: usize, initial: f64) -> f64 {
        let mut before = initial;
        let mut at = 0.0;
        for j in 0..=k {
            let (a, b) = self.segment(j);
            if (b[0] - a[0]).hypot(b[1] - a[1]) > 0.5 {
                let h = heading(&a, &b);
                at = turn(before, h);
                before = h;
            } else {
                at = 0.0;
            }
        }
        at
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn cross_track_of_a_point_to_a_segment() {
        let (a, b) = ([0.0, 0.0, 0.0], [4.0, 0.0, 0.0]);
        assert_eq!(cross_track(&a, &b, &[2.0, 0.3, 0.0]), 0.3);
        assert!((cross_track(&a, &b, &[2.0, 0.3, 0.4]) - 0.5).abs() < 1e-12);
        // Beyond the ends: the distance to the nearest end.
        assert!((cross_track(&a, &b, &[7.0, 4.0, 0.0]) - 5.0).abs() < 1e-12);
        assert!((cross_track(&a, &b, &[-3.0, 0.0, 4.0]) - 5.0).abs() < 1e-12);
        // A diagonal climbing leg: (1, 1, -1) / sqrt 3 from the origin.
        let c = [3.0, 3.0, -3.0];
        assert!(cross_track(&a, &c, &[1.0, 1.0, -1.0]) < 1e-12);
        let off = [1.0 + 0.1, 1.0 - 0.1, -1.0];
        assert!((cross_track(&a, &c, &off) - 0.1 * 2f64.sqrt()).abs() < 1e-12);
        // A leg of zero length is a point.
        assert_eq!(cross_track(&a, &a, &[0.0, 3.0, 4.0]), 5.0);
    }

    #[test]
    fn turns_are_the_smaller_angle() {
        use std::f64::consts::PI;
        assert!((turn(0.0, PI / 2.0) - PI / 2.0).abs() < 1e-12);
        assert!((turn(-3.0, 3.0) - (2.0 * PI - 6.0)).abs() < 1e-12);
        assert!((turn(0.0, PI) - PI).abs() < 1e-12);
        assert!(turn(1.0, 1.0 + 2.0 * PI).abs() < 1e-12);
        assert!((heading(&[0.0; 3], &[0.0, 1.0, 5.0]) - PI / 2.0).abs() < 1e-12);
    }

    #[test]
    fn legs_follow_the_reached_waypoints() {
        // Items: 0 waypoint, 1 DO_CHANGE_SPEED, 2 waypoint, 3 waypoint.
        let mut l = Legs::new(
            [0.0, 0.0, 0.0],
            vec![
                (0, [4.0, 0.0, 1.0]),
                (2, [4.0, 4.0, 1.0]),
                (3, [0.0, 4.0, 2.0]),
            ],
        );
        assert_eq!((l.len(), l.current()), (3, Some(0)));
        assert_eq!(l.segment(0), ([0.0, 0.0, 0.0], [4.0, 0.0, 1.0]));
        assert!(l.error(&[2.0, 0.0, 0.5]) < 1e-12);
        l.reached(1);
        assert_eq!(l.current(), Some(0), "a speed change is no waypoint");
        l.reached(0);
        l.reached(0);
        assert_eq!(l.current(), Some(1), "a repeat changes nothing");
        assert_eq!(l.segment(1), ([4.0, 0.0, 1.0], [4.0, 4.0, 1.0]));
        assert!((l.error(&[4.2, 2.0, 1.0]) - 0.2).abs() < 1e-12);
        l.reached(3);
        assert_eq!(l.current(), Some(1), "out of order: not the current one");
        l.reached(2);
        l.reached(3);
        assert_eq!(l.current(), None);
        assert!(
            (l.error(&[0.0, 4.0, 2.5]) - 0.5).abs() < 1e-12,
            "holds the last leg's end"
        );
        // Turns: north, then east (90 deg), then west (180 deg).
        let deg = |k| l.turn_into(k, 0.0).to_degrees();
        assert!(
            deg(0).abs() < 1e-9 && (deg(1) - 90.0).abs() < 1e-9 && (deg(2) - 90.0).abs() < 1e-9
        );
        let back = Legs::new([0.0; 3], vec![(0, [4.0, 0.0, 0.0]), (1, [0.0, 0.1, 1.0])]);
        assert!((back.turn_into(1, 0.0).to_degrees() - 178.57).abs() < 0.01);
    }
}
