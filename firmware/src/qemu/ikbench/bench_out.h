// The IK bench's text output, one byte at a time through the board's UART: out_init and out_put
// come from the board (bench_out_cmsdk.cpp on the MPS2 AN385, qemu_m0/bench_out_nrf51.cpp on the
// micro:bit), the rest is shared (bench_out.cpp).
#pragma once

#include <stdint.h>

namespace ikbench {

void out_init();
void out_put(uint8_t byte);

void out_write(const char* text);
void out_u32(uint32_t v);
void out_i32(int32_t v);
void out_hex64(uint64_t v);

}  // namespace ikbench
