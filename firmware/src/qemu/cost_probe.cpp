#include "cost_probe.h"

#ifdef MIURA_COST_PROBE

#include "systick.h"

namespace {

constexpr uint32_t kStates = 5;     // miura::State: idle, moving, grasping, fault, disabled
constexpr uint32_t kMaxLines = 64;  // lines kept; later ones are only counted

}  // namespace

// Layout read by tools/bench/tick_cost (words, in this order).
extern "C" {
struct CostStats {
    uint32_t magic;  // "CSTP" in memory order once started
    uint32_t ticks_per_ms;
    uint32_t pass_count[kStates];
    uint32_t pass_max[kStates];
    uint32_t pass_sum[kStates];
    uint32_t quiet_max[kStates];  // the longest pass that wrote no event line
    uint32_t line_count;
    uint32_t line_ticks[kMaxLines];
    uint32_t event_lines;     // event lines written after their pass
    uint32_t event_line_max;  // the longest of them, its formatting and its UART writes
    uint32_t event_line_sum;
    uint32_t events_max;      // the longest writing of one pass' events
};
__attribute__((used)) CostStats g_cost_stats;
}

namespace qemu {
namespace cost {
namespace {

uint32_t g_pass_t0;
uint32_t g_pass_state;
uint32_t g_feed_t0;
uint32_t g_line_acc;
bool g_line_open;
bool g_in_feed;
bool g_event_written;
bool g_in_events;
uint32_t g_events_t0;
uint32_t g_event_t0;

void start() {
    if (g_cost_stats.magic == 0u) {
        g_cost_stats.ticks_per_ms = kCoreClockHz / 1000u;
        g_cost_stats.magic = 0x50545343u;
    }
}

}  // namespace

void pass_begin(miura::Node& node) {
    start();
    // state(), not status(): that would do the pass' own work (Controller::settle) before it.
    const uint32_t state = static_cast<uint32_t>(node.controller().state());
    g_pass_state = state < kStates ? state : 0u;
    g_event_written = false;
    g_pass_t0 = systick_ticks();
}

void pass_end() {
    const uint32_t dt = systick_ticks() - g_pass_t0;
    const uint32_t s = g_pass_state;
    g_cost_stats.pass_count[s] += 1u;
    g_cost_stats.pass_sum[s] += dt;
    if (dt > g_cost_stats.pass_max[s]) g_cost_stats.pass_max[s] = dt;
    if (!g_event_written && dt > g_cost_stats.quiet_max[s]) g_cost_stats.quiet_max[s] = dt;
}

void feed_begin() {
    start();
    if (!g_line_open) {
        g_line_open = true;
        g_line_acc = 0u;
    }
    g_in_feed = true;
    g_feed_t0 = systick_ticks();
}

void feed_end() {
    const uint32_t now = systick_ticks();
    g_in_feed = false;
    if (g_line_open) g_line_acc += now - g_feed_t0;
}

void events_begin() {
    g_in_events = true;
    g_events_t0 = systick_ticks();
    g_event_t0 = g_events_t0;
}

void events_end() {
    const uint32_t dt = systick_ticks() - g_events_t0;
    g_in_events = false;
    if (dt > g_cost_stats.events_max && g_event_t0 != g_events_t0) g_cost_stats.events_max = dt;
}

void reply_written() {
    if (g_in_events) {
        const uint32_t now = systick_ticks();
        const uint32_t dt = now - g_event_t0;
        g_event_t0 = now;
        g_cost_stats.event_lines += 1u;
        g_cost_stats.event_line_sum += dt;
        if (dt > g_cost_stats.event_line_max) g_cost_stats.event_line_max = dt;
        return;
    }
    if (!g_in_feed) {
        g_event_written = true;  // an event from the servo loop, not a reply
        return;
    }
    if (!g_line_open) return;
    const uint32_t total = g_line_acc + (systick_ticks() - g_feed_t0);
    if (g_cost_stats.line_count < kMaxLines) g_cost_stats.line_ticks[g_cost_stats.line_count] = total;
    g_cost_stats.line_count += 1u;
    g_line_open = false;
}

}  // namespace cost
}  // namespace qemu

#endif
