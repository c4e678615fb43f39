#include "servo_sched.h"

namespace miura {

namespace {
constexpr uint32_t kMoveTimeMinMs = 10;   // ZP move time T: the servo's own interpolation
constexpr uint32_t kMoveTimeMaxMs = 100;  // between our setpoints, bounded
constexpr uint8_t kFailCap = 250;
// Unchanged setpoints are sent again this often: no family acknowledges a move, so a frame
// lost to noise would otherwise leave a servo short of its target for good.
constexpr uint32_t kRefreshUs = 250000;
}  // namespace

void ServoScheduler::sched_begin(ServoBus* bus, uint8_t nservo, const uint8_t* ids) {
    bus_ = bus;
    n_ = nservo > MIURA_MAX_SERVO ? MIURA_MAX_SERVO : nservo;
    for (uint8_t i = 0; i < MIURA_MAX_SERVO; ++i) {
        fb_[i] = ServoFeedback{};
        fb_[i].last = BusResult::ok;
        targets_[i] = ServoTarget{i < n_ ? ids[i] : static_cast<uint8_t>(0), 0};
        if (i < n_) fb_[i].id = ids[i];
    }
    dirty_ = false;
    moves_on_ = false;
    torque_sends_ = 0;
    scanning_ = false;
    next_read_ = 0;
}

void ServoScheduler::sched_set_targets(const qang_t* q) {
    for (uint8_t i = 0; i < n_; ++i) {
        if (targets_[i].q != q[i]) dirty_ = true;
        targets_[i].q = q[i];
    }
    if (!moves_on_) dirty_ = true;
    moves_on_ = true;
}

void ServoScheduler::sched_stop_moves() {
    moves_on_ = false;
    dirty_ = false;
}

void ServoScheduler::sched_torque(bool on) {
    torque_on_ = on;
    torque_sends_ = 2;
}

bool ServoScheduler::sched_scan(uint8_t max_id) {
    if (scanning_) return false;
    scanning_ = true;
    scan_id_ = 0;
    scan_max_ = max_id;
    scan_found_ = 0;
    return true;
}

void ServoScheduler::sched_reset_faults() {
    for (uint8_t i = 0; i < n_; ++i) {
        fb_[i].fail_streak = 0;
        fb_[i].last = BusResult::ok;
    }
}

bool ServoScheduler::start_next(uint32_t now_us) {
    if (torque_sends_ > 0) {
        uint8_t ids[MIURA_MAX_SERVO];
        for (uint8_t i = 0; i < n_; ++i) ids[i] = fb_[i].id;
        --torque_sends_;
        if (n_ > 0 && bus_->start_torque(ids, n_, torque_on_, now_us)) return true;
    }
    const bool want_move = moves_on_ && n_ > 0 && (dirty_ || now_us - last_move_us_ >= kRefreshUs);
    if (want_move && (last_was_move_ == false || scanning_)) {
        uint32_t t_ms = (now_us - last_move_us_) / 1000;
        t_ms = t_ms < kMoveTimeMinMs ? kMoveTimeMinMs : (t_ms > kMoveTimeMaxMs ? kMoveTimeMaxMs : t_ms);
        if (bus_->start_move(targets_, n_, static_cast<uint16_t>(t_ms), now_us)) {
            dirty_ = false;
            last_was_move_ = true;
            last_move_us_ = now_us;
            ++move_frames_;
            return true;
        }
        // A frame that cannot be encoded is never retried as is: the loop checks ranges
        // before it sets targets, so this only happens on a bug.
        dirty_ = false;
    }
    last_was_move_ = false;
    if (scanning_) {
        if (scan_id_ > scan_max_) return false;
        return bus_->start_ping(static_cast<uint8_t>(scan_id_), now_us);
    }
    if (n_ > 0) {
        const uint8_t i = next_read_;
        next_read_ = static_cast<uint8_t>((next_read_ + 1) % n_);
        return bus_->start_read(fb_[i].id, now_us);
    }
    return false;
}

void ServoScheduler::sched_poll(uint32_t now_us, SchedReport* r) {
    r->news = SchedNews::none;
    if (bus_ == nullptr) return;
    if (done_pending_) {
        done_pending_ = false;
        r->news = SchedNews::scan_done;
        r->count = scan_found_;
        return;
    }
    ServoBusCompletion done{};
    if (bus_->poll(now_us, &done)) {
        switch (done.op) {
        case BusOp::read:
            for (uint8_t i = 0; i < n_; ++i) {
                if (fb_[i].id != done.id) continue;
                ServoFeedback& f = fb_[i];
                f.last = done.result;
                if (done.result == BusResult::ok) {
                    f.q = done.reading.q;
                    f.load = done.reading.load;
                    f.status = done.reading.status;
                    f.online = true;
                    f.fail_streak = 0;
                    ++f.reads;
                } else if (f.fail_streak < kFailCap) {
                    ++f.fail_streak;
                }
                r->news = SchedNews::read;
                r->index = i;
                break;
            }
            break;
        case BusOp::ping:
            if (done.result == BusResult::ok) {
                ++scan_found_;
                r->news = SchedNews::scan_found;
                r->id = done.id;
            }
            ++scan_id_;
            if (scan_id_ > scan_max_) {
                scanning_ = false;
                if (r->news == SchedNews::scan_found) {
                    done_pending_ = true;  // report the finding now, the end next call
                } else {
                    r->news = SchedNews::scan_done;
                    r->count = scan_found_;
                }
            }
            break;
        case BusOp::move:
        case BusOp::torque:
        case BusOp::none:
            break;
        }
        if (done.result == BusResult::tx_fail) r->news = SchedNews::tx_fail;
    }
    if (!bus_->busy()) start_next(now_us);
}

}  // namespace miura
