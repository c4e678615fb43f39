#include "ikbench_profile.h"

#include <math.h>

#include "bench_out.h"
#include "fixmath.h"
#include "systick.h"

namespace ikbench {
namespace {

inline void barrier() { __asm__ volatile("" ::: "memory"); }

// Volatile sinks keep each timed call from being dropped or merged with its neighbours.
volatile int32_t g_sink_i;
volatile double g_sink_d;

void field(uint32_t ticks) {
    ikbench::out_put(' ');
    ikbench::out_u32(ticks);
}

template <typename F>
uint32_t timed(F&& f) {
    const uint32_t t0 = qemu::systick_now();
    barrier();
    f();
    barrier();
    return qemu::systick_elapsed(t0, qemu::systick_now());
}

}  // namespace

void profile_components(uint32_t index, miura::q16_t x, miura::q16_t y, miura::qang_t beta1,
                        miura::qang_t beta2) {
    using namespace miura;
    const qang_t u = fx_atan2(x, y);
    const q30_t s1 = fx_sin(beta1 / 2);
    const q30_t s2 = fx_sin(beta2 / 2);
    ikbench::out_write("P");
    field(index);
    field(timed([&] {
        const FxArc a = fx_arc(x, y);
        g_sink_i = a.u;
        g_sink_i = static_cast<int32_t>(a.f);
    }));
    field(timed([&] { g_sink_i = fx_asin(s1); }));
    field(timed([&] { g_sink_i = fx_asin(s2); }));

    volatile double xv = x / 65536.0, yv = y / 65536.0;
    volatile double uv = u / 268435456.0, s1v = s1 / 1073741824.0, s2v = s2 / 1073741824.0;
    const double xd = xv, yd = yv, ud = uv, s1d = s1v, s2d = s2v;
    field(timed([&] { g_sink_d = atan2(xd, yd); }));
    field(timed([&] { g_sink_d = sqrt(xd * xd + yd * yd); }));
    field(timed([&] { g_sink_d = sin(ud); }));
    field(timed([&] { g_sink_d = asin(s1d); }));
    field(timed([&] { g_sink_d = asin(s2d); }));
    ikbench::out_write("\r\n");
}

}  // namespace ikbench
