//! Detachment-limited stream-power incision, implicit along the stack (Braun & Willett 2013).
//!
//! Every node that is not an outlet obeys
//!
//! ```text
//!   dh/dt = U - K A^m S^n,    S = (h - h_r) / d
//! ```
//!
//! with `U` the uplift rate (m/yr), `K` the erodibility in m^(1-2m)/yr (S is dimensionless,
//! so `K A^m S^n` is a rate in m/yr for any n), `A` the drainage area (m^2), `h_r` the
//! height of the node's receiver and `d` the distance to it (m). One step of `dt` years first adds `U dt` to the node, then
//! solves the backward-Euler equation
//!
//! ```text
//!   h' = h* - F (h' - h_r')^n,   F = K dt A^m / d^n,   h* = h + U dt,
//! ```
//!
//! where `h_r'` is the receiver's height at the end of the step. Visiting the nodes in stack
//! order (every receiver before its donors) makes `h_r'` known when node `i` is solved, so the
//! implicit system is solved exactly in one pass:
//!
//! * n = 1: `h' = (h* + F h_r') / (1 + F)`;
//! * n != 1: Newton's method on the drop `x = h' - h_r'`, `g(x) = x + F x^n - (h* - h_r') = 0`,
//!   started at `x = h* - h_r'`, stopped when `|g| <= tolerance` (metres). For n > 1 `g` is
//!   convex and the iterates fall monotonically onto the root; for n < 1, where a Newton step
//!   can overshoot, a step that leaves the bracket `(lo, hi)` of the root is replaced by a
//!   bisection, so the iteration always converges.
//!
//! The new height lies between `h_r'` and `h*`: no step, however long, can make a node
//! overshoot its receiver, which is why the scheme is unconditionally stable (it is not
//! implicit in `A`, which is held at its value at the start of the step).
//!
//! # Conventions (those of fastscapelib's `SPLEroder`, with uplift added before the solve)
//!
//! * **Outlets are fixed**: a node that is its own receiver (base level, or a pit left by the
//!   router) is neither uplifted nor eroded.
//! * **Lakes**: a node whose uplifted height `h*` is not above its receiver's new height
//!   `h_r'` (it lies in a depression the router drains across) is only uplifted, not eroded.
//! * **Uphill routes**: a node whose receiver's uplifted height is above its own (the spill
//!   route out of a depression) is not eroded either.
//! * **No new depressions**: should a solve end below `h_r'` (possible only through the
//!   Newton tolerance), the node is set to `h_r'` plus the smallest positive normal number,
//!   and counted in [`StreamPowerReport::limited`].
//!
//! After a step, therefore, every node that is not in a lake and not on an uphill route is at
//! least as high as its receiver: rivers do not flow uphill.
//!
//! # Determinism
//!
//! The per-node coefficients `F` are computed in parallel (each from its own node's values
//! only); the solve runs in stack order on one thread. The result is the same bits for any
//! number of threads. Powers use the pure-Rust libm, so the bits are the same on every
//! machine (a small cache of recent powers only saves time: it returns libm's bits).
//!
//! Memory beyond the heights: one `f64` per node (the coefficients), and the one bit per node
//! that [`Routes::new`] uses while checking the stack.

use rayon::prelude::*;

use super::field::{Domain, Field};
use super::routes::Routes;
use crate::error::{CoreError, Result};

/// Nodes per parallel task of the coefficient pass.
const CHUNK: usize = 1 << 14;

/// Most Newton (or bisection) iterations per node; the tolerance stops them long before on
/// any realistic input (far from the root, Newton on n = 2 about halves the drop per
/// iteration, so a first drop 10^18 times the root takes some 60 iterations).
pub const MAX_ITERATIONS: usize = 1000;

/// The stream-power eroder's parameters.
#[derive(Debug, Clone, Copy)]
pub struct StreamPower<'a> {
    k: Field<'a>,
    m: f64,
    n: f64,
    tolerance: f64,
}

