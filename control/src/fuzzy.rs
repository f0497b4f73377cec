//! The fuzzy scheduler of eq (14) and (22), with exact centroid defuzzification.
//!
//! Five triangular sets VS, S, N, L, VL equally spaced over the input range and over
//! the output range, the outer two centred on the range ends (their membership is 1
//! there, as the paper asks), rules VS->VS ... VL->VL, Mamdani inference: each rule
//! clips its output set at the degree of its input set (min), the clipped sets are
//! joined by max, and the output is the centroid of the joined shape over
//! `[out_min, out_max]` (the integration bounds of eq 14).
//!
//! Because the sets are equally spaced triangles, at most two adjacent rules fire,
//! with degrees `1 - t` and `t`, and the centroid has a closed form (derived in
//! [`centroid`]): no numeric grid, a few dozen flops. A consequence of centroid
//! defuzzification with sets cut at the range ends is that the output never quite
//! reaches the ends: it spans `[out_min + w/12, out_max - w/12]` for a range of width
//! w (the centroid of the half triangle alone).

use model::{Error, Problems};

/// Number of fuzzy sets per variable.
pub const SETS: usize = 5;

/// A validated single-input single-output fuzzy scheduler.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct FuzzyScheduler {
    in_min: f64,
    in_max: f64,
    out_min: f64,
    out_max: f64,
}

impl FuzzyScheduler {
    /// A scheduler from `[in_min, in_max]` to `[out_min, out_max]`; `field` names the
    /// configuration entry in errors.
    pub fn new(input: [f64; 2], output: [f64; 2], field: &str) -> Result<Self, Error> {
        let mut p = Problems::new();
        for (name, r) in [("input", input), ("output", output)] {
            p.check(
                r[0].is_finite() && r[1].is_finite() && r[0] < r[1],
                format!("{field}.{name}"),
                format!("[{}, {}] must be a finite range with min < max", r[0], r[1]),
            );
        }
        p.finish(FuzzyScheduler {
            in_min: input[0],
            in_max: input[1],
            out_min: output[0],
            out_max: output[1],
        })
    }

    /// Input range.
    pub fn input(&self) -> [f64; 2] {
        [self.in_min, self.in_max]
    }

    /// Output range.
    pub fn output(&self) -> [f64; 2] {
        [self.out_min, self.out_max]
    }

    /// Firing degrees of the five input sets for `x` (saturated to the input range;
    /// NaN reads as the lower end).
    pub fn degrees(&self, x: f64) -> [f64; SETS] {
        let (j, t) = self.locate(x);
        let mut d = [0.0; SETS];
        d[j] = 1.0 - t;
        d[j + 1] += t;
        d
    }

    /// Index `j` of the left firing set and the degree `t` of set `j + 1`.
    #[inline]
    fn locate(&self, x: f64) -> (usize, f64) {
        let x = if x.is_nan() { self.in_min } else { x };
        let p = ((x - self.in_min) / (self.in_max - self.in_min)).clamp(0.0, 1.0) * 4.0;
        let j = (p.floor() as usize).min(SETS - 2);
        (j, p - j as f64)
    }

    /// The scheduled output for input `x`.
    #[inline]
    pub fn eval(&self, x: f64) -> f64 {
        let (j, t) = self.locate(x);
        let u = centroid(j, 1.0 - t, t);
        self.out_min + u * (self.out_max - self.out_min) / 4.0
    }
}

/// Centroid, on the normalized output axis `[0, 4]` (set k centred at k, half-width 1),
/// of set `j` clipped at `a` joined by max with set `j + 1` clipped at `b`.
///
/// With `q = 1 - level`:
/// * interior set clipped at `a`: area `2a - a^2`, symmetric about its centre;
/// * set 0 or 4 (half triangle inside the range): area `(2a - a^2) / 2`, first moment
///   about its centre `(1 - q^3) / 6` towards the inside;
/// * overlap of the two on `[j, j+1]`: the triangle `min(T_j, T_j+1)` (height 1/2, base
///   1) clipped at `m = min(a, b)`, area `m (1 - m)`, symmetric about `j + 1/2`.
///
/// The joined area is the sum of the two minus the overlap, likewise the moment.
#[inline]
pub fn centroid(j: usize, a: f64, b: f64) -> f64 {
    let set = |k: usize, level: f64| -> (f64, f64) {
        let area = 2.0 * level - level * level;
        let c = k as f64;
        if k == 0 || k == SETS - 1 {
            let q = 1.0 - level;
            let inward = (1.0 - q * q * q) / 6.0;
            let moment = if k == 0 {
                inward
            } else {
                c * 0.5 * area - inward
            };
            (0.5 * area, moment)
        } else {
            (area, c * area)
        }
    };
    let (a1, m1) = set(j, a);
    let (a2, m2) = set(j + 1, b);
    let m = a.min(b);
    let ao = m * (1.0 - m);
    let mo = (j as f64 + 0.5) * ao;
    (m1 + m2 - mo) / (a1 + a2 - ao)
}

