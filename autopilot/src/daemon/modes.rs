//! Flight modes, numbered as ArduSub numbers them so that pymavlink, MAVProxy and
//! QGroundControl name them unchanged (pymavlink's `mode_mapping_sub`). RTL, which
//! ArduSub lacks, takes ArduCopter's number 6, unused by ArduSub (whose numbers are
//! Copter's).

/// A flight mode.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum FlightMode {
    /// Heading held, turned by the yaw stick at a bounded rate (ACRO_YAW_P); surge,
    /// sway and heave from MANUAL_CONTROL as a body wrench (ArduSub's STABILIZE).
    Stabilize,
    /// Depth and heading held by FADSC, moved by the throttle (PILOT_SPEED_UP/DN) and
    /// yaw sticks at bounded rates; surge and sway from MANUAL_CONTROL as a body wrench
    /// (ArduSub's ALT_HOLD).
    AltHold,
    /// Mission (the missions issue; refused until then).
    Auto,
    /// Setpoints from SET_POSITION_TARGET_LOCAL_NED.
    Guided,
    /// Return to launch (entered only with a home set): from the reference, a straight
    /// leg at the current depth to home's north and east, heading toward home when it
    /// is farther than 0.5 m, then up to the surface (z = 0) at home, then a hold there
    /// in RTL, with one STATUSTEXT on arrival. Legs as the mission executor flies them
    /// (`WP_SPEED`, `REF_*`, `WP_RADIUS`); the stored mission and its current item are
    /// left as they are. Disarmed it waits, and starts from where the vehicle is at
    /// arming, as AUTO does. Home is taken when the return starts.
    Rtl,
    /// Ascend to z = 0 and hold.
    Surface,
    /// x, y, z and psi held; the surge and sway sticks move the horizontal target in
    /// the body frame turned by the heading (PILOT_SPEED), throttle and yaw as in
    /// ALT_HOLD (ArduSub's POSHOLD).
    PosHold,
    /// MANUAL_CONTROL axes to the body wrench, no feedback.
    Manual,
}

/// Which channels (x, y, z, psi) the controller holds in a mode; the others come from
/// the sticks as a body wrench.
pub type Channels = [bool; 4];

impl FlightMode {
    /// Every mode, by number.
    pub const ALL: [FlightMode; 8] = [
        FlightMode::Stabilize,
        FlightMode::AltHold,
        FlightMode::Auto,
        FlightMode::Guided,
        FlightMode::Rtl,
        FlightMode::Surface,
        FlightMode::PosHold,
        FlightMode::Manual,
    ];

    /// ArduSub's custom_mode number (RTL: ArduCopter's).
    pub fn custom_mode(self) -> u32 {
        match self {
            FlightMode::Stabilize => 0,
            FlightMode::AltHold => 2,
            FlightMode::Auto => 3,
            FlightMode::Guided => 4,
            FlightMode::Rtl => 6,
            FlightMode::Surface => 9,
            FlightMode::PosHold => 16,
            FlightMode::Manual => 19,
        }
    }

    /// The mode of an ArduSub custom_mode number.
    pub fn from_custom_mode(n: u32) -> Option<FlightMode> {
        FlightMode::ALL.into_iter().find(|m| m.custom_mode() == n)
    }

    /// Name as ground stations show it.
    pub fn name(self) -> &'static str {
        match self {
            FlightMode::Stabilize => "STABILIZE",
            FlightMode::AltHold => "ALT_HOLD",
            FlightMode::Auto => "AUTO",
            FlightMode::Guided => "GUIDED",
            FlightMode::Rtl => "RTL",
            FlightMode::Surface => "SURFACE",
            FlightMode::PosHold => "POSHOLD",
            FlightMode::Manual => "MANUAL",
        }
    }

    /// Channels under feedback control.
    pub fn controlled(self) -> Channels {
        match self {
            FlightMode::Manual => [false; 4],
            FlightMode::Stabilize => [false, false, false, true],
            FlightMode::AltHold => [false, false, true, true],
            FlightMode::Auto
            | FlightMode::Guided
            | FlightMode::Rtl
            | FlightMode::Surface
            | FlightMode::PosHold => [true; 4],
        }
    }

    /// Channels held whose target the sticks move at a bounded rate
    /// (`daemon::pilot`), as an ArduSub pilot flies them: STABILIZE's heading,
    /// ALT_HOLD's depth and heading, POSHOLD's every axis. A subset of
    /// [`Self::controlled`]; the missions, GUIDED, RTL and SURFACE ignore the sticks.
    pub fn piloted(self) -> Channels {
        match self {
            FlightMode::Stabilize => [false, false, false, true],
            FlightMode::AltHold => [false, false, true, true],
            FlightMode::PosHold => [true; 4],
            FlightMode::Manual
            | FlightMode::Auto
            | FlightMode::Guided
            | FlightMode::Rtl
            | FlightMode::Surface => [false; 4],
        }
    }

    /// Whether the mode needs a horizontal position (ArduSub's `requires_GPS`: AUTO,
    /// GUIDED, POSHOLD; and RTL, which flies to home): the position failsafe acts in
    /// these (FS_EKF_ACTION).
    pub fn needs_position(self) -> bool {
        matches!(
            self,
            FlightMode::Auto | FlightMode::Guided | FlightMode::PosHold | FlightMode::Rtl
        )
    }

    /// Whether the mode holds depth (ArduSub's depth-sensor failsafe acts in ALT_HOLD,
    /// SURFACE and the modes that need a position): the depth failsafe acts in these
    /// (FS_DEPTH_ACTION).
    pub fn holds_depth(self) -> bool {
        self.controlled()[2]
    }

    /// Whether the mode depends on a ground station (sticks or setpoints), so that
    /// losing the GCS heartbeat triggers the failsafe (AUTO, RTL, SURFACE and POSHOLD
    /// fly on their own).
    pub fn needs_gcs(self) -> bool {
        matches!(
            self,
            FlightMode::Manual | FlightMode::Stabilize | FlightMode::AltHold | FlightMode::Guided
        )
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn ardusub_numbers_round_trip() {
        for m in FlightMode::ALL {
            assert_eq!(FlightMode::from_custom_mode(m.custom_mode()), Some(m));
        }
        assert_eq!(FlightMode::from_custom_mode(2), Some(FlightMode::AltHold));
        assert_eq!(FlightMode::from_custom_mode(1), None, "ACRO is not offered");
        assert_eq!(FlightMode::from_custom_mode(6), Some(FlightMode::Rtl));
        let numbers = FlightMode::ALL.map(FlightMode::custom_mode);
        assert!(numbers.windows(2).all(|w| w[0] < w[1]), "by number");
    }

    #[test]
    fn position_and_depth_needs_follow_ardusub() {
        let position: Vec<_> = FlightMode::ALL
            .into_iter()
            .filter(|m| m.needs_position())
            .collect();
        use FlightMode::*;
        assert_eq!(position, [Auto, Guided, Rtl, PosHold]);
        let depth: Vec<_> = FlightMode::ALL
            .into_iter()
            .filter(|m| m.holds_depth())
            .collect();
        assert_eq!(depth, [AltHold, Auto, Guided, Rtl, Surface, PosHold]);
    }

    #[test]
    fn the_sticks_move_only_held_channels() {
        for m in FlightMode::ALL {
            let (held, piloted) = (m.controlled(), m.piloted());
            assert!((0..4).all(|i| !piloted[i] || held[i]), "{m:?}");
        }
    }
}
