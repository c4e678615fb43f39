// One bus transaction at a time on a half-duplex servo bus, as a non-blocking state machine:
// direction to TX, write, wait for the last stop bit, direction to RX, drop our own echo,
// collect the reply until it parses or times out, retry a bounded number of times.
// A shared bus carries leftovers: late replies to earlier, timed-out queries. So bytes waiting
// before a query are flushed, and inside the reply window the engine resynchronises on frame
// starts and drops whole replies from other servos (stale, counted, not a garble), listening
// on until the same deadline. Only a frame from the servo asked can make a read fail as garbled.
// A frame that asks no reply (move, torque) is followed by a configured quiet gap in which
// nothing is sent: a ZP servo misses a query that comes right after a move (a published bench
// log: a read straight after a position command timed out, ~20 ms later it was answered), and
// an acknowledging ZP firmware answers torque commands with #OK! in that gap. Bytes arriving
// in it are dropped and counted as junk.
// poll() only ever does what is possible right now, so the servo loop and the command link
// never wait for the bus.
#pragma once

#include <stddef.h>
#include <stdint.h>

#include "hal.h"
#include "servo_proto.h"

namespace miura {

enum class BusOp : uint8_t { none, move, torque, read, ping, version, mode };
enum class BusResult : uint8_t { ok, no_reply, garbled, tx_fail };

struct ServoBusConfig {
    uint32_t baud;              // for the time a frame takes on the wire
    bool echo;                  // the wiring returns every TX byte to RX
    uint32_t reply_timeout_us;  // from the end of TX to the whole reply
    uint8_t retries;            // extra attempts of a read before it fails (pings: none)
    uint32_t gap_us;            // quiet after a frame without reply (move, torque)
};

struct ServoBusCompletion {
    BusOp op;
    BusResult result;
    uint8_t id;             // read/ping: the servo asked
    ServoReading reading;   // read ok: what it answered
    uint8_t mode;           // mode ok: the servo's operating mode
    const char* text;       // version ok: the version text, valid until the next start_*
};

class ServoBus {
public:
    static constexpr size_t kFrameMax = 96;

    void begin(HalfDuplex* io, const ServoProtocol* proto, const ServoBusConfig& cfg);
    // New reply timeout and retries, taken into force when the bus next goes idle (now, when it
    // is): a transaction keeps the deadline it started with.
    void tune(uint32_t reply_timeout_us, uint8_t retries);
    // The settings in force (a pending tune is not yet).
    const ServoBusConfig& settings() const { return cfg_; }

    // Each start_* returns false (and does nothing) when the bus is busy or the frame cannot
    // be encoded.
    bool start_move(const ServoTarget* t, size_t n, uint16_t time_ms, uint32_t now_us);
    bool start_torque(const uint8_t* ids, size_t n, bool on, uint32_t now_us);
    bool start_read(uint8_t id, uint32_t now_us);
    bool start_ping(uint8_t id, uint32_t now_us);
    bool start_version(uint8_t id, uint32_t now_us);
    bool start_mode(uint8_t id, uint32_t now_us);

    bool busy() const { return phase_ != Phase::idle; }
    uint32_t gap_us() const { return cfg_.gap_us; }
    // Takes effect from the next frame; safe at any time (a gap in progress keeps its start).
    void set_gap_us(uint32_t us) { cfg_.gap_us = us; }
    const ServoProtocol* protocol() const { return proto_; }

    // Advances the transaction; true when one finished during this call, with *done filled.
    bool poll(uint32_t now_us, ServoBusCompletion* done);

    // Microseconds that n bytes hold the wire (10 bits each).
    uint32_t wire_us(size_t n) const;

    // Abandons any transaction (used when the bus is reconfigured).
    void reset();

    // Since begin: replies from other servos dropped inside a reply window, and bytes
    // dropped outside any frame (flushed before a query, or junk before a frame start).
    uint32_t stale_replies() const { return stale_; }
    uint32_t junk_bytes() const { return junk_; }

private:
    enum class Phase : uint8_t { idle, tx, tx_drain, rx, gap };

    bool start(BusOp op, uint8_t id, size_t len, uint32_t now_us);
    void apply_tune();
    void send_attempt(uint32_t now_us);
    bool finish(BusResult r, uint32_t now_us, ServoBusCompletion* done);
    bool query() const { return op_ != BusOp::move && op_ != BusOp::torque; }
    ServoParse parse(const uint8_t* buf, size_t len);
    void pump_rx();
    void scan_rx();
    void drop_rx(size_t n);

    HalfDuplex* io_ = nullptr;
    const ServoProtocol* proto_ = nullptr;
    ServoBusConfig cfg_{};
    Phase phase_ = Phase::idle;
    BusOp op_ = BusOp::none;
    uint8_t id_ = 0;
    uint8_t attempt_ = 0;
    uint8_t retries_ = 0;
    uint8_t tx_[kFrameMax];
    size_t tx_len_ = 0;
    size_t tx_off_ = 0;
    uint8_t rx_[kFrameMax];
    size_t rx_len_ = 0;
    size_t echo_left_ = 0;
    bool echo_bad_ = false;
    ServoParse verdict_ = ServoParse::incomplete;  // of the reply search in rx_
    uint32_t stale_ = 0;
    uint32_t junk_ = 0;
    bool tune_pending_ = false;
    uint32_t tune_timeout_us_ = 0;
    uint8_t tune_retries_ = 0;
    uint32_t t0_us_ = 0;       // start of the current phase
    ServoReading reading_{};
    uint8_t mode_ = 0;
    char text_[kServoVersionMax] = {};
};

}  // namespace miura
