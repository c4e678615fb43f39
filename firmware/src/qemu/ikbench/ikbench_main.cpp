// Composition root of the IK cost bench (tools/bench/ik_cost): for every target of the input
// block, times miura::kin_ik (fixed point) and ikd_solve (double, soft-float) with SysTick on the
// processor clock and prints one line per target. Under QEMU -icount the tick counts are exact
// functions of the instructions executed, so every run gives the same numbers.
//
// IKB_WITH_FIXED / IKB_WITH_DOUBLE (0 or 1) leave a solver out: the bench links the four
// combinations and takes code size as the difference to the image with neither.
#include <stdint.h>
#include <string.h>

#include "bench_out.h"
#include "design.h"
#include "ik_double.h"
#include "ikbench_input.h"
#include "ikbench_profile.h"
#include "kinematics.h"
#include "systick.h"

#ifndef IKB_WITH_FIXED
#define IKB_WITH_FIXED 1
#endif
#ifndef IKB_WITH_DOUBLE
#define IKB_WITH_DOUBLE 1
#endif

extern "C" const uint8_t __host_input[];

namespace {

using ikbench::out_write;

inline void barrier() { __asm__ volatile("" ::: "memory"); }

// Ticks of a loop of known length: 1 + 2 * n instructions (mov, then subs/bne per pass).
__attribute__((noinline)) uint32_t time_loop(uint32_t n) {
    uint32_t t0 = qemu::systick_now();
    __asm__ volatile(
        "   movs r0, %0\n"
        "1: subs r0, #1\n"
        "   bne 1b\n"
        :
        : "r"(n)
        : "r0", "cc");
    uint32_t t1 = qemu::systick_now();
    return qemu::systick_elapsed(t0, t1);
}

__attribute__((noinline)) uint32_t time_nothing() {
    uint32_t t0 = qemu::systick_now();
    barrier();
    uint32_t t1 = qemu::systick_now();
    return qemu::systick_elapsed(t0, t1);
}

// Stack high-water mark of a call: paint the kStackProbe bytes below the caller's stack pointer,
// run the call, and find the deepest word that changed. Both helpers are inlined into main, so
// they run in main's frame and never write below its live stack pointer into their own frame.
constexpr uint32_t kStackProbe = 4096;
constexpr uint32_t kPaint = 0xA5C3E1F7u;

__attribute__((always_inline)) inline uint32_t* stack_pointer() {
    uint32_t* sp;
    __asm__ volatile("mov %0, sp" : "=r"(sp));
    return sp;
}

__attribute__((always_inline)) inline void paint_stack(uint32_t* sp) {
    volatile uint32_t* p = sp;
    for (uint32_t i = 1; i <= kStackProbe / 4u; ++i) {
        *(p - i) = kPaint;
    }
}

__attribute__((always_inline)) inline uint32_t stack_used(uint32_t* sp) {
    volatile uint32_t* p = sp;
    uint32_t deepest = 0;
    for (uint32_t i = 1; i <= kStackProbe / 4u; ++i) {
        if (*(p - i) != kPaint) deepest = i;
    }
    return deepest * 4u;
}

void write_field(int32_t v) {
    ikbench::out_put(' ');
    ikbench::out_i32(v);
}

[[maybe_unused]] void write_hex_field(double v) {
    uint64_t bits;
    memcpy(&bits, &v, sizeof bits);
    ikbench::out_put(' ');
    ikbench::out_hex64(bits);
}

}  // namespace

