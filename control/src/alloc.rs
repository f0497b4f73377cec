//! Thruster allocation: body wrench `[X, Y, Z, N]` to six thrusts.
//!
//! The geometry (effectiveness matrix `B`) comes from the frame file (`model::Frame`);
//! this module only holds the algorithm, as PX4's control_allocator does.
//!
//! Algorithm: weighted pseudo-inverse `f = W^-1 B^T (B W^-1 B^T)^-1 tau`, `W^-1` 1 for
//! every thruster in use and 0 for one switched off (the minimum-norm thrusts over the
//! thrusters left), with saturation handled by redistribution (the "redistributed
//! pseudo-inverse"): thrusters that exceed a limit are clamped and frozen, the rest of
//! the wrench is allocated again over the free thrusters, until none exceeds or none
//! is left. The wrench actually achieved, `B f`, is returned so the controller and
//! observer know what was applied. A small Tikhonov term keeps the solve defined when
//! the free thrusters do not span every axis (e.g. both vertical thrusters saturated):
//! that axis then gets what the frozen thrusters give, and the others are still
//! allocated.
//!
//! When the thrusters cannot give the whole wrench, redistribution alone loses it
//! wherever the clamps happen to fall: in a turn while translating, the path goes as
//! readily as the heading. [`Mode::Prioritized`] (the default) gives it up in a fixed
//! order instead, as PX4's desaturation gives up yaw first: depth `Z` first, then the
//! horizontal force `[X, Y]` scaled as a whole (its direction kept, so the vehicle does
//! not leave its line sideways), then the yaw moment `N`. Each level gets the largest
//! share `s` in [0, 1] of its demand that the allocation can still meet exactly with
//! the levels before it (a bisection over the redistributed allocation); a wrench that
//! can be met whole is allocated exactly as [`Mode::Redistributed`] does, so a frame
//! that never saturates (the paper's) flies the same either way.

use model::{DOF, Effectiveness, Frame, Matrix4, THRUSTERS, Vector4, Vector6};

/// Result of one allocation.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Allocation {
    /// Thrust per thruster (N), within limits.
    pub thrust: Vector6,
    /// Body wrench achieved, `B f` (N, N m).
    pub achieved: Vector4,
    /// Bit k set when thruster k was at a limit, or would have been under the whole
    /// wrench asked for (a share bounded by it leaves it just inside).
    pub saturated: u8,
}

/// How a wrench the thrusters cannot give is cut down (`prioritized` or
/// `redistributed` in configuration files).
#[derive(Debug, Clone, Copy, Default, PartialEq, Eq, serde::Deserialize)]
#[serde(rename_all = "lowercase")]
pub enum Mode {
    /// Redistribution only: what cannot be given is lost where the clamps fall.
    Redistributed,
    /// Axis priorities: depth, then the horizontal force (direction kept), then yaw.
    #[default]
    Prioritized,
}

impl Mode {
    /// The name in configuration files.
    pub fn name(self) -> &'static str {
        match self {
            Mode::Redistributed => "redistributed",
            Mode::Prioritized => "prioritized",
        }
    }
}

impl std::str::FromStr for Mode {
    type Err = String;
    fn from_str(s: &str) -> Result<Self, String> {
        match s {
            "redistributed" => Ok(Mode::Redistributed),
            "prioritized" => Ok(Mode::Prioritized),
            _ => Err(format!(
                "allocation {s:?}: expected prioritized or redistributed"
            )),
        }
    }
}

/// Bisection steps of a priority level's share: its demand is met to 2^-10 (0.1 %).
const SHARE_STEPS: usize = 10;

/// Weighted pseudo-inverse allocator with saturation redistribution.
#[derive(Debug, Clone)]
pub struct Allocator {
    /// The frame's effectiveness matrix `B`: body wrench (N, N, N, N m) per N of each
    /// thruster's thrust.
    nominal: Effectiveness,
    /// The matrix in use, `B diag(e)` (N, N, N, N m per N).
    matrix: Effectiveness,
    /// The effectiveness assumed for each thruster, `e` (0..1).
    scale: Vector6,
    /// The inverse weight `W^-1` of each thruster: 1 for a thruster in use, 0 for one
    /// switched off (effectiveness 0), which is then never commanded.
    inverse_weight: Vector6,
    /// Each thruster's largest reverse thrust, negative (N).
    min_thrust: Vector6,
    /// Each thruster's largest forward thrust (N).
    max_thrust: Vector6,
    /// What is given up first when the thrusters cannot give everything.
    mode: Mode,
}

