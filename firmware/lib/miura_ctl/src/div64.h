// 64-bit by 32-bit division for the servo loop. A Cortex-M3 divides 32 bits by 32 in hardware;
// libgcc's 64-bit division takes hundreds of instructions for what two 32-bit divides and a
// few multiplies give exactly (the trajectory planner's and step's quotients, the codecs'
// angle <-> step conversions). The AVR image keeps libgcc's, the shortest code there.
#pragma once

#include <stdint.h>

namespace miura {

// floor(a / d), d > 0, bit for bit C's a / d; libgcc's division only for a d beyond 32 bits.
uint64_t udiv64(uint64_t a, uint64_t d);

// round(num / den), halves away from zero, bit for bit (num +- den / 2) / den in 64 bits cast
// to 32 (a quotient beyond 32 bits is a reading far outside any servo's range: the range
// checks refuse it either way). den > 0, |num| + den / 2 < 2^63 (as the 64-bit formula needs).
int32_t div_round(int64_t num, uint32_t den);

}  // namespace miura
