//! Lane arithmetic: [`WIDTH`] f64 values per operation, each lane rounded exactly as the scalar
//! operation (IEEE add, subtract, multiply, divide and square root; nothing fused), so code
//! written once over [`Ops`] gives every lane the bits of a scalar run of it. [`Portable`] works
//! on plain arrays everywhere; [`Avx`] uses x86-64's 256-bit registers, for functions compiled
//! with AVX enabled and entered only when the CPU has it (`is_x86_feature_detected!`).

/// Values per lane register.
pub const WIDTH: usize = 4;

/// One register's values in memory.
pub type L = [f64; WIDTH];

/// Lane arithmetic: each operation is one IEEE operation per lane (rounded as a scalar one
/// is), none fused. `V` is a register of [`WIDTH`] values, loaded from and stored to `[f64;
/// WIDTH]`.
///
/// # Safety
/// An implementation's operations may need CPU features: they may only be called where those
/// are available ([`Portable`] needs none; [`Avx`] needs AVX).
pub unsafe trait Ops {
    type V: Copy;
    unsafe fn ld(p: &L) -> Self::V;
    unsafe fn st(p: &mut L, v: Self::V);
    unsafe fn splat(x: f64) -> Self::V;
    unsafe fn add(a: Self::V, b: Self::V) -> Self::V;
    unsafe fn sub(a: Self::V, b: Self::V) -> Self::V;
    unsafe fn mul(a: Self::V, b: Self::V) -> Self::V;
    unsafe fn div(a: Self::V, b: Self::V) -> Self::V;
    unsafe fn sqrt(a: Self::V) -> Self::V;
    /// per lane: `t` where `v != 0.0` (NaN included), else `x`
    unsafe fn where_nonzero(v: Self::V, t: Self::V, x: Self::V) -> Self::V;
    /// per lane: `t` where `a < b` (false when either is NaN), else `x`
    unsafe fn where_lt(a: Self::V, b: Self::V, t: Self::V, x: Self::V) -> Self::V;
    /// per lane: `|a|` (`f64::abs`)
    unsafe fn abs(a: Self::V) -> Self::V;
    /// per lane: `f64::signum` (±1.0 by the sign bit, NaN for NaN)
    unsafe fn signum(a: Self::V) -> Self::V;
}

/// `add`, `sub`, `mul` and `div` of [`Ops`] on plain arrays, lane by lane.
macro_rules! binary_ops {
    ($($name:ident: $op:tt),*) => {
        $(
            #[inline(always)]
            unsafe fn $name(a: L, b: L) -> L {
                std::array::from_fn(|l| a[l] $op b[l])
            }
        )*
    };
}

/// `add`, `sub`, `mul` and `div` of [`Ops`] by their AVX intrinsics.
#[cfg(target_arch = "x86_64")]
macro_rules! avx_binary_ops {
    ($($name:ident: $intrinsic:ident),*) => {
        $(
            #[inline(always)]
            unsafe fn $name(a: Self::V, b: Self::V) -> Self::V {
                unsafe { std::arch::x86_64::$intrinsic(a, b) }
            }
        )*
    };
}

/// Plain arrays (whatever vector instructions the compiler finds for them).
pub struct Portable;

// SAFETY: plain Rust arithmetic, no CPU feature needed.
unsafe impl Ops for Portable {
    type V = L;
    #[inline(always)]
    unsafe fn ld(p: &L) -> L {
        *p
    }
    #[inline(always)]
    unsafe fn st(p: &mut L, v: L) {
        *p = v;
    }
    #[inline(always)]
    unsafe fn splat(x: f64) -> L {
        [x; WIDTH]
    }
    binary_ops!(add: +, sub: -, mul: *, div: /);
    #[inline(always)]
    unsafe fn sqrt(a: L) -> L {
        std::array::from_fn(|l| a[l].sqrt())
    }
    #[inline(always)]
    unsafe fn where_nonzero(v: L, t: L, x: L) -> L {
        std::array::from_fn(|l| if v[l] != 0.0 { t[l] } else { x[l] })
    }
    #[inline(always)]
    unsafe fn where_lt(a: L, b: L, t: L, x: L) -> L {
        std::array::from_fn(|l| if a[l] < b[l] { t[l] } else { x[l] })
    }
    #[inline(always)]
    unsafe fn abs(a: L) -> L {
        a.map(f64::abs)
    }
    #[inline(always)]
    unsafe fn signum(a: L) -> L {
        a.map(f64::signum)
    }
}