/// What one step did besides updating the heights.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
pub struct StreamPowerReport {
    /// Nodes whose erosion was limited so that they stay above their receiver (fastscapelib's
    /// `n_corr`).
    pub limited: usize,
}

impl<'a> StreamPower<'a> {
    /// Erodibility `k` (>= 0, uniform or per node; see the module documentation for its
    /// units), area exponent `m` (finite, >= 0), slope exponent `n` (finite, > 0) and the
    /// Newton tolerance in metres (finite, > 0; unused when n = 1).
    pub fn new(k: Field<'a>, m: f64, n: f64, tolerance: f64) -> Result<Self> {
        // Per-node values are matched to the node count when eroding.
        k.check_values("k", Domain::NonNegative)?;
        if !(m.is_finite() && m >= 0.0) {
            return Err(CoreError::invalid("m", "finite and >= 0", m));
        }
        if !(n.is_finite() && n > 0.0) {
            return Err(CoreError::invalid("n", "finite and > 0", n));
        }
        if !(tolerance.is_finite() && tolerance > 0.0) {
            return Err(CoreError::invalid("tolerance", "finite and > 0", tolerance));
        }
        Ok(StreamPower { k, m, n, tolerance })
    }

    /// One step of `dt` years (finite, >= 0) on `heights` (m, one per node, updated in
    /// place), with drainage area `drainage_area` (m^2, finite and >= 0, one per node) and
    /// uplift rate `uplift` (m/yr, finite, uniform or per node; ignored at outlets).
    ///
    /// Every input is checked before any height changes: on error `heights` is untouched.
    pub fn erode(
        &self,
        routes: &Routes<'_>,
        drainage_area: &[f64],
        uplift: Field<'_>,
        dt: f64,
        heights: &mut [f64],
    ) -> Result<StreamPowerReport> {
        let n_nodes = routes.len();
        if !(dt.is_finite() && dt >= 0.0) {
            return Err(CoreError::invalid("dt", "finite and >= 0", dt));
        }
        for (name, len) in [
            ("heights", heights.len()),
            ("drainage_area", drainage_area.len()),
        ] {
            if len != n_nodes {
                return Err(CoreError::Shape(format!(
                    "{name} must have one value per node of the routes ({n_nodes}), got {len}"
                )));
            }
        }
        self.k.check_len("k", n_nodes)?;
        uplift.check("uplift", n_nodes, Domain::Finite)?;
        let factor = self.coefficients(routes, drainage_area, uplift, dt, heights)?;
        Ok(self.solve(routes, &factor, uplift, dt, heights))
    }

    /// `F = K dt A^m / d^n` at every node that can erode, 0 at outlets and on uphill routes;
    /// checks the heights and areas on the way.
    fn coefficients(
        &self,
        routes: &Routes<'_>,
        area: &[f64],
        uplift: Field<'_>,
        dt: f64,
        heights: &[f64],
    ) -> Result<Vec<f64>> {
        let receivers = routes.receivers();
        let distance = routes.receiver_distance();
        let linear = self.n == 1.0;
        let mut factor = vec![0.0f64; routes.len()];
        let bad = factor
            .par_chunks_mut(CHUNK)
            .enumerate()
            .find_map_first(|(c, out)| {
                let mut area_power = PowCache::new(self.m);
                let mut distance_power = PowCache::new(self.n);
                for (k, f) in out.iter_mut().enumerate() {
                    let i = c * CHUNK + k;
                    let (h, a) = (heights[i], area[i]);
                    if !h.is_finite() {
                        return Some(CoreError::invalid(
                            "heights",
                            "finite",
                            format!("{h} at node {i}"),
                        ));
                    }
                    if !(a.is_finite() && a >= 0.0) {
                        return Some(CoreError::invalid(
                            "drainage_area",
                            "finite and >= 0",
                            format!("{a} at node {i}"),
                        ));
                    }
                    let r = receivers[i] as usize;
                    if r == i {
                        continue;
                    }
                    let raised = h + uplift.at(i) * dt;
                    let receiver = uplifted(heights, receivers, uplift, dt, r);
                    if receiver > raised {
                        // The spill route out of a depression: no incision.
                        continue;
                    }
                    let kda = self.k.at(i) * dt * area_power.pow(a);
                    *f = if linear {
                        kda / distance[i]
                    } else {
                        kda / distance_power.pow(distance[i])
                    };
                }
                None
            });
        match bad {
            Some(err) => Err(err),
            None => Ok(factor),
        }
    }

