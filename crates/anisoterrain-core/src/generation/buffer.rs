//! Output buffers that the kernel backs with transparent huge pages.
//!
//! A new terrain is written once into fresh pages. With 4 KiB pages every first write faults
//! (about 65 000 faults per 256 MiB); a buffer advised with `MADV_HUGEPAGE` faults once per
//! 2 MiB, which is what a NumPy array of the same size gets (NumPy advises its large
//! allocations the same way, and the machine's THP mode is commonly `madvise`). The advice
//! changes only how the memory is mapped, never its contents: the buffer is zeroed either way.

use crate::height::Height;

/// Allocations below this many bytes are left alone (NumPy's threshold: 4 MiB).
const HUGE_PAGE_MIN_BYTES: usize = 4 << 20;

/// A zeroed buffer of `len` heights, advised for transparent huge pages when it is large.
///
/// The memory comes from the global allocator as usual (so it is freed like any `Vec`,
/// including by NumPy when it owns the array); only the page-aligned interior of a large
/// allocation is advised, before any page of it is touched.
pub fn zeroed<T: Height>(len: usize) -> Vec<T> {
    let values = vec![T::default(); len];
    advise_huge_pages(&values);
    values
}

/// Ask the kernel for transparent huge pages on the page-aligned interior of `values`
/// (Linux only; a no-op elsewhere and for buffers below 4 MiB; failure is ignored, since the
/// advice only affects speed).
pub fn advise_huge_pages<T>(values: &[T]) {
    let bytes = std::mem::size_of_val(values);
    if bytes < HUGE_PAGE_MIN_BYTES {
        return;
    }
    #[cfg(target_os = "linux")]
    {
        const PAGE: usize = 4096;
        let start = values.as_ptr() as usize;
        let first = start.div_ceil(PAGE) * PAGE;
        let last = (start + bytes) / PAGE * PAGE;
        if last > first {
            // SAFETY: [first, last) lies inside the allocation behind `values`; MADV_HUGEPAGE
            // neither reads, writes nor unmaps memory, it only sets a flag on the mapping.
            unsafe {
                libc::madvise(
                    first as *mut libc::c_void,
                    last - first,
                    libc::MADV_HUGEPAGE,
                );
            }
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn zeroed_is_zero_for_small_and_large_buffers() {
        for len in [0usize, 1, 1000, (8 << 20) / 4 + 3] {
            let v: Vec<f32> = zeroed(len);
            assert_eq!(v.len(), len);
            assert!(v.iter().all(|&x| x == 0.0));
        }
        let v: Vec<f64> = zeroed((8 << 20) / 8 + 1);
        assert!(v.iter().all(|&x| x == 0.0));
    }
}
