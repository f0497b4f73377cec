//! The autopilot daemon: MAVLink 2 to ground stations and to the plant, modes, arming,
//! setpoints, parameters, telemetry and failsafes around the control core.
//!
//! * [`io`], [`commands`]: the daemon's own vocabulary (measurements, actuations,
//!   ground-station inputs and commands, outputs), without MAVLink;
//! * [`core`]: the [`Autopilot`], pure (time as arguments, outputs polled, only the
//!   vocabulary in and out): a router over sub-states that own their fields and keep
//!   their invariants, and do not know the `Autopilot`:
//!   * [`navigation`]: the control loop, the measurement gate, the measurement times,
//!     the convergence check, the last outputs;
//!   * [`targets`]: the reference shaper, the setpoint stream, the sticks; [`pilot`]:
//!     the sticks moving the hold modes' targets at bounded rates;
//!   * [`failsafe`]: armed, EMERGENCY, the plant-link and GCS-heartbeat failsafes;
//!   * [`mission_state`]: the mission protocol, the executor, the origin;
//!   * [`rtl`]: the return of mode RTL, apart from the mission;
//!   * [`outbox`]: the output queue and the STATUSTEXT budget;
//!   * [`service_state`]: home, the clocks and the battery (its failsafe is
//!     [`battery`]'s);
//!   * [`sensing`]: the navigation front end (`navigation::Navigator`) on the plant's
//!     sensor suite, and which pose the loop flies on (the ideal ODOMETRY or the fused
//!     estimate); its readings as decoded (`sensing::input`) and its reports;
//! * [`step`], [`gcs`], [`setpoints`], [`missions`], [`streams`], [`integrity`],
//!   [`faults`], [`services`]: the [`Autopilot`]'s `impl` blocks, the handlers that
//!   route one input through the sub-states; [`denial`]: why a request is refused; [`setpoint_check`]:
//!   a setpoint against the limits; [`setpoint_input`]: the setpoints as received;
//! * [`wire`]: every conversion between MAVLink messages and the vocabulary;
//! * [`telemetry`], [`params`], [`limits`], [`modes`], [`stats`], [`config`],
//!   [`validation`], [`embedded`] (the default configuration, built in): the parts;
//! * [`run`], [`links`], [`plant`], [`persist`], [`tlog`]: the I/O edge (tokio, sockets,
//!   frames, files, the telemetry log, the loop's timing); [`realtime`]: the control
//!   thread's clock when not in lockstep (absolute deadlines, `SCHED_FIFO`, `mlockall`).
//!   [`link_guard`] signs and checks each link's frames by [`signing`]'s rules (pure);
//!   [`signing_store`] keeps the key and the timestamps.

pub mod battery;
pub mod commands;
pub mod config;
pub mod core;
pub mod denial;
pub mod embedded;
pub mod failsafe;
pub mod faults;
pub mod gcs;
pub mod integrity;
pub mod io;
pub mod limits;
pub mod link_bind;
pub mod link_guard;
pub mod link_spec;
pub mod links;
pub mod mission_state;
pub mod missions;
pub mod modes;
pub mod navigation;
pub mod outbox;
pub mod owner;
pub mod ownership;
pub mod param_store;
pub mod parameters;
pub mod params;
pub mod persist;
pub mod pilot;
pub mod plant;
pub mod realtime;
pub mod rtl;
pub mod run;
pub mod sensing;
pub mod service_state;
pub mod services;
pub mod setpoint_check;
pub mod setpoint_input;
pub mod setpoints;
pub mod signing;
pub mod signing_store;
pub mod stats;
pub mod step;
pub mod streams;
pub mod targets;
pub mod telemetry;
pub mod tlog;
pub mod validation;
pub mod wire;

pub use config::{AutopilotConfig, DaemonConfig};
pub use core::Autopilot;