    /// The implicit solve in stack order.
    fn solve(
        &self,
        routes: &Routes<'_>,
        factor: &[f64],
        uplift: Field<'_>,
        dt: f64,
        heights: &mut [f64],
    ) -> StreamPowerReport {
        let receivers = routes.receivers();
        let linear = self.n == 1.0;
        let mut report = StreamPowerReport::default();
        for &node in routes.stack() {
            let i = node as usize;
            let r = receivers[i] as usize;
            if r == i {
                continue;
            }
            let raised = heights[i] + uplift.at(i) * dt;
            // The receiver was solved before (stack order): its height is the new one.
            let floor = heights[r];
            if raised <= floor {
                heights[i] = raised;
                continue;
            }
            let f = factor[i];
            let mut new = if linear {
                (raised + f * floor) / (1.0 + f)
            } else {
                let drop = raised - floor;
                raised - (drop - newton_drop(drop, f, self.n, self.tolerance))
            };
            if new < floor {
                report.limited += 1;
                new = floor + f64::MIN_POSITIVE;
            }
            heights[i] = new;
        }
        report
    }
}

/// `libm::pow(x, exponent)`, remembered for the last values seen in a small direct-mapped
/// table: drainage areas on a raster are mostly small multiples of the cell area and receiver
/// distances take a few values, so most powers are found there. A hit returns the very bits
/// `libm::pow` gave, so the cache changes the speed only.
struct PowCache {
    exponent: f64,
    keys: Vec<u64>,
    values: Vec<f64>,
}

/// Entries of a [`PowCache`] (a power of two).
const POW_CACHE: usize = 4096;

impl PowCache {
    fn new(exponent: f64) -> Self {
        // The key of an empty slot: the bits of a NaN no input can have (inputs are checked).
        PowCache {
            exponent,
            keys: vec![u64::MAX; POW_CACHE],
            values: vec![0.0; POW_CACHE],
        }
    }

    #[inline]
    fn pow(&mut self, x: f64) -> f64 {
        let bits = x.to_bits();
        let slot = (bits.wrapping_mul(0x9E37_79B9_7F4A_7C15) >> 52) as usize & (POW_CACHE - 1);
        if self.keys[slot] == bits {
            return self.values[slot];
        }
        let v = libm::pow(x, self.exponent);
        self.keys[slot] = bits;
        self.values[slot] = v;
        v
    }
}

/// Node `r`'s height after uplift (outlets are not uplifted).
#[inline(always)]
fn uplifted(heights: &[f64], receivers: &[u32], uplift: Field<'_>, dt: f64, r: usize) -> f64 {
    if receivers[r] as usize == r {
        heights[r]
    } else {
        heights[r] + uplift.at(r) * dt
    }
}

/// The drop `x` in (0, drop0] with `x + f x^n = drop0` (`drop0 > 0`, `f >= 0`), to
/// `|x + f x^n - drop0| <= tolerance`.
///
/// Newton's method from `x = drop0`; a step that leaves the current bracket of the root (or is
/// not a number) is replaced by bisecting the bracket. For n > 1 Newton never leaves it, so the
/// iterates are exactly Newton's (those of fastscapelib's `SPLEroder`).
fn newton_drop(drop0: f64, f: f64, n: f64, tolerance: f64) -> f64 {
    let (mut lo, mut hi) = (0.0f64, drop0);
    let mut x = drop0;
    for _ in 0..MAX_ITERATIONS {
        let fxn = f * libm::pow(x, n);
        let g = x + fxn - drop0;
        if g.abs() <= tolerance {
            break;
        }
        if g > 0.0 {
            hi = x;
        } else {
            lo = x;
        }
        let next = x - g / (1.0 + n * fxn / x);
        x = if next > lo && next < hi {
            next
        } else {
            0.5 * (lo + hi)
        };
    }
    x
}

