// The HAL of the simulated board: fixed-size byte queues in place of UARTs, a counter in place
// of the timer, a RAM image in place of the EEPROM. All sizes are fixed at compile time.
#pragma once

#include <stddef.h>
#include <stdint.h>
#include <string.h>

#include "hal.h"
#include "node.h"

namespace simhw {

template <size_t N>
class ByteQueue {
public:
    size_t push(const uint8_t* p, size_t n) {
        size_t k = 0;
        while (k < n && count_ < N) {
            buf_[(head_ + count_) % N] = p[k++];
            ++count_;
        }
        return k;
    }
    size_t pop(uint8_t* p, size_t max) {
        size_t k = 0;
        while (k < max && count_ > 0) {
            p[k++] = buf_[head_];
            head_ = (head_ + 1) % N;
            --count_;
        }
        return k;
    }
    size_t size() const { return count_; }
    size_t space() const { return N - count_; }
    void clear() { head_ = count_ = 0; }

private:
    uint8_t buf_[N];
    size_t head_ = 0;
    size_t count_ = 0;
};

class Clock final : public miura::Clock {
public:
    uint64_t us = 0;
    uint32_t now_ms() override { return static_cast<uint32_t>(us / 1000u); }
    uint32_t now_us() override { return static_cast<uint32_t>(us); }
};

// The command link: rx is what the host sent, tx what the controller answers.
class Link final : public miura::ByteStream {
public:
    ByteQueue<4096> rx, tx;
    size_t read(uint8_t* buf, size_t max) override { return rx.pop(buf, max); }
    size_t write(const uint8_t* buf, size_t len) override { return tx.push(buf, len); }
    size_t available() override { return rx.size(); }
};

// The servo bus. Bytes leave at the bus's baud rate, so tx_done() (the moment a transceiver may
// turn around) comes as late as it would on the wire, and the servos see a frame only once it
// has been sent.
class Bus final : public miura::HalfDuplex {
public:
    explicit Bus(const Clock& clock) : clock_(clock) {}
    ByteQueue<1024> rx, tx;
    uint32_t byte_us = 87;  // 10 bits at 115200 baud
    bool transmitting = false;

    size_t read(uint8_t* buf, size_t max) override { return transmitting ? 0 : rx.pop(buf, max); }
    size_t write(const uint8_t* buf, size_t len) override {
        const size_t n = tx.push(buf, len);
        const uint64_t start = tx_end_us_ > clock_.us ? tx_end_us_ : clock_.us;
        tx_end_us_ = start + static_cast<uint64_t>(n) * byte_us;
        return n;
    }
    size_t available() override { return transmitting ? 0 : rx.size(); }
    void set_direction(bool tx_on) override { transmitting = tx_on; }
    bool tx_done() override { return clock_.us >= tx_end_us_; }
    // Bytes whose last bit has left by now (what the servos can have received).
    size_t sent(uint8_t* buf, size_t cap) {
        if (clock_.us < tx_end_us_) {
            const uint64_t pending = (tx_end_us_ - clock_.us + byte_us - 1) / byte_us;
            const size_t ready = tx.size() > pending ? tx.size() - static_cast<size_t>(pending) : 0;
            return tx.pop(buf, ready < cap ? ready : cap);
        }
        return tx.pop(buf, cap);
    }

private:
    const Clock& clock_;
    uint64_t tx_end_us_ = 0;
};

// The CAN port: frames from the host's side (an slcan adapter in the program, ctypes in the
// library) and frames the controller sends, each a small fixed ring.
class Can final : public miura::CanPort {
public:
    static constexpr size_t kFrames = 64;
    bool send(const miura::CanFrame& f) override { return put(tx_, tx_head_, tx_count_, f); }
    bool recv(miura::CanFrame* f) override { return take(rx_, rx_head_, rx_count_, f); }
    bool host_put(const miura::CanFrame& f) { return put(rx_, rx_head_, rx_count_, f); }
    bool host_take(miura::CanFrame* f) { return take(tx_, tx_head_, tx_count_, f); }

private:
    static bool put(miura::CanFrame* q, size_t head, size_t& count, const miura::CanFrame& f) {
        if (count == kFrames) return false;
        q[(head + count) % kFrames] = f;
        ++count;
        return true;
    }
    static bool take(miura::CanFrame* q, size_t& head, size_t& count, miura::CanFrame* f) {
        if (count == 0) return false;
        *f = q[head];
        head = (head + 1) % kFrames;
        --count;
        return true;
    }
    miura::CanFrame rx_[kFrames];
    miura::CanFrame tx_[kFrames];
    size_t rx_head_ = 0, rx_count_ = 0, tx_head_ = 0, tx_count_ = 0;
};

// The EEPROM: a RAM image, loaded and saved through the C ABI.
using Storage = miura::RamStorage<1024>;

}  // namespace simhw
