// Where the solve time goes: times each elementary function that the two IK solvers call, with
// the arguments the solvers give it for one target, and prints a "P" line of tick counts:
//   P i | fixed: arc (atan2 and length) asin(S1) asin(S2) | double: atan2 sqrt sin asin(S1) asin(S2)
#pragma once

#include <stdint.h>

#include "fixed.h"

namespace ikbench {

// beta1, beta2: the fixed solver's solution for (x, y), used to form the asin arguments.
void profile_components(uint32_t index, miura::q16_t x, miura::q16_t y, miura::qang_t beta1,
                        miura::qang_t beta2);

}  // namespace ikbench