impl Allocator {
    /// An allocator for `frame`, every thruster healthy and weighted equally.
    pub fn new(frame: &Frame) -> Self {
        Allocator {
            nominal: frame.effectiveness,
            matrix: frame.effectiveness,
            scale: Vector6::repeat(1.0),
            inverse_weight: Vector6::repeat(1.0),
            min_thrust: -frame.max_reverse,
            max_thrust: frame.max_forward,
            mode: Mode::default(),
        }
    }

    /// Chooses how a wrench beyond the thrusters is cut down.
    pub fn set_mode(&mut self, mode: Mode) {
        self.mode = mode;
    }

    /// How a wrench beyond the thrusters is cut down.
    pub fn mode(&self) -> Mode {
        self.mode
    }

    /// Allocates with thruster `k` delivering `e[k]` of its thrust (0..1, from fault
    /// estimation): the effectiveness matrix becomes `B diag(e)`, the achieved wrench
    /// is reported with it, and a thruster at 0 is left out (commanded 0).
    pub fn set_effectiveness(&mut self, e: &Vector6) {
        self.scale = e.map(|x| x.clamp(0.0, 1.0));
        self.matrix = Effectiveness::from_fn(|r, c| self.nominal[(r, c)] * self.scale[c]);
        self.inverse_weight = self.scale.map(|x| if x > 0.0 { 1.0 } else { 0.0 });
    }

    /// The effectiveness in use.
    pub fn effectiveness_scale(&self) -> &Vector6 {
        &self.scale
    }

    /// The effectiveness matrix in use (`B diag(e)`).
    pub fn effectiveness(&self) -> &Effectiveness {
        &self.matrix
    }

    /// Adds the thrust pattern `extra` (N, the fault detector's null-space probe) to
    /// `a`, scaled down as a whole (its direction kept) as far as needed to keep every
    /// thruster within its limits; the achieved wrench is recomputed.
    #[inline]
    pub fn add_within_limits(&self, a: &Allocation, extra: &Vector6) -> Allocation {
        let mut s = 1.0f64;
        for k in 0..THRUSTERS {
            let (f, p) = (a.thrust[k], extra[k]);
            if p > 0.0 {
                s = s.min(((self.max_thrust[k] - f) / p).max(0.0));
            } else if p < 0.0 {
                s = s.min(((f - self.min_thrust[k]) / -p).max(0.0));
            }
        }
        if s <= 0.0 {
            return *a;
        }
        let thrust = (a.thrust + extra * s)
            .zip_map(&self.min_thrust, f64::max)
            .zip_map(&self.max_thrust, f64::min);
        Allocation {
            thrust,
            achieved: self.matrix * thrust,
            saturated: a.saturated,
        }
    }

    /// Allocates the body wrench `tau` (N, N m): exactly when the thrusters can give
    /// it, else cut down by the [`Mode`].
    #[inline]
    pub fn allocate(&self, tau: &Vector4) -> Allocation {
        let whole = self.redistribute(tau);
        if self.mode == Mode::Redistributed || meets(&whole, tau) {
            return whole;
        }
        let levels = [
            Vector4::new(0.0, 0.0, tau[2], 0.0),
            Vector4::new(tau[0], tau[1], 0.0, 0.0),
            Vector4::new(0.0, 0.0, 0.0, tau[3]),
        ];
        let mut given = Vector4::zeros();
        let mut best = self.redistribute(&given);
        for level in &levels {
            if level.iter().all(|v| *v == 0.0) {
                continue;
            }
            let full = self.redistribute(&(given + level));
            if meets(&full, &(given + level)) {
                given += level;
                best = full;
                continue;
            }
            // Redistribution often finds the largest share itself (one axis, or a
            // force whose clamps keep its direction): take it when it keeps what the
            // levels before gave and gives this level a share of its own demand.
            if let Some(share) = share_of(&full.achieved, &given, level) {
                given += level * share;
                best = full;
                continue;
            }
            // Otherwise the largest share still met exactly, by bisection (share 0 is:
            // it is what the levels before gave).
            let (mut lo, mut hi) = (0.0, 1.0);
            for _ in 0..SHARE_STEPS {
                let mid = 0.5 * (lo + hi);
                let want = given + level * mid;
                let a = self.redistribute(&want);
                if meets(&a, &want) {
                    (lo, best) = (mid, a);
                } else {
                    hi = mid;
                }
            }
            given += level * lo;
        }
        // Saturation is reported as the whole wrench's allocation saw it: a thruster
        // that bounds the share is at its limit, or the demand would put it there.
        Allocation {
            saturated: best.saturated | whole.saturated,
            ..best
        }
    }

