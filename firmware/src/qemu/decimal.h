// Decimal and hex formatting for harness output without printf (which pulls in too much of libc),
// over any byte sink `put(uint8_t)`: the CMSDK UART driver and the IK bench's output share it.
#pragma once

#include <stdint.h>

namespace qemu {

template <typename Put>
void write_u32(Put put, uint32_t v) {
    char digits[10];
    int n = 0;
    do {
        digits[n++] = static_cast<char>('0' + v % 10u);
        v /= 10u;
    } while (v != 0u && n < 10);
    while (n > 0) {
        put(static_cast<uint8_t>(digits[--n]));
    }
}

template <typename Put>
void write_i32(Put put, int32_t v) {
    if (v < 0) {
        put(static_cast<uint8_t>('-'));
        write_u32(put, 0u - static_cast<uint32_t>(v));
    } else {
        write_u32(put, static_cast<uint32_t>(v));
    }
}

template <typename Put>
void write_hex64(Put put, uint64_t v) {
    static const char kHex[] = "0123456789abcdef";
    for (int shift = 60; shift >= 0; shift -= 4) {
        put(static_cast<uint8_t>(kHex[(v >> shift) & 0xFu]));
    }
}

}  // namespace qemu