#[cfg(test)]
mod tests {
    use super::*;

    /// Membership of normalized output set k at u, cut to [0, 4].
    fn tri(k: usize, u: f64) -> f64 {
        (1.0 - (u - k as f64).abs()).max(0.0)
    }

    /// Centroid by brute-force numeric integration on a fine grid.
    fn numeric(s: &FuzzyScheduler, x: f64) -> f64 {
        let d = s.degrees(x);
        let n = 400_000;
        let (mut num, mut den) = (0.0, 0.0);
        for i in 0..n {
            let u = 4.0 * (i as f64 + 0.5) / n as f64;
            let mu = (0..SETS).map(|k| tri(k, u).min(d[k])).fold(0.0, f64::max);
            num += u * mu;
            den += mu;
        }
        let u = num / den;
        s.out_min + u * (s.out_max - s.out_min) / 4.0
    }

    #[test]
    fn closed_form_centroid_matches_a_fine_numeric_integral() {
        let s = FuzzyScheduler::new([0.0, 2e-3], [5.0, 25.0], "t").unwrap();
        for i in 0..=40 {
            let x = 2e-3 * i as f64 / 40.0 + 1.3e-6 * (i % 3) as f64;
            let (exact, approx) = (s.eval(x), numeric(&s, x));
            assert!(
                (exact - approx).abs() < 1e-6,
                "x = {x}: {exact} vs {approx}"
            );
        }
    }

    #[test]
    fn hand_computed_values() {
        let s = FuzzyScheduler::new([0.0, 1.0], [0.0, 4.0], "t").unwrap();
        // Only VS fires at degree 1: centroid of the half triangle on [0, 1] is 1/3.
        assert!((s.eval(0.0) - 1.0 / 3.0).abs() < 1e-15);
        assert!((s.eval(-5.0) - 1.0 / 3.0).abs() < 1e-15, "input saturates");
        assert!((s.eval(f64::NAN) - 1.0 / 3.0).abs() < 1e-15);
        assert!((s.eval(1.0) - (4.0 - 1.0 / 3.0)).abs() < 1e-15);
        assert!((s.eval(7.0) - (4.0 - 1.0 / 3.0)).abs() < 1e-15);
        // Only N fires: the full triangle is centred on 2.
        assert!((s.eval(0.5) - 2.0).abs() < 1e-15);
        // S and N at 1/2 each: two triangles clipped at 1/2, symmetric about 1.5.
        assert!((s.eval(0.375) - 1.5).abs() < 1e-15);
        // S at 3/4, N at 1/4 (input 0.3125): areas 15/16 and 7/16 minus the overlap
        // 3/16 about 1.5: (15/16 + 2 * 7/16 - 1.5 * 3/16) / (19/16) = 24.5 / 19.
        assert!((s.eval(0.3125) - 24.5 / 19.0).abs() < 1e-14);
    }

    #[test]
    fn output_is_monotone_and_within_range() {
        let s = FuzzyScheduler::new([0.02, 0.1], [10.0, 100.0], "t").unwrap();
        let mut prev = f64::NEG_INFINITY;
        for i in 0..=1000 {
            let y = s.eval(0.02 + 0.08 * i as f64 / 1000.0);
            assert!(y >= prev - 1e-12 && (10.0..=100.0).contains(&y));
            prev = y;
        }
    }

    #[test]
    fn bad_ranges_are_refused() {
        let e = FuzzyScheduler::new([1.0, 0.0], [0.0, f64::NAN], "law.filter")
            .unwrap_err()
            .to_string();
        assert!(
            e.contains("law.filter.input") && e.contains("law.filter.output"),
            "{e}"
        );
    }
}
