//! The crate's own typed sensor samples, SI units. No MAVLink or driver type reaches
//! this crate: the daemon (or a test) converts its messages into these.
//!
//! Frames: body is forward-starboard-down, earth is North-East-Down about the
//! mission origin (z positive down = depth). Every `t` is the sample's time of
//! validity on the caller's clock (s), the same clock as the `now` passed with it.

/// One inertial sample (200-400 Hz).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Imu {
    /// Time of validity (s).
    pub t: f64,
    /// Angular rate, body frame (rad/s).
    pub gyro: [f64; 3],
    /// Specific force, body frame, z down (m/s^2): `[0, 0, -g]` at rest and level.
    pub accel: [f64; 3],
    /// Magnetic field, body frame (gauss); `None`: no magnetometer reading in this
    /// sample (magnetometers often run slower than the gyro). A bad field refuses the
    /// magnetometer part alone, counted under [`Kind::Mag`](crate::Kind::Mag).
    pub mag: Option<[f64; 3]>,
}

/// One pressure sample of the depth sensor.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Pressure {
    /// Time of validity (s).
    pub t: f64,
    /// Absolute pressure (Pa).
    pub pascal: f64,
}

/// One Doppler velocity log sample (5-10 Hz), bottom-locked: velocity over ground.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Dvl {
    /// Time of validity (s).
    pub t: f64,
    /// Velocity over ground in the body frame (m/s); `None`: bottom lock lost.
    pub vel_body: Option<[f64; 3]>,
}

/// One horizontal position fix (acoustic, ~1 Hz), arriving after its time of validity.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Fix {
    /// Time at which the position was true (s); earlier than the `now` it arrives at.
    pub t_valid: f64,
    /// North of the origin (m).
    pub north: f64,
    /// East of the origin (m).
    pub east: f64,
    /// Standard deviation of each horizontal component (m).
    pub sigma: f64,
}
