// Layout of the bench input that tools/bench/ik_cost loads at __host_input (mps2_an385.ld)
// before reset. Little-endian, no padding; the host packs it with the same offsets.
#pragma once

#include <stdint.h>

namespace ikbench {

constexpr uint32_t kMagic = 0x31424B49u;  // "IKB1"
constexpr uint32_t kMaxTargets = 8192;

struct Input {
    uint32_t magic;
    uint32_t count;                 // targets that follow, <= kMaxTargets
    int32_t design[8];              // DesignParams: n, m, a0, b0, a1, b1 (Q16.16), beta range (Q3.28)
    double ikd[6];                  // IkdDesign: mh, r_d, beta_min, beta_max, theta_max, tol
    int32_t target[kMaxTargets][2];  // x, y, Q16.16 mm
};

static_assert(sizeof(Input) == 8 + 32 + 48 + 8 * kMaxTargets, "the host packs this layout");

}  // namespace ikbench
