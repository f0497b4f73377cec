//! The in-process campaign of issue 12 under realistic sensing (binary `sensing`):
//! plant → plant-sim's sensor models → `navigation::Navigator` → `control::ControlLoop`
//! stepping on the fused estimate at the IMU tick → thrust back to the plant.
//!
//! * [`chain`]: the sensors and the navigator of one run;
//! * [`run`]: one closed-loop run, ideal or realistic, and its figures from truth;
//! * [`calibrate`]: the tuning-seed calibration (navigator, rule constant);
//! * [`rule`]: the FAESO's fuzzy error range scaled to the noise of the fused estimate;
//! * [`studies`]: station keeping, Section 5.1, Scenarios 1-3, the fault detector;
//! * [`report`]: the tables.
//!
//! Every run is seeded and deterministic; `docs/sensing-campaign.md` has the figures.

pub mod calibrate;
pub mod chain;
pub mod report;
pub mod rule;
pub mod run;
pub mod studies;

pub use chain::{Chain, ChainStats, Spike};
pub use run::{Figures, Sensing, Settle, Setup, run};
