#include "cmsdk_uart.h"

#include "systick.h"

namespace qemu {
namespace {

struct UartRegs {
    volatile uint32_t data;
    volatile uint32_t state;
    volatile uint32_t ctrl;
    volatile uint32_t intclear;  // reads as INTSTATUS
    volatile uint32_t bauddiv;
};

UartRegs* const kUart0 = reinterpret_cast<UartRegs*>(0x40004000u);
volatile uint32_t* const kNvicIser0 = reinterpret_cast<volatile uint32_t*>(0xE000E100u);

constexpr uint32_t kStateTxFull = 1u << 0;
constexpr uint32_t kStateRxFull = 1u << 1;
constexpr uint32_t kCtrlTxEnable = 1u << 0;
constexpr uint32_t kCtrlRxEnable = 1u << 1;
constexpr uint32_t kCtrlRxIrq = 1u << 3;
constexpr uint32_t kIntRx = 1u << 1;
constexpr uint32_t kUart0RxIrq = 0;

static_assert((kRxCapacity & (kRxCapacity - 1u)) == 0u, "ring indices wrap by masking");

// Single producer (the RX interrupt) and single consumer (the main loop): each side writes only
// its own index, so no lock is needed on a single core.
uint8_t g_rx[kRxCapacity];
volatile uint32_t g_rx_head = 0;  // written by the ISR
volatile uint32_t g_rx_tail = 0;  // written by the reader
volatile uint32_t g_rx_dropped = 0;

}  // namespace

void uart0_init(uint32_t baud) {
    kUart0->ctrl = 0;
    kUart0->bauddiv = kCoreClockHz / (baud ? baud : 115200u);
    kUart0->intclear = 0xFu;
    kUart0->ctrl = kCtrlTxEnable | kCtrlRxEnable | kCtrlRxIrq;
    *kNvicIser0 = 1u << kUart0RxIrq;
}

void uart0_put(uint8_t byte) {
    while (kUart0->state & kStateTxFull) {
    }
    kUart0->data = byte;
}

void uart0_write(const uint8_t* data, size_t len) {
    for (size_t i = 0; i < len; ++i) {
        uart0_put(data[i]);
    }
}

void uart0_write(const char* text) {
    // Harness strings are literals; the bound only guards against a missing terminator.
    for (size_t i = 0; i < 4096u && text[i] != '\0'; ++i) {
        uart0_put(static_cast<uint8_t>(text[i]));
    }
}

size_t uart0_available() { return (g_rx_head - g_rx_tail) & (2u * kRxCapacity - 1u); }

size_t uart0_read(uint8_t* buf, size_t max) {
    size_t n = 0;
    uint32_t tail = g_rx_tail;
    const uint32_t head = g_rx_head;
    while (n < max && tail != head) {
        buf[n++] = g_rx[tail & (kRxCapacity - 1u)];
        tail = (tail + 1u) & (2u * kRxCapacity - 1u);
    }
    g_rx_tail = tail;
    return n;
}

uint32_t uart0_dropped() { return g_rx_dropped; }

void uart0_wait_rx() {
    // Interrupts are masked while checking, so a byte that lands between the check and wfi
    // still wakes the core (wfi wakes on a pending interrupt even when masked).
    __asm__ volatile("cpsid i" ::: "memory");
    if (uart0_available() == 0u) {
        __asm__ volatile("wfi" ::: "memory");
    }
    __asm__ volatile("cpsie i" ::: "memory");
}

void uart0_write_u32(uint32_t v) {
    char digits[10];
    int n = 0;
    do {
        digits[n++] = static_cast<char>('0' + v % 10u);
        v /= 10u;
    } while (v != 0u && n < 10);
    while (n > 0) {
        uart0_put(static_cast<uint8_t>(digits[--n]));
    }
}

void uart0_write_i32(int32_t v) {
    if (v < 0) {
        uart0_put('-');
        uart0_write_u32(0u - static_cast<uint32_t>(v));
    } else {
        uart0_write_u32(static_cast<uint32_t>(v));
    }
}

void uart0_write_hex64(uint64_t v) {
    static const char kHex[] = "0123456789abcdef";
    for (int shift = 60; shift >= 0; shift -= 4) {
        uart0_put(static_cast<uint8_t>(kHex[(v >> shift) & 0xFu]));
    }
}

}  // namespace qemu

extern "C" void UART0RX_IRQHandler() {
    using namespace qemu;
    kUart0->intclear = kIntRx;  // clear first: a byte arriving while draining re-raises it
    for (int guard = 0; guard < 64 && (kUart0->state & kStateRxFull); ++guard) {
        const uint8_t byte = static_cast<uint8_t>(kUart0->data);
        const uint32_t head = g_rx_head;
        if (((head - g_rx_tail) & (2u * kRxCapacity - 1u)) >= kRxCapacity) {
            g_rx_dropped = g_rx_dropped + 1u;
            continue;
        }
        g_rx[head & (kRxCapacity - 1u)] = byte;
        g_rx_head = (head + 1u) & (2u * kRxCapacity - 1u);
    }
}
