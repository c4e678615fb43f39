#include "servo_bus.h"

#include "fixed.h"

namespace miura {

namespace {
constexpr size_t kDrainMax = 64;        // stale bytes dropped before a new transaction
constexpr uint32_t kTxSlackUs = 2000;   // UART/USB latency allowed on top of the wire time
}  // namespace

void ServoBus::begin(HalfDuplex* io, const ServoProtocol* proto,
                               const ServoBusConfig& cfg) {
    io_ = io;
    proto_ = proto;
    cfg_ = cfg;
    if (cfg_.baud == 0) cfg_.baud = 115200;
    stale_ = 0;
    junk_ = 0;
    tune_pending_ = false;
    reset();
}

void ServoBus::tune(uint32_t reply_timeout_us, uint8_t retries) {
    tune_timeout_us_ = reply_timeout_us;
    tune_retries_ = retries;
    tune_pending_ = true;
    if (!busy()) apply_tune();
}

void ServoBus::apply_tune() {
    cfg_.reply_timeout_us = tune_timeout_us_;
    cfg_.retries = tune_retries_;
    tune_pending_ = false;
}

void ServoBus::reset() {
    phase_ = Phase::idle;
    op_ = BusOp::none;
    if (io_ != nullptr) io_->set_direction(false);
}

uint32_t ServoBus::wire_us(size_t n) const {
    return static_cast<uint32_t>(fx_udiv64(static_cast<uint64_t>(n) * 10u * 1000000u + cfg_.baud - 1, cfg_.baud));
}

bool ServoBus::start_move(const ServoTarget* t, size_t n, uint16_t time_ms, uint32_t now_us) {
    if (busy() || proto_ == nullptr) return false;
    return start(BusOp::move, 0, proto_->encode_move(t, n, time_ms, tx_, kFrameMax), now_us);
}

bool ServoBus::start_torque(const uint8_t* ids, size_t n, bool on, uint32_t now_us) {
    if (busy() || proto_ == nullptr) return false;
    return start(BusOp::torque, 0, proto_->encode_torque(ids, n, on, tx_, kFrameMax), now_us);
}

bool ServoBus::start_read(uint8_t id, uint32_t now_us) {
    if (busy() || proto_ == nullptr) return false;
    return start(BusOp::read, id, proto_->encode_read(id, tx_, kFrameMax), now_us);
}

bool ServoBus::start_ping(uint8_t id, uint32_t now_us) {
    if (busy() || proto_ == nullptr) return false;
    return start(BusOp::ping, id, proto_->encode_ping(id, tx_, kFrameMax), now_us);
}

bool ServoBus::start_version(uint8_t id, uint32_t now_us) {
    if (busy() || proto_ == nullptr) return false;
    return start(BusOp::version, id, proto_->encode_version(id, tx_, kFrameMax), now_us);
}

bool ServoBus::start_mode(uint8_t id, uint32_t now_us) {
    if (busy() || proto_ == nullptr) return false;
    return start(BusOp::mode, id, proto_->encode_mode(id, tx_, kFrameMax), now_us);
}

bool ServoBus::start(BusOp op, uint8_t id, size_t len, uint32_t now_us) {
    if (len == 0 || io_ == nullptr) return false;
    if (tune_pending_) apply_tune();  // idle now: in force from this transaction on
    op_ = op;
    id_ = id;
    tx_len_ = len;
    attempt_ = 0;
    // A scan asks 255 ids, most of them absent: one attempt each keeps it near 2 s on ZP.
    retries_ = (op == BusOp::read || op == BusOp::mode || op == BusOp::version) ? cfg_.retries : 0;
    send_attempt(now_us);
    return true;
}

void ServoBus::send_attempt(uint32_t now_us) {
    // A late reply to an earlier query would otherwise be taken for this one's.
    uint8_t junk[16];
    size_t dropped = 0;
    while (io_->available() > 0 && dropped < kDrainMax) {
        const size_t got = io_->read(junk, sizeof junk);
        if (got == 0) break;
        dropped += got;
    }
    junk_ += static_cast<uint32_t>(dropped);
    rx_len_ = 0;
    verdict_ = ServoParse::incomplete;
    echo_left_ = cfg_.echo ? tx_len_ : 0;
    echo_bad_ = false;
    tx_off_ = 0;
    io_->set_direction(true);
    phase_ = Phase::tx;
    t0_us_ = now_us;
    tx_off_ += io_->write(tx_, tx_len_);
    if (tx_off_ >= tx_len_) phase_ = Phase::tx_drain;
}

void ServoBus::drop_rx(size_t n) {
    if (n > rx_len_) n = rx_len_;
    for (size_t i = n; i < rx_len_; ++i) rx_[i - n] = rx_[i];
    rx_len_ -= n;
}

void ServoBus::scan_rx() {
    // Each pass drops at least one byte or stops, so kFrameMax + 1 passes see any rx_.
    for (size_t pass = 0; pass <= kFrameMax && rx_len_ > 0; ++pass) {
        const size_t s = proto_->frame_sync(rx_, rx_len_);
        if (s > 0) {
            // Cannot belong to any reply: the tail of a frame cut by an earlier flush, noise.
            junk_ += static_cast<uint32_t>(s);
            drop_rx(s);
            if (rx_len_ == 0) return;
        }
        const size_t n = proto_->frame_len(rx_, rx_len_);
        const size_t m = n > 0 ? n : rx_len_;
        const ServoParse p = parse(rx_, m);
        if (p == ServoParse::other_id && n > 0) {
            // A late answer to an earlier query: ours may still follow, within the deadline.
            ++stale_;
            drop_rx(n);
            continue;
        }
        if (p == ServoParse::incomplete) {
            // A frame that fills the buffer unfinished is longer than any reply.
            if (rx_len_ >= kFrameMax) verdict_ = ServoParse::garbled;
            return;
        }
        // ok, garbled, or other_id without a length (a codec bug): decided either way.
        verdict_ = (p == ServoParse::other_id) ? ServoParse::garbled : p;
        return;
    }
}

ServoParse ServoBus::parse(const uint8_t* buf, size_t len) {
    switch (op_) {
    case BusOp::read: return proto_->parse_read(id_, buf, len, &reading_);
    case BusOp::version: return proto_->parse_version(id_, buf, len, text_);
    case BusOp::mode: return proto_->parse_mode(id_, buf, len, &mode_);
    default: return proto_->parse_ping(id_, buf, len);
    }
}

void ServoBus::pump_rx() {
    const bool query = this->query() && phase_ != Phase::gap;
    uint8_t buf[16];
    // Once the reply is decided, the rest stays in the UART for the next flush.
    for (int guard = 0; guard < 8 && verdict_ == ServoParse::incomplete; ++guard) {
        if (io_->available() == 0) break;
        const size_t got = io_->read(buf, sizeof buf);
        if (got == 0) break;
        bool fresh = false;
        for (size_t i = 0; i < got; ++i) {
            if (echo_left_ > 0) {
                // Our own frame coming back; a difference means a collision on the wire.
                if (buf[i] != tx_[tx_len_ - echo_left_]) echo_bad_ = true;
                --echo_left_;
            } else if (!query) {
                ++junk_;  // a move or torque frame: an acknowledgement, or stale
            } else {
                if (rx_len_ >= kFrameMax) scan_rx();  // make room by dropping junk first
                if (rx_len_ < kFrameMax) rx_[rx_len_++] = buf[i];
                fresh = true;
            }
        }
        if (fresh) scan_rx();
    }
}

bool ServoBus::finish(BusResult r, uint32_t now_us, ServoBusCompletion* done) {
    const bool query = this->query();
    if (query && r != BusResult::ok && r != BusResult::tx_fail && attempt_ < retries_) {
        ++attempt_;
        send_attempt(now_us);
        return false;
    }
    done->op = op_;
    done->result = r;
    done->id = id_;
    done->reading = reading_;
    done->mode = mode_;
    done->text = text_;
    if (!query && r == BusResult::ok && cfg_.gap_us > 0) {
        // Reported now; the bus stays busy until the gap is over.
        phase_ = Phase::gap;
        t0_us_ = now_us;
        return true;
    }
    phase_ = Phase::idle;
    op_ = BusOp::none;
    return true;
}

bool ServoBus::poll(uint32_t now_us, ServoBusCompletion* done) {
    if (phase_ == Phase::idle) return false;
    if (phase_ == Phase::gap) {
        pump_rx();
        if (now_us - t0_us_ >= cfg_.gap_us) {
            phase_ = Phase::idle;
            op_ = BusOp::none;
        }
        return false;
    }
    // Waiting for a reply (most polls) needs no transmit deadline.
    const uint32_t tx_limit = phase_ == Phase::rx ? 0 : wire_us(tx_len_) * 2 + kTxSlackUs;
    if (phase_ == Phase::tx) {
        tx_off_ += io_->write(tx_ + tx_off_, tx_len_ - tx_off_);
        if (tx_off_ >= tx_len_) {
            phase_ = Phase::tx_drain;
        } else if (now_us - t0_us_ > tx_limit) {
            io_->set_direction(false);
            return finish(BusResult::tx_fail, now_us, done);
        } else {
            return false;
        }
    }
    if (phase_ == Phase::tx_drain) {
        if (!io_->tx_done()) {
            if (now_us - t0_us_ > tx_limit) {
                io_->set_direction(false);
                return finish(BusResult::tx_fail, now_us, done);
            }
            pump_rx();
            return false;
        }
        io_->set_direction(false);
        if (!query()) return finish(BusResult::ok, now_us, done);
        phase_ = Phase::rx;
        t0_us_ = now_us;
    }
    // Phase::rx
    pump_rx();
    if (echo_bad_) return finish(BusResult::garbled, now_us, done);
    if (verdict_ == ServoParse::ok) return finish(BusResult::ok, now_us, done);
    if (verdict_ == ServoParse::garbled) return finish(BusResult::garbled, now_us, done);
    const uint32_t limit = cfg_.reply_timeout_us + (cfg_.echo ? wire_us(tx_len_) : 0);
    if (now_us - t0_us_ > limit) {
        // What is left is the start of a frame that never completed; junk and other servos'
        // replies were dropped as they came, so without one the servo asked did not answer.
        return finish(rx_len_ > 0 ? BusResult::garbled : BusResult::no_reply, now_us, done);
    }
    return false;
}

}  // namespace miura