/// AVX's 256-bit registers: the four lanes in one instruction.
#[cfg(target_arch = "x86_64")]
pub struct Avx;

#[cfg(target_arch = "x86_64")]
// SAFETY: AVX intrinsics; callers guarantee AVX (the trait's contract). `_mm256_{add,sub,mul,
// div,sqrt}_pd` round each lane as the scalar operation does.
unsafe impl Ops for Avx {
    type V = std::arch::x86_64::__m256d;
    #[inline(always)]
    unsafe fn ld(p: &L) -> Self::V {
        unsafe { std::arch::x86_64::_mm256_loadu_pd(p.as_ptr()) }
    }
    #[inline(always)]
    unsafe fn st(p: &mut L, v: Self::V) {
        unsafe { std::arch::x86_64::_mm256_storeu_pd(p.as_mut_ptr(), v) }
    }
    #[inline(always)]
    unsafe fn splat(x: f64) -> Self::V {
        unsafe { std::arch::x86_64::_mm256_set1_pd(x) }
    }
    avx_binary_ops!(add: _mm256_add_pd, sub: _mm256_sub_pd, mul: _mm256_mul_pd, div: _mm256_div_pd);
    #[inline(always)]
    unsafe fn sqrt(a: Self::V) -> Self::V {
        unsafe { std::arch::x86_64::_mm256_sqrt_pd(a) }
    }
    #[inline(always)]
    unsafe fn where_nonzero(v: Self::V, t: Self::V, x: Self::V) -> Self::V {
        use std::arch::x86_64::*;
        unsafe {
            let nz = _mm256_cmp_pd::<_CMP_NEQ_UQ>(v, _mm256_setzero_pd());
            _mm256_blendv_pd(x, t, nz)
        }
    }
    #[inline(always)]
    unsafe fn where_lt(a: Self::V, b: Self::V, t: Self::V, x: Self::V) -> Self::V {
        use std::arch::x86_64::*;
        unsafe { _mm256_blendv_pd(x, t, _mm256_cmp_pd::<_CMP_LT_OQ>(a, b)) }
    }
    #[inline(always)]
    unsafe fn abs(a: Self::V) -> Self::V {
        use std::arch::x86_64::*;
        unsafe { _mm256_andnot_pd(_mm256_set1_pd(-0.0), a) }
    }
    #[inline(always)]
    unsafe fn signum(a: Self::V) -> Self::V {
        use std::arch::x86_64::*;
        unsafe {
            let one = _mm256_or_pd(_mm256_and_pd(a, _mm256_set1_pd(-0.0)), _mm256_set1_pd(1.0));
            _mm256_blendv_pd(one, a, _mm256_cmp_pd::<_CMP_UNORD_Q>(a, a))
        }
    }
}

/// `Σ_{k<n} a(k) b[k]` per lane, summed in order from −0.0 (the bits of [`crate::linalg::dot`]
/// and of the Cholesky kernels' products); `a(k)` gives the first factor's register.
///
/// # Safety
/// O's operations must be available.
#[inline(always)]
unsafe fn dot_by<O: Ops>(a: impl Fn(usize) -> O::V, b: &[L], n: usize) -> O::V {
    let b = &b[..n];
    unsafe {
        let mut s = O::splat(-0.0);
        for k in 0..n {
            s = O::add(s, O::mul(a(k), O::ld(&b[k])));
        }
        s
    }
}

/// [`dot_by`] of two lane vectors.
///
/// # Safety
/// O's operations must be available.
#[inline(always)]
pub unsafe fn dot_l<O: Ops>(a: &[L], b: &[L], n: usize) -> O::V {
    let a = &a[..n];
    // SAFETY: O's operations are available (this function's contract)
    unsafe { dot_by::<O>(|k| O::ld(&a[k]), b, n) }
}

/// [`dot_by`] with the first factor the same in every lane.
///
/// # Safety
/// O's operations must be available.
#[inline(always)]
pub unsafe fn dot_sl<O: Ops>(a: &[f64], b: &[L], n: usize) -> O::V {
    let a = &a[..n];
    // SAFETY: O's operations are available (this function's contract)
    unsafe { dot_by::<O>(|k| O::splat(a[k]), b, n) }
}