    /// The redistributed pseudo-inverse: clamp, freeze, allocate the rest again.
    #[inline]
    fn redistribute(&self, tau: &Vector4) -> Allocation {
        let mut free = self.inverse_weight;
        let mut fixed = Vector6::zeros();
        let mut f = Vector6::zeros();
        for _ in 0..THRUSTERS {
            let residual = tau - self.matrix * fixed;
            // B W_free^-1 B^T, with frozen thrusters weighted zero.
            let bw = Effectiveness::from_fn(|r, c| self.matrix[(r, c)] * free[c]);
            let mut a: Matrix4 = bw * self.matrix.transpose();
            let reg = 1e-12 * a.trace().max(1e-300);
            for i in 0..DOF {
                a[(i, i)] += reg;
            }
            let lambda = match a.cholesky() {
                Some(ch) => ch.solve(&residual),
                None => Vector4::zeros(),
            };
            f = fixed + bw.transpose() * lambda;
            let mut clamped_any = false;
            for k in 0..THRUSTERS {
                if free[k] > 0.0 && (f[k] > self.max_thrust[k] || f[k] < self.min_thrust[k]) {
                    fixed[k] = f[k].clamp(self.min_thrust[k], self.max_thrust[k]);
                    free[k] = 0.0;
                    clamped_any = true;
                }
            }
            if !clamped_any || free.iter().all(|&x| x == 0.0) {
                break;
            }
        }
        let mut saturated = 0u8;
        for k in 0..THRUSTERS {
            f[k] = f[k].clamp(self.min_thrust[k], self.max_thrust[k]);
            if f[k] >= self.max_thrust[k] || f[k] <= self.min_thrust[k] {
                saturated |= 1 << k;
            }
        }
        Allocation {
            thrust: f,
            achieved: self.matrix * f,
            saturated,
        }
    }
}

/// The share `s` in [0, 1] of `level` that `achieved` gives on top of `given`, when
/// `achieved` is exactly `given + s level`; None otherwise.
#[inline]
fn share_of(achieved: &Vector4, given: &Vector4, level: &Vector4) -> Option<f64> {
    let extra = achieved - given;
    let share = extra.dot(level) / level.norm_squared();
    let tol = 1e-6 * (1.0 + given.amax() + level.amax());
    ((0.0..=1.0).contains(&share) && (extra - level * share).amax() <= tol).then_some(share)
}

impl Allocator {
    /// The largest force (N, N m) on each body axis alone that the allocation gives in
    /// full, under the effectiveness in use: per axis the smaller of the positive and
    /// the negative direction, found by bisection (40 halvings from the sum of every
    /// thruster's limit: to 1e-12 of it). Not for the control step: 320 allocations.
    pub fn pure_axis_capability(&self) -> Vector4 {
        let bound = self.max_thrust.sum().max(-self.min_thrust.sum()) * self.nominal.amax();
        Vector4::from_fn(|i, _| {
            let mut side = [0.0f64; 2];
            for (s, sign) in side.iter_mut().zip([1.0, -1.0]) {
                let (mut lo, mut hi) = (0.0, bound);
                for _ in 0..40 {
                    let mid = 0.5 * (lo + hi);
                    let mut tau = Vector4::zeros();
                    tau[i] = sign * mid;
                    if meets(&self.allocate(&tau), &tau) {
                        lo = mid;
                    } else {
                        hi = mid;
                    }
                }
                *s = lo;
            }
            side[0].min(side[1])
        })
    }
}

/// Whether `a` achieves `tau` (to 1e-6 of its size, plus 1 uN).
#[inline]
fn meets(a: &Allocation, tau: &Vector4) -> bool {
    let tol = 1e-6 * (1.0 + tau.amax());
    (a.achieved - tau).amax() <= tol
}
