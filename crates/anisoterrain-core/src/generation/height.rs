//! The element types a terrain can be computed in.

/// A height sample: `f32` or `f64`. Every node is computed in `f64` from its parents and
/// stored as `Self`, so a terrain in `f32` is the same computation rounded at each level,
/// identical whichever window or thread computes it.
pub trait Height: Copy + Send + Sync + Default + 'static {
    /// `value` rounded to `Self` (to nearest, ties to even).
    fn from_f64(value: f64) -> Self;
    /// `self` widened to `f64` (exact).
    fn to_f64(self) -> f64;
    /// Neither NaN nor infinite.
    fn is_finite(self) -> bool;
}

impl Height for f32 {
    #[inline(always)]
    fn from_f64(value: f64) -> Self {
        value as f32
    }
    #[inline(always)]
    fn to_f64(self) -> f64 {
        self as f64
    }
    #[inline(always)]
    fn is_finite(self) -> bool {
        f32::is_finite(self)
    }
}

impl Height for f64 {
    #[inline(always)]
    fn from_f64(value: f64) -> Self {
        value
    }
    #[inline(always)]
    fn to_f64(self) -> f64 {
        self
    }
    #[inline(always)]
    fn is_finite(self) -> bool {
        f64::is_finite(self)
    }
}