int main() {
    ikbench::out_init();
    qemu::systick_start_cycles();

    const auto* in = reinterpret_cast<const ikbench::Input*>(__host_input);
    if (in->magic != ikbench::kMagic || in->count > ikbench::kMaxTargets) {
        out_write("E no bench input at __host_input\r\n");
        return 2;
    }

    miura::DesignParams p{in->design[0], in->design[1], in->design[2], in->design[3],
                          in->design[4], in->design[5], in->design[6], in->design[7]};
    miura::Design design;
    if (miura::design_init(p, &design) != miura::DesignError::ok) {
        out_write("E design_init refused the design\r\n");
        return 2;
    }
    [[maybe_unused]] IkdDesign dd{in->ikd[0], in->ikd[1], in->ikd[2], in->ikd[3], in->ikd[4], in->ikd[5]};

    // Calibration: ticks per instruction, and the cost of the timing itself.
    out_write("C");
    write_field(static_cast<int32_t>(time_loop(1u)));
    write_field(static_cast<int32_t>(time_loop(100001u)));
    write_field(static_cast<int32_t>(time_nothing()));
    write_field(IKB_WITH_FIXED);
    write_field(IKB_WITH_DOUBLE);
    out_write("\r\n");

    const uint32_t count = in->count;
    for (uint32_t i = 0; i < count; ++i) {
        [[maybe_unused]] const miura::q16_t x = in->target[i][0];
        [[maybe_unused]] const miura::q16_t y = in->target[i][1];
        [[maybe_unused]] bool profile_after = false;
        [[maybe_unused]] miura::qang_t pb1 = 0, pb2 = 0;
        out_write("R");
        write_field(static_cast<int32_t>(i));
#if IKB_WITH_FIXED
        {
            miura::qang_t b1 = 0, b2 = 0;
            const uint32_t t0 = qemu::systick_now();
            barrier();
            const miura::IkStatus st = miura::kin_ik(design, x, y, &b1, &b2);
            barrier();
            const uint32_t t1 = qemu::systick_now();
            write_field(static_cast<int32_t>(st));
            write_field(b1);
            write_field(b2);
            write_field(static_cast<int32_t>(qemu::systick_elapsed(t0, t1)));
#if IKB_WITH_DOUBLE
            if (st == miura::IkStatus::ok) {
                profile_after = true;
                pb1 = b1;
                pb2 = b2;
            }
#endif
        }
#endif
#if IKB_WITH_DOUBLE
        {
            // The conversion to double stays outside the timed span: a double port would get
            // its targets as doubles.
            volatile double xd = x / 65536.0;
            volatile double yd = y / 65536.0;
            const double xv = xd, yv = yd;
            double b1 = 0.0, b2 = 0.0;
            const uint32_t t0 = qemu::systick_now();
            barrier();
            const int st = ikd_solve(&dd, xv, yv, &b1, &b2);
            barrier();
            const uint32_t t1 = qemu::systick_now();
            write_field(st);
            write_hex_field(b1);
            write_hex_field(b2);
            write_field(static_cast<int32_t>(qemu::systick_elapsed(t0, t1)));
        }
#endif
        out_write("\r\n");
#if IKB_WITH_FIXED && IKB_WITH_DOUBLE
        if (profile_after) {
            ikbench::profile_components(i, x, y, pb1, pb2);
        }
#endif
    }
#if IKB_WITH_FIXED && IKB_WITH_DOUBLE
    // Stack depth of each solver over every target (the timed loop above kept none of it).
    {
        uint32_t* sp = stack_pointer();
        paint_stack(sp);
        for (uint32_t i = 0; i < count; ++i) {
            miura::qang_t b1, b2;
            (void)miura::kin_ik(design, in->target[i][0], in->target[i][1], &b1, &b2);
        }
        const uint32_t fixed_stack = stack_used(sp);
        // The targets go in as doubles built by a multiply, whose libgcc routine uses no stack.
        paint_stack(sp);
        for (uint32_t i = 0; i < count; ++i) {
            double b1, b2;
            (void)ikd_solve(&dd, in->target[i][0] * (1.0 / 65536.0), in->target[i][1] * (1.0 / 65536.0),
                            &b1, &b2);
        }
        const uint32_t double_stack = stack_used(sp);
        out_write("S");
        write_field(static_cast<int32_t>(fixed_stack));
        write_field(static_cast<int32_t>(double_stack));
        out_write("\r\n");
    }
#endif
    out_write("D\r\n");
    return 0;
}
