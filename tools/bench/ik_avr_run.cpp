// Bench-only ATmega2560 program of tools/bench/ik_cost, run in simavr: times miura::kin_ik (the
// core's fixed point) and ikd_solve (the closed form in C `double`, which avr-gcc makes a 32-bit
// float) on each target of the generated ik_avr_targets.h, in CPU cycles from Timer1 at clk/1
// with its overflows counted, and prints one line per target on USART0, which simavr echoes
// (ik_avr_mcu.c tells simavr the core and clock). Sleeps with interrupts off at the end, which ends simavr.
#include <avr/interrupt.h>
#include <avr/io.h>
#include <avr/pgmspace.h>
#include <avr/sleep.h>
#include <stdint.h>

#include "design.h"
#include "ik_avr_targets.h"
#include "ik_double.h"
#include "kinematics.h"

namespace {

volatile uint16_t g_overflows = 0;

uint32_t cycles() {
    const uint8_t sreg = SREG;
    cli();
    uint16_t lo = TCNT1;
    uint16_t hi = g_overflows;
    if ((TIFR1 & _BV(TOV1)) && lo < 0x8000u) ++hi;  // wrapped after cli, before the read
    SREG = sreg;
    return (static_cast<uint32_t>(hi) << 16) | lo;
}

// USART0 at 115200 baud, polled (simavr prints what it sends, line by line).
void put(char c) {
    while (!(UCSR0A & _BV(UDRE0))) {
    }
    UDR0 = static_cast<uint8_t>(c);
}

void put_text(const char* s) {
    while (*s) put(*s++);
}

void put_i32(int32_t v) {
    char digits[11];
    int n = 0;
    uint32_t u = v < 0 ? 0u - static_cast<uint32_t>(v) : static_cast<uint32_t>(v);
    do {
        digits[n++] = static_cast<char>('0' + u % 10u);
        u /= 10u;
    } while (u != 0u && n < 11);
    put(' ');
    if (v < 0) put('-');
    while (n > 0) put(digits[--n]);
}

inline void barrier() { __asm__ volatile("" ::: "memory"); }

}  // namespace

ISR(TIMER1_OVF_vect) { g_overflows = g_overflows + 1u; }

int main() {
    UBRR0 = 8;  // 16 MHz / (16 * (8 + 1)) = 111 kBd, the nearest to 115200
    UCSR0B = _BV(TXEN0);
    TCCR1A = 0;
    TCCR1B = _BV(CS10);  // clk/1
    TIMSK1 = _BV(TOIE1);
    sei();
    miura::Design design;
    const miura::DesignParams p{kDesign[0], kDesign[1], kDesign[2], kDesign[3],
                                kDesign[4], kDesign[5], kDesign[6], kDesign[7]};
    if (miura::design_init(p, &design) != miura::DesignError::ok) {
        put_text("E design_init\n");
    }
    const IkdDesign dd{kIkd[0], kIkd[1], kIkd[2], kIkd[3], kIkd[4], kIkd[5]};
    uint32_t t0 = cycles();
    barrier();
    uint32_t t1 = cycles();
    put_text("C");
    put_i32(static_cast<int32_t>(t1 - t0));
    put('\n');
    for (uint16_t i = 0; i < kCount; ++i) {
        const int32_t x = static_cast<int32_t>(pgm_read_dword(&kTargets[i][0]));
        const int32_t y = static_cast<int32_t>(pgm_read_dword(&kTargets[i][1]));
        miura::qang_t b1 = 0, b2 = 0;
        t0 = cycles();
        barrier();
        const miura::IkStatus st = miura::kin_ik(design, x, y, &b1, &b2);
        barrier();
        t1 = cycles();
        volatile double xv = x / 65536.0, yv = y / 65536.0;
        const double xd = xv, yd = yv;
        double d1 = 0, d2 = 0;
        const uint32_t t2 = cycles();
        barrier();
        const int sd = ikd_solve(&dd, xd, yd, &d1, &d2);
        barrier();
        const uint32_t t3 = cycles();
        put_text("R");
        put_i32(i);
        put_i32(static_cast<int32_t>(st));
        put_i32(b1);
        put_i32(b2);
        put_i32(static_cast<int32_t>(t1 - t0));
        put_i32(sd);
        put_i32(static_cast<int32_t>(d1 * 1e6));  // micro-radians: enough to check the float solve
        put_i32(static_cast<int32_t>(d2 * 1e6));
        put_i32(static_cast<int32_t>(t3 - t2));
        put('\n');
    }
    put_text("D\n");
    while (!(UCSR0A & _BV(TXC0))) {
    }
    cli();
    sleep_enable();
    sleep_cpu();
    return 0;
}
