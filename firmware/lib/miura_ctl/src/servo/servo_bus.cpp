#include "servo_bus.h"

namespace miura {

namespace {
constexpr size_t kDrainMax = 64;        // stale bytes dropped before a new transaction
constexpr uint32_t kTxSlackUs = 2000;   // UART/USB latency allowed on top of the wire time
}  // namespace

void ServoBus::servo_bus_begin(HalfDuplex* io, const ServoProtocol* proto,
                               const ServoBusConfig& cfg) {
    io_ = io;
    proto_ = proto;
    cfg_ = cfg;
    if (cfg_.baud == 0) cfg_.baud = 115200;
    reset();
}

void ServoBus::reset() {
    phase_ = Phase::idle;
    op_ = BusOp::none;
    if (io_ != nullptr) io_->set_direction(false);
}

uint32_t ServoBus::wire_us(size_t n) const {
    return static_cast<uint32_t>((static_cast<uint64_t>(n) * 10u * 1000000u + cfg_.baud - 1) /
                                 cfg_.baud);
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

bool ServoBus::start(BusOp op, uint8_t id, size_t len, uint32_t now_us) {
    if (len == 0 || io_ == nullptr) return false;
    op_ = op;
    id_ = id;
    tx_len_ = len;
    attempt_ = 0;
    // A scan asks 255 ids, most of them absent: one attempt each keeps it near 2 s on ZP.
    retries_ = (op == BusOp::read) ? cfg_.retries : 0;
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
    rx_len_ = 0;
    echo_left_ = cfg_.echo ? tx_len_ : 0;
    echo_bad_ = false;
    tx_off_ = 0;
    io_->set_direction(true);
    phase_ = Phase::tx;
    t0_us_ = now_us;
    tx_off_ += io_->write(tx_, tx_len_);
    if (tx_off_ >= tx_len_) phase_ = Phase::tx_drain;
}

void ServoBus::pump_rx() {
    uint8_t buf[16];
    for (int guard = 0; guard < 8 && io_->available() > 0; ++guard) {
        const size_t got = io_->read(buf, sizeof buf);
        if (got == 0) break;
        for (size_t i = 0; i < got; ++i) {
            if (echo_left_ > 0) {
                // Our own frame coming back; a difference means a collision on the wire.
                if (buf[i] != tx_[tx_len_ - echo_left_]) echo_bad_ = true;
                --echo_left_;
            } else if (rx_len_ < kFrameMax) {
                rx_[rx_len_++] = buf[i];
            }
        }
    }
}

bool ServoBus::finish(BusResult r, uint32_t now_us, ServoBusCompletion* done) {
    const bool query = (op_ == BusOp::read || op_ == BusOp::ping);
    if (query && r != BusResult::ok && r != BusResult::tx_fail && attempt_ < retries_) {
        ++attempt_;
        send_attempt(now_us);
        return false;
    }
    done->op = op_;
    done->result = r;
    done->id = id_;
    done->reading = reading_;
    phase_ = Phase::idle;
    op_ = BusOp::none;
    return true;
}

bool ServoBus::poll(uint32_t now_us, ServoBusCompletion* done) {
    if (phase_ == Phase::idle) return false;
    const uint32_t tx_limit = wire_us(tx_len_) * 2 + kTxSlackUs;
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
        if (op_ == BusOp::move || op_ == BusOp::torque) return finish(BusResult::ok, now_us, done);
        phase_ = Phase::rx;
        t0_us_ = now_us;
    }
    // Phase::rx
    pump_rx();
    if (echo_bad_) return finish(BusResult::garbled, now_us, done);
    if (echo_left_ == 0 && rx_len_ > 0) {
        const ServoParse p = (op_ == BusOp::read)
                                 ? proto_->parse_read(id_, rx_, rx_len_, &reading_)
                                 : proto_->parse_ping(id_, rx_, rx_len_);
        if (p == ServoParse::ok) return finish(BusResult::ok, now_us, done);
        if (p == ServoParse::garbled) return finish(BusResult::garbled, now_us, done);
    }
    const uint32_t limit = cfg_.reply_timeout_us + (cfg_.echo ? wire_us(tx_len_) : 0);
    if (now_us - t0_us_ > limit) {
        return finish(rx_len_ > 0 ? BusResult::garbled : BusResult::no_reply, now_us, done);
    }
    return false;
}

}  // namespace miura
