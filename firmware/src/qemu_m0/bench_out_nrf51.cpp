// The IK bench's output on the micro:bit: the nRF51 UART (0x40002000), transmit only, polled.
#include "bench_out.h"

namespace ikbench {
namespace {

volatile uint32_t* reg(uint32_t offset) { return reinterpret_cast<volatile uint32_t*>(0x40002000u + offset); }

constexpr uint32_t kTasksStartTx = 0x008u;
constexpr uint32_t kEventsTxdRdy = 0x11Cu;
constexpr uint32_t kEnable = 0x500u;
constexpr uint32_t kTxd = 0x51Cu;
constexpr uint32_t kEnableUart = 4u;
constexpr int kTxWaitPolls = 100000;  // QEMU sets TXDRDY at once; bounded all the same

}  // namespace

void out_init() {
    *reg(kEnable) = kEnableUart;
    *reg(kTasksStartTx) = 1u;
}

void out_put(uint8_t byte) {
    *reg(kEventsTxdRdy) = 0u;
    *reg(kTxd) = byte;
    for (int i = 0; i < kTxWaitPolls && *reg(kEventsTxdRdy) == 0u; ++i) {
    }
}

}  // namespace ikbench
