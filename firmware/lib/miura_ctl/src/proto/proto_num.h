// Decimal numbers straight to fixed point and back, with integer arithmetic only: the command
// layer never touches libc floating point (no strtod, no float printf).
#pragma once

#include <stddef.h>
#include <stdint.h>

#include "proto_gen.h"

namespace miura {

// A JSON number literal as an exact decimal: (-1)^neg * mant * 10^exp, plus `sticky` when
// significant digits beyond the 19 kept were non-zero (the value is then slightly larger in
// magnitude than mant * 10^exp; it only matters for range checks and ties).
struct ProtoNum {
    bool neg;
    bool sticky;
    bool integer;   // written as an integer literal: no fraction, no exponent
    uint64_t mant;
    int32_t exp;
};

// Scans a complete JSON number (RFC 8259 grammar: no leading zeros, no '+', no bare '.').
// False when s[0..n) is anything else.
bool proto_num_scan(const char* s, size_t n, ProtoNum* out);

// Exact comparison with a decimal limit: -1, 0 or +1.
int proto_num_cmp(const ProtoNum& a, const ProtoDec& b);

// The integer value of an integer literal; false when it is not one or exceeds int64.
bool proto_num_to_int(const ProtoNum& a, int64_t* out);

enum class ProtoUnit : uint8_t { mm, deg };

// round(value * scale) with ties away from zero: mm -> Q16.16, deg -> Q3.28 radians.
// Call after the range check; saturates to int32 rather than wrap.
int32_t proto_num_to_fixed(const ProtoNum& a, ProtoUnit unit);

// Fixed point to millionths of the unit (micro-mm, micro-degrees), rounded half away from zero.
int64_t proto_fixed_to_micro(int32_t raw, ProtoUnit unit);

// Writes micro / 10^6 as a JSON number without trailing zeros ("-12.5", "120", "0.000001").
// Returns the length written (at most 24), or 0 when cap is too small.
size_t proto_fmt_micro(char* buf, size_t cap, int64_t micro);

// Writes a signed integer in decimal; returns the length (at most 20), 0 when cap is too small.
size_t proto_fmt_int(char* buf, size_t cap, int64_t v);

}  // namespace miura
