// Planar kinematics of one segment (model.md sections 3 and 4): closed-form IK from a tip target to
// the two folding angles, and FK back, in fixed point.
//
// Reachability (shared with the host): 0 <= S_i <= 1 and beta_i in
// [beta_min - tol, beta_max + tol], tol = MIURA_BOUNDARY_TOL_QANG (1e-4 deg). An angle inside the
// tolerance band but outside the range is returned clamped onto the limit, as the host does; every
// other target is refused with the first limit it crosses, in the order of IkStatus, and the
// outputs are left untouched. The origin and the negative y axis are unreachable.
//
// Accuracy, default design (tools/bench/ik_accuracy, 122,657 reachable targets of the host's
// float64 reference vectors, on the design as both sides hold it: the host rounds every design
// to these fixed-point formats, miura.model.quantize): beta within 2.8e-5 deg of the reference at
// the requested target (1.9e-6 deg of the host's IK at the Q16.16-rounded target the firmware
// receives), tip within 2.0e-5 mm, no disagreement about reachability on any of 248,289 cases
// (200 IK boundary probes among them); test_kinematics checks a sample of the same vectors. Cost on a Cortex-M3: 379 instructions mean,
// 415 max (tools/bench/ik_cost). Lengths are normalised to the design (Design::len_shift) so S_i carries ~2 LSB of Q1.30 error
// for every design size; beta = 2 asin(S) amplifies that by 2/cos(beta/2), which only matters for
// folding ranges reaching toward 180 deg (resolution 2 sqrt(2^-29) = 8.6e-5 rad at beta = pi).
#ifndef MIURA_KINEMATICS_H
#define MIURA_KINEMATICS_H

#include <stdint.h>

#include "design.h"
#include "fixed.h"
#include "miura_rom.h"
#include "model_constants_gen.h"

namespace miura {

// S_i within this many Q1.30 LSB outside [0, 1] is the IK's own rounding (a pose at beta = 0 or
// beta = pi), taken as 0 or 1; beyond it the side-length limit is crossed.
constexpr int32_t KIN_S_TOL = 4;

// Built from the generated MIURA_IK_STATUSES(X) (host miura.model.kinematics.IkStatus), so that
// names and codes cannot drift from the host's: ok, origin ((0, 0)), behind_base (x = 0, y < 0:
// Theta would be 2 pi), theta_max (|Theta| beyond what the folding range allows), s1_below_0,
// s1_above_1, s2_below_0, s2_above_1, beta1_below_min, beta1_above_max, beta2_below_min,
// beta2_above_max. ik_status_text's switch has no default, so -Wswitch (an error here) catches a
// status without a text.
enum class IkStatus : uint8_t {
#define MIURA_IK_STATUS_ENUMERATOR(name, code) name = code,
    MIURA_IK_STATUSES(MIURA_IK_STATUS_ENUMERATOR)
#undef MIURA_IK_STATUS_ENUMERATOR
};

// How many statuses there are; their codes are 0 .. IK_STATUS_COUNT - 1.
#define MIURA_IK_STATUS_ONE(name, code) +1
constexpr int IK_STATUS_COUNT = 0 MIURA_IK_STATUSES(MIURA_IK_STATUS_ONE);
#undef MIURA_IK_STATUS_ONE
static_assert(static_cast<int>(IkStatus::beta2_above_max) == IK_STATUS_COUNT - 1, "IkStatus codes are 0 .. count - 1");

// Short English text for an IkStatus ("ok", "beta1 below beta_min", ...); never null. A RomStr
// (miura_rom.h): in flash on AVR, read with rom_char/rom_copy; plain memory elsewhere.
RomStr ik_status_text(IkStatus s);

// Folding angles (Q3.28) of the tip target (x, y) (Q16.16). Outs untouched unless ok.
IkStatus kin_ik(const Design& d, q16_t x, q16_t y, qang_t* beta1, qang_t* beta2);

// Whether a pair of folding angles lies in the folding range with the boundary tolerance:
// ok, or the first of beta1_below_min .. beta2_above_max that it crosses.
IkStatus kin_check_beta(const Design& d, qang_t beta1, qang_t beta2);

// Tip (x, y) (Q16.16), bending angle Theta (Q3.28) and arc length s (Q16.16) of a pair of folding
// angles. Angles are saturated to [beta_min, beta_max]: within the tolerance that is the clamping
// the host and the protocol apply; beyond it the caller must refuse them first (kin_check_beta).
// The saturation also keeps |Theta| inside the domain of the arc polynomials. Outs may be null.
void kin_fk(const Design& d, qang_t beta1, qang_t beta2, q16_t* x, q16_t* y, qang_t* theta, q16_t* s);

// kin_fk's Theta alone, bit for bit: the servo loop needs a finger's bend every tick, and the
// tip's sin/cos and chord cost more than the two half-angle sines Theta is made of.
qang_t kin_theta(const Design& d, qang_t beta1, qang_t beta2);

}  // namespace miura

#endif
