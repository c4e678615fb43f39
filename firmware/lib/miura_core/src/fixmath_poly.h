// Minimax polynomial coefficients of fixmath.cpp, and the one Horner evaluator they share.
// Internal header: include fixmath.h instead.
//
// Every polynomial is in t = (reduced argument)^2 scaled into [0, 1], given in Q2.30; the
// coefficients are Q2.30 (value = raw / 2^30) except kUOverSinU, which is Q3.29 because u/sin(u)
// reaches 2.2. The literals are printed by firmware/lib/miura_core/tools/fit_poly.py (Lawson's
// weighted minimax fit, then rounding and an exact emulation of fx_horner); its printed error is
// quoted beside each table. Change a degree there, never by hand here.
#ifndef MIURA_FIXMATH_POLY_H
#define MIURA_FIXMATH_POLY_H

#include <stdint.h>

namespace miura {
namespace poly {

// atan(r)/r, t = r^2 in [0, 1]; degree 9, |atan error| <= 3.4e-9 rad.
constexpr int32_t kAtan[] = {1073741803, -357912299, 214710105, -152978388, 116801741,
                             -88194591,  59085968,   -30591733, 10272851,   -1620601};
// asin(w)/w, t = w^2 in [0, 1/4]; degree 6, |asin error| <= 4.4e-10 rad.
constexpr int32_t kAsin[] = {1073741826, 178956653, 80543897, 47692383,
                             34867057,   13224360,  43082305};
// sin(r)/r, t = r^2 in [0, (pi/4)^2]; degree 4, |sin error| <= 6.8e-10.
constexpr int32_t kSin[] = {1073741824, -178956970, 8947841, -213016, 2914};
// cos(r), t = r^2 in [0, (pi/4)^2]; degree 4, |cos error| <= 8.9e-10.
constexpr int32_t kCos[] = {1073741824, -536870908, 44739189, -1491064, 26178};
// u/sin(u) (Q3.29), t = u^2 / 4 in [0, 1]; degree 9, relative error <= 6.0e-9.
constexpr int32_t kUOverSinU[] = {536870910, 357914431, 167010177, 70655169, 27525254,
                                  16555683,  -5618925,  15236205,  -8837530, 3536375};
// sin(u)/u, t = u^2 / 4 in [0, 1]; degree 5, |error| <= 2.1e-9.
constexpr int32_t kSinc[] = {1073741824, -715827859, 143165304, -13633648, 755220, -25502};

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

// c[0] + c[1] t + ... in the coefficients' format; t in Q2.30 within [0, 2^30].
template <int N>
inline int32_t horner(const int32_t (&c)[N], int32_t t) {
    int32_t acc = c[N - 1];
    for (int k = N - 2; k >= 0; --k) {
        acc = c[k] + static_cast<int32_t>((static_cast<int64_t>(acc) * t + (1 << 29)) >> 30);
    }
    return acc;
}

}  // namespace poly
}  // namespace miura

#endif
