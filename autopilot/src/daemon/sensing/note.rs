//! [`Note`]: what the sensing side says in STATUSTEXTs, and its text.

use navigation::{Event, Kind};

use super::watch::Change;

/// Something worth a STATUSTEXT.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum Note {
    /// `auto` found no ideal pose: the fused estimate is flown.
    Fused,
    /// The navigator is healthy: the loop flies on it from now on.
    Ready,
    /// The navigator's own events.
    Navigator(Event),
    /// A change of its state once flown (dead reckoning, DVL, position, depth).
    Watch(Change),
}

impl Note {
    /// Its text (formatted only when one happens).
    pub fn text(&self) -> String {
        match self {
            Note::Fused => "Sensors: no ideal pose, flying on the fused estimate".into(),
            Note::Ready => "Navigation ready: attitude, depth and position".into(),
            Note::Navigator(Event::Aligned) => "Navigation: attitude aligned".into(),
            Note::Navigator(Event::PressureStuck) => "Navigation: pressure sensor stuck".into(),
            Note::Navigator(Event::Reacquired { kind, jump }) => format!(
                "Navigation: {} re-acquired, jump {:.2}",
                kind_name(*kind),
                jump[0].hypot(jump[1]).min(9999.0)
            ),
            Note::Watch(c) => watch_text(c),
        }
    }
}

/// The text of a change (the failsafe's action is said apart, by the `Autopilot`).
fn watch_text(c: &Change) -> String {
    match *c {
        Change::NoFix { since } => {
            format!("Navigation: no position fix for {since:.0} s, dead reckoning")
        }
        Change::FixBack { after, drift } => format!(
            "Navigation: position fixes back after {after:.0} s, drift {:.2} m (the correction of the first fix)",
            drift.min(9999.0)
        ),
        Change::DvlLost => {
            "Navigation: DVL velocity lost, position propagated on the last one".into()
        }
        Change::DvlBack { after } => format!("Navigation: DVL velocity back after {after:.0} s"),
        Change::PositionLost { sigma, threshold } => format!(
            "Navigation: position lost, 1-sigma {:.2} m over FS_EKF_THRESH {threshold:.2} m",
            sigma.min(9999.0)
        ),
        Change::PositionBack { sigma } => {
            format!("Navigation: position good again, 1-sigma {sigma:.2} m")
        }
        Change::DepthLost(why) => format!("Depth sensor error: {}, depth not held", why.text()),
        Change::DepthBack { after } => format!("Navigation: depth back after {after:.0} s"),
    }
}

pub(super) fn kind_name(k: Kind) -> &'static str {
    match k {
        Kind::Imu => "imu",
        Kind::Mag => "mag",
        Kind::Pressure => "pressure",
        Kind::Dvl => "dvl",
        Kind::Fix => "fix",
    }
}
