//! The range-Doppler circle of a radar pixel: the points at slant range `R` from the sensor's
//! position `p` at zero-Doppler time `t`, in the plane through `p` perpendicular to its
//! velocity `v`: `x(a) = p + R (cos(a) l + sin(a) w)`, `l` the unit vector toward a point on it
//! (the node that set the pixel) and `w = v x l / |v x l|`. A pixel's ellipsoid point (its
//! flat-earth reference) is the point of height 0 on its circle, and a phase -> height
//! inversion moves along the circle to the point of the observed phase (Newton's method on the
//! angle `a` in both, with `dx/da = R (-sin(a) l + cos(a) w)`).

use rayon::prelude::*;

use super::ellipsoid::Ellipsoid;
use super::orbit::{cross, dot, sub, zero_doppler, Orbit};

/// Geodetic height (m) of an ECEF point and the ellipsoid's unit normal there, by Bowring's
/// (1976) formula (sub-millimetre near the surface).
pub fn height_and_normal(x: [f64; 3], e: Ellipsoid) -> (f64, [f64; 3]) {
    let (a, f) = (e.a, e.f);
    let b = a * (1.0 - f);
    let e2 = f * (2.0 - f);
    let ep2 = e2 / (1.0 - e2);
    let p = x[0].hypot(x[1]);
    let beta = (x[2] * a).atan2(p * b);
    let (sb, cb) = beta.sin_cos();
    let lat = (x[2] + ep2 * b * sb * sb * sb).atan2(p - e2 * a * cb * cb * cb);
    let (sl, cl) = lat.sin_cos();
    let n = a / (1.0 - e2 * sl * sl).sqrt();
    let lon = x[1].atan2(x[0]);
    let (so, co) = lon.sin_cos();
    (p / cl - n, [cl * co, cl * so, sl])
}

/// One pixel's circle.
#[derive(Debug, Clone, Copy)]
pub struct Circle {
    p: [f64; 3],
    l: [f64; 3],
    w: [f64; 3],
    r: f64,
}

impl Circle {
    /// The circle through the ECEF point `x` seen from `orbit` at time `t` and range `r`.
    pub fn new(orbit: &Orbit, t: f64, r: f64, x: [f64; 3]) -> Circle {
        let s = orbit.at(t);
        let d = sub(x, s.position);
        let n = dot(d, d).sqrt();
        let l = [d[0] / n, d[1] / n, d[2] / n];
        let c = cross(s.velocity, l);
        let m = dot(c, c).sqrt();
        Circle {
            p: s.position,
            l,
            w: [c[0] / m, c[1] / m, c[2] / m],
            r,
        }
    }

    /// The point at angle `a` and the derivative of the point by `a`.
    pub fn at(&self, a: f64) -> ([f64; 3], [f64; 3]) {
        let (s, c) = a.sin_cos();
        let mut x = [0.0; 3];
        let mut dx = [0.0; 3];
        for k in 0..3 {
            x[k] = self.p[k] + self.r * (c * self.l[k] + s * self.w[k]);
            dx[k] = self.r * (-s * self.l[k] + c * self.w[k]);
        }
        (x, dx)
    }

    /// The angle of the circle's point of ellipsoidal `height`, Newton from 0 (`steps` steps).
    pub fn angle_at_height(&self, height: f64, e: Ellipsoid, steps: usize) -> f64 {
        let mut a = 0.0;
        for _ in 0..steps {
            let (x, dx) = self.at(a);
            let (h, up) = height_and_normal(x, e);
            a -= (h - height) / dot(up, dx);
        }
        a
    }
}

/// Per pixel (zero-Doppler time `t`, slant range `r` on `first`, the ECEF point `x` that set it,
/// `3 n` values): the slant range from `second` (at its own zero Doppler, Newton from `guess`)
/// of the pixel's ellipsoid point. NaN where a value is not finite.
pub fn flat_ranges(
    t: &[f64],
    r: &[f64],
    x: &[f64],
    orbits: (&Orbit, &Orbit),
    e: Ellipsoid,
    guess: f64,
) -> Vec<f64> {
    let mut out = vec![f64::NAN; t.len()];
    out.par_iter_mut().enumerate().for_each(|(k, o)| {
        let xk = [x[3 * k], x[3 * k + 1], x[3 * k + 2]];
        if !(t[k].is_finite() && r[k].is_finite() && xk.iter().all(|v| v.is_finite())) {
            return;
        }
        let circle = Circle::new(orbits.0, t[k], r[k], xk);
        let (x0, _) = circle.at(circle.angle_at_height(0.0, e, 4));
        let (_, s) = zero_doppler(orbits.1, x0, guess);
        let d = sub(s.position, x0);
        *o = dot(d, d).sqrt();
    });
    out
}

/// Per pixel as in [`flat_ranges`], with the observed phase `phase[k]` (rad) of
/// `k_wave (R2 - R1)`: the ellipsoidal height of the point of the pixel's circle whose phase it
/// is, by `steps` Newton steps along the circle from the pixel's ellipsoid point.
#[allow(clippy::too_many_arguments)]
pub fn invert(
    t: &[f64],
    r: &[f64],
    x: &[f64],
    phase: &[f64],
    k_wave: f64,
    orbits: (&Orbit, &Orbit),
    e: Ellipsoid,
    guess: f64,
    steps: usize,
) -> Vec<f64> {
    let mut out = vec![f64::NAN; t.len()];
    out.par_iter_mut().enumerate().for_each(|(k, o)| {
        let xk = [x[3 * k], x[3 * k + 1], x[3 * k + 2]];
        if !(t[k].is_finite()
            && r[k].is_finite()
            && phase[k].is_finite()
            && xk.iter().all(|v| v.is_finite()))
        {
            return;
        }
        let circle = Circle::new(orbits.0, t[k], r[k], xk);
        let mut a = circle.angle_at_height(0.0, e, 4);
        let mut g = guess;
        for _ in 0..steps {
            let (xa, dx) = circle.at(a);
            let (tz, s) = zero_doppler(orbits.1, xa, g);
            g = tz;
            let d = sub(xa, s.position);
            let r2 = dot(d, d).sqrt();
            let slope = dot(d, dx) / r2;
            a -= (k_wave * (r2 - r[k]) - phase[k]) / (k_wave * slope);
        }
        *o = height_and_normal(circle.at(a).0, e).0;
    });
    out
}

#[cfg(test)]
mod tests {
    use super::*;

    const WGS84: Ellipsoid = Ellipsoid {
        a: 6378137.0,
        f: 1.0 / 298.257223563,
    };

    #[test]
    fn bowring_inverts_the_geodetic_formula() {
        for (lon, lat, h) in [(0.3, 0.7, 1234.5), (-2.0, -0.2, -50.0), (1.0, 1.4, 8000.0)] {
            let (got, up) = height_and_normal(WGS84.ecef(lon, lat, h), WGS84);
            assert!((got - h).abs() < 1e-6, "{got} {h}");
            assert!((up[2] - f64::sin(lat)).abs() < 1e-12);
        }
    }
}
