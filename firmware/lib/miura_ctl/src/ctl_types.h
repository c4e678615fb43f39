// The controller's public value types: results, states, status and events. Split from
// controller.h so that the loop's parts (servo/, motion/, grasp/, safety/) can use them
// without seeing the facade.
#pragma once

#include <stddef.h>
#include <stdint.h>

#include "config.h"
#include "fixed.h"

namespace miura {

// not_ready: enable refused because a servo has not answered yet (retry shortly).
enum class Err : uint8_t { ok, bad_arg, unreachable, disabled, busy, fault, storage, not_ready };

enum class State : uint8_t { idle, moving, grasping, fault, disabled };

enum class FaultReason : uint8_t {
    none,
    watchdog,
    servo_no_reply,
    servo_garbled,
    servo_stalled,
    servo_out_of_range,
    bus,        // the bus driver could not send (TX never completed)
    config,     // the configuration could not be applied
    servo_not_following,  // a servo stayed beyond follow_err from its setpoint, without load
    servo_status,         // a Feetech servo reported error bits (servo/servo_status.h)
    servo_mode,           // a servo is not in the mode the driver is written for
};

enum class GraspPhase : uint8_t { none, pregrasp, acquire, secure, hold, release, open };

enum class GraspAction : uint8_t { close, open, release };

// Per-servo fault, in ServoStatus.fault.
enum class ServoFault : uint8_t { none, no_reply, garbled, stalled, out_of_range, not_following, status, mode };

// One grasp request's parameters; -1 = the configuration's value. The overrides hold for this
// cycle only (the configuration never changes).
struct GraspParams {
    int32_t cycle_ms;   // -1 = config().grasp_ms. Nominal duration of the whole cycle: pregrasp,
                        // closing sweep, secure, release/open take Grasp::k*Pct of it
    qang_t preload;     // -1 = config().preload; finger bend Theta past contact, rad
    qang_t open_theta;  // bend of the open (pre-grasp) pose, rad
    qang_t close_theta; // bend at which a finger that met nothing stops ("reached its limit")
    uint8_t fingers;    // bit mask of fingers taking part; 0 = all
    // close only. -1 = the closing sweep takes its share of cycle_ms, at most at config().vel_max.
    // Else the folding-angle speed of the closing sweep, rad/s, in (0, config().vel_max]: the
    // sweep then takes as long as this speed (and acc_max) needs, whatever cycle_ms says.
    qang_t speed;
    // close only: the contact threshold of this cycle, for the bus's kind of sensing.
    qang_t contact_err;    // -1 = config().contact_err; ZP only: position error, rad, > 0
    int16_t contact_load;  // -1 = config().contact_load; STS/SCS only: |load|, 1..1000
};

// close_theta meaning "the finger's limit".
constexpr qang_t GRASP_CLOSE_AT_LIMIT = INT32_MIN;

// Fills p with the defaults: config values, open at Theta 0, close at the finger's limit.
void grasp_params_default(GraspParams* p);

struct SegStatus {
    qang_t beta[2];     // estimate from servo feedback
    qang_t target[2];   // folding angles of the final target
    qang_t setpoint[2]; // where the trajectory is now
    q16_t x, y;         // tip from beta
    bool contact;
    bool moving;
};

struct ServoStatus {
    uint8_t id;
    qang_t position;    // last feedback, servo angle, rad
    qang_t setpoint;    // last written target, servo angle, rad
    int16_t load;       // STS/SCS load (signed, 0..1000); 0 on ZP
    uint8_t fault;      // ServoFault
    bool online;        // has answered since begin/clear
    uint16_t misses;    // consecutive queries without a good reply
    uint8_t err;        // the servo's own status bits (Feetech), 0 on ZP
};

struct Status {
    State state;
    FaultReason fault;
    GraspPhase phase;
    uint8_t nseg;
    SegStatus seg[MIURA_MAX_SEG];
    uint8_t nservo;
    ServoStatus servo[MIURA_MAX_SERVO];
    bool enabled;
    bool config_defaulted;   // the stored configuration was missing or corrupt
    uint32_t uptime_ms;
    uint32_t loop_overruns;  // ticks that started later than one period after the last
    uint32_t bus_stale;      // servo replies from another servo than the one asked (late replies)
    uint32_t bus_junk;       // servo-bus bytes dropped outside any frame
    uint32_t evt_dropped;    // events the link could not queue (CAN), never replies
};

enum class EventKind : uint8_t {
    grasp_phase,   // phase
    fault,         // fault, servo_id (0xFF when not a servo's), error
    scan_result,   // servo_id answered the scan, with mode and text (its version)
    scan_done,     // value = number of servos found
    telemetry,     // status points at a snapshot, valid during emit() only
    contact,       // seg, flag = contact now on/off
    motion_done,   // seg reached its target
    calibrated,    // seg (-1 all), flag = success
};

struct Event {
    EventKind kind;
    GraspPhase phase;
    FaultReason fault;
    int8_t seg;
    uint8_t servo_id;
    bool flag;
    int32_t value;
    const Status* status;
    qang_t error;        // fault: the servo's position error, setpoint - feedback
    uint8_t mode;        // scan_result
    const char* text;    // scan_result: version, valid during emit() only
};

class EventSink {
public:
    virtual void emit(const Event& e) = 0;
    // Events this sink had to drop since start-up (a full queue); replies are never dropped.
    virtual uint32_t dropped() const { return 0; }

protected:
    ~EventSink() = default;
};

}  // namespace miura
