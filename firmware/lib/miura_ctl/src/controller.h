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
#include "tendon.h"
#include "grasp/grasp.h"
#include "motion/traj.h"
#include "safety/safety.h"
#include "servo/servo_bus.h"
#include "servo/servo_feetech.h"
#include "servo/servo_sched.h"
#include "servo/servo_zp.h"

namespace miura {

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

    // blame: the bus id of the servo that refused it (not_ready: it has not answered yet; fault:
    // it is faulted), 0xFF when no servo is to blame.
    Err enable(uint8_t* blame = nullptr);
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

    // Not const: the loop's state is first brought up to date (settle).
    void status(Status* s);
    // status()'s state as things stand, without settling (a measuring hook's look).
    State state() const;
    bool enabled() const { return safety_.enabled(); }
    bool faulted() const { return safety_.faulted(); }
    // The servo bus' reply timeout and retries actually in force.
    const ServoBusConfig& bus_settings() const { return bus_.settings(); }
    const Config& config() const;
    Err config_set(const Config& c);
    Err config_save();
    Err config_load();
    const Design& design() const;

private:
    // Per servo: what the loop decided from its feedback.
    struct ServoRt {
        qang_t set_q;          // last target handed to the scheduler
        ServoFault fault;
        bool cond;             // contact condition (error or load beyond threshold)
        uint32_t cond_since_ms;
        uint32_t seen_reads;
        bool lagging;          // beyond follow_err, without the contact condition
        uint32_t lag_since_ms;
        bool still_valid;      // still_*: where the servo last showed progress (check_progress),
        qang_t still_q;        // when, and the goal it had been sent by then
        qang_t still_sent;
        uint32_t still_since_ms;
    };
    struct SegRt {
        bool moving;
        bool contact;
        bool est_ok;
        // The estimate; while there is none (!est_ok), the setpoints whose bend est_theta holds,
        // the grasp's view of the finger then (est_theta()).
        qang_t est[2];
        bool est_theta_ok;  // est_theta is the bend of est (computed when first needed)
        qang_t est_theta;
    };
    // The servo loop's memos: the same inputs give the same outputs, so the loop only recomputes
    // an estimate when its feedback changed and a servo target when its setpoints moved.
    // forget_memos() whenever the configuration, design or rig changes.
    struct EstInput {
        qang_t q;
        bool online;
    };
    // An estimate made ahead (stage_estimate), for the inputs in stage_in_.
    struct EstStage {
        bool ok;
        bool theta_ok;
        qang_t b[2];
        qang_t theta;
    };
    struct TargetMemo {
        qang_t b[2];  // the setpoints the target was computed from
        qang_t q;
        bool set;
        bool ok;
    };

    Err apply_config(const Config& c, bool initial);
    bool structure_same(const Config& a, const Config& b) const;
    const ServoProtocol* protocol() const;
    Err motion_args(uint8_t seg, int32_t ms, RigKind kind) const;
    Err motion_gate() const;
    Err check_targets(uint8_t seg, qang_t b1, qang_t b2) const;
    Err start_move(uint8_t seg, qang_t b1, qang_t b2, int32_t ms, int32_t* planned_ms);
    // vel: velocity limit of this move, rad/s; 0 = cfg_.vel_max.
    void plan_internal(uint8_t seg, qang_t b1, qang_t b2, int32_t ms, qang_t vel);
    void on_read(uint8_t i, uint32_t now_ms);
    void on_mode(uint8_t i);
    void check_following(uint8_t i, qang_t q, uint32_t now_ms);
    void check_progress(uint8_t i, qang_t q, uint32_t now_ms);
    void servo_fault(uint8_t i, ServoFault f);
    // error: the servo's position error, for the fault event.
    void trip(FaultReason r, uint8_t servo_id, qang_t error = 0);
    void hold_all();
    void end_cycle_holding();
    void abort_grasp();
    // dt_us: the time since the last step (one period, more after a late tick). It runs up to
    // the grasp's decisions; settle() does the rest. light: this pass' polls had nothing to handle.
    void loop_step(uint32_t now_ms, uint32_t dt_us, bool light);
    // The rest of the last step, when still to do: the trajectories' steps, the servos' targets,
    // the contact flags. The next pass runs it first, and so does every request and status()
    // before it looks: each sees the loop as a step run whole leaves it. True when it ran.
    bool settle();
    void step(uint32_t now_ms);
    void work_ahead();
    void plan_due(uint8_t max);
    void update_estimates();
    bool inputs_same(uint8_t j, const EstInput* in) const;
    void take_inputs(uint8_t j, EstInput* in) const;
    void estimate(uint8_t j, EstStage* out, bool with_theta);
    bool stage_estimate();
    void forget_memos();
    // The bend of seg_[seg].est: of the estimate, or of the setpoints when there is none.
    qang_t est_theta(uint8_t seg);
    bool servo_target(uint8_t i, qang_t b1, qang_t b2, qang_t* q);
    // Any servo of segment seg in the contact condition.
    bool seg_cond(uint8_t seg) const;
    void emit_phase(GraspPhase ph);
    void emit_simple(EventKind k, int8_t seg, bool flag, int32_t value);
    void grasp_limits(GraspLimits* lim) const;