#[cfg(test)]
mod tests {
    use super::*;

    /// A 1D channel of `len` nodes spaced `dx`, node 0 the outlet, node j draining to j - 1,
    /// with drainage area `a0 (len - j)^1.5 + a1` (area grows downstream, as Hack's law).
    fn channel(len: usize, dx: f64) -> (Vec<u32>, Vec<f64>, Vec<u32>, Vec<f64>) {
        let receivers = (0..len as u32).map(|j| j.saturating_sub(1)).collect();
        let mut distance = vec![dx; len];
        distance[0] = 0.0;
        let stack = (0..len as u32).collect();
        let area = (0..len)
            .map(|j| 5.0e3 * ((len - j) as f64).powf(1.5) + 100.0)
            .collect();
        (receivers, distance, stack, area)
    }

    /// Steady state S = (U / K)^(1/n) A^(-m/n) on every reach of the channel, for n = 1, a
    /// convex n > 1 and a concave n < 1 (where Newton alone overshoots), reached from flat
    /// ground with long steps.
    #[test]
    fn steady_state_slope_is_recovered() {
        let (rec, dist, stack, area) = channel(60, 100.0);
        let routes = Routes::new(&rec, &dist, &stack).unwrap();
        let (k, m, u) = (2.0e-5, 0.45, 1.0e-3);
        for n in [1.0, 2.0, 0.7] {
            let spl = StreamPower::new(Field::uniform(k), m, n, 1e-12).unwrap();
            let mut h = vec![0.0; rec.len()];
            for _ in 0..20_000 {
                spl.erode(&routes, &area, Field::uniform(u), 5.0e4, &mut h)
                    .unwrap();
            }
            assert_eq!(h[0], 0.0, "the outlet is fixed");
            for j in 1..h.len() {
                let slope = (h[j] - h[j - 1]) / 100.0;
                let expect = (u / k).powf(1.0 / n) * area[j].powf(-m / n);
                assert!(
                    ((slope - expect) / expect).abs() < 1e-9,
                    "n {n} node {j}: slope {slope}, expected {expect}"
                );
            }
        }
    }

    /// For n = 1 one step is (h* + F h_r') / (1 + F) node after node.
    #[test]
    fn linear_step_is_the_closed_form() {
        let rec = [0u32, 0, 1];
        let dist = [0.0, 10.0, 20.0];
        let stack = [0u32, 1, 2];
        let routes = Routes::new(&rec, &dist, &stack).unwrap();
        let area = [300.0, 200.0, 100.0];
        let (k, m, dt, u) = (1e-3, 0.5, 10.0, 0.01);
        let mut h = vec![1.0, 5.0, 9.0];
        StreamPower::new(Field::uniform(k), m, 1.0, 1e-3)
            .unwrap()
            .erode(&routes, &area, Field::uniform(u), dt, &mut h)
            .unwrap();
        let f1 = k * dt * 200.0f64.sqrt() / 10.0;
        let h1 = (5.0 + u * dt + f1 * 1.0) / (1.0 + f1);
        let f2 = k * dt * 100.0f64.sqrt() / 20.0;
        let h2 = (9.0 + u * dt + f2 * h1) / (1.0 + f2);
        assert_eq!(h[0], 1.0);
        assert!(
            (h[1] - h1).abs() < 1e-14 && (h[2] - h2).abs() < 1e-14,
            "{h:?}"
        );
    }

