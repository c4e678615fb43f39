#include "controller.h"

#include "motion/seg_map.h"
#include "servo/servo_status.h"
#include "settings/settings.h"

namespace miura {

namespace {

// Failed reads in a row (each after the bus' retries, which stay inside one read's window) that
// make a fault. With torque on, the first one does: a silent servo may be driving into something,
// and the next read of it on a ZP bus is some 40 ms away. With torque off a second read confirms
// before enable is refused on it.
constexpr uint8_t kFailLimitDriven = 1;
constexpr uint8_t kFailLimitIdle = 2;
constexpr uint8_t kNoServo = 0xFF;
constexpr int kPollsPerTick = 4;        // bus completions handled per tick() call, bounded
// Feedback beyond the servo's configured range by more than this is out of range (the servo
// overshoots and its pot is noisy by a degree or two).
constexpr qang_t kRangeMargin = static_cast<qang_t>(5LL * QANG_PI / 180);

// A jam, judged by progress: the servo stands still (within kStillTol, above a ZP reading's
// 0.14 degree step) for kJamMs while a goal it was sent at least kJamMs ago has moved away from
// it, by kStillTol since it stood, to more than kJamErr. kJamMs is the ZP bus gap: a healthy servo shows motion by then.
constexpr qang_t kStillTol = static_cast<qang_t>(QANG_PI / 360);       // 0.5 degree
constexpr qang_t kJamErr = static_cast<qang_t>(2LL * QANG_PI / 180);   // 2 degrees
constexpr uint32_t kJamMs = ServoScheduler::kGoalAgeUs / 1000;

qang_t qabs(qang_t v) { return v < 0 ? -v : v; }

}  // namespace

Controller::Controller() : ft_(feetech_format_sts()) {}

// ---------------------------------------------------------------- set-up and configuration

bool Controller::begin(Clock& clock, HalfDuplex& bus, Storage& storage, EventSink& events) {
    clock_ = &clock;
    io_ = &bus;
    storage_ = &storage;
    events_ = &events;
    start_ms_ = clock.now_ms();
    now_ms_ = start_ms_;
    safety_.reset();
    Config c{};
    const SettingsLoad r = settings_load(storage, &c);
    if (r == SettingsLoad::ok && apply_config(c, true) == Err::ok) {
        defaulted_ = false;
    } else {
        config_defaults(&c, config_default_kind());
        if (apply_config(c, true) != Err::ok) return false;
        defaulted_ = true;
    }
    began_ = true;
    return true;
}

const ServoProtocol* Controller::protocol() const {
    if (cfg_.bus == BusKind::zp) return &zp_;
    return &ft_;
}

bool Controller::structure_same(const Config& a, const Config& b) const {
    if (a.kind != b.kind || a.nseg != b.nseg || a.nservo != b.nservo || a.bus != b.bus ||
        a.bus_baud != b.bus_baud || a.bus_echo != b.bus_echo || a.pulley_r != b.pulley_r ||
        a.routing != b.routing || a.beta_rest != b.beta_rest)
        return false;
    const DesignParams &p = a.design, &q = b.design;
    if (p.n != q.n || p.m != q.m || p.a0 != q.a0 || p.b0 != q.b0 || p.a1 != q.a1 || p.b1 != q.b1 ||
        p.beta_min != q.beta_min || p.beta_max != q.beta_max)
        return false;
    for (uint8_t i = 0; i < a.nservo; ++i) {
        const ServoConfig &s = a.servo[i], &t = b.servo[i];
        if (s.id != t.id || s.seg != t.seg || s.side != t.side || s.sign != t.sign || s.q0 != t.q0 ||
            s.q_min != t.q_min || s.q_max != t.q_max)
            return false;
    }
    return true;
}

// Makes c the configuration in force. Validation happens before anything changes.
Err Controller::apply_config(const Config& c, bool initial) {
    if (!config_validate(c, nullptr, 0)) return Err::bad_arg;
    Design d{};
    if (design_init(c.design, &d) != DesignError::ok) return Err::bad_arg;
    TendonRig rig{};
    if (!segmap_rig(c, d, &rig)) return Err::bad_arg;
    const bool same = began_ && structure_same(cfg_, c);
    if (!initial && !same && (safety_.enabled() || grasp_.busy() || sched_.scanning()))
        return Err::busy;
    cfg_ = c;
    design_ = d;
    rig_ = rig;
    bends_ = c.kind == RigKind::gripper ? segmap_finger_bends(c, d, rig) : FingerBends{0, 0, 1, 0};
    forget_memos();
    period_us_ = 1000000u / cfg_.loop_hz;
    const ServoBusConfig bc{cfg_.bus_baud, cfg_.bus_echo, cfg_.reply_timeout_us, cfg_.retries, cfg_.bus_gap_us};
    if (!same) {
        if (cfg_.bus == BusKind::scs) ft_ = FeetechProtocol(feetech_format_scs());
        else ft_ = FeetechProtocol(feetech_format_sts());
        bus_.begin(io_, protocol(), bc);
        uint8_t ids[MIURA_MAX_SERVO];
        for (uint8_t i = 0; i < cfg_.nservo; ++i) ids[i] = cfg_.servo[i].id;
        sched_.begin(&bus_, cfg_.nservo, ids);
        // Disabled here (a new bus is only taken while disabled), but the servos may still hold
        // torque from before a reset of this board, a watchdog's say: release it first.
        sched_.torque(false);
        for (ServoRt& s : srv_) s = ServoRt{};
        for (uint8_t j = 0; j < MIURA_MAX_SEG; ++j) {
            seg_[j] = SegRt{};
            qang_t rest[2] = {cfg_.beta_rest, cfg_.beta_rest};
            traj_[j].reset(rest);
        }
        grasp_.abort();
    } else {
        // Tunables only: the bus keeps running; timeouts and retries take effect when it next
        // goes idle (the transaction on the wire keeps its deadline).
        bus_.tune(bc.reply_timeout_us, bc.retries);
    }
    bus_.set_gap_us(cfg_.bus_gap_us);  // in force at once, busy bus or not
    next_step_us_ = clock_ != nullptr ? clock_->now_us() : 0;
    return Err::ok;
}

const Config& Controller::config() const { return cfg_; }
const Design& Controller::design() const { return design_; }

Err Controller::config_set(const Config& c) {
    settle();
    if (!began_) return Err::fault;
    return apply_config(c, false);
}

Err Controller::config_save() {
    settle();
    if (!began_) return Err::fault;
    // Writing the settings can take the loop away for long (an AVR EEPROM byte takes 3.4 ms, a
    // settings image hundreds of them): never while the servos are driven.
    if (safety_.enabled()) return Err::busy;
    if (!settings_save(*storage_, cfg_)) return Err::storage;
    defaulted_ = false;
    return Err::ok;
}

Err Controller::config_load() {
    settle();
    if (!began_) return Err::fault;
    Config c{};
    const SettingsLoad r = settings_load(*storage_, &c);
    if (r == SettingsLoad::io) return Err::storage;
    const bool ok = (r == SettingsLoad::ok);
    if (!ok) config_defaults(&c, cfg_.kind);
    const Err e = apply_config(c, false);
    if (e != Err::ok) return e;
    defaulted_ = !ok;
    return Err::ok;
}

// ---------------------------------------------------------------- the loop

void Controller::tick(uint32_t now_ms) {
    if (!began_) return;
    now_ms_ = now_ms;
    const bool settled = settle();  // before the bus polls: they send its targets
    const uint32_t now_us = clock_->now_us();
    bool bus_news = false;
    // A pass that ran the last step's second half handles one completion: the next waits for
    // the next pass (well under a bus transaction later), so that no pass does both in full.
    const int polls = settled ? 1 : kPollsPerTick;
    for (int k = 0; k < polls; ++k) {
        SchedReport r{};
        sched_.poll(now_us, &r);
        if (r.news == SchedNews::none) break;
        bus_news = true;
        switch (r.news) {
        case SchedNews::read:
            on_read(r.index, now_ms);
            break;
        case SchedNews::mode:
            on_mode(r.index);
            break;
        case SchedNews::scan_found: {
            Event e{};
            e.kind = EventKind::scan_result;
            e.servo_id = r.id;
            e.seg = -1;
            e.mode = r.mode;
            e.text = r.text;
            events_->emit(e);
            break;
        }
        case SchedNews::scan_done:
            emit_simple(EventKind::scan_done, -1, true, r.count);
            break;
        case SchedNews::tx_fail:
            if (safety_.enabled()) trip(FaultReason::bus, kNoServo);
            break;
        case SchedNews::none:
            break;
        }
    }
    if (safety_.watchdog_due(now_ms, cfg_.watchdog_ms)) trip(FaultReason::watchdog, kNoServo);
    // Fixed-rate servo loop. A late tick runs once and re-phases: catching up in a burst
    // would step the trajectories faster than their limits allow. It steps them by the time
    // that passed, though (up to kMaxStepPeriods periods), so that a loop held up (a pass slower
    // than the period on a small MCU, a wide reply leaving the UART) keeps the motion's pace
    // instead of stretching it, which the follow check would take for a servo lagging behind.
    if (static_cast<int32_t>(now_us - next_step_us_) >= 0) {
        uint32_t dt_us = period_us_;
        const uint32_t late_us = now_us - next_step_us_;
        if (late_us >= period_us_) {
            ++overruns_;
            next_step_us_ = now_us;
            dt_us = late_us < (kMaxStepPeriods - 1) * period_us_ ? period_us_ + late_us : kMaxStepPeriods * period_us_;
        }
        next_step_us_ += period_us_;
        loop_step(now_ms, dt_us, !bus_news);
    } else if (settled || bus_news) {
        // This pass had the last step's second half, or bus news to handle: the spare work
        // waits for a quiet pass (there are several between two steps).
    } else if (due_mask_ != 0 && safety_.enabled() && !safety_.faulted() && grasp_.phase() != GraspPhase::none) {
        plan_due(1);
    } else {
        work_ahead();
    }
    if (cfg_.telemetry_ms != 0 && now_ms - last_telemetry_ms_ >= cfg_.telemetry_ms) {
        last_telemetry_ms_ = now_ms;
        Status st{};
        status(&st);
        Event e{};
        e.kind = EventKind::telemetry;
        e.seg = -1;
        e.status = &st;
        events_->emit(e);
    }
}

void Controller::feed_watchdog(uint32_t now_ms) { safety_.feed(now_ms); }

void Controller::on_read(uint8_t i, uint32_t now_ms) {
    if (i >= cfg_.nservo) return;
    const ServoFeedback& f = sched_.feedback(i);
    ServoRt& s = srv_[i];
    if (f.last != BusResult::ok) {
        if (f.fail_streak >= (safety_.enabled() ? kFailLimitDriven : kFailLimitIdle))
            servo_fault(i, f.last == BusResult::no_reply ? ServoFault::no_reply : ServoFault::garbled);
        return;
    }
    s.seen_reads = f.reads;
    // While disabled nothing is latched: a servo that answers again is healthy again.
    if (!safety_.enabled() && (s.fault == ServoFault::no_reply || s.fault == ServoFault::garbled))
        s.fault = ServoFault::none;
    const ServoConfig& sc = cfg_.servo[i];
    if (f.q < sc.q_min - kRangeMargin || f.q > sc.q_max + kRangeMargin) {
        servo_fault(i, ServoFault::out_of_range);
        return;
    }
    if (servo_status_fault(f.status)) {
        // The servo's own protection speaks (overheat, overload, ...): not driven any more.
        sched_.hold_servo(i);
        servo_fault(i, ServoFault::status);
        return;
    }
    if (!safety_.enabled()) {
        s.cond = false;
        return;
    }
    // Outside a grasp, a servo pushing against something for longer than stall_ms is a fault;
    // within one, the grasp cycle relieves it first (grasp.h). The cycle may bring its own
    // contact threshold (GraspParams), in force while it owns the fingers.
    const bool grasp_owned = grasp_.busy() || grasp_.phase() == GraspPhase::hold || grip_held_;
    const int16_t thr_load = grasp_owned && grasp_contact_load_ >= 0 ? grasp_contact_load_ : cfg_.contact_load;
    const qang_t thr_err = grasp_owned && grasp_contact_err_ >= 0 ? grasp_contact_err_ : cfg_.contact_err;
    const bool cond = protocol()->has_load() ? (f.load > thr_load || f.load < -thr_load)
                                             : (qabs(s.set_q - f.q) > thr_err);
    if (cond && !s.cond) s.cond_since_ms = now_ms;
    s.cond = cond;
    // Pushing with the setpoint standing (a static load) is a stall only after stall_ms; a setpoint
    // that runs away from a servo that does not move is one at once. Where a grasp's fingers are
    // meant to stop at the object (closing onto it, securing, holding) the cycle judges them
    // (grasp.h); on the way to the open pose or backing off, a finger that stands is jammed.
    if (cond && !grasp_owned && now_ms - s.cond_since_ms > cfg_.stall_ms) servo_fault(i, ServoFault::stalled);
    const GraspPhase ph = grasp_.phase();
    if (!grip_held_ && ph != GraspPhase::acquire && ph != GraspPhase::secure && ph != GraspPhase::hold)
        check_progress(i, f.q, now_ms);
    check_following(i, f.q, now_ms);
}

void Controller::check_progress(uint8_t i, qang_t q, uint32_t now_ms) {
    ServoRt& s = srv_[i];
    // A goal the servo has had kJamMs to act on; the frame now starting does not count yet.
    qang_t sent = 0;
    const bool aged = sched_.goal_aged(i, clock_->now_us(), &sent);
    if (!s.still_valid || qabs(q - s.still_q) > kStillTol) {
        s.still_valid = true;
        s.still_q = q;
        s.still_sent = aged ? sent : q;
        s.still_since_ms = now_ms;
        return;
    }
    // Goals that stand (a static load) are stall_ms' to judge; this is a motion that goes nowhere.
    // The goal must run away from it: one coming back (a finger backing off an object it was
    // pressed against, the preload still ahead of it) finds it standing, rightly.
    if (!aged || now_ms - s.still_since_ms < kJamMs || qabs(sent - q) <= kJamErr ||
        qabs(sent - q) <= qabs(s.still_sent - q) + kStillTol)
        return;
    // Where a load sense says nothing pushes back, the servo is not following; where the contact
    // sense is this same position error (ZP), standing still is all there is to see: a stall.
    servo_fault(i, protocol()->has_load() && !s.cond ? ServoFault::not_following : ServoFault::stalled);
}

// A servo far from its setpoint for long, while its contact sense says nothing pushes back,
// is not following: it ignores its goals, runs slow, or has stopped. Where the contact sense
// is this same position error (ZP), the condition is contact and stall_ms decides instead.
void Controller::check_following(uint8_t i, qang_t q, uint32_t now_ms) {
    ServoRt& s = srv_[i];
    const bool lag = cfg_.follow_ms != 0 && !s.cond && qabs(s.set_q - q) > cfg_.follow_err;
    if (lag && !s.lagging) s.lag_since_ms = now_ms;
    s.lagging = lag;
    if (lag && now_ms - s.lag_since_ms > cfg_.follow_ms) servo_fault(i, ServoFault::not_following);
}

void Controller::on_mode(uint8_t i) {
    if (i >= cfg_.nservo) return;
    const ServoFeedback& f = sched_.feedback(i);
    if (f.last != BusResult::ok) return;  // the position reads judge the link
    ServoRt& s = srv_[i];
    if (f.mode != protocol()->mode_expected()) {
        servo_fault(i, ServoFault::mode);
    } else if (s.fault == ServoFault::mode && !safety_.enabled()) {
        s.fault = ServoFault::none;  // set right with a vendor's tool while disabled
    }
}

void Controller::servo_fault(uint8_t i, ServoFault f) {
    if (srv_[i].fault == ServoFault::none) srv_[i].fault = f;
    if (!safety_.enabled()) return;  // reported in status; enable refuses it
    // A faulted servo gets no more setpoints until clear: one that rebooted (torque off at power-on)
    // would otherwise be driven back by the hold's re-sends, and a jammed one pushed on.
    sched_.hold_servo(i);
    FaultReason r = FaultReason::servo_no_reply;
    if (f == ServoFault::garbled) r = FaultReason::servo_garbled;
    if (f == ServoFault::stalled) r = FaultReason::servo_stalled;
    if (f == ServoFault::out_of_range) r = FaultReason::servo_out_of_range;
    if (f == ServoFault::not_following) r = FaultReason::servo_not_following;
    if (f == ServoFault::status) r = FaultReason::servo_status;
    if (f == ServoFault::mode) r = FaultReason::servo_mode;
    trip(r, cfg_.servo[i].id, srv_[i].set_q - sched_.feedback(i).q);
}

void Controller::trip(FaultReason r, uint8_t servo_id, qang_t error) {
    if (!safety_.trip(r)) return;
    const bool was_grasp = grasp_.phase() != GraspPhase::none;
    end_cycle_holding();
    hold_all();
    Event e{};
    e.kind = EventKind::fault;
    e.fault = r;
    e.servo_id = servo_id;
    e.error = error;
    e.seg = -1;
    events_->emit(e);
    if (was_grasp) emit_phase(GraspPhase::none);
}

// A cycle ended by stop or by a fault keeps what the fingers hold: the setpoints stay where they
// are (at the preload, when the grip was secured) and the load of that grip is not a stall.
void Controller::end_cycle_holding() {
    bool holding = false;
    for (uint8_t j = 0; j < cfg_.nseg; ++j) holding = holding || grasp_.contact(j) || seg_cond(j);
    if (grasp_.phase() != GraspPhase::none && holding) grip_held_ = true;
    grasp_.abort();
}

void Controller::hold_all() {
    for (uint8_t j = 0; j < cfg_.nseg; ++j) traj_[j].hold();
    due_mask_ = 0;
}

void Controller::forget_memos() {
    est_memo_ok_ = false;
    for (bool& s : stage_ok_) s = false;
    for (TargetMemo& m : target_memo_) m.set = false;
}

// Whether the feedback of segment j's servos is what in[] holds.
bool Controller::inputs_same(uint8_t j, const EstInput* in) const {
    for (uint8_t i = 0; i < cfg_.nservo; ++i) {
        if (cfg_.servo[i].seg != j) continue;
        const ServoFeedback& f = sched_.feedback(i);
        if (f.q != in[i].q || f.online != in[i].online) return false;
    }
    return true;
}

// The feedback of segment j's servos into in[].
void Controller::take_inputs(uint8_t j, EstInput* in) const {
    for (uint8_t i = 0; i < cfg_.nservo; ++i) {
        if (cfg_.servo[i].seg != j) continue;
        const ServoFeedback& f = sched_.feedback(i);
        in[i] = EstInput{f.q, f.online};
    }
}

// Segment j's estimate from its servos' feedback now; with_theta: its bend too, on a gripper.
void Controller::estimate(uint8_t j, EstStage* out, bool with_theta) {
    qang_t q[MIURA_MAX_SERVO];
    bool online = true;
    for (uint8_t i = 0; i < cfg_.nservo; ++i) {
        const ServoFeedback& f = sched_.feedback(i);
        q[i] = f.q;
        if (cfg_.servo[i].seg == j && !f.online) online = false;
    }
    qang_t b1 = 0, b2 = 0;
    out->ok = online && segmap_estimate(cfg_, design_, rig_, j, q, &b1, &b2);
    out->theta_ok = false;
    if (!out->ok) return;
    out->b[0] = b1;
    out->b[1] = b2;
    if (with_theta && cfg_.kind == RigKind::gripper) {
        out->theta = segmap_theta(design_, b1, b2);
        out->theta_ok = true;
    }
}

void Controller::update_estimates() {
    for (uint8_t j = 0; j < cfg_.nseg; ++j) {
        if (est_memo_ok_ && inputs_same(j, est_in_)) continue;
        take_inputs(j, est_in_);
        EstStage e{};
        if (stage_ok_[j] && inputs_same(j, stage_in_)) e = stage_[j];  // a spare pass made it
        else estimate(j, &e, false);  // its bend when first needed (est_theta)
        SegRt& g = seg_[j];
        g.est_ok = e.ok;
        if (e.ok) {
            g.est[0] = e.b[0];
            g.est[1] = e.b[1];
        }
        g.est_theta_ok = e.theta_ok;
        g.est_theta = e.theta;
    }
    est_memo_ok_ = true;
}

// A spare pass: the estimate of a segment whose feedback changed since the last step, kept
// for the next step (update_estimates); one segment a pass. True when it made one.
bool Controller::stage_estimate() {
    for (uint8_t j = 0; j < cfg_.nseg; ++j) {
        if ((est_memo_ok_ && inputs_same(j, est_in_)) || (stage_ok_[j] && inputs_same(j, stage_in_))) continue;
        take_inputs(j, stage_in_);
        estimate(j, &stage_[j], true);
        stage_ok_[j] = true;
        return true;
    }
    return false;
}

qang_t Controller::est_theta(uint8_t seg) {
    SegRt& g = seg_[seg];
    if (!g.est_ok) {
        const qang_t b0 = traj_[seg].setpoint(0), b1 = traj_[seg].setpoint(1);
        if (g.est[0] != b0 || g.est[1] != b1) g.est_theta_ok = false;
        g.est[0] = b0;
        g.est[1] = b1;
    }
    if (!g.est_theta_ok) {
        g.est_theta = segmap_theta(design_, g.est[0], g.est[1]);
        g.est_theta_ok = true;
    }
    return g.est_theta;
}

// segmap_servo_q of servo i at setpoints (b1, b2), and whether it is inside the servo's range.
bool Controller::servo_target(uint8_t i, qang_t b1, qang_t b2, qang_t* q) {
    TargetMemo& m = target_memo_[i];
    if (!m.set || m.b[0] != b1 || m.b[1] != b2) {
        const ServoConfig& sc = cfg_.servo[i];
        m.q = 0;
        m.ok = segmap_servo_q(cfg_, design_, rig_, bends_, sc, b1, b2, &m.q) && m.q >= sc.q_min && m.q <= sc.q_max;
        m.b[0] = b1;
        m.b[1] = b2;
        m.set = true;
    }
    *q = m.q;
    return m.ok;
}

// A pass between two steps takes one segment's share of the next step: the estimate of new
// feedback (stage_estimate), else its trajectory's step (Traj::prepare) and its servos' targets
// there (the target memo). The step then finds them done, unless new feedback, a plan, a hold
// or a late tick came in between; either way it computes the same, so positions, setpoints and
// status are those of a loop without spare passes (the step's pass alone costs less).
void Controller::work_ahead() {
    if (stage_estimate() || !safety_.enabled()) return;
    for (uint8_t j = 0; j < cfg_.nseg; ++j) {
        Traj& t = traj_[j];
        // A trajectory at rest stays where it is: its targets are those of its setpoints now
        // (cold after an enable or a new configuration).
        const bool rest = t.done();
        bool did = false;
#if MIURA_TRAJ_AHEAD
        if (!rest && !t.prepared(period_us_)) {
            t.prepare(period_us_);
            did = true;
        }
        const qang_t b1 = rest ? t.setpoint(0) : t.ahead_setpoint(0);
        const qang_t b2 = rest ? t.setpoint(1) : t.ahead_setpoint(1);
#else
        if (!rest) continue;  // its next setpoints are not known before its step
        const qang_t b1 = t.setpoint(0);
        const qang_t b2 = t.setpoint(1);
#endif
        for (uint8_t i = 0; i < cfg_.nservo; ++i) {
            const TargetMemo& m = target_memo_[i];
            if (cfg_.servo[i].seg != j || (m.set && m.b[0] == b1 && m.b[1] == b2)) continue;
            qang_t q = 0;
            (void)servo_target(i, b1, b2, &q);
            did = true;
        }
        if (did) return;
    }
}

void Controller::loop_step(uint32_t now_ms, uint32_t dt_us, bool light) {
    update_estimates();
    const bool drive = safety_.enabled();
    if (!drive) {
        // Torque off: the setpoints follow the tube, so that enable starts where it is.
        for (uint8_t j = 0; j < cfg_.nseg; ++j)
            if (seg_[j].est_ok) traj_[j].reset(seg_[j].est);
        sched_.stop_moves();
        return;
    }
    if (grasp_.phase() != GraspPhase::none && !safety_.faulted()) {
        plan_due(MIURA_MAX_SEG);  // what the passes since the last step did not get to
        step(now_ms);
    }
    // A pass whose polls had nothing to handle takes half the step of a trajectory planned just
    // now (the spare passes prepare the others) off the second half: one of its two axes.
    for (uint8_t j = 0; j < cfg_.nseg && light && Traj::kAhead; ++j) {
        Traj& t = traj_[j];
        if (t.done() || t.prepared(dt_us)) continue;
        t.prepare(dt_us, 1);
        break;
    }
    settle_dt_us_ = dt_us;
}

bool Controller::settle() {
    if (settle_dt_us_ == 0) return false;
    const uint32_t dt_us = settle_dt_us_;
    settle_dt_us_ = 0;
    qang_t q[MIURA_MAX_SERVO];
    bool ok = true;
    for (uint8_t j = 0; j < cfg_.nseg; ++j) {
        traj_[j].step(dt_us);
        const bool moving = !traj_[j].done();
        if (seg_[j].moving && !moving) emit_simple(EventKind::motion_done, static_cast<int8_t>(j), true, 0);
        seg_[j].moving = moving;
    }
    for (uint8_t i = 0; i < cfg_.nservo && ok; ++i) {
        const Traj& t = traj_[cfg_.servo[i].seg];
        // The last line of defence: no target outside the servo's range is ever written.
        if (!servo_target(i, t.setpoint(0), t.setpoint(1), &q[i])) {
            ok = false;
            servo_fault(i, ServoFault::out_of_range);
        }
    }
    if (!ok) {
        sched_.stop_moves();
        return true;
    }
    for (uint8_t i = 0; i < cfg_.nservo; ++i) srv_[i].set_q = q[i];
    sched_.set_targets(q);
    // Contact flags per segment: any of its servos in the contact condition, or (in a grasp)
    // the finger having met the object.
    for (uint8_t j = 0; j < cfg_.nseg; ++j) {
        const bool c = grasp_.contact(j) || seg_cond(j);
        if (c != seg_[j].contact) {
            seg_[j].contact = c;
            emit_simple(EventKind::contact, static_cast<int8_t>(j), c, 0);
        }
    }
    return true;
}

// The grasp's plans still due, lowest finger first, at most max of them.
void Controller::plan_due(uint8_t max) {
    for (uint8_t j = 0; j < cfg_.nseg && max != 0 && due_mask_ != 0; ++j) {
        if (((due_mask_ >> j) & 1u) == 0) continue;
        due_mask_ = static_cast<uint8_t>(due_mask_ & ~(1u << j));
        --max;
        const GraspCmd& c = due_[j];
        qang_t b1 = 0, b2 = 0;
        if (segmap_finger_betas(cfg_, design_, rig_, c.theta, &b1, &b2) == TendonStatus::ok &&
            check_targets(j, b1, b2) == Err::ok)
            plan_internal(j, b1, b2, c.ms, c.vel);
        else
            traj_[j].hold();
    }
}

void Controller::step(uint32_t now_ms) {
    GraspFinger io[MIURA_MAX_SEG] = {};
    for (uint8_t j = 0; j < cfg_.nseg; ++j) {
        io[j].contact = seg_cond(j);
        io[j].done = traj_[j].done() && ((due_mask_ >> j) & 1u) == 0;  // a plan still due: not there
        io[j].theta_est = est_theta(j);
    }
    GraspCmd cmd[MIURA_MAX_SEG] = {};
    bool changed = false;
    uint8_t stalled = 0;
    const GraspResult r = grasp_.step(now_ms, io, cmd, &changed, &stalled);
    for (uint8_t j = 0; j < cfg_.nseg; ++j) {
        if (!cmd[j].move) continue;
        due_[j] = cmd[j];
        due_mask_ = static_cast<uint8_t>(due_mask_ | (1u << j));
    }
    plan_due(1);
    if (changed) emit_phase(grasp_.phase());
    if (r == GraspResult::stalled) {
        for (uint8_t i = 0; i < cfg_.nservo; ++i)
            if (cfg_.servo[i].seg == stalled) {
                servo_fault(i, ServoFault::stalled);
                break;
            }
    }
}

bool Controller::seg_cond(uint8_t seg) const {
    for (uint8_t i = 0; i < cfg_.nservo; ++i)
        if (cfg_.servo[i].seg == seg && srv_[i].cond) return true;
    return false;
}

void Controller::emit_phase(GraspPhase ph) {
    Event e{};
    e.kind = EventKind::grasp_phase;
    e.phase = ph;
    e.seg = -1;
    events_->emit(e);
}

void Controller::emit_simple(EventKind k, int8_t seg, bool flag, int32_t value) {
    Event e{};
    e.kind = k;
    e.seg = seg;
    e.flag = flag;
    e.value = value;
    e.servo_id = kNoServo;
    events_->emit(e);
}

// ---------------------------------------------------------------- safety commands

Err Controller::enable(uint8_t* blame) {
    settle();
    if (blame != nullptr) *blame = kNoServo;
    if (!began_) return Err::fault;
    if (safety_.faulted()) return Err::fault;
    if (safety_.enabled()) return Err::ok;
    // Start from where the tube is: every servo must have answered, be healthy, and be in the
    // mode the driver's angle scaling is written for (a wrong mode is already the servo's fault,
    // from on_mode). A faulted servo needs clear; one not heard from yet (or whose mode is not
    // read yet) needs only time.
    for (uint8_t i = 0; i < cfg_.nservo; ++i) {
        if (srv_[i].fault == ServoFault::none) continue;
        if (blame != nullptr) *blame = cfg_.servo[i].id;
        return Err::fault;
    }
    for (uint8_t i = 0; i < cfg_.nservo; ++i) {
        const ServoFeedback& f = sched_.feedback(i);
        if (f.online && f.mode == protocol()->mode_expected()) continue;
        if (blame != nullptr) *blame = cfg_.servo[i].id;
        return Err::not_ready;
    }
    update_estimates();
    for (uint8_t j = 0; j < cfg_.nseg; ++j) {
        if (!seg_[j].est_ok) return Err::fault;
    }
    for (uint8_t j = 0; j < cfg_.nseg; ++j) {
        traj_[j].reset(seg_[j].est);
        seg_[j].moving = false;
    }
    for (uint8_t i = 0; i < cfg_.nservo; ++i) {
        srv_[i].set_q = sched_.feedback(i).q;
        srv_[i].cond = false;
        srv_[i].lagging = false;
        srv_[i].still_valid = false;
    }
    grip_held_ = false;
    safety_.enable(now_ms_);
    sched_.torque(true);
    return Err::ok;
}

Err Controller::disable() {
    settle();
    if (!began_) return Err::fault;
    if (grasp_.phase() != GraspPhase::none) abort_grasp();
    grip_held_ = false;
    hold_all();
    safety_.disable();
    sched_.stop_moves();
    sched_.torque(false);
    for (uint8_t i = 0; i < cfg_.nservo; ++i) srv_[i].cond = false;
    return Err::ok;
}

// A cycle still moving its fingers ends; a hold (nothing moving) holds on.
Err Controller::stop() {
    settle();
    if (!began_) return Err::fault;
    if (grasp_.busy()) {
        end_cycle_holding();
        emit_phase(GraspPhase::none);
    }
    hold_all();
    return Err::ok;
}

// A client watching phase events must see the cycle end, whoever ended it.
void Controller::abort_grasp() {
    due_mask_ = 0;
    if (grasp_.phase() == GraspPhase::none) return;
    grasp_.abort();
    emit_phase(GraspPhase::none);
}

Err Controller::clear() {
    settle();
    if (!began_) return Err::fault;
    for (uint8_t i = 0; i < cfg_.nservo; ++i) {
        srv_[i].fault = ServoFault::none;
        srv_[i].cond = false;
        srv_[i].lagging = false;
        srv_[i].still_valid = false;
    }
    sched_.reset_faults();
    if (!safety_.faulted()) return Err::ok;
    hold_all();
    safety_.clear(now_ms_);
    return Err::ok;
}

// ---------------------------------------------------------------- motion commands

// After the arguments and the target's reachability (protocol/spec.md: bad_arg, then
// unreachable, then the controller's state).
Err Controller::motion_gate() const {
    const Err e = safety_.motion_allowed();
    if (e != Err::ok) return e;
    if (grasp_.busy() || sched_.scanning()) return Err::busy;
    return Err::ok;
}

// Folding range, then every servo's range, for a target of segment seg.
Err Controller::check_targets(uint8_t seg, qang_t b1, qang_t b2) const {
    if (cfg_.kind == RigKind::continuum && kin_check_beta(design_, b1, b2) != IkStatus::ok) return Err::unreachable;
    for (uint8_t i = 0; i < cfg_.nservo; ++i) {
        const ServoConfig& sc = cfg_.servo[i];
        if (sc.seg != seg) continue;
        qang_t q = 0;
        if (!segmap_servo_q(cfg_, design_, rig_, bends_, sc, b1, b2, &q) || q < sc.q_min || q > sc.q_max) return Err::unreachable;
    }
    return Err::ok;
}

void Controller::plan_internal(uint8_t seg, qang_t b1, qang_t b2, int32_t ms, qang_t vel) {
    const qang_t t[2] = {b1, b2};
    traj_[seg].plan(t, ms, TrajLimits{vel > 0 && vel < cfg_.vel_max ? vel : cfg_.vel_max, cfg_.acc_max});
}

// The arguments of every motion command, before anything else is checked.
Err Controller::motion_args(uint8_t seg, int32_t ms, RigKind kind) const {
    if (!began_) return Err::fault;
    if (ms < -1 || ms > TRAJ_MAX_MS || seg >= cfg_.nseg || cfg_.kind != kind) return Err::bad_arg;
    return Err::ok;
}

// The target's servo ranges, then the controller's state, then the plan.
Err Controller::start_move(uint8_t seg, qang_t b1, qang_t b2, int32_t ms, int32_t* planned_ms) {
    Err e = check_targets(seg, b1, b2);
    if (e != Err::ok) return e;
    e = motion_gate();
    if (e != Err::ok) return e;
    const qang_t t[2] = {b1, b2};
    const int32_t planned = traj_[seg].plan(t, ms, TrajLimits{cfg_.vel_max, cfg_.acc_max});
    if (planned_ms != nullptr) *planned_ms = planned;
    grip_held_ = false;
    // A motion ends a holding or open cycle: that is a cycle end like any other.
    if (grasp_.phase() == GraspPhase::hold || grasp_.phase() == GraspPhase::open) abort_grasp();
    return Err::ok;
}

Err Controller::move_xy(uint8_t seg, q16_t x, q16_t y, int32_t ms, int32_t* planned_ms, IkStatus* why) {
    settle();
    const Err e = motion_args(seg, ms, RigKind::continuum);  // a one-servo finger takes bend
    if (e != Err::ok) return e;
    qang_t b1 = 0, b2 = 0;
    const IkStatus st = kin_ik(design_, x, y, &b1, &b2);
    if (why != nullptr) *why = st;
    if (st != IkStatus::ok) return Err::unreachable;
    return start_move(seg, b1, b2, ms, planned_ms);
}

Err Controller::move_beta(uint8_t seg, qang_t b1, qang_t b2, int32_t ms, int32_t* planned_ms) {
    settle();
    const Err e = motion_args(seg, ms, RigKind::continuum);
    if (e != Err::ok) return e;
    if (kin_check_beta(design_, b1, b2) != IkStatus::ok) return Err::unreachable;
    return start_move(seg, b1, b2, ms, planned_ms);
}

Err Controller::bend(uint8_t seg, qang_t theta, int32_t ms, int32_t* planned_ms) {
    settle();
    const Err e = motion_args(seg, ms, RigKind::gripper);
    if (e != Err::ok) return e;
    qang_t b1 = 0, b2 = 0;
    if (segmap_finger_betas(cfg_, design_, rig_, theta, &b1, &b2) != TendonStatus::ok) return Err::unreachable;
    return start_move(seg, b1, b2, ms, planned_ms);
}

void Controller::grasp_limits(GraspLimits* lim) const {
    lim->theta_lo = bends_.lo;
    lim->theta_hi = bends_.hi;
    lim->stall_ms = cfg_.stall_ms;
}

Err Controller::grasp(GraspAction action, const GraspParams& p) {
    settle();
    if (!began_) return Err::fault;
    if (cfg_.kind != RigKind::gripper) return Err::bad_arg;
    if (action != GraspAction::close && action != GraspAction::open && action != GraspAction::release)
        return Err::bad_arg;
    // The per-cycle overrides belong to close; each within its limit and for this bus's sensing.
    const bool close = action == GraspAction::close;
    if (!close && (p.speed != -1 || p.contact_err != -1 || p.contact_load != -1)) return Err::bad_arg;
    if (p.speed != -1 && (p.speed <= 0 || p.speed > cfg_.vel_max)) return Err::bad_arg;
    const bool by_load = protocol()->has_load();
    if (p.contact_err != -1 && (by_load || p.contact_err <= 0 || p.contact_err > QANG_PI)) return Err::bad_arg;
    if (p.contact_load != -1 && (!by_load || p.contact_load <= 0 || p.contact_load > 1000)) return Err::bad_arg;
    GraspLimits lim{};
    grasp_limits(&lim);
    GraspParams q = p;
    if (q.cycle_ms < 0) q.cycle_ms = cfg_.grasp_ms;
    if (q.preload < 0) q.preload = cfg_.preload;
    if (q.close_theta == GRASP_CLOSE_AT_LIMIT) q.close_theta = lim.theta_hi;
    // Every pose of the cycle must be one the fingers' servos can take.
    for (uint8_t j = 0; j < cfg_.nseg; ++j) {
        qang_t b1 = 0, b2 = 0;
        if (segmap_finger_betas(cfg_, design_, rig_, q.open_theta, &b1, &b2) != TendonStatus::ok ||
            check_targets(j, b1, b2) != Err::ok)
            return Err::unreachable;
        if (segmap_finger_betas(cfg_, design_, rig_, q.close_theta, &b1, &b2) != TendonStatus::ok ||
            check_targets(j, b1, b2) != Err::ok)
            return Err::unreachable;
    }
    Err e = motion_gate();
    if (e != Err::ok) return e;
    e = grasp_.start(action, q, cfg_.nseg, lim, now_ms_);
    if (e == Err::ok) {
        grip_held_ = false;
        due_mask_ = 0;  // a held cycle's relief plans are the old cycle's
    }
    if (e == Err::ok && close) {
        grasp_contact_err_ = p.contact_err;
        grasp_contact_load_ = p.contact_load;
    }
    return e;
}

// ---------------------------------------------------------------- calibration and scan

Err Controller::calibrate(int seg) {
    settle();
    if (!began_) return Err::fault;
    if (seg < -1 || seg >= static_cast<int>(cfg_.nseg)) return Err::bad_arg;
    if (safety_.faulted()) return Err::fault;
    if (grasp_.busy() || sched_.scanning()) return Err::busy;
    for (uint8_t j = 0; j < cfg_.nseg; ++j)
        if ((seg < 0 || seg == j) && !traj_[j].done()) return Err::busy;
    // The current pose becomes the rest pose: each servo's zero is where it stands now.
    Config c = cfg_;
    for (uint8_t i = 0; i < c.nservo; ++i) {
        if (seg >= 0 && c.servo[i].seg != seg) continue;
        const ServoFeedback& f = sched_.feedback(i);
        if (!f.online || srv_[i].fault != ServoFault::none) return Err::fault;
        c.servo[i].q0 = f.q;
    }
    if (!config_validate(c, nullptr, 0)) {
        emit_simple(EventKind::calibrated, static_cast<int8_t>(seg), false, 0);
        return Err::unreachable;
    }
    cfg_ = c;  // same structure otherwise; the bus keeps running
    forget_memos();
    for (uint8_t j = 0; j < cfg_.nseg; ++j) {
        if (seg >= 0 && seg != j) continue;
        const qang_t rest[2] = {cfg_.beta_rest, cfg_.beta_rest};
        traj_[j].reset(rest);
    }
    update_estimates();
    emit_simple(EventKind::calibrated, static_cast<int8_t>(seg), true, 0);
    return Err::ok;
}

// Refused while enabled: a scan's pings take the bus from the position reads that stall,
// no-reply, range and contact detection need while torque is on.
Err Controller::scan_start() {
    settle();
    if (!began_) return Err::fault;
    if (safety_.enabled()) return Err::busy;
    if (grasp_.busy() || sched_.scanning()) return Err::busy;
    for (uint8_t j = 0; j < cfg_.nseg; ++j)
        if (!traj_[j].done()) return Err::busy;
    return sched_.scan(protocol()->max_id()) ? Err::ok : Err::busy;
}

// ---------------------------------------------------------------- status

void Controller::status(Status* s) {
    settle();
    *s = Status{};
    s->enabled = safety_.enabled();
    s->fault = safety_.fault();
    s->phase = grasp_.phase();
    s->nseg = cfg_.nseg;
    s->nservo = cfg_.nservo;
    s->config_defaulted = defaulted_;
    s->uptime_ms = now_ms_ - start_ms_;
    s->loop_overruns = overruns_;
    s->bus_stale = bus_.stale_replies();
    s->bus_junk = bus_.junk_bytes();
    s->evt_dropped = events_ != nullptr ? events_->dropped() : 0;
    for (uint8_t j = 0; j < cfg_.nseg; ++j) {
        SegStatus& g = s->seg[j];
        const Traj& t = traj_[j];
        g.beta[0] = seg_[j].est_ok ? seg_[j].est[0] : t.setpoint(0);
        g.beta[1] = seg_[j].est_ok ? seg_[j].est[1] : t.setpoint(1);
        g.target[0] = t.target(0);
        g.target[1] = t.target(1);
        g.setpoint[0] = t.setpoint(0);
        g.setpoint[1] = t.setpoint(1);
        kin_fk(design_, g.beta[0], g.beta[1], &g.x, &g.y, nullptr, nullptr);
        g.contact = seg_[j].contact || grasp_.contact(j);
        g.moving = !t.done();
    }
    for (uint8_t i = 0; i < cfg_.nservo; ++i) {
        const ServoFeedback& f = sched_.feedback(i);
        ServoStatus& v = s->servo[i];
        v.id = cfg_.servo[i].id;
        v.position = f.q;
        v.setpoint = srv_[i].set_q;
        v.load = f.load;
        v.fault = static_cast<uint8_t>(srv_[i].fault);
        v.online = f.online;
        v.misses = f.fail_streak;
        v.err = f.status;
    }
    s->state = state();
}

State Controller::state() const {
    bool moving = false;
    for (uint8_t j = 0; j < cfg_.nseg; ++j) moving = moving || !traj_[j].done();
    if (safety_.faulted()) return State::fault;
    if (!safety_.enabled()) return State::disabled;
    if (grasp_.grasping()) return State::grasping;
    if (moving || grasp_.busy()) return State::moving;
    return State::idle;
}

}  // namespace miura
