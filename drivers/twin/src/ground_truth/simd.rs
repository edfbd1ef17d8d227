//! Instruction sets for Preview's vectorised passes (preview.rs, shadow_maps.rs).
//!
//! Each pass is one `#[inline(always)]` body generic over [`Arith`], compiled twice:
//! for the baseline target (SSE2 on x86-64: 4 lanes, a·b + c as two roundings) and, on
//! x86-64, inside a `#[target_feature(enable = "avx2,fma")]` function (8 lanes, a·b + c
//! fused). The caller picks at run time with [`wide`] (`is_x86_feature_detected!`),
//! so one binary runs everywhere and uses AVX2 where it is. The two differ by f32
//! rounding only (about 1e-7 relative per operation), far inside Preview's 1 % budget;
//! on one machine the choice is fixed, so a render is still deterministic.

/// a·b + c as the instruction set has it.
pub(crate) trait Arith {
    fn mul_add(a: f32, b: f32, c: f32) -> f32;
}

/// Two roundings (no FMA instruction: `f32::mul_add` would be a libm call).
pub(crate) struct Plain;

impl Arith for Plain {
    #[inline(always)]
    fn mul_add(a: f32, b: f32, c: f32) -> f32 {
        a * b + c
    }
}

/// One rounding: only for bodies inlined into an FMA-enabled function.
#[cfg(target_arch = "x86_64")]
pub(crate) struct Fused;

#[cfg(target_arch = "x86_64")]
impl Arith for Fused {
    #[inline(always)]
    fn mul_add(a: f32, b: f32, c: f32) -> f32 {
        a.mul_add(b, c)
    }
}

/// True when this CPU has AVX2 and FMA (the runtime check every `*_wide` call of the
/// passes is made under; `is_x86_feature_detected!` caches its answer).
#[cfg(target_arch = "x86_64")]
#[inline]
pub(crate) fn wide() -> bool {
    std::is_x86_feature_detected!("avx2") && std::is_x86_feature_detected!("fma")
}

/// `simd::variants! { fn name(args…) -> R = body; }` defines `name`, which calls
/// `body::<Fused>` inside an AVX2 + FMA function where [`wide`] says the CPU has them,
/// else `body::<Plain>`. `body` must be `#[inline(always)]`, so that it is compiled
/// for the instruction set of the function it lands in.
macro_rules! variants {
    ($(#[$meta:meta])* $vis:vis fn $name:ident ( $($arg:ident : $ty:ty),* $(,)? ) $(-> $ret:ty)? = $body:ident;) => {
        $(#[$meta])*
        $vis fn $name($($arg: $ty),*) $(-> $ret)? {
            #[cfg(target_arch = "x86_64")]
            {
                #[target_feature(enable = "avx2,fma")]
                fn wide_variant($($arg: $ty),*) $(-> $ret)? {
                    $body::<$crate::ground_truth::simd::Fused>($($arg),*)
                }
                if $crate::ground_truth::simd::wide() {
                    // SAFETY: `simd::wide()` has just checked with `is_x86_feature_detected!`
                    // that this CPU has AVX2 and FMA, the features `wide_variant` enables.
                    return unsafe { wide_variant($($arg),*) };
                }
            }
            $body::<$crate::ground_truth::simd::Plain>($($arg),*)
        }
    };
}
pub(crate) use variants;
