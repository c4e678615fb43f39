// The grasp cycle of a one-servo-finger gripper (model.md s.6), as a state machine that only
// sees each finger through GraspFinger (filled by the controller every loop tick) and answers
// with bend commands; it never touches the bus.
//   close:   pregrasp  every finger to the open pose
//            acquire   every finger closes toward its limit; a finger that meets the object
//                      stops at the contact pose while the others go on (passive adaptation)
//            secure    once every finger has met the object or reached its limit, the fingers
//                      in contact flex together by the preload
//            hold      holding; a finger still stalled after stall_ms loses its preload,
//                      and one stalled stall_ms longer is a fault
//   release: fingers in contact back off from the object (phase release, then none)
//   open:    every finger returns to the open pose (phase release, then open)
#pragma once

#include <stdint.h>

#include "ctl_types.h"

namespace miura {

struct GraspFinger {
    bool contact;      // the contact condition now (position error or load beyond threshold)
    bool done;         // the finger's setpoint has reached its target
    qang_t theta_est;  // bend from feedback
};

struct GraspCmd {
    bool move;         // plan a move of this finger to theta
    qang_t theta;
    int32_t ms;        // -1: as fast as the limits allow
    qang_t vel;        // velocity limit of this move, rad/s; 0 = the configuration's vel_max
};

struct GraspLimits {
    qang_t theta_lo, theta_hi;  // bends the finger can take
    uint16_t stall_ms;
};

enum class GraspResult : uint8_t { running, finished, stalled };

class Grasp {
public:
    // Starts an action for nfinger fingers; bad_arg when the params are out of the fingers'
    // range (nothing changes then). p.speed (> 0) drives the closing sweep at that speed;
    // the caller has checked it against the velocity limit.
    Err start(GraspAction action, const GraspParams& p, uint8_t nfinger, const GraspLimits& lim,
                    uint32_t now_ms);

    // One loop tick: reads io[0..nfinger), writes cmd[0..nfinger). A phase change is
    // reported through *phase_changed. stalled: *stalled_finger says which.
    GraspResult step(uint32_t now_ms, const GraspFinger* io, GraspCmd* cmd, bool* phase_changed,
                           uint8_t* stalled_finger);

    void abort();
    GraspPhase phase() const { return phase_; }
    // Grasping in the protocol's sense: until every finger has met the object or its limit.
    bool grasping() const {
        return phase_ == GraspPhase::pregrasp || phase_ == GraspPhase::acquire || phase_ == GraspPhase::secure;
    }
    bool busy() const { return grasping() || phase_ == GraspPhase::release; }
    bool contact(uint8_t j) const { return j < MIURA_MAX_SEG && contact_[j]; }
    bool takes_part(uint8_t j) const { return (mask_ >> j) & 1u; }

    // Share of the cycle time (GraspParams.cycle_ms) of each phase, percent (the closing sweep
    // takes the most; a given speed replaces its share).
    static constexpr int kPregraspPct = 20;
    static constexpr int kAcquirePct = 50;
    static constexpr int kSecurePct = 10;
    static constexpr int kReleasePct = 20;

private:
    enum class Finger : uint8_t { idle, closing, met, limit };
    void enter(GraspPhase ph, GraspCmd* cmd);

    GraspPhase phase_ = GraspPhase::none;
    GraspAction action_ = GraspAction::close;
    uint8_t n_ = 0;
    uint8_t mask_ = 0;
    Finger finger_[MIURA_MAX_SEG] = {};
    bool contact_[MIURA_MAX_SEG] = {};
    qang_t contact_theta_[MIURA_MAX_SEG] = {};
    bool relieved_[MIURA_MAX_SEG] = {};
    uint32_t stall_since_[MIURA_MAX_SEG] = {};
    bool stalling_[MIURA_MAX_SEG] = {};
    bool entered_ = false;
    uint32_t cycle_ms_ = 0;
    qang_t preload_ = 0;
    qang_t speed_ = -1;
    qang_t open_ = 0;
    qang_t close_ = 0;
    GraspLimits lim_{};
};

}  // namespace miura
