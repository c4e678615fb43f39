// The controller facade: the one object the command layer (proto/, can/) talks to. It owns
// the servo loop, the bus scheduler, the grasp state machine, safety and the settings.
// Every command method either succeeds or changes nothing.
#pragma once

#include <stddef.h>
#include <stdint.h>

#include "config.h"
#include "ctl_types.h"
#include "design.h"
#include "fixed.h"
#include "hal.h"
#include "kinematics.h"

namespace miura {

class ControllerImpl;

class Controller {
public:
    Controller();

    // Loads the stored configuration (defaults if missing or corrupt) and starts the bus.
    // False only when even the defaults cannot be applied. Call once.
    bool begin(Clock& clock, HalfDuplex& bus, Storage& storage, EventSink& events);

    // Call as often as possible: runs the bus state machine every call and the servo loop at
    // its fixed rate. Never blocks.
    void tick(uint32_t now_ms);

    // Any well-formed request (parsed, known cmd) feeds the watchdog, whether it succeeds.
    void feed_watchdog(uint32_t now_ms);

    Err enable();
    Err disable();
    Err stop();
    Err clear();

    // ms: requested duration, -1 = as fast as the limits allow. planned_ms: the duration
    // actually planned. why: the kinematic reason when unreachable.
    Err move_xy(uint8_t seg, q16_t x, q16_t y, int32_t ms, int32_t* planned_ms, IkStatus* why);
    Err move_beta(uint8_t seg, qang_t b1, qang_t b2, int32_t ms, int32_t* planned_ms);
    Err bend(uint8_t seg, qang_t theta, int32_t ms, int32_t* planned_ms);
    Err grasp(GraspAction action, const GraspParams& p);
    Err calibrate(int seg);
    Err scan_start();

    void status(Status* s) const;
    const Config& config() const;
    Err config_set(const Config& c);
    Err config_save();
    Err config_load();
    const Design& design() const;

private:
    // Fixed-size storage for the implementation, so that the header needs no internals and
    // nothing is allocated. Checked with a static_assert in controller.cpp.
    alignas(8) uint8_t impl_buf_[4096];
    ControllerImpl* impl_;
};

}  // namespace miura
