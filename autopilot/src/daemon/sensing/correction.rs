//! What the loop takes from the navigator beside the pose.
//!
//! * The corrections its fusions made (`navigation::Navigator::take_correction`): each
//!   fix, DVL velocity and pressure the navigator fuses moves its estimate now by a
//!   step that is a correction of the estimate's past, not motion of the vehicle.
//! * The IMU's acceleration and rates at a tick, for the fault detector's inertial
//!   residual (`control::fdi::Inertial`): the fused pose's steps are not in them.

use control::fdi::Inertial;
use navigation::Correction;

use super::Sensing;

impl Sensing {
    /// The corrections fused since the last call (their sum), for
    /// [`control::ControlLoop::correct`] before the next tick is flown.
    pub fn take_correction(&mut self) -> Option<Correction> {
        self.navigator.take_correction()
    }

    /// The IMU acceleration (earth frame) and the navigator's rates of the last tick
    /// flown ([`Tick::Fly`](super::Tick::Fly)), from the estimate it was flown on, for
    /// [`control::ControlLoop::sense`] before it is flown; `None` before the first.
    pub fn inertial(&self) -> Option<Inertial> {
        self.flown_inertial
    }
}
