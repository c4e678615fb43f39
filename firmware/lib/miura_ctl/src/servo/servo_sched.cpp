#include "servo_sched.h"

namespace miura {

namespace {
constexpr uint32_t kMoveTimeMinMs = 10;   // ZP move time T: the servo's own interpolation
constexpr uint32_t kMoveTimeMaxMs = 100;  // between our setpoints, bounded
constexpr uint8_t kFailCap = 250;
// Unchanged setpoints are sent again this often: no family acknowledges a move, so a frame
// lost to noise would otherwise leave a servo short of its target for good.
constexpr uint32_t kRefreshUs = 250000;
// While torque is off, one servo's mode is asked again this often.
constexpr uint32_t kModeRefreshUs = 1000000;
constexpr uint8_t kTorqueSends = 2;
}  // namespace

void ServoScheduler::begin(ServoBus* bus, uint8_t nservo, const uint8_t* ids) {
    bus_ = bus;
    n_ = nservo > MIURA_MAX_SERVO ? MIURA_MAX_SERVO : nservo;
    for (uint8_t i = 0; i < MIURA_MAX_SERVO; ++i) {
        fb_[i] = ServoFeedback{};
        fb_[i].last = BusResult::ok;
        fb_[i].mode = kModeUnknown;
        targets_[i] = ServoTarget{i < n_ ? ids[i] : static_cast<uint8_t>(0), 0};
        if (i < n_) fb_[i].id = ids[i];
        skip_[i] = false;
    }
    dirty_ = false;
    moves_on_ = false;
    torque_sends_ = 0;
    torque_on_ = false;
    scanning_ = false;
    next_read_ = 0;
    reads_since_move_ = 255;  // the first setpoints go out at once
    mode_next_ = 0;
}

void ServoScheduler::set_targets(const qang_t* q) {
    for (uint8_t i = 0; i < n_; ++i) {
        if (targets_[i].q != q[i]) dirty_ = true;
        targets_[i].q = q[i];
    }
    if (!moves_on_) dirty_ = true;
    moves_on_ = true;
}

void ServoScheduler::note_sent(uint8_t i, qang_t q, uint32_t now_us) {
    if (now_us - sent_us_[i][0] >= kGoalAgeUs / 2) {
        for (uint8_t k = kSentKept - 1; k > 0; --k) {
            sent_[i][k] = sent_[i][k - 1];
            sent_us_[i][k] = sent_us_[i][k - 1];
        }
    }
    sent_[i][0] = q;
    sent_us_[i][0] = now_us;
}

bool ServoScheduler::goal_aged(uint8_t i, uint32_t now_us, qang_t* goal) const {
    if (i >= n_) return false;
    for (uint8_t k = 0; k < kSentKept; ++k) {
        if (now_us - sent_us_[i][k] < kGoalAgeUs) continue;
        *goal = sent_[i][k];
        return true;
    }
    return false;
}

void ServoScheduler::stop_moves() {
    moves_on_ = false;
    dirty_ = false;
}

void ServoScheduler::torque(bool on) {
    torque_on_ = on;
    if (on) {
        // Torque on holds where it stands: that is the goal, sent now (older goals are void).
        for (uint8_t i = 0; i < n_; ++i)
            for (uint8_t k = 0; k < kSentKept; ++k) {
                sent_[i][k] = fb_[i].q;
                sent_us_[i][k] = last_poll_us_;
            }
    }
    const bool grouped = bus_ == nullptr || bus_->protocol() == nullptr || bus_->protocol()->torque_grouped();
    torque_sends_ = static_cast<uint8_t>(kTorqueSends * (grouped ? 1 : n_));
}

bool ServoScheduler::scan(uint8_t max_id) {
    if (scanning_) return false;
    scanning_ = true;
    scan_id_ = 0;
    scan_max_ = max_id;
    scan_found_ = 0;
    scan_step_ = ScanStep::ping;
    return true;
}

void ServoScheduler::reset_faults() {
    for (uint8_t i = 0; i < n_; ++i) {
        fb_[i].fail_streak = 0;
        fb_[i].last = BusResult::ok;
        skip_[i] = false;
    }
}

bool ServoScheduler::start_torque(uint32_t now_us) {
    if (n_ == 0) {
        torque_sends_ = 0;
        return false;
    }
    --torque_sends_;
    if (bus_->protocol()->torque_grouped()) {
        uint8_t ids[MIURA_MAX_SERVO];
        for (uint8_t i = 0; i < n_; ++i) ids[i] = fb_[i].id;
        return bus_->start_torque(ids, n_, torque_on_, now_us);
    }
    // One servo per frame, each followed by the bus gap (its acknowledgement, if any).
    const uint8_t id = fb_[n_ - 1 - torque_sends_ % n_].id;
    return bus_->start_torque(&id, 1, torque_on_, now_us);
}

bool ServoScheduler::start_scan(uint32_t now_us) {
    if (scan_id_ > scan_max_) return false;
    const uint8_t id = static_cast<uint8_t>(scan_id_);
    switch (scan_step_) {
    case ScanStep::version: return bus_->start_version(id, now_us);
    case ScanStep::mode:
        if (bus_->start_mode(id, now_us)) return true;
        found_pending_ = true;  // no mode to ask: reported as found on the next poll
        return false;
    case ScanStep::ping: break;
    }
    return bus_->start_ping(id, now_us);
}

bool ServoScheduler::start_next(uint32_t now_us) {
    if (torque_sends_ > 0 && start_torque(now_us)) return true;
    // With a gap after every move, a move waits for a full round of reads.
    const uint8_t reads_per_move = (bus_->gap_us() > 0 && !scanning_) ? n_ : 1;
    const bool want_move = moves_on_ && n_ > 0 && (dirty_ || now_us - last_move_us_ >= kRefreshUs);
    if (want_move && (reads_since_move_ >= reads_per_move || scanning_)) {
        uint32_t t_ms = (now_us - last_move_us_) / 1000;
        t_ms = t_ms < kMoveTimeMinMs ? kMoveTimeMinMs : (t_ms > kMoveTimeMaxMs ? kMoveTimeMaxMs : t_ms);
        ServoTarget driven[MIURA_MAX_SERVO];
        uint8_t nd = 0;
        for (uint8_t i = 0; i < n_; ++i)
            if (!skip_[i]) driven[nd++] = targets_[i];
        if (nd > 0 && bus_->start_move(driven, nd, static_cast<uint16_t>(t_ms), now_us)) {
            for (uint8_t i = 0; i < n_; ++i)
                if (!skip_[i]) note_sent(i, targets_[i].q, now_us);
            dirty_ = false;
            reads_since_move_ = 0;
            last_move_us_ = now_us;
            ++move_frames_;
            return true;
        }
        // A frame that cannot be encoded is never retried as is: the loop checks ranges
        // before it sets targets, so this only happens on a bug.
        dirty_ = false;
    }
    if (reads_since_move_ < 255) ++reads_since_move_;
    if (scanning_) return start_scan(now_us);
    if (n_ == 0) return false;
    for (uint8_t i = 0; i < n_; ++i) {
        if (fb_[i].mode != kModeUnknown || fb_[i].fail_streak != 0) continue;
        if (bus_->start_mode(fb_[i].id, now_us)) return true;
        fb_[i].mode = bus_->protocol()->mode_expected();  // the bus is idle: nothing to ask
    }
    if (!torque_on_ && now_us - mode_at_us_ >= kModeRefreshUs) {
        mode_at_us_ = now_us;
        const uint8_t i = mode_next_;
        mode_next_ = static_cast<uint8_t>((mode_next_ + 1) % n_);
        if (bus_->start_mode(fb_[i].id, now_us)) return true;
    }
    const uint8_t i = next_read_;
    next_read_ = static_cast<uint8_t>((next_read_ + 1) % n_);
    return bus_->start_read(fb_[i].id, now_us);
}

void ServoScheduler::scan_next_id(SchedReport* r) {
    scan_step_ = ScanStep::ping;
    ++scan_id_;
    if (scan_id_ <= scan_max_) return;
    scanning_ = false;
    if (r->news == SchedNews::scan_found) {
        done_pending_ = true;  // report the finding now, the end next call
    } else {
        r->news = SchedNews::scan_done;
        r->count = scan_found_;
    }
}

void ServoScheduler::on_scan(const ServoBusCompletion& done, SchedReport* r) {
    const bool ok = done.result == BusResult::ok;
    switch (done.op) {
    case BusOp::ping:
        if (!ok) {
            scan_next_id(r);
            return;
        }
        ++scan_found_;
        scan_text_[0] = 0;
        scan_mode_ = kModeUnknown;
        scan_step_ = ScanStep::version;
        return;
    case BusOp::version:
        if (ok) {
            size_t k = 0;
            for (; k + 1 < kServoVersionMax && done.text[k] != 0; ++k) scan_text_[k] = done.text[k];
            scan_text_[k] = 0;
        }
        scan_step_ = ScanStep::mode;
        return;
    default:  // BusOp::mode: the servo is reported whatever the extra queries answered
        if (ok) scan_mode_ = done.mode;
        report_found(r);
        return;
    }
}

void ServoScheduler::report_found(SchedReport* r) {
    r->news = SchedNews::scan_found;
    r->id = static_cast<uint8_t>(scan_id_);
    r->mode = scan_mode_;
    r->text = scan_text_;
    scan_next_id(r);
}

void ServoScheduler::poll(uint32_t now_us, SchedReport* r) {
    r->news = SchedNews::none;
    last_poll_us_ = now_us;
    if (bus_ == nullptr) return;
    if (done_pending_) {
        done_pending_ = false;
        r->news = SchedNews::scan_done;
        r->count = scan_found_;
        return;
    }
    if (found_pending_) {
        found_pending_ = false;
        report_found(r);
        if (!bus_->busy()) start_next(now_us);
        return;
    }
    ServoBusCompletion done{};
    if (bus_->poll(now_us, &done)) {
        switch (done.op) {
        case BusOp::read:
        case BusOp::mode:
            if (scanning_ && done.op == BusOp::mode && scan_step_ == ScanStep::mode && done.id == scan_id_) {
                on_scan(done, r);
                break;
            }
            for (uint8_t i = 0; i < n_; ++i) {
                if (fb_[i].id != done.id) continue;
                ServoFeedback& f = fb_[i];
                f.last = done.result;
                if (done.result == BusResult::ok) {
                    if (done.op == BusOp::mode) {
                        f.mode = done.mode;
                    } else {
                        f.q = done.reading.q;
                        f.load = done.reading.load;
                        f.status = done.reading.status;
                        ++f.reads;
                        ++read_count_;
                    }
                    f.online = true;
                    f.fail_streak = 0;
                } else if (f.fail_streak < kFailCap) {
                    ++f.fail_streak;
                }
                r->news = done.op == BusOp::mode ? SchedNews::mode : SchedNews::read;
                r->index = i;
                break;
            }
            break;
        case BusOp::ping:
        case BusOp::version:
            if (scanning_ && done.id == scan_id_) on_scan(done, r);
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
