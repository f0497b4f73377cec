//! The 4-DOF AUV model of the paper (Sensors 2020, 20(24), 7084, Section 2, eq 1-9).
//!
//! This crate is the single place where the vehicle equations live. The plant
//! (`plant-sim`) instantiates it with the *true* parameters, the controllers in
//! `autopilot` with the *nominal* ones. Everything is SI: m, rad, s, kg, N, N m.
//!
//! Frames: the earth frame is North-East-Down (z positive down = depth), the
//! body frame is forward-starboard-down. `eta = [x, y, z, psi]` is the earth-frame
//! pose, `nu = [u, v, w, r]` the body-frame velocity.

pub mod config;
pub mod embedded;
pub mod frame;
pub mod integrate;
pub mod kinematics;
pub mod vehicle;

pub use config::{Error, Problem, Problems, load_toml};
pub use frame::{Frame, FrameConfig, ThrusterConfig, ThrusterCurve};
pub use integrate::{State, rk4_step};
pub use kinematics::{body_to_earth, earth_to_body, rotation, rotation_dot, wrap_angle};
pub use vehicle::{Vehicle, VehicleConfig};

/// Number of degrees of freedom of the model: x, y, z, psi.
pub const DOF: usize = 4;
/// Number of thrusters of every frame this project supports.
pub const THRUSTERS: usize = 6;

/// A 4-vector over the DOFs (x, y, z, psi) or (u, v, w, r) or (X, Y, Z, N).
pub type Vector4 = nalgebra::Vector4<f64>;
/// A 4x4 matrix over the DOFs.
pub type Matrix4 = nalgebra::Matrix4<f64>;
/// One value per thruster.
pub type Vector6 = nalgebra::SVector<f64, THRUSTERS>;
/// Thruster effectiveness: body wrench [X, Y, Z, N] per unit thrust of each thruster.
pub type Effectiveness = nalgebra::SMatrix<f64, DOF, THRUSTERS>;

/// Names of the four channels, in order.
pub const CHANNELS: [&str; DOF] = ["x", "y", "z", "psi"];
