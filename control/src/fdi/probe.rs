//! The null-space probe: a small sinusoidal thrust pattern that the effectiveness
//! matrix maps to no wrench at all.
//!
//! Six thrusters on four degrees of freedom leave a two-dimensional null space: thrust
//! patterns `v` with `B v = 0`. Added to the allocation they do not move a healthy
//! vehicle, and make a fault of thruster `k` show as the wrench `(e_k - 1) v_k B_k`,
//! whatever the thruster was carrying; the two vertical thrusters, whose columns are
//! the same, get opposite signals, so their faults differ.
//!
//! The pattern is `p(t) = a v1 sin wt + a v2 cos wt`, with `v1`, `v2` two orthogonal
//! directions of the null space of `B` among the probed thrusters (from the columns of
//! its orthogonal projector `P`), each scaled to a largest element of 1, and `a` such
//! that the largest thruster's peak is the amplitude. Units: N, Hz, s.

use std::f64::consts::TAU;

use model::{Effectiveness, Matrix4, THRUSTERS, Vector6};

/// The probe of one set of thrusters.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Probe {
    /// The thrust pattern multiplied by `sin wt` (N per thruster).
    sin_pattern: Vector6,
    /// The thrust pattern multiplied by `cos wt` (N per thruster).
    cos_pattern: Vector6,
    /// The probe's angular frequency `w` (rad/s).
    angular_frequency: f64,
}

impl Probe {
    /// The probe for the nominal matrix `b` over the thrusters with `probed[k] > 0`
    /// (the others get nothing), peak `amplitude` (N) at `frequency` (Hz). No null
    /// space among them (or `amplitude` 0): no probe.
    pub fn new(b: &Effectiveness, probed: &Vector6, amplitude: f64, frequency: f64) -> Self {
        let off = Probe {
            sin_pattern: Vector6::zeros(),
            cos_pattern: Vector6::zeros(),
            angular_frequency: TAU * frequency,
        };
        if amplitude <= 0.0 {
            return off;
        }
        // The nominal columns, not the believed `B diag(e)`: the probe is then absent
        // from the wrench the observers are told (`B f`), so it cannot pass for the
        // test's model-error term. The Gram matrix is singular when the probed
        // thrusters do not span every axis: its pseudo-inverse still gives `P`.
        let be = Effectiveness::from_fn(|r, c| if probed[c] > 0.0 { b[(r, c)] } else { 0.0 });
        let gram: Matrix4 = be * be.transpose();
        let Ok(inv) = gram.pseudo_inverse(1e-9 * gram.norm().max(1e-300)) else {
            return off;
        };
        // P = D - Be^T (Be Be^T)^+ Be, D = the probed thrusters.
        let mut p = -(be.transpose() * inv * be);
        for k in 0..THRUSTERS {
            p[(k, k)] += if probed[k] > 0.0 { 1.0 } else { 0.0 };
        }
        // An orthonormal basis of the null space from P's columns, the largest first
        // (Gram-Schmidt); the first two directions carry the probe, in quadrature.
        let mut order: [usize; THRUSTERS] = std::array::from_fn(|k| k);
        order.sort_by(|&i, &j| p.column(j).norm().total_cmp(&p.column(i).norm()));
        let mut basis = [Vector6::zeros(); 2];
        let mut found = 0;
        for &k in &order {
            if found == basis.len() {
                break;
            }
            let mut v: Vector6 = p.column(k).into();
            for q in &basis[..found] {
                v -= q * q.dot(&v);
            }
            if v.norm() > 1e-6 {
                basis[found] = v / v.norm();
                found += 1;
            }
        }
        if found == 0 {
            return off;
        }
        let unit = |v: &Vector6| {
            let m = v.amax();
            if m > 0.0 { v / m } else { *v }
        };
        let (sin, cos) = (unit(&basis[0]), unit(&basis[1]));
        let peak = (0..THRUSTERS)
            .map(|k| sin[k].hypot(cos[k]))
            .fold(0.0, f64::max);
        Probe {
            sin_pattern: sin * (amplitude / peak),
            cos_pattern: cos * (amplitude / peak),
            angular_frequency: TAU * frequency,
        }
    }

