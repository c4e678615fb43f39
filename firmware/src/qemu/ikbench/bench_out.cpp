#include "bench_out.h"

#include "decimal.h"

namespace ikbench {

void out_write(const char* text) {
    while (*text != '\0') {
        out_put(static_cast<uint8_t>(*text++));
    }
}

void out_u32(uint32_t v) { qemu::write_u32(out_put, v); }
void out_i32(int32_t v) { qemu::write_i32(out_put, v); }
void out_hex64(uint64_t v) { qemu::write_hex64(out_put, v); }

}  // namespace ikbench
