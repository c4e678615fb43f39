// A whole controller on a simulated servo bus, with a settable clock: the harness of the
// controller, safety and grasp tests.
#pragma once

#include <math.h>

#include <vector>

#include "controller.h"
#include "fake_hal.h"
#include "settings/settings.h"
#include "sim_servo_bus.h"

namespace fakes {

class EventLog final : public miura::EventSink {
public:
    std::vector<miura::Event> ev;
    std::vector<std::string> texts;  // each event's text (scan_result version), "" for none
    void emit(const miura::Event& e) override {
        miura::Event c = e;
        c.status = nullptr;  // only valid during emit
        texts.push_back(e.text != nullptr ? e.text : "");
        c.text = nullptr;
        ev.push_back(c);
    }
    int count(miura::EventKind k) const {
        int n = 0;
        for (const auto& e : ev) n += e.kind == k;
        return n;
    }
    std::vector<miura::GraspPhase> phases() const {
        std::vector<miura::GraspPhase> p;
        for (const auto& e : ev)
            if (e.kind == miura::EventKind::grasp_phase) p.push_back(e.phase);
        return p;
    }
};

inline miura::qang_t deg(double d) { return static_cast<miura::qang_t>(lround(d * M_PI / 180 * 268435456.0)); }
inline double to_deg(miura::qang_t q) { return q / 268435456.0 * 180 / M_PI; }
inline double q_rad(miura::qang_t q) { return q / 268435456.0; }

struct Rig {
    FakeClock clock;
    SimServoBus bus;
    MemStorage storage;
    EventLog events;
    miura::Controller ctl;
    bool feed = true;  // feed the watchdog as a client sending heartbeats would

    // kind/bus: the configuration stored before begin (defaults of that kind otherwise).
    explicit Rig(miura::RigKind kind = miura::RigKind::gripper, SimServoBus::Kind bk = SimServoBus::Kind::zp,
                 void (*tweak)(miura::Config&) = nullptr)
        : bus(&clock, bk) {
        clock.us = 1000000;
        miura::Config c{};
        miura::config_defaults(&c, kind);
        if (bk != SimServoBus::Kind::zp) {
            miura::config_bus_defaults(&c, bk == SimServoBus::Kind::sts ? miura::BusKind::sts : miura::BusKind::scs);
            // The defaults' range is the ZP one; the Feetech families' is clipped to theirs.
        }
        if (tweak) tweak(c);
        if (kind != miura::RigKind::gripper || bk != SimServoBus::Kind::zp || tweak) {
            miura::settings_save(storage, c);
        }
        for (uint8_t i = 0; i < c.nservo; ++i) {
            SimServo s;
            s.q = q_rad(c.servo[i].q0);
            s.goal = s.q;
            s.mode = bk == SimServoBus::Kind::zp ? 1 : 0;
            bus.servo[c.servo[i].id] = s;
        }
        ctl.begin(clock, bus, storage, events);
    }

    // Advances time in steps, ticking the controller each step.
    void run_ms(uint32_t ms, uint32_t step_us = 500) {
        const uint64_t end = clock.us + static_cast<uint64_t>(ms) * 1000;
        while (clock.us < end) {
            clock.us += step_us;
            if (feed) ctl.feed_watchdog(clock.now_ms());
            ctl.tick(clock.now_ms());
        }
    }
    // Runs until pred() or max_ms; true when pred() came true.
    template <class F>
    bool run_until(F pred, uint32_t max_ms, uint32_t step_us = 500) {
        for (uint32_t t = 0; t < max_ms * 1000; t += step_us) {
            clock.us += step_us;
            if (feed) ctl.feed_watchdog(clock.now_ms());
            ctl.tick(clock.now_ms());
            if (pred()) return true;
        }
        return false;
    }
    miura::Status st() {  // status() settles the loop first (Controller::settle)
        miura::Status s{};
        ctl.status(&s);
        return s;
    }
    miura::State state() { return st().state; }
    // Gets feedback and enables.
    miura::Err enable() {
        run_ms(300);
        return ctl.enable();
    }
};

}  // namespace fakes
