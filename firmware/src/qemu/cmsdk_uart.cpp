#include "cmsdk_uart.h"

#include "decimal.h"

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

volatile uint32_t* const kNvicIser0 = reinterpret_cast<volatile uint32_t*>(0xE000E100u);

constexpr uint32_t kStateTxFull = 1u << 0;
constexpr uint32_t kStateRxFull = 1u << 1;
constexpr uint32_t kCtrlTxEnable = 1u << 0;
constexpr uint32_t kCtrlRxEnable = 1u << 1;
constexpr uint32_t kCtrlRxIrq = 1u << 3;
constexpr uint32_t kIntRx = 1u << 1;

static_assert((kRxCapacity & (kRxCapacity - 1u)) == 0u, "ring indices wrap by masking");
constexpr uint32_t kIndexMask = 2u * kRxCapacity - 1u;  // one lap more than the ring: full != empty

// One UART and its receive ring. Single producer (the RX interrupt) and single consumer (the
// main loop): each side writes only its own index, so no lock is needed on a single core.
struct Ring {
    uint8_t rx[kRxCapacity];
    volatile uint32_t head;  // written by the ISR
    volatile uint32_t tail;  // written by the reader
    volatile uint32_t dropped;
};

struct Port {
    UartRegs* regs;
    uint32_t irq;  // RX interrupt number (AN385: UART0 0, UART1 2; TX is one above)
    Ring& ring;    // zero-initialised (.bss), so the rings cost no flash for .data
};

Ring g_ring0;
Ring g_ring1;
const Port g_uart0{reinterpret_cast<UartRegs*>(0x40004000u), 0u, g_ring0};
const Port g_uart1{reinterpret_cast<UartRegs*>(0x40005000u), 2u, g_ring1};

void port_init(const Port& p, uint32_t baud) {
    p.regs->ctrl = 0;
    p.regs->bauddiv = kCoreClockHz / (baud ? baud : 115200u);
    p.regs->intclear = 0xFu;
    p.regs->ctrl = kCtrlTxEnable | kCtrlRxEnable | kCtrlRxIrq;
    *kNvicIser0 = 1u << p.irq;
}

void port_put(const Port& p, uint8_t byte) {
    while (p.regs->state & kStateTxFull) {
    }
    p.regs->data = byte;
}

size_t port_available(const Port& p) { return (p.ring.head - p.ring.tail) & kIndexMask; }

size_t port_read(const Port& p, uint8_t* buf, size_t max) {
    Ring& r = p.ring;
    size_t n = 0;
    uint32_t tail = r.tail;
    const uint32_t head = r.head;
    while (n < max && tail != head) {
        buf[n++] = r.rx[tail & (kRxCapacity - 1u)];
        tail = (tail + 1u) & kIndexMask;
    }
    r.tail = tail;
    return n;
}

void port_isr(const Port& p) {
    Ring& r = p.ring;
    p.regs->intclear = kIntRx;  // clear first: a byte arriving while draining re-raises it
    for (int guard = 0; guard < 64 && (p.regs->state & kStateRxFull); ++guard) {
        const uint8_t byte = static_cast<uint8_t>(p.regs->data);
        const uint32_t head = r.head;
        if (((head - r.tail) & kIndexMask) >= kRxCapacity) {
            r.dropped = r.dropped + 1u;
            continue;
        }
        r.rx[head & (kRxCapacity - 1u)] = byte;
        r.head = (head + 1u) & kIndexMask;
    }
}

// Interrupts are masked while checking, so a byte that lands between the check and wfi still
// wakes the core (wfi wakes on a pending interrupt even when masked).
template <typename Idle>
void sleep_if(Idle idle) {
    __asm__ volatile("cpsid i" ::: "memory");
    if (idle()) {
        __asm__ volatile("wfi" ::: "memory");
    }
    __asm__ volatile("cpsie i" ::: "memory");
}

}  // namespace

void uart0_init(uint32_t baud) { port_init(g_uart0, baud); }
void uart0_put(uint8_t byte) { port_put(g_uart0, byte); }

void uart0_write(const uint8_t* data, size_t len) {
    for (size_t i = 0; i < len; ++i) {
        port_put(g_uart0, data[i]);
    }
}

void uart0_write(const char* text) {
    // Harness strings are literals; the bound only guards against a missing terminator.
    for (size_t i = 0; i < 4096u && text[i] != '\0'; ++i) {
        port_put(g_uart0, static_cast<uint8_t>(text[i]));
    }
}

size_t uart0_available() { return port_available(g_uart0); }
size_t uart0_read(uint8_t* buf, size_t max) { return port_read(g_uart0, buf, max); }
uint32_t uart0_dropped() { return g_ring0.dropped; }

void uart0_wait_rx() {
    sleep_if([] { return port_available(g_uart0) == 0u; });
}

void uart1_init(uint32_t baud) { port_init(g_uart1, baud); }

void uart1_write(const uint8_t* data, size_t len) {
    for (size_t i = 0; i < len; ++i) {
        port_put(g_uart1, data[i]);
    }
}

size_t uart1_read(uint8_t* buf, size_t max) { return port_read(g_uart1, buf, max); }
size_t uart1_available() { return port_available(g_uart1); }
bool uart1_tx_idle() { return (g_uart1.regs->state & kStateTxFull) == 0u; }
uint32_t uart1_dropped() { return g_ring1.dropped; }

void wait_rx_any() {
    sleep_if([] { return port_available(g_uart0) == 0u && port_available(g_uart1) == 0u; });
}

void uart0_write_u32(uint32_t v) { write_u32(uart0_put, v); }
void uart0_write_i32(int32_t v) { write_i32(uart0_put, v); }
void uart0_write_hex64(uint64_t v) { write_hex64(uart0_put, v); }

}  // namespace qemu

extern "C" void UART0RX_IRQHandler() { qemu::port_isr(qemu::g_uart0); }
extern "C" void UART1RX_IRQHandler() { qemu::port_isr(qemu::g_uart1); }
