//! Orbit state vectors and their interpolation: a piecewise cubic Hermite curve through the
//! positions and velocities (ECEF, meters and m/s) at strictly increasing times (seconds).
//!
//! Between two vectors at `t0 < t1` (`h = t1 - t0`, `s = (t - t0) / h`) the position is
//! `p(t) = h00(s) p0 + h h10(s) v0 + h01(s) p1 + h h11(s) v1` with the Hermite basis
//! `h00 = 2s^3 - 3s^2 + 1`, `h10 = s^3 - 2s^2 + s`, `h01 = -2s^3 + 3s^2`, `h11 = s^3 - s^2`;
//! velocity and acceleration are its first and second derivatives. The curve matches every
//! vector's position and velocity exactly; its error on a smooth orbit is about
//! `h^4 max|p''''| / 384` (0.3 mm for Sentinel-1's 10 s spacing). Outside the vectors the end
//! intervals' cubics extend the curve.

use crate::error::{CoreError, Result};

/// State vectors: `times[k]` (s, strictly increasing), `positions[3k..3k+3]` and
/// `velocities[3k..3k+3]` (ECEF, m and m/s).
#[derive(Debug, Clone, Copy)]
pub struct Orbit<'a> {
    times: &'a [f64],
    positions: &'a [f64],
    velocities: &'a [f64],
}

/// Position, velocity and acceleration of the sensor at one time (ECEF).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct State {
    /// Position, meters.
    pub position: [f64; 3],
    /// Velocity, m/s.
    pub velocity: [f64; 3],
    /// Acceleration, m/s^2.
    pub acceleration: [f64; 3],
}

impl<'a> Orbit<'a> {
    /// Checked state vectors: at least two, finite, times strictly increasing, three
    /// components per position and velocity.
    pub fn new(times: &'a [f64], positions: &'a [f64], velocities: &'a [f64]) -> Result<Self> {
        let n = times.len();
        if n < 2 || positions.len() != 3 * n || velocities.len() != 3 * n {
            return Err(CoreError::Shape(format!(
                "an orbit needs at least 2 state vectors with 3 position and 3 velocity components each, got {n} \
                 times, {} positions and {} velocities",
                positions.len(),
                velocities.len()
            )));
        }
        if !times
            .iter()
            .chain(positions)
            .chain(velocities)
            .all(|v| v.is_finite())
        {
            return Err(CoreError::invalid(
                "orbit",
                "finite state vectors",
                "a non-finite value",
            ));
        }
        if let Some(k) = (1..n).find(|&k| times[k] <= times[k - 1]) {
            return Err(CoreError::invalid(
                "orbit times",
                "strictly increasing",
                format!("{} after {}", times[k], times[k - 1]),
            ));
        }
        Ok(Orbit {
            times,
            positions,
            velocities,
        })
    }

    /// First and last state vector times, s.
    pub fn span(&self) -> (f64, f64) {
        (self.times[0], self.times[self.times.len() - 1])
    }

    /// The interval `k` with `times[k] <= t < times[k + 1]` (the end intervals outside).
    fn interval(&self, t: f64) -> usize {
        let n = self.times.len();
        let upper = self.times.partition_point(|&x| x <= t);
        upper.clamp(1, n - 1) - 1
    }

    /// The interpolated state at time `t` (s).
    pub fn at(&self, t: f64) -> State {
        let k = self.interval(t);
        let (t0, t1) = (self.times[k], self.times[k + 1]);
        let h = t1 - t0;
        let s = (t - t0) / h;
        let (s2, s3) = (s * s, s * s * s);
        let b = [
            2.0 * s3 - 3.0 * s2 + 1.0,
            s3 - 2.0 * s2 + s,
            -2.0 * s3 + 3.0 * s2,
            s3 - s2,
        ];
        let d = [
            6.0 * s2 - 6.0 * s,
            3.0 * s2 - 4.0 * s + 1.0,
            -6.0 * s2 + 6.0 * s,
            3.0 * s2 - 2.0 * s,
        ];
        let dd = [
            12.0 * s - 6.0,
            6.0 * s - 4.0,
            -12.0 * s + 6.0,
            6.0 * s - 2.0,
        ];
        let mut state = State {
            position: [0.0; 3],
            velocity: [0.0; 3],
            acceleration: [0.0; 3],
        };
        for axis in 0..3 {
            let p0 = self.positions[3 * k + axis];
            let p1 = self.positions[3 * k + 3 + axis];
            let v0 = h * self.velocities[3 * k + axis];
            let v1 = h * self.velocities[3 * k + 3 + axis];
            let terms = [p0, v0, p1, v1];
            let combine = |w: &[f64; 4]| w.iter().zip(terms).map(|(a, b)| a * b).sum::<f64>();
            state.position[axis] = combine(&b);
            state.velocity[axis] = combine(&d) / h;
            state.acceleration[axis] = combine(&dd) / (h * h);
        }
        state
    }
}

/// Dot product of two 3-vectors.
#[inline(always)]
pub fn dot(a: [f64; 3], b: [f64; 3]) -> f64 {
    a[0] * b[0] + a[1] * b[1] + a[2] * b[2]
}

/// `a - b` of two 3-vectors.
#[inline(always)]
pub fn sub(a: [f64; 3], b: [f64; 3]) -> [f64; 3] {
    [a[0] - b[0], a[1] - b[1], a[2] - b[2]]
}

