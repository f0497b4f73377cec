//! The setpoints a ground station sends, decoded: SET_POSITION_TARGET_LOCAL_NED
//! ([`Setpoint`]) and SET_POSITION_TARGET_GLOBAL_INT ([`GlobalSetpoint`], whose place
//! the core puts about the origin).

/// Which setpoint fields are used (the inverse of the type_mask's ignore bits).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
pub struct SetpointUse {
    /// x, y, z position.
    pub pos: [bool; 3],
    /// x, y, z velocity.
    pub vel: [bool; 3],
    /// x, y, z acceleration.
    pub acc: [bool; 3],
    /// Yaw angle.
    pub yaw: bool,
    /// Yaw rate.
    pub yaw_rate: bool,
}

/// SET_POSITION_TARGET_LOCAL_NED, decoded.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Setpoint {
    /// The frame is MAV_FRAME_LOCAL_NED (the only local one supported).
    pub local_ned: bool,
    /// Fields in use.
    pub used: SetpointUse,
    /// Position (m).
    pub pos: [f64; 3],
    /// Velocity (m/s).
    pub vel: [f64; 3],
    /// Acceleration (m/s^2).
    pub acc: [f64; 3],
    /// Yaw (rad).
    pub yaw: f64,
    /// Yaw rate (rad/s).
    pub yaw_rate: f64,
}

impl Setpoint {
    /// A local NED target of position `pos` (m) alone: where a go-to flies.
    pub fn position(pos: [f64; 3]) -> Self {
        Setpoint {
            local_ned: true,
            used: SetpointUse {
                pos: [true; 3],
                ..Default::default()
            },
            pos,
            vel: [0.0; 3],
            acc: [0.0; 3],
            yaw: 0.0,
            yaw_rate: 0.0,
        }
    }

    /// True when a field the mask enables is NaN or infinite.
    pub fn has_non_finite(&self) -> bool {
        let u = &self.used;
        (0..3).any(|i| {
            (u.pos[i] && !self.pos[i].is_finite())
                || (u.vel[i] && !self.vel[i].is_finite())
                || (u.acc[i] && !self.acc[i].is_finite())
        }) || (u.yaw && !self.yaw.is_finite())
            || (u.yaw_rate && !self.yaw_rate.is_finite())
    }
}

/// SET_POSITION_TARGET_GLOBAL_INT, decoded: a setpoint whose position is a place.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct GlobalSetpoint {
    /// The MAV_FRAME number when it is not one the daemon reads (MAV_FRAME_GLOBAL,
    /// GLOBAL_RELATIVE_ALT and their _INT forms; altitude is negative below the
    /// surface in each, the surface being sea level and home's level alike).
    pub unsupported_frame: Option<u8>,
    /// Latitude (deg, exact from 1e-7 deg).
    pub lat: f64,
    /// Longitude (deg, exact from 1e-7 deg).
    pub lon: f64,
    /// Altitude (m, negative below the surface).
    pub alt: f64,
    /// The mask, velocity (m/s, NED), acceleration (m/s^2) and yaw (rad); `pos` unused
    /// (the place's, once put about the origin), `local_ned` true.
    pub setpoint: Setpoint,
}
