//! One shape for the loops compiled for a CPU feature and chosen at run time.
//!
//! [`first_words`](super::rng::first_words) (BMI2), the 32-bit
//! [`first_words`](super::philox32::first_words) (AVX2) and the ziggurat's fast rows (AVX-512,
//! AVX2) each have an `#[inline(always)]` body that is compiled again with a target feature and
//! called through it when the CPU has that feature. [`dispatch!`](crate::random::dispatch) writes
//! that function once: the same source compiled with more instructions available, so the values
//! are the same bits on every CPU (the tests of both streams and the golden digests check it).

/// `fn NAME(ARGS) = BODY [ENABLE if DETECT && ...; ...]`: a function that calls `BODY(ARGS)`
/// compiled with the target features `ENABLE` (a `#[target_feature(enable = ...)]` list) of
/// the first entry whose features `DETECT` the CPU has, and the plain `BODY` otherwise (and
/// off x86-64). `BODY` should be `#[inline(always)]`, so that each copy is compiled whole
/// with its features.
macro_rules! dispatch {
    (
        $(#[$meta:meta])*
        $vis:vis fn $name:ident $params:tt = $body:ident
        [$($enable:literal if $($detect:tt)&&+);+ $(;)?]
    ) => {
        dispatch!(@fn [$(#[$meta])*] $vis $name $params $body [$($enable [$($detect)+])+]);
    };
    (@fn [$($attr:tt)*] $vis:vis $name:ident ($($arg:ident: $ty:ty),* $(,)?) $body:ident $entries:tt) => {
        $($attr)*
        $vis fn $name($($arg: $ty),*) {
            #[cfg(target_arch = "x86_64")]
            dispatch!(@try $entries $body ($($arg: $ty),*));
            $body($($arg),*)
        }
    };
    (@try [] $body:ident $params:tt) => {};
    (@try [$enable:literal [$($detect:tt)+] $($rest:tt)*] $body:ident ($($arg:ident: $ty:ty),*)) => {
        if $(std::arch::is_x86_feature_detected!($detect))&&+ {
            #[target_feature(enable = $enable)]
            unsafe fn compiled($($arg: $ty),*) {
                $body($($arg),*)
            }
            // SAFETY: the CPU has every feature that `compiled` enables.
            unsafe { compiled($($arg),*) };
            return;
        }
        dispatch!(@try [$($rest)*] $body ($($arg: $ty),*));
    };
}

pub(crate) use dispatch;

#[cfg(test)]
mod tests {
    #[inline(always)]
    fn sum_body(values: &[u64], out: &mut u64) {
        *out = values
            .iter()
            .fold(0u64, |a, &v| a.wrapping_mul(31).wrapping_add(v));
    }

    dispatch! {
        /// [`sum_body`], compiled for AVX2 or BMI2 where the CPU has them.
        fn sum(values: &[u64], out: &mut u64) = sum_body ["avx2" if "avx2"; "bmi2" if "bmi2"]
    }

    #[test]
    fn a_dispatched_function_gives_the_body_s_result() {
        let values: Vec<u64> = (0..1000u64)
            .map(|v| v.wrapping_mul(0x9e37_79b9_7f4a_7c15))
            .collect();
        let (mut fast, mut plain) = (0, 0);
        sum(&values, &mut fast);
        sum_body(&values, &mut plain);
        assert_eq!(fast, plain);
    }
}