    /// Huge steps never push a node below its receiver, for any n, and leave lakes and
    /// uphill routes uneroded.
    #[test]
    fn long_steps_stay_monotone_and_spare_lakes() {
        // Outlet 0; 1 -> 0; 2 -> 1 lies in a depression (below its receiver); 3 -> 2 spills
        // into it from above; 4 -> 3.
        let rec = [0u32, 0, 1, 2, 3];
        let dist = [0.0, 1.0, 1.0, 1.0, 1.0];
        let stack = [0u32, 1, 2, 3, 4];
        let routes = Routes::new(&rec, &dist, &stack).unwrap();
        let area = [5.0, 4.0, 3.0, 2.0, 1.0];
        for n in [0.5, 1.0, 1.5, 4.0] {
            let spl = StreamPower::new(Field::uniform(1.0), 0.5, n, 1e-6).unwrap();
            let mut h = vec![0.0, 10.0, 4.0, 20.0, 30.0];
            spl.erode(&routes, &area, Field::uniform(0.0), 1e9, &mut h)
                .unwrap();
            // Node 1 is eroded towards its outlet, node 2 lies in a lake and stays, node 3
            // drains to the lake: eroded towards it, not below. F x^n <= drop bounds the
            // remaining drop x (the tolerance adds at most 1e-6).
            let bound = |drop: f64, a: f64| (drop / (1e9 * a.sqrt())).powf(1.0 / n) + 1e-6;
            assert!(h[1] >= 0.0 && h[1] <= bound(10.0, 4.0), "n {n}: {h:?}");
            assert_eq!(h[2], 4.0);
            assert!(
                h[3] >= 4.0 && h[3] - 4.0 <= bound(16.0, 2.0),
                "n {n}: {h:?}"
            );
            assert!(h[4] >= h[3], "n {n}: {h:?}");
        }
    }

    /// A receiver higher than its donor (the route out of a depression) does not erode it,
    /// even when that receiver is eroded below the donor during the step.
    #[test]
    fn uphill_routes_do_not_erode() {
        let rec = [0u32, 0, 1];
        let dist = [0.0, 1.0, 1.0];
        let stack = [0u32, 1, 2];
        let routes = Routes::new(&rec, &dist, &stack).unwrap();
        let mut h = vec![0.0, 10.0, 8.0];
        StreamPower::new(Field::uniform(1.0), 0.5, 1.0, 1e-6)
            .unwrap()
            .erode(&routes, &[3.0, 2.0, 1.0], Field::uniform(0.0), 1e6, &mut h)
            .unwrap();
        assert!(h[1] < 8.0, "{h:?}");
        assert_eq!(h[2], 8.0);
    }

    /// Per-node K and uplift equal to uniform ones give the same bits; per-node uplift is
    /// ignored at outlets.
    #[test]
    fn per_node_fields_match_uniform_ones() {
        let (rec, dist, stack, area) = channel(30, 50.0);
        let routes = Routes::new(&rec, &dist, &stack).unwrap();
        let ks = vec![3e-5; rec.len()];
        let us = vec![2e-3; rec.len()];
        for n in [1.0, 2.0] {
            let mut a = (0..rec.len()).map(|j| j as f64 * 0.7).collect::<Vec<_>>();
            let mut b = a.clone();
            StreamPower::new(Field::uniform(3e-5), 0.5, n, 1e-9)
                .unwrap()
                .erode(&routes, &area, Field::uniform(2e-3), 1e3, &mut a)
                .unwrap();
            StreamPower::new(Field::per_node(&ks), 0.5, n, 1e-9)
                .unwrap()
                .erode(&routes, &area, Field::per_node(&us), 1e3, &mut b)
                .unwrap();
            assert_eq!(a, b);
            assert_eq!(a[0], 0.0);
        }
    }