/// Cross product `a x b`.
#[inline(always)]
pub fn cross(a: [f64; 3], b: [f64; 3]) -> [f64; 3] {
    [
        a[1] * b[2] - a[2] * b[1],
        a[2] * b[0] - a[0] * b[2],
        a[0] * b[1] - a[1] * b[0],
    ]
}

/// Zero-Doppler time of the point `x` (ECEF): the root of `f(t) = (x - p(t)) . v(t)` by
/// Newton's method from `guess`, `f'(t) = (x - p) . a - v . v`, until a step is below
/// `1e-9` s (at most 30 steps). Returns the time and the sensor's state then.
pub fn zero_doppler(orbit: &Orbit, x: [f64; 3], guess: f64) -> (f64, State) {
    let mut t = guess;
    let mut state = orbit.at(t);
    for _ in 0..30 {
        let d = sub(x, state.position);
        let f = dot(d, state.velocity);
        let fp = dot(d, state.acceleration) - dot(state.velocity, state.velocity);
        let step = f / fp;
        t -= step;
        state = orbit.at(t);
        if step.abs() <= 1e-9 || step.is_nan() {
            break;
        }
    }
    (t, state)
}

/// Zero-Doppler time, slant range and sensor position of every ECEF point of `points`
/// (`3 n` values), in chunks of 4096 points run in parallel: each chunk's first Newton iteration
/// starts from `guess`, the next ones from the previous point's time (NaN for a point with a
/// non-finite coordinate). Returns `(times, ranges, positions)` (n, n and `3 n` values).
pub fn zero_doppler_points(
    orbit: &Orbit,
    points: &[f64],
    guess: f64,
) -> (Vec<f64>, Vec<f64>, Vec<f64>) {
    use rayon::prelude::*;
    const CHUNK: usize = 4096;
    let n = points.len() / 3;
    let (mut t, mut r, mut p) = (vec![f64::NAN; n], vec![f64::NAN; n], vec![f64::NAN; 3 * n]);
    t.par_chunks_mut(CHUNK)
        .zip(r.par_chunks_mut(CHUNK))
        .zip(p.par_chunks_mut(3 * CHUNK))
        .enumerate()
        .for_each(|(c, ((tc, rc), pc))| {
            let mut g = guess;
            for k in 0..tc.len() {
                let i = c * CHUNK + k;
                let x = [points[3 * i], points[3 * i + 1], points[3 * i + 2]];
                if !x.iter().all(|v| v.is_finite()) {
                    continue;
                }
                let (ti, s) = zero_doppler(orbit, x, g);
                g = ti;
                tc[k] = ti;
                let d = sub(s.position, x);
                rc[k] = dot(d, d).sqrt();
                pc[3 * k..3 * k + 3].copy_from_slice(&s.position);
            }
        });
    (t, r, p)
}

#[cfg(test)]
mod tests {
    use super::*;

    /// A circular orbit of radius r and angular rate w in the x-y plane, sampled every 10 s.
    fn circle(n: usize) -> (Vec<f64>, Vec<f64>, Vec<f64>) {
        let (r, w) = (7.07e6, 1.06e-3);
        let times: Vec<f64> = (0..n).map(|k| 10.0 * k as f64).collect();
        let mut p = Vec::new();
        let mut v = Vec::new();
        for &t in &times {
            p.extend([r * (w * t).cos(), r * (w * t).sin(), 0.0]);
            v.extend([-r * w * (w * t).sin(), r * w * (w * t).cos(), 0.0]);
        }
        (times, p, v)
    }

    #[test]
    fn hermite_matches_a_circle_to_a_millimetre() {
        let (t, p, v) = circle(12);
        let orbit = Orbit::new(&t, &p, &v).unwrap();
        let (r, w) = (7.07e6, 1.06e-3);
        for k in 0..200 {
            let time = 0.5 + k as f64 * 0.53;
            let s = orbit.at(time);
            let exact = [r * (w * time).cos(), r * (w * time).sin(), 0.0];
            let err = sub(s.position, exact);
            // h^4 r w^4 / 384 = 1e4 * 7.07e6 * 1.26e-12 / 384 = 2.3e-4 m
            assert!(dot(err, err).sqrt() < 2.5e-4, "{:?}", err);
            let acc = [
                -r * w * w * (w * time).cos(),
                -r * w * w * (w * time).sin(),
                0.0,
            ];
            let da = sub(s.acceleration, acc);
            assert!(dot(da, da).sqrt() < 0.05 * r * w * w);
        }
    }

    #[test]
    fn zero_doppler_of_a_point_on_the_circle_axis_is_its_bearing() {
        let (t, p, v) = circle(12);
        let orbit = Orbit::new(&t, &p, &v).unwrap();
        let (w, angle) = (1.06e-3, 0.05f64);
        // a point on the ground below the orbit at polar angle 0.05: closest at t = angle / w
        let x = [6.4e6 * angle.cos(), 6.4e6 * angle.sin(), 1.0e5];
        let (time, _) = zero_doppler(&orbit, x, 0.0);
        assert!((time - angle / w).abs() < 2e-6, "{time}");
    }

    #[test]
    fn bad_vectors_are_errors() {
        let (t, p, v) = circle(3);
        assert!(Orbit::new(&t[..1], &p[..3], &v[..3]).is_err());
        let back = [0.0, 10.0, 10.0];
        assert!(Orbit::new(&back, &p, &v).is_err());
    }
}
