// Trajectory interpolator of one segment in folding-angle space (beta1, beta2).
// Each axis runs a trapezoidal velocity profile generated tick by tick: accelerate at most
// acc, cruise at the axis' cap, and brake along the discrete-time stopping curve so that the
// setpoint lands on the target without overshoot. plan() chooses each axis' cap so that
// both axes arrive together after the planned duration; because the profile is generated
// online from the current setpoint and velocity, a new move may start mid-motion and the
// limits still hold at every tick.
#pragma once

#include <stdint.h>

#include "fixed.h"

namespace miura {

// The next step worked out ahead in spare passes (Traj::prepare): it halves the worst servo
// pass on a 32-bit core; an ATmega2560's 8 KB of RAM cannot spare its 159 bytes (the static RAM
// budget is 4 KiB), so there each step computes its tick when it comes, with the same result.
#ifndef MIURA_TRAJ_AHEAD
#if defined(__AVR__)
#define MIURA_TRAJ_AHEAD 0
#else
#define MIURA_TRAJ_AHEAD 1
#endif
#endif

constexpr int TRAJ_AXES = 2;
constexpr int32_t TRAJ_MAX_MS = 600000;  // longest duration accepted (10 min)

struct TrajLimits {
    qang_t vel;  // rad/s, > 0
    qang_t acc;  // rad/s^2, > 0
};

// Shortest duration (us) of a rest-to-rest move over |dist| with these limits.
int64_t traj_min_us(int64_t dist, const TrajLimits& lim);

// Cruise velocity (qang/s) that covers |dist| rest-to-rest in exactly t_us (>= traj_min_us).
int64_t traj_cruise_for(int64_t dist, int64_t t_us, const TrajLimits& lim);

class Traj {
public:
    // At rest at p.
    void reset(const qang_t p[TRAJ_AXES]);

    // Plans a move from the current setpoint to target. ms < 0: as fast as the limits allow;
    // a shorter ms than that is stretched. Returns the planned duration in ms.
    int32_t plan(const qang_t target[TRAJ_AXES], int32_t ms, const TrajLimits& lim);

    // Advances by one tick of dt_us: the tick prepared ahead, when it was for this dt_us.
    void step(uint32_t dt_us);

    // Works out the next step(dt_us) now, leaving the setpoint where it is, so that a loop with
    // spare passes between its ticks spreads the work over them; the step then only takes it
    // over (the same arithmetic, so the same result bit for bit). Any plan, hold or reset voids it.
    // axes: at most that many more axes of it, so that two passes may share the work.
    // Without MIURA_TRAJ_AHEAD it does nothing and nothing is ever prepared.
    static constexpr bool kAhead = MIURA_TRAJ_AHEAD != 0;
    void prepare(uint32_t dt_us, int axes = TRAJ_AXES);
#if MIURA_TRAJ_AHEAD
    bool prepared(uint32_t dt_us) const { return ahead_dt_ == dt_us && ahead_n_ == TRAJ_AXES; }
    // The setpoint the prepared step lands on.
    qang_t ahead_setpoint(int i) const { return static_cast<qang_t>(ahead_[i].p); }
#else
    bool prepared(uint32_t) const { return false; }
#endif

    // Stops at once where the setpoint is now (stop and faults: no braking ramp, by design).
    void hold();

    bool done() const;
    qang_t setpoint(int i) const { return static_cast<qang_t>(p_[i]); }
    qang_t target(int i) const { return target_[i]; }
    int64_t velocity(int i) const { return v_[i]; }

private:
    struct Axis {
        int64_t p, v, rem;
    };
    void constants(uint32_t dt_us);
    // The step of axis i from its state now, into *out (which may be that state).
    void advance(int i, uint32_t dt_us, Axis* out) const;

    int64_t p_[TRAJ_AXES] = {0, 0};     // qang
    int64_t v_[TRAJ_AXES] = {0, 0};     // qang/s
    int64_t vcap_[TRAJ_AXES] = {0, 0};  // qang/s
    int64_t rem_[TRAJ_AXES] = {0, 0};   // travel below one qang carried to the next tick, qang*us/s
#if MIURA_TRAJ_AHEAD
    Axis ahead_[TRAJ_AXES] = {};        // prepare()'s step, for a tick of ahead_dt_ (0: none)
    uint32_t ahead_dt_ = 0;
    uint8_t ahead_n_ = 0;  // the axes of ahead_ worked out, first ones first
    void void_ahead() { ahead_dt_ = 0; }
#else
    void void_ahead() {}
#endif
    qang_t target_[TRAJ_AXES] = {0, 0};
    int64_t acc_ = 1;
    // step()'s per-tick constants for a tick of step_dt_ (0: none yet) at acc_: A = acc dt,
    // and 10^6 / dt when exact.
    uint32_t step_dt_ = 0;
    uint32_t step_per_dt_ = 0;
    int64_t step_a_ = 0;
};

}  // namespace miura