    /// The same bits on one thread and on several.
    #[test]
    fn thread_count_does_not_change_the_bits() {
        let (rec, dist, stack, area) = channel(100_000, 10.0);
        let routes = Routes::new(&rec, &dist, &stack).unwrap();
        let spl = StreamPower::new(Field::uniform(1e-5), 0.4, 2.0, 1e-6).unwrap();
        let start: Vec<f64> = (0..rec.len()).map(|j| (j as f64).sqrt()).collect();
        let run = |threads| {
            let mut h = start.clone();
            crate::threads::with_threads(Some(threads), || {
                spl.erode(&routes, &area, Field::uniform(1e-3), 1e4, &mut h)
            })
            .unwrap()
            .unwrap();
            h
        };
        let one = run(1);
        assert_eq!(one, run(3));
        assert_ne!(one, start);
    }

    #[test]
    fn bad_input_is_an_error_and_leaves_heights_alone() {
        let (rec, dist, stack, mut area) = channel(10, 1.0);
        let routes = Routes::new(&rec, &dist, &stack).unwrap();
        let spl = StreamPower::new(Field::uniform(1.0), 0.5, 1.0, 1e-3).unwrap();
        let mut h = vec![1.0; 10];
        let up = Field::uniform(0.0);
        let msg = |r: Result<StreamPowerReport>| r.unwrap_err().to_string();
        assert!(msg(spl.erode(&routes, &area[..9], up, 1.0, &mut h))
            .contains("drainage_area must have"));
        assert!(msg(spl.erode(&routes, &area, up, -1.0, &mut h)).starts_with("dt must be"));
        assert!(
            msg(spl.erode(&routes, &area, Field::uniform(f64::NAN), 1.0, &mut h))
                .starts_with("uplift")
        );
        area[7] = -2.0;
        assert_eq!(
            msg(spl.erode(&routes, &area, up, 1.0, &mut h)),
            "drainage_area must be finite and >= 0, got -2 at node 7"
        );
        area[7] = 2.0;
        h[4] = f64::INFINITY;
        assert!(msg(spl.erode(&routes, &area, up, 1.0, &mut h)).contains("inf at node 4"));
        h[4] = 1.0;
        assert_eq!(h, vec![1.0; 10]);
        let ks = [1.0; 3];
        assert!(msg(StreamPower::new(Field::per_node(&ks), 0.5, 1.0, 1e-3)
            .unwrap()
            .erode(&routes, &area, up, 1.0, &mut h))
        .contains("k must have one value per node (10), got 3"));
        assert!(StreamPower::new(Field::uniform(-1.0), 0.5, 1.0, 1e-3).is_err());
        assert!(StreamPower::new(Field::per_node(&[1.0, -1.0]), 0.5, 1.0, 1e-3).is_err());
        assert!(StreamPower::new(Field::uniform(1.0), -0.5, 1.0, 1e-3).is_err());
        assert!(StreamPower::new(Field::uniform(1.0), 0.5, 0.0, 1e-3).is_err());
        assert!(StreamPower::new(Field::uniform(1.0), 0.5, 1.0, 0.0).is_err());
    }

    /// The power cache gives libm's bits, on repeated, colliding and fresh values alike.
    #[test]
    fn pow_cache_returns_libm_bits() {
        let mut cache = PowCache::new(0.45);
        for round in 0..3 {
            for c in 1..20_000u32 {
                let a = 900.0 * c as f64 + round as f64 * 0.5;
                assert_eq!(cache.pow(a).to_bits(), libm::pow(a, 0.45).to_bits());
            }
        }
    }

    /// The safeguarded Newton solve meets its tolerance for convex and concave n, and large F.
    #[test]
    fn newton_meets_the_tolerance() {
        for n in [0.3, 0.7, 1.5, 2.0, 6.0] {
            for f in [0.0, 1e-6, 1.0, 1e6, 1e15] {
                for drop in [1e-6, 1.0, 1e3] {
                    let x = newton_drop(drop, f, n, 1e-12);
                    let g = x + f * x.powf(n) - drop;
                    assert!(
                        x > 0.0 && x <= drop && g.abs() <= 1e-12,
                        "n {n} f {f} drop {drop}: x {x}, g {g}"
                    );
                }
            }
        }
    }
}
