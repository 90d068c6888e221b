//! The rotated CFBS row kernel four pixels at a time with AVX2.
//!
//! Each lane does the scalar kernel's f64 operations in the scalar kernel's order
//! ([`super::RowKernel::pixels`] and [`super::lerp_unchecked`]): the sum `x cos + y sin`
//! (and the difference `y cos - x sin`), the scale by `1 / delta` (or the division by
//! `delta`), `floor`, the node index, the fraction, `left + frac (right - left)` as a separate
//! multiply and add (never fused), the node itself where the fraction is zero, and
//! `p a + q b`; the reads of Bx and By are one 16-byte load of each pixel's two nodes ([`nodes`]). IEEE arithmetic is the same in a vector
//! lane as in a scalar register and the f32 conversion rounds to nearest even as `as f32`
//! does, so every pixel has the bits of the scalar kernel (the tests compare them).

use std::any::TypeId;
use std::arch::x86_64::*;

use super::RowKernel;
use crate::height::Height;

impl RowKernel<'_> {
    /// The first `4 * (row.len() / 4)` pixels of the row; returns how many it wrote (the
    /// caller finishes the rest with the scalar kernel).
    ///
    /// # Safety
    /// The CPU has AVX2, and the row is one that [`super::Combination::fast_path_is_safe`]
    /// admits (every node index of every pixel inside its axis, below 2^30).
    #[target_feature(enable = "avx2")]
    pub(super) unsafe fn pixels_avx2<T: Height>(
        &self,
        xcos: &[f64],
        xsin: &[f64],
        recip: Option<f64>,
        row: &mut [T],
    ) -> usize {
        let whole = row.len().min(xcos.len()).min(xsin.len()) / 4 * 4;
        let lanes = Lanes {
            p: _mm256_set1_pd(self.p),
            q: _mm256_set1_pd(self.q),
            ysin: _mm256_set1_pd(self.ysin),
            ycos: _mm256_set1_pd(self.ycos),
            bx0: _mm256_set1_pd(self.bx.start as f64),
            by0: _mm256_set1_pd(self.by.start as f64),
            bxv: self.bx.values.as_ptr(),
            byv: self.by.values.as_ptr(),
        };
        let store_f32 = TypeId::of::<T>() == TypeId::of::<f32>();
        let out = row.as_mut_ptr();
        let (xc, xs) = (xcos.as_ptr(), xsin.as_ptr());
        let mut i = 0;
        macro_rules! sweep {
            ($op:ident, $by:expr) => {
                while i < whole {
                    let su = _mm256_add_pd(_mm256_loadu_pd(xc.add(i)), lanes.ysin);
                    let sw = _mm256_sub_pd(lanes.ycos, _mm256_loadu_pd(xs.add(i)));
                    let h = lanes.height($op(su, $by), $op(sw, $by));
                    if store_f32 {
                        // T is f32: the row's memory holds f32 values.
                        _mm_storeu_ps(out.add(i) as *mut f32, _mm256_cvtpd_ps(h));
                    } else {
                        // T is f64, the only other Height.
                        _mm256_storeu_pd(out.add(i) as *mut f64, h);
                    }
                    i += 4;
                }
            };
        }
        match recip {
            Some(recip) => {
                let recip = _mm256_set1_pd(recip);
                sweep!(_mm256_mul_pd, recip);
            }
            None => {
                let delta = _mm256_set1_pd(self.delta);
                sweep!(_mm256_div_pd, delta);
            }
        }
        whole
    }
}

/// The row's constants broadcast to four lanes, and the axes' values.
struct Lanes {
    p: __m256d,
    q: __m256d,
    ysin: __m256d,
    ycos: __m256d,
    bx0: __m256d,
    by0: __m256d,
    bxv: *const f64,
    byv: *const f64,
}

impl Lanes {
    /// `p Bx(u) + q By(w)` in each lane.
    ///
    /// # Safety
    /// AVX2, and every lane's nodes inside the axes (see [`RowKernel::pixels_avx2`]).
    #[target_feature(enable = "avx2")]
    #[inline]
    unsafe fn height(&self, u: __m256d, w: __m256d) -> __m256d {
        let a = lerp4(self.bxv, self.bx0, u);
        let b = lerp4(self.byv, self.by0, w);
        _mm256_add_pd(_mm256_mul_pd(self.p, a), _mm256_mul_pd(self.q, b))
    }
}

/// [`super::lerp_unchecked`] in four lanes.
///
/// # Safety
/// AVX2, and `floor(t) - start` and that plus one indices of `values` below 2^30 in every lane.
#[target_feature(enable = "avx2")]
#[inline]
unsafe fn lerp4(values: *const f64, start: __m256d, t: __m256d) -> __m256d {
    let node = _mm256_floor_pd(t);
    // node and start are integers below 2^30 in magnitude: the difference is exact
    let index = _mm256_cvttpd_epi32(_mm256_sub_pd(node, start));
    let frac = _mm256_sub_pd(t, node);
    let (left, right) = nodes(values, index);
    let between = _mm256_add_pd(left, _mm256_mul_pd(frac, _mm256_sub_pd(right, left)));
    let on_node = _mm256_cmp_pd::<_CMP_EQ_OQ>(frac, _mm256_setzero_pd());
    _mm256_blendv_pd(between, left, on_node)
}

/// `(values[i], values[i + 1])` for the four indices `i` of `index`, as the vectors of the
/// left and of the right nodes: one 16-byte load per lane (each lane's two nodes are
/// adjacent), then two unpacks: faster than two `vgatherdpd` on the Zen 3 it was measured on.
///
/// # Safety
/// AVX2, and `index[l]`, `index[l] + 1` indices of `values` in every lane.
#[target_feature(enable = "avx2")]
#[inline]
unsafe fn nodes(values: *const f64, index: __m128i) -> (__m256d, __m256d) {
    let at = |i: i32| values.offset(i as isize);
    let i0 = _mm_cvtsi128_si32(index);
    let i1 = _mm_extract_epi32::<1>(index);
    let i2 = _mm_extract_epi32::<2>(index);
    let i3 = _mm_extract_epi32::<3>(index);
    // (l0, r0, l2, r2) and (l1, r1, l3, r3)
    let even = _mm256_loadu2_m128d(at(i2), at(i0));
    let odd = _mm256_loadu2_m128d(at(i3), at(i1));
    (_mm256_unpacklo_pd(even, odd), _mm256_unpackhi_pd(even, odd))
}
