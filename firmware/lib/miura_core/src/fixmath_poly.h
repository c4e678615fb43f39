// Minimax polynomial coefficients of fixmath.cpp, and the one Horner evaluator they share.
// Internal header: include fixmath.h instead.
//
// Every polynomial is in t = (reduced argument)^2 scaled into [0, 1], given in Q2.30, and has its
// value at t = 0 pinned to exactly 1 (no error for a straight tube or a tiny angle); the
// coefficients are Q2.30 (value = raw / 2^30) except kUOverSinU, which is Q3.29 because u/sin(u)
// reaches 2.2. The literals are printed by firmware/lib/miura_core/tools/fit_poly.py (Lawson's
// weighted minimax fit, then rounding and an exact emulation of fx_horner); its printed error is
// quoted beside each table. Change a degree there, never by hand here.
#ifndef MIURA_FIXMATH_POLY_H
#define MIURA_FIXMATH_POLY_H

#include <stdint.h>

#include "fixed.h"
#include "miura_rom.h"

namespace miura {
namespace poly {

// atan(r)/r, t = r^2 in [0, 1]; degree 9, |error| <= 3.7e-9, unweighted: fx_arc takes the arc
// length from this polynomial itself, so its relative error matters, not only r times it (the atan
// error). Fitted to the atan error instead it gave 2.5e-9 rad but 5.7e-9 relative at r = 0.47;
// degree 10 would overflow the Horner partial sums.
constexpr int32_t kAtan[] = {1073741824, -357913603, 214733747, -153171907, 117656082, -90403261, 62528881, -33775310, 11880356, -1961956};
// asin(w)/w, t = w^2 in [0, 1/4]; degree 5, |asin error| <= 1.8e-9 rad (0.5 LSB of Q3.28; degree
// 6 gave 4.0e-10 for 4 more instructions a call).
constexpr int32_t kAsin[] = {1073741824, 178958633, 80456304, 49078363, 24848839, 46990207};
// sin(r)/r, t = r^2 in [0, (pi/4)^2]; degree 4, |sin error| <= 7.1e-10.
constexpr int32_t kSin[] = {1073741824, -178956970, 8947843, -213020, 2916};
// cos(r), t = r^2 in [0, (pi/4)^2]; degree 4, |cos error| <= 9.6e-10.
constexpr int32_t kCos[] = {1073741824, -536870909, 44739196, -1491080, 26189};
// u/sin(u) (Q3.29), t = u^2 / 4 in [0, 1]; degree 9, relative error <= 6.2e-9.
constexpr int32_t kUOverSinU[] = {536870912, 357914268, 167013245, 70629382, 27641336, 16250923, -5137782, 14786486, -8608327, 3487305};
// sin(u)/u, t = u^2 / 4 in [0, 1]; degree 5, |error| <= 2.2e-9.
constexpr int32_t kSinc[] = {1073741824, -715827866, 143165344, -13633741, 755314, -25536};

// Sum of |c|: bounds every partial Horner sum for t in [0, 1], so below 2^31 nothing overflows.
template <int N>
constexpr int64_t abs_sum(const int32_t (&c)[N]) {
    int64_t s = 0;
    for (int i = 0; i < N; ++i) {
        s += c[i] < 0 ? -static_cast<int64_t>(c[i]) : c[i];
    }
    return s;
}
static_assert(abs_sum(kAtan) < INT32_MAX, "atan partial sums overflow");
static_assert(abs_sum(kAsin) < INT32_MAX, "asin partial sums overflow");
static_assert(abs_sum(kSin) < INT32_MAX, "sin partial sums overflow");
static_assert(abs_sum(kCos) < INT32_MAX, "cos partial sums overflow");
static_assert(abs_sum(kUOverSinU) < INT32_MAX, "u/sin(u) partial sums overflow");
static_assert(abs_sum(kSinc) < INT32_MAX, "sinc partial sums overflow");

// A coefficient table widened for Horner's rule: c * 2^30 + 2^29, so that one multiply-accumulate
// (SMLAL on a Cortex-M3) both adds the coefficient and rounds the product.
// The widened tables are MIURA_ROM (flash on AVR, read with rom_get; plain constants elsewhere).
template <int N>
struct Wide {
    int64_t c[N];
    constexpr explicit Wide(const int32_t (&src)[N]) : c{} {
        for (int i = 0; i < N; ++i) {
            c[i] = static_cast<int64_t>(src[i]) * (static_cast<int64_t>(1) << 30) + (static_cast<int64_t>(1) << 29);
        }
    }
};

template <int N>
constexpr Wide<N> widen(const int32_t (&src)[N]) {
    return Wide<N>(src);
}

#if defined(__AVR__)
// On AVR one loop (fixmath.cpp) serves every table: there each unrolled step is a chain of libgcc
// 64-bit calls, about 100 bytes of code, and the loop's own cost is a few cycles of a step's
// several hundred. Same steps, same results as the unrolled rule below.
int32_t horner_rom(const int64_t* c, int n, int32_t t);

template <int N>
inline int32_t horner(const Wide<N>& w, int32_t t) {
    return horner_rom(w.c, N, t);
}
#else
// Step K of the unrolled rule, then K - 1 down to 0. A class template with the end (K = -1)
// specialised rather than `if constexpr`: gcc-avr 5.4 (the Arduino AVR toolchain) has no
// `if constexpr`, and this unrolls to exactly the same steps.
template <int K>
struct HornerStep {
    template <int N>
    static inline int32_t run(const Wide<N>& w, int32_t acc, int32_t t) {
        acc = fx_narrow_shift(rom_get(w.c[K]) + static_cast<int64_t>(acc) * t, 30);
        return HornerStep<K - 1>::run(w, acc, t);
    }
};
template <>
struct HornerStep<-1> {
    template <int N>
    static inline int32_t run(const Wide<N>&, int32_t acc, int32_t) {
        return acc;
    }
};

// c[0] + c[1] t + ... in the coefficients' format; t in Q2.30 within [0, 2^30]. Each step is
// acc = c[k] + round(acc * t / 2^30), exactly as tools/fit_poly.py emulates it, unrolled at
// compile time (about 4 instructions a step on a Cortex-M3 instead of 12 for the loop).
template <int N>
inline int32_t horner(const Wide<N>& w, int32_t t) {
    // An empty asm hides what GCC knows of t's range (no instruction): knowing t >= 0 it would
    // multiply with UMULL plus a sign fix-up in every step instead of one SMLAL.
    __asm__("" : "+r"(t));
    return HornerStep<N - 2>::run(w, static_cast<int32_t>(rom_get(w.c[N - 1]) >> 30), t);
}
#endif

constexpr auto kAtanW MIURA_ROM = widen(kAtan);
constexpr auto kAsinW MIURA_ROM = widen(kAsin);
constexpr auto kSinW MIURA_ROM = widen(kSin);
constexpr auto kCosW MIURA_ROM = widen(kCos);
constexpr auto kUOverSinUW MIURA_ROM = widen(kUOverSinU);
constexpr auto kSincW MIURA_ROM = widen(kSinc);

}  // namespace poly
}  // namespace miura

#endif
