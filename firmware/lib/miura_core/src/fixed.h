// Fixed-point formats of the firmware and the helpers that convert and saturate between them.
//
// Formats (the public API uses exactly these three):
//   q16_t  Q16.16, millimetres.      raw = round(v * 2^16); range [-32768, 32768) mm, step 1.5e-5 mm.
//   qang_t Q3.28,  radians.          raw = round(v * 2^28); range [-8, 8) rad, step 3.7e-9 rad.
//   q30_t  Q1.30,  dimensionless.    raw = round(v * 2^30); range [-2, 2), step 9.3e-10.
// Products that can leave 32 bits are formed in int64_t and brought back with fx_sat32(), which
// saturates to [INT32_MIN, INT32_MAX] instead of wrapping: a wrapped angle or length would look
// valid, a saturated one fails every range check downstream.
#ifndef MIURA_FIXED_H
#define MIURA_FIXED_H

#include <limits.h>
#include <stdint.h>

// For a function whose 64-bit temporaries would otherwise be inlined into a caller with a large
// frame: avr-gcc reaches stack slots past 63 bytes only by moving its frame pointer (4-8 bytes of
// code per byte accessed), so on AVR such helpers keep their own, small frame. Elsewhere the
// compiler decides as before.
#if defined(__AVR__)
#define MIURA_OWN_FRAME __attribute__((noinline))
#else
#define MIURA_OWN_FRAME
#endif

// For the 64-bit helpers below that hundreds of call sites use: on AVR every inlined copy is a
// chain of libgcc calls with both operands marshalled through 16 registers (60-100 bytes), where
// a call of one shared copy costs a few instructions and, measured on ik_cycles_avr, about 2 % of
// the time. Constant expressions still evaluate them at compile time.
#if defined(__AVR__)
#define MIURA_FX_CALL __attribute__((noinline))
#else
#define MIURA_FX_CALL
#endif

