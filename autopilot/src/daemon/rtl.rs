//! [`Rtl`]: the return of mode RTL, apart from the stored mission: a one-off
//! [`Executor`] without items ([`Executor::return_home`]) flying the same legs as a
//! mission, with the same limits ([`super::mission_state::path_limits`]).
//!
//! * A return exists from its start (RTL entered armed, or arming in RTL) until RTL is
//!   left; starting again (arming again) replaces it, from where the reference is then.
//! * Its first leg ends at home's north and east at the start's depth, so it is level;
//!   then it rises to the surface at home and holds there.
//! * It is told about nothing else: the mission's executor, current item and
//!   MISSION_CURRENT are `Missions`'s and do not change.
//! * The executor is allocated at the start; a step allocates nothing.

use mission::executor::{Event, Executor, PathLimits, Target};

/// The return being flown, if any.
#[derive(Debug, Default)]
pub struct Rtl {
    exec: Option<Executor>,
}

impl Rtl {
    /// Starts a return at `t` (s) from the reference position `pos` (m, NED) to `home`
    /// (m, NED): level to home's north and east at `pos`'s depth, then up.
    pub(super) fn start(&mut self, t: f64, pos: [f64; 3], home: [f64; 3], limits: PathLimits) {
        let above = [home[0], home[1], pos[2]];
        self.exec = Some(Executor::return_home(t, pos, above, limits));
    }

    /// Forgets the return (RTL left).
    pub(super) fn stop(&mut self) {
        self.exec = None;
    }

    /// New limits (`WP_SPEED`, `REF_*`, `WP_RADIUS`): from the return's next leg on.
    pub(super) fn set_limits(&mut self, limits: PathLimits) {
        if let Some(e) = &mut self.exec {
            e.set_limits(limits);
        }
    }

    /// The return's target at `t` (s) for the estimated position `est` (m), and whether
    /// this step reached the surface at home (once per return); `None` without a return.
    pub(super) fn step(&mut self, t: f64, est: &[f64; 3]) -> Option<(Target, bool)> {
        let exec = self.exec.as_mut()?;
        let target = exec.step(t, est)?;
        let mut arrived = false;
        while let Some(ev) = exec.poll_event() {
            arrived |= matches!(ev, Event::Finished);
        }
        Some((target, arrived))
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use guidance::leg::LegLimits;
    use mission::executor::Reach;

    const LIMITS: PathLimits = PathLimits {
        leg: LegLimits {
            speed_xy: 0.5,
            speed_z: 0.25,
            accel_xy: 0.3,
            accel_z: 0.2,
            jerk: 0.5,
            bandwidth: 1.0,
        },
        radius: 0.2,
        turn_first: std::f64::consts::PI,
        yaw_rate: 0.5,
        yaw_accel: 0.5,
        reach: Reach::UNLIMITED,
    };

    #[test]
    fn level_to_home_then_up_arriving_once() {
        let mut rtl = Rtl::default();
        assert!(
            rtl.step(0.0, &[0.0; 3]).is_none(),
            "no return before a start"
        );
        // Home 1 m deep (set at arming there): the return still ends on the surface.
        rtl.start(0.0, [3.0, -4.0, 2.5], [0.0, 0.0, 1.0], LIMITS);
        let mut pos = [3.0, -4.0, 2.5];
        let mut arrivals = 0;
        for k in 1..=60_000 {
            let (target, arrived) = rtl.step(k as f64 * 0.01, &pos).unwrap();
            if target.pos[0].hypot(target.pos[1]) > 1e-6 {
                assert!((target.pos[2] - 2.5).abs() < 1e-9, "level: {target:?}");
            }
            pos = target.pos;
            arrivals += usize::from(arrived);
        }
        assert_eq!(arrivals, 1);
        assert!(pos.iter().all(|p| p.abs() < 1e-3), "{pos:?}");
        rtl.stop();
        assert!(rtl.step(700.0, &pos).is_none());
    }
}
