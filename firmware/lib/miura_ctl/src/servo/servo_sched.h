// The bus scheduler: decides, each time the bus falls idle, what it does next, so that the
// bus is shared fairly between setpoints and feedback at whatever speed it has:
//   1. a pending torque command (enable/disable), sent twice because no family reliably
//      acknowledges it; one frame per servo where the family may answer it (ZP #OK!)
//   2. the latest setpoints of every servo in one grouped frame, when they changed (and every
//      250 ms regardless), taking turns with reads so that neither starves. Without a bus gap
//      one read follows each move (ZP: ~4 ms move + ~8 ms read); with one (ServoBusConfig::
//      gap_us, ZP default 20 ms) every servo is read once between two moves, so that the gap
//      is paid once per round of reads rather than once per read
//   3. a mode query of a servo whose mode is not known (after begin, and every second per
//      servo while torque is off, so that enable sees a mode changed with a vendor's tool)
//   4. position reads, round robin over the servos
//   5. during a scan, presence queries of every id instead of reads, and for each servo found
//      its version and mode
// It keeps each servo's feedback and counts its failed reads; what they mean (faults,
// contact) is decided by the servo loop.
#pragma once

#include <stdint.h>

#include "config.h"
#include "servo_bus.h"

namespace miura {

struct ServoFeedback {
    uint8_t id;
    qang_t q;            // last good reading
    int16_t load;
    uint8_t status;      // the servo's own error bits
    bool online;         // answered at least once since begin / sched_reset_faults
    uint8_t fail_streak; // consecutive failed reads (each after the bus' retries)
    BusResult last;      // result of the last read
    uint32_t reads;      // good readings so far (lets the loop see a fresh one)
    uint8_t mode;        // operating mode, kModeUnknown until read
};

constexpr uint8_t kModeUnknown = 0xFF;

enum class SchedNews : uint8_t { none, read, mode, scan_found, scan_done, tx_fail };

struct SchedReport {
    SchedNews news;
    uint8_t index;     // read, mode: servo index
    uint8_t id;        // scan_found: id
    uint8_t count;     // scan_done: servos found
    uint8_t mode;      // scan_found: its mode (kModeUnknown when it did not say)
    const char* text;  // scan_found: its version ("" when it did not say), valid until next poll
};

class ServoScheduler {
public:
    void begin(ServoBus* bus, uint8_t nservo, const uint8_t* ids);

    // Latest setpoints, one per servo in configuration order.
    void set_targets(const qang_t* q);
    // Stop sending setpoints (torque off, or nothing valid to send).
    void stop_moves();
    void torque(bool on);
    // Starts a scan of ids 0..max_id; false when one is running.
    bool scan(uint8_t max_id);
    bool scanning() const { return scanning_; }
    // Clears the read failures, and lets every servo be driven again.
    void reset_faults();
    // Servo i gets no more setpoints (its own status bits said it must not be driven).
    void hold_servo(uint8_t i) { if (i < n_) skip_[i] = true; }

    // Runs the bus; at most one completion reported per call. Never blocks.
    void poll(uint32_t now_us, SchedReport* r);

    const ServoFeedback& feedback(uint8_t i) const { return fb_[i]; }
    // The newest goal of servo i that has been on the wire for at least kGoalAgeUs (its position
    // when torque went on counts as one, sent then); false when none is that old yet.
    static constexpr uint32_t kGoalAgeUs = 20000;
    bool goal_aged(uint8_t i, uint32_t now_us, qang_t* goal) const;
    uint8_t count() const { return n_; }
    uint32_t move_frames() const { return move_frames_; }
    uint32_t read_count() const { return read_count_; }

private:
    enum class ScanStep : uint8_t { ping, version, mode };

    bool start_next(uint32_t now_us);
    bool start_torque(uint32_t now_us);
    void note_sent(uint8_t i, qang_t q, uint32_t now_us);
    bool start_scan(uint32_t now_us);
    void on_scan(const ServoBusCompletion& done, SchedReport* r);
    void scan_next_id(SchedReport* r);
    void report_found(SchedReport* r);

    ServoBus* bus_ = nullptr;
    uint8_t n_ = 0;
    ServoFeedback fb_[MIURA_MAX_SERVO] = {};
    ServoTarget targets_[MIURA_MAX_SERVO] = {};
    bool skip_[MIURA_MAX_SERVO] = {};
    // Goals sent per servo, newest first, at least kGoalAgeUs / 2 apart (a newer frame within that
    // replaces the newest), so that the third is always kGoalAgeUs old: when each went out.
    static constexpr uint8_t kSentKept = 3;
    qang_t sent_[MIURA_MAX_SERVO][kSentKept] = {};
    uint32_t sent_us_[MIURA_MAX_SERVO][kSentKept] = {};
    bool dirty_ = false;
    bool moves_on_ = false;
    uint8_t torque_sends_ = 0;  // torque frames still to send
    bool torque_on_ = false;
    uint8_t reads_since_move_ = 0;
    uint8_t mode_next_ = 0;       // the servo whose mode is refreshed next while torque is off
    uint32_t mode_at_us_ = 0;
    uint8_t next_read_ = 0;
    uint32_t last_move_us_ = 0;
    bool scanning_ = false;
    uint16_t scan_id_ = 0;
    uint8_t scan_max_ = 0;
    uint8_t scan_found_ = 0;
    ScanStep scan_step_ = ScanStep::ping;
    uint8_t scan_mode_ = kModeUnknown;
    char scan_text_[kServoVersionMax] = {};
    bool done_pending_ = false;
    bool found_pending_ = false;
    uint32_t move_frames_ = 0;
    uint32_t read_count_ = 0;
    uint32_t last_poll_us_ = 0;
};

}  // namespace miura
