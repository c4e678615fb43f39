// Fixed-point elementary functions for the kinematics: sqrt/hypot, atan2, sin/cos, asin, and the
// two even functions of the arc, u/sin(u) and sin(u)/u. No division in any of them except one
// 32-bit hardware UDIV in fx_atan2 / fx_arc (Cortex-M3 has UDIV; no 64-bit division anywhere here).
//
// Method, chosen by measurement: minimax polynomials in t = x^2 (tables in fixmath_poly.h), after
// range reduction, evaluated by an unrolled Horner rule of one SMLAL and three more instructions
// a step. On a Cortex-M3 (arm-none-eabi-g++ 12 -O2, QEMU mps2-an385 -icount, tools/bench/ik_cost)
// the IK's arc (fx_arc: angle and length from one atan polynomial) costs 138 instructions where
// fx_atan2 + fx_hypot_shifted + fx_u_over_sin_u cost 277; a CORDIC vectoring loop giving angle and
// magnitude is 12 instructions a step, about 375 for the 30 steps of the same resolution. asin is a
// polynomial too (about 72 instructions a call; its half-angle root for |s| > 1/2 is a line seed
// and two Newton steps, 2 LSB, not the exact fx_sqrt_u64): CORDIC arcsine needs double iterations
// and loses accuracy near 1, where beta_max lives. Whole kin_ik: 379 instructions mean (334-415).
//
// Error bounds (measured against <cmath> in firmware/test/test_fixmath, asserted there):
//   fx_sqrt_u64   exact floor(sqrt(v))
//   fx_hypot      exact round(sqrt(x^2 + y^2)); fx_hypot_shifted the same times 2^k
//   fx_atan2      |error| <= 3 LSB of Q3.28 (1.2e-8 rad), any inputs
//   fx_sin/cos    |error| <= 3 LSB of Q1.30 (2.8e-9), any qang_t
//   fx_asin       |error| <= 4 LSB of Q3.28 (1.5e-8 rad) on [-1, 1] given exact input; near |s| = 1
//                 asin itself amplifies input rounding (d asin / ds -> inf), see the tests
//   fx_u_over_sin_u, fx_sinc  relative error <= 1e-8 for |u| <= FX_ARC_U_MAX
// Saturation: out-of-domain inputs are saturated to the domain edge (documented per function);
// no function wraps or returns garbage for any int32 input.
#ifndef MIURA_FIXMATH_H
#define MIURA_FIXMATH_H

#include <stdint.h>

#include "fixed.h"

namespace miura {

// Domain of fx_u_over_sin_u and fx_sinc: |u| <= 2 rad, i.e. |Theta| <= 4 rad (229 deg) per segment.
constexpr qang_t FX_ARC_U_MAX = 2 * QANG_ONE;

// floor(sqrt(v)) for any 64-bit v.
uint32_t fx_sqrt_u64(uint64_t v);

// round(sqrt(x^2 + y^2)) for any two values of the same Q format, in that format. Unsigned because
// the result reaches 2^31.5 for extreme inputs; x^2 + y^2 is formed in 64 bits.
uint32_t fx_hypot(int32_t x, int32_t y);

// round(sqrt(x^2 + y^2) * 2^k) for k in [0, 15], when that is below 2^31 (then true, else false and
// *out untouched): the chord with k extra fraction bits, for lengths normalised to a design.
bool fx_hypot_shifted(int32_t x, int32_t y, int k, uint32_t* out);

// atan2(y, x) with the <cmath> argument order and quadrants, for any two values of the same format;
// Q3.28 in (-pi, pi]. atan2(0, 0) = 0.
qang_t fx_atan2(int32_t y, int32_t x);

// The circular arc that leaves the origin along +y and passes through (x, y), as the IK needs it:
// half its bending angle u = atan2(x, y) (Q3.28, the <cmath> atan2 with x, y swapped) and its length
// s = den * f, with den = max(|x|, |y|) (the inputs' format) and f (Q3.29, unsigned). With r = min / max of
// |x|, |y| and t = r^2, the chord is c = den sqrt(1 + t) and sin|u| = r / sqrt(1 + t) (|x| <= |y|)
// or 1 / sqrt(1 + t) (|x| > |y|), so s = c u / sin(u) = den (1 + t) atan(r)/r, resp.
// den (1 + t) |u|: the atan polynomial gives the length too, with no square root and no u/sin(u).
// f is defined for |u| < 3 pi / 4; beyond (|x| <= -y) f = 0. (0, 0) gives all zeros.
// Error: u is exactly fx_atan2(x, y); f relative <= 1e-8 (test_fixmath), like u/sin(u).
struct FxArc {
    qang_t u;
    uint32_t den;
    uint32_t f;
};
FxArc fx_arc(int32_t x, int32_t y);

// sin and cos of any qang_t (|a| < 8 rad), Q1.30.
void fx_sincos(qang_t a, q30_t* s, q30_t* c);
q30_t fx_sin(qang_t a);
q30_t fx_cos(qang_t a);

// asin(s) for s in Q1.30, Q3.28 in [-pi/2, pi/2]; |s| > 1 saturates to +-pi/2.
qang_t fx_asin(q30_t s);

// u / sin(u) in Q3.29 (value = raw / 2^29), 1 at u = 0, no 0/0; |u| > FX_ARC_U_MAX saturates.
int32_t fx_u_over_sin_u(qang_t u);

// sin(u) / u in Q1.30, 1 at u = 0; |u| > FX_ARC_U_MAX saturates.
q30_t fx_sinc(qang_t u);

}  // namespace miura

#endif