namespace miura {

typedef int32_t q16_t;
typedef int32_t qang_t;
typedef int32_t q30_t;

constexpr int Q16_FRAC = 16;
constexpr int QANG_FRAC = 28;
constexpr int Q30_FRAC = 30;

// Shifted as int32_t, never as int: int is 16 bits on AVR, where 1 << 16 is undefined.
constexpr q16_t Q16_ONE = static_cast<int32_t>(1) << Q16_FRAC;
constexpr q30_t Q30_ONE = static_cast<int32_t>(1) << Q30_FRAC;
constexpr qang_t QANG_ONE = static_cast<int32_t>(1) << QANG_FRAC;

// round(pi * 2^28) and friends; the Q1.60 value keeps range reduction exact to 1e-18 rad.
constexpr qang_t QANG_PI = 843314857;
constexpr qang_t QANG_HALF_PI = 421657428;
constexpr qang_t QANG_TWO_PI = 1686629713;
constexpr int64_t QANG60_HALF_PI = 1811004864519280711LL;  // round(pi/2 * 2^60)

// Saturates a 64-bit intermediate to the int32 range.
MIURA_FX_CALL constexpr int32_t fx_sat32(int64_t v) {
    return v > INT32_MAX ? INT32_MAX : (v < INT32_MIN ? INT32_MIN : static_cast<int32_t>(v));
}

// Arithmetic right shift with rounding to nearest (ties toward +inf); sh in [1, 62].
MIURA_FX_CALL constexpr int64_t fx_rshift_round(int64_t v, int sh) {
    return (v + (static_cast<int64_t>(1) << (sh - 1))) >> sh;
}

// The same with ties away from zero, so that f(-v) = -f(v) exactly: used wherever the kinematics
// must stay mirror-symmetric in x.
MIURA_FX_CALL constexpr int64_t fx_rshift_round_sym(int64_t v, int sh) {
    return v < 0 ? -fx_rshift_round(-v, sh) : fx_rshift_round(v, sh);
}

// The low 32 bits of v >> sh (0 < sh < 32), i.e. static_cast<int32_t>(v >> sh), written from the two
// 32-bit words: GCC for Cortex-M otherwise keeps the whole 64-bit value alive and multiplies it
// 64 x 64 in the next product (12 instructions a Horner step instead of 4). No saturation: for
// values known to fit.
constexpr int32_t fx_narrow_shift(int64_t v, int sh) {
    return static_cast<int32_t>((static_cast<uint32_t>(static_cast<uint64_t>(v) >> 32) << (32 - sh)) |
                                (static_cast<uint32_t>(static_cast<uint64_t>(v)) >> sh));
}

// Leading zeros of a non-zero 32-bit value. __builtin_clz takes an unsigned int, which is 16 bits
// on AVR (it would truncate v there); unsigned long is the 32-bit type on such targets.
inline int fx_clz32(uint32_t v) {
#if UINT_MAX >= 0xFFFFFFFFUL
    return __builtin_clz(v);
#else
    return __builtin_clzl(v);
#endif
}

// a * b / 2^sh, rounded, saturated to int32.
constexpr int32_t fx_mul_shift(int32_t a, int32_t b, int sh) {
    return fx_sat32(fx_rshift_round(static_cast<int64_t>(a) * b, sh));
}

// Saturating add and subtract: the sum of two valid values must not wrap into another valid value.
constexpr int32_t fx_add_sat(int32_t a, int32_t b) {
    return fx_sat32(static_cast<int64_t>(a) + b);
}
constexpr int32_t fx_sub_sat(int32_t a, int32_t b) {
    return fx_sat32(static_cast<int64_t>(a) - b);
}

// A positive scale factor mant * 2^-shift, with mant normalised into [2^30, 2^31) so that every
// scale keeps 31 significant bits whatever its magnitude. Used for the reciprocals a design
// precomputes (1/(2mh), m*h/r_d, 1/r_p) so that the hot path multiplies instead of dividing.
struct Scale {
    int32_t mant;
    int32_t shift;  // in [0, 62]
};

// v * scale, rounded (ties away from zero: odd in v), in 64 bits without saturation; exact for
// |v| < 2^32 (product < 2^63).
MIURA_FX_CALL constexpr int64_t fx_scale64(int64_t v, Scale s) {
    return s.shift == 0 ? v * s.mant : fx_rshift_round_sym(v * s.mant, s.shift);
}

// v * scale, rounded, saturated to int32; |v| < 2^32.
constexpr int32_t fx_scale(int64_t v, Scale s) {
    return fx_sat32(fx_scale64(v, s));
}

// Builds the Scale equal to num / den * 2^pow2, rounded to 31 significant bits. Returns false
// (and leaves *out alone) unless num > 0, 0 < den < 2^62 and the value lies in [2^-32, 2^31).
// Configuration time only: it is a bounded bit-serial long division.
bool fx_make_scale(uint64_t num, uint64_t den, int pow2, Scale* out);

// v / 1000000 truncated toward zero, exactly as C's division, for any int64 v, by a 64-bit
// reciprocal: a Cortex-M has no 64-bit divide, and libgcc's costs about 100 instructions (the
// servo loop divides microsecond products by 10^6 every tick).
int64_t fx_div_million(int64_t v);

// a / b, b > 0, exactly as C's division. A Cortex-M3 divides 32 bits by 32 in hardware;
// libgcc's 64-bit division takes hundreds of instructions for what two 32-bit divides and a
// few multiplies give exactly (the trajectory planner's and step's quotients, the codecs'
// angle <-> step conversions): libgcc's only for a b beyond 32 bits, and on AVR, where it is
// the shortest code.
uint64_t fx_udiv64(uint64_t a, uint64_t b);

// round(num / den), halves away from zero, bit for bit (num +- den / 2) / den in 64 bits cast
// to 32 (a quotient beyond 32 bits is a reading far outside any servo's range: the range
// checks refuse it either way). den > 0, |num| + den / 2 < 2^63 (as the 64-bit formula needs).
int32_t fx_div_round(int64_t num, uint32_t den);

}  // namespace miura

#endif
