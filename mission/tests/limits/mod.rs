//! The path limits the executor tests fly with: REF_*-like values, no turn in place,
//! no thrust cap.

use guidance::leg::LegLimits;
use mission::executor::{PathLimits, Reach};

pub const PATH: PathLimits = PathLimits {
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