    Clock* clock_ = nullptr;
    HalfDuplex* io_ = nullptr;
    Storage* storage_ = nullptr;
    EventSink* events_ = nullptr;
    bool began_ = false;
    Config cfg_{};
    Design design_{};
    TendonRig rig_{};
    FingerBends bends_{};  // a gripper's finger bends (segmap_finger_bends), with the rig
    bool defaulted_ = false;
    ZpProtocol zp_;
    FeetechProtocol ft_;
    ServoBus bus_;
    ServoScheduler sched_;
    Safety safety_;
    Grasp grasp_;
    Traj traj_[MIURA_MAX_SEG];
    SegRt seg_[MIURA_MAX_SEG] = {};
    ServoRt srv_[MIURA_MAX_SERVO] = {};
    EstInput est_in_[MIURA_MAX_SERVO] = {};
    TargetMemo target_memo_[MIURA_MAX_SERVO] = {};
    bool est_memo_ok_ = false;
    EstInput stage_in_[MIURA_MAX_SERVO] = {};
    EstStage stage_[MIURA_MAX_SEG] = {};
    bool stage_ok_[MIURA_MAX_SEG] = {};
    // The longest step of the trajectories after a late tick, in loop periods.
    static constexpr uint32_t kMaxStepPeriods = 4;
    uint32_t period_us_ = 10000;
    uint32_t next_step_us_ = 0;
    // The dt of the step whose second half is still to run (settle), 0 when none is. The
    // scheduler takes targets in its next poll, so that half waits for the next pass (or the
    // next request, whichever comes first), which then does no spare work: a step's work
    // spreads over two passes, with the outputs and their order of a step run whole.
    uint32_t settle_dt_us_ = 0;
    uint32_t overruns_ = 0;
    uint32_t start_ms_ = 0;
    uint32_t now_ms_ = 0;
    uint32_t last_telemetry_ms_ = 0;
    // The contact thresholds of the grasp cycle in progress (GraspParams overrides; -1 = config),
    // in force while the cycle owns the fingers.
    qang_t grasp_contact_err_ = -1;
    int16_t grasp_contact_load_ = -1;
    // The fingers hold the grip a stopped (or faulted) cycle left; its load is not a stall.
    // Cleared by the next motion, grasp, enable or disable.
    bool grip_held_ = false;
    // The grasp's plans not made yet (bit j: finger j's due_[j]). A pass makes one: the step
    // whose grasp decided them the lowest finger's, each pass without a step the next one, and
    // a step first any still due. A finger with a plan due is not done (GraspFinger::done).
    GraspCmd due_[MIURA_MAX_SEG] = {};
    uint8_t due_mask_ = 0;
};

}  // namespace miura
