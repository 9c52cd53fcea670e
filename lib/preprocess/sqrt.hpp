// Square root of a value known to be >= 0, without the errno branch of std::sqrt: that branch
// calls the library on a negative input, and a call in a summation loop makes GCC keep the
// loop's accumulators in memory. Correctly rounded either way, so the same bits.
#pragma once
#include <cmath>
#if defined(__SSE2__) && !defined(FLUIDRAY_NO_SIMD)
#include <emmintrin.h>
#endif

namespace fluidray::detail {

inline double sqrt_nonneg(double x) {
#if defined(__SSE2__) && !defined(FLUIDRAY_NO_SIMD)
    const __m128d v = _mm_set_sd(x);
    return _mm_cvtsd_f64(_mm_sqrt_sd(v, v));
#else
    return std::sqrt(x);
#endif
}

} // namespace fluidray::detail
