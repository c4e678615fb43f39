#include "grasp.h"

namespace miura {

namespace {

// Backing off after release: the preload plus this much again, so the object is free.
constexpr qang_t kReleaseMargin = static_cast<qang_t>(10LL * QANG_PI / 180);  // 10 deg of bend

int32_t share(uint32_t cycle_ms, int pct) { return static_cast<int32_t>(cycle_ms * pct / 100); }

qang_t clampq(qang_t v, qang_t lo, qang_t hi) { return v < lo ? lo : (v > hi ? hi : v); }

}  // namespace

Err Grasp::start(GraspAction action, const GraspParams& p, uint8_t nfinger, const GraspLimits& lim,
                       uint32_t now_ms) {
    (void)now_ms;
    if (nfinger == 0 || nfinger > MIURA_MAX_SEG) return Err::bad_arg;
    const uint8_t all = static_cast<uint8_t>((1u << nfinger) - 1);
    const uint8_t mask = p.fingers == 0 ? all : p.fingers;
    if ((mask & ~all) != 0) return Err::bad_arg;
    if (p.cycle_ms < -1 || p.cycle_ms > 600000) return Err::bad_arg;
    if (p.speed != -1 && p.speed <= 0) return Err::bad_arg;
    if (p.preload < -1 || (p.preload >= 0 && p.preload > lim.theta_hi - lim.theta_lo)) return Err::bad_arg;
    if (p.open_theta < lim.theta_lo || p.open_theta > lim.theta_hi) return Err::unreachable;
    if (p.close_theta < lim.theta_lo || p.close_theta > lim.theta_hi) return Err::unreachable;
    if (action == GraspAction::close && p.close_theta <= p.open_theta) return Err::bad_arg;
    if (action == GraspAction::release && phase_ != GraspPhase::hold) {
        // Nothing held: releasing is the same as staying where we are.
        bool any = false;
        for (uint8_t j = 0; j < nfinger; ++j) any = any || contact_[j];
        if (!any) return Err::bad_arg;
    }
    action_ = action;
    n_ = nfinger;
    mask_ = mask;
    lim_ = lim;
    cycle_ms_ = p.cycle_ms >= 0 ? static_cast<uint32_t>(p.cycle_ms) : 0;
    preload_ = p.preload;
    if (action == GraspAction::close) speed_ = p.speed;
    open_ = p.open_theta;
    close_ = p.close_theta;
    if (action == GraspAction::close) {
        for (uint8_t j = 0; j < MIURA_MAX_SEG; ++j) {
            finger_[j] = Finger::idle;
            contact_[j] = false;
            relieved_[j] = false;
            stalling_[j] = false;
        }
        phase_ = GraspPhase::pregrasp;
    } else {
        phase_ = GraspPhase::release;
    }
    entered_ = false;
    return Err::ok;
}

void Grasp::abort() {
    phase_ = GraspPhase::none;
    entered_ = false;
    // What the fingers met belongs to the cycle: a new motion or a drop makes it stale.
    for (bool& c : contact_) c = false;
}

void Grasp::enter(GraspPhase ph, GraspCmd* cmd) {
    phase_ = ph;
    entered_ = true;
    for (uint8_t j = 0; j < n_; ++j) {
        if (!takes_part(j)) continue;
        GraspCmd& c = cmd[j];
        switch (ph) {
        case GraspPhase::pregrasp:
            c = GraspCmd{true, open_, share(cycle_ms_, kPregraspPct), 0};
            break;
        case GraspPhase::acquire:
            finger_[j] = Finger::closing;
            // A given speed sets the sweep's pace; otherwise the sweep takes its share of the cycle.
            c = speed_ > 0 ? GraspCmd{true, close_, -1, speed_}
                           : GraspCmd{true, close_, share(cycle_ms_, kAcquirePct), 0};
            break;
        case GraspPhase::secure:
            if (finger_[j] == Finger::met)
                c = GraspCmd{true, clampq(contact_theta_[j] + preload_, lim_.theta_lo, lim_.theta_hi),
                             share(cycle_ms_, kSecurePct), 0};
            break;
        case GraspPhase::release:
            if (action_ == GraspAction::open) {
                c = GraspCmd{true, open_, share(cycle_ms_, kReleasePct), 0};
            } else if (contact_[j]) {
                c = GraspCmd{true,
                             clampq(contact_theta_[j] - kReleaseMargin, lim_.theta_lo, lim_.theta_hi),
                             share(cycle_ms_, kReleasePct), 0};
            }
            break;
        default:
            break;
        }
    }
}

GraspResult Grasp::step(uint32_t now_ms, const GraspFinger* io, GraspCmd* cmd, bool* phase_changed,
                              uint8_t* stalled_finger) {
    *phase_changed = false;
    for (uint8_t j = 0; j < n_; ++j) cmd[j] = GraspCmd{false, 0, -1, 0};
    if (phase_ == GraspPhase::none || phase_ == GraspPhase::open) return GraspResult::finished;

    if (!entered_) {
        enter(phase_, cmd);
        *phase_changed = true;
        return GraspResult::running;
    }
    bool all_done = true;
    for (uint8_t j = 0; j < n_; ++j)
        if (takes_part(j) && !io[j].done) all_done = false;

    switch (phase_) {
    case GraspPhase::pregrasp:
        if (all_done) {
            enter(GraspPhase::acquire, cmd);
            *phase_changed = true;
        }
        break;
    case GraspPhase::acquire: {
        bool settled = true;
        for (uint8_t j = 0; j < n_; ++j) {
            if (!takes_part(j)) continue;
            if (finger_[j] == Finger::closing) {
                if (io[j].contact) {
                    // Passive adaptation: this finger stops at the object, the others go on.
                    finger_[j] = Finger::met;
                    contact_[j] = true;
                    contact_theta_[j] = clampq(io[j].theta_est, lim_.theta_lo, lim_.theta_hi);
                    cmd[j] = GraspCmd{true, contact_theta_[j], -1, 0};
                } else if (io[j].done) {
                    finger_[j] = Finger::limit;
                }
            }
            if (finger_[j] == Finger::closing || (finger_[j] == Finger::met && !io[j].done)) settled = false;
        }
        if (settled) {
            enter(GraspPhase::secure, cmd);
            *phase_changed = true;
        }
        break;
    }
    case GraspPhase::secure:
        if (all_done) {
            phase_ = GraspPhase::hold;
            *phase_changed = true;
            for (uint8_t j = 0; j < n_; ++j) stalling_[j] = false;
        }
        break;
    case GraspPhase::hold:
        for (uint8_t j = 0; j < n_; ++j) {
            if (!takes_part(j) || !contact_[j]) continue;
            if (!io[j].contact) {
                stalling_[j] = false;
                continue;
            }
            if (!stalling_[j]) {
                stalling_[j] = true;
                stall_since_[j] = now_ms;
                continue;
            }
            if (now_ms - stall_since_[j] < lim_.stall_ms) continue;
            if (!relieved_[j]) {
                // Pushing at stall: give up the preload rather than crush the tube or cook the servo.
                relieved_[j] = true;
                stall_since_[j] = now_ms;
                cmd[j] = GraspCmd{true, contact_theta_[j], -1, 0};
            } else {
                *stalled_finger = j;
                phase_ = GraspPhase::none;
                *phase_changed = true;  // a cycle ended by a stall is a cycle end too
                return GraspResult::stalled;
            }
        }
        break;
    case GraspPhase::release:
        if (all_done) {
            if (action_ == GraspAction::open) {
                phase_ = GraspPhase::open;
            } else {
                phase_ = GraspPhase::none;
            }
            for (uint8_t j = 0; j < n_; ++j) contact_[j] = false;
            *phase_changed = true;
            return GraspResult::finished;
        }
        break;
    default:
        break;
    }
    return GraspResult::running;
}

}  // namespace miura