    /// The probe thrusts at time `t` (s), N.
    #[inline]
    pub fn at(&self, t: f64) -> Vector6 {
        let (s, c) = (self.angular_frequency * t).sin_cos();
        self.sin_pattern * s + self.cos_pattern * c
    }

    /// Peak thrust of thruster `k` (N).
    pub fn peak(&self, k: usize) -> f64 {
        self.sin_pattern[k].hypot(self.cos_pattern[k])
    }

    /// Whether the probe does anything.
    pub fn is_active(&self) -> bool {
        self.sin_pattern != Vector6::zeros() || self.cos_pattern != Vector6::zeros()
    }
}

impl super::Detector {
    /// Changes the probe's peak thrust per thruster (N, 0 = off).
    pub fn set_probe_amplitude(&mut self, amplitude: f64) {
        self.config.probe_amplitude = amplitude.max(0.0);
        self.update_probe();
    }

    /// The probe drives the thrusters believed healthy, and a group whose loss is still
    /// shared (for the share test); not a thruster with a belief of its own: a belief a
    /// little off would make the probe leak a wrench that the controller fights, which
    /// then passes for further changes.
    pub(super) fn update_probe(&mut self) {
        let probed = Vector6::from_fn(|k, _| {
            let e = self.belief[k];
            if e >= 1.0 || self.unresolved(k) {
                1.0
            } else {
                0.0
            }
        });
        self.probe = Probe::new(
            &self.effectiveness_matrix,
            &probed,
            self.config.probe_amplitude,
            self.config.probe_frequency,
        );
    }

    /// The probe thrusts to add to the allocation at time `t` (s), N: in the null
    /// space of the probed thrusters' columns (no wrench while they are healthy).
    #[inline]
    pub fn probe(&self, t: f64) -> Vector6 {
        self.probe.at(t)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn frame(name: &str) -> model::Frame {
        let path = format!(
            "{}/../config/frames/{name}.toml",
            env!("CARGO_MANIFEST_DIR")
        );
        model::config::load_toml::<model::FrameConfig>(std::path::Path::new(&path))
            .expect("frame file")
            .validate()
            .expect("valid frame")
    }

    #[test]
    fn the_probe_makes_no_wrench_and_reaches_every_thruster() {
        for name in ["paper", "vectored6"] {
            let b = frame(name).effectiveness;
            let p = Probe::new(&b, &Vector6::repeat(1.0), 2.0, 4.0);
            for i in 0..50 {
                let f = p.at(i as f64 * 0.0137);
                assert!((b * f).norm() < 1e-9, "{name}: wrench {}", (b * f).norm());
            }
            let peaks: Vec<f64> = (0..THRUSTERS).map(|k| p.peak(k)).collect();
            assert!((peaks.iter().cloned().fold(0.0, f64::max) - 2.0).abs() < 1e-12);
            assert!(peaks.iter().all(|&x| x > 0.5), "{name}: {peaks:?}");
            // The vertical pair gets opposite signals: their faults differ.
            let f = p.at(0.1);
            assert!((f[4] + f[5]).abs() < 1e-9 && f[4].abs() > 0.0);
        }
    }

    #[test]
    fn only_the_probed_thrusters_are_driven() {
        let b = frame("vectored6").effectiveness;
        let mut probed = Vector6::repeat(1.0);
        probed[2] = 0.0;
        let p = Probe::new(&b, &probed, 3.0, 4.0);
        assert!(p.is_active());
        assert_eq!(p.peak(2), 0.0);
        assert!((b * p.at(0.3)).norm() < 1e-9);
        // Neither vertical thruster probed: the horizontal ones still are.
        let mut v = Vector6::repeat(1.0);
        v[4] = 0.0;
        v[5] = 0.0;
        let p = Probe::new(&b, &v, 3.0, 4.0);
        assert!(p.is_active() && p.peak(4) == 0.0 && p.peak(5) == 0.0);
        assert!((b * p.at(0.2)).norm() < 1e-9);
        // Three horizontal thrusters for surge, sway and yaw, no vertical: no freedom.
        probed[4] = 0.0;
        probed[5] = 0.0;
        assert!(!Probe::new(&b, &probed, 3.0, 4.0).is_active());
        assert!(!Probe::new(&b, &Vector6::repeat(1.0), 0.0, 4.0).is_active());
    }
}
