// Test doubles of the HAL: a settable clock, RAM storage with failure injection, and a
// scripted half-duplex bus that checks byte-exact exchanges. Header-only, for doctest tests.
#pragma once

#include <stdint.h>
#include <string.h>

#include <deque>
#include <string>
#include <vector>

#include "hal.h"

namespace fakes {

class FakeClock final : public miura::Clock {
public:
    uint32_t us = 0;
    uint32_t now_ms() override { return us / 1000; }
    uint32_t now_us() override { return us; }
    void advance_us(uint32_t d) { us += d; }
};

class MemStorage final : public miura::Storage {
public:
    explicit MemStorage(size_t n = 1024) : mem(n, 0xFF) {}
    std::vector<uint8_t> mem;
    bool fail_reads = false;
    bool fail_writes = false;
    size_t writes = 0;
    size_t size() override { return mem.size(); }
    bool read(size_t off, uint8_t* buf, size_t len) override {
        if (fail_reads || off + len > mem.size()) return false;
        memcpy(buf, mem.data() + off, len);
        return true;
    }
    // Bytes that still reach the storage before a reset cuts the write (-1: no cut).
    long cut_after = -1;
    bool write(size_t off, const uint8_t* buf, size_t len) override {
        ++writes;
        if (fail_writes || off + len > mem.size()) return false;
        if (cut_after >= 0 && static_cast<size_t>(cut_after) < len) {
            memcpy(mem.data() + off, buf, static_cast<size_t>(cut_after));
            cut_after = 0;
            return false;
        }
        if (cut_after >= 0) cut_after -= static_cast<long>(len);
        memcpy(mem.data() + off, buf, len);
        return true;
    }
};

inline std::vector<uint8_t> bytes(const std::string& s) {
    return std::vector<uint8_t>(s.begin(), s.end());
}

// A half-duplex bus that plays a script: after the master has written exactly `expect`,
// `reply` becomes readable (once the transmitter reports done). Any other write is recorded
// as a mismatch. With echo on, every written byte also comes back on RX, as on a single wire.
class ScriptedBus final : public miura::HalfDuplex {
public:
    struct Step {
        std::vector<uint8_t> expect;
        std::vector<uint8_t> reply;
    };

    std::deque<Step> script;
    std::vector<uint8_t> written;      // everything the master sent
    std::vector<bool> directions;      // every set_direction call
    bool echo = false;
    bool dir_tx = false;
    int tx_busy_polls = 1;             // tx_done() is false this many times after a write
    size_t write_limit = 1 << 20;      // bytes accepted per write call (partial writes)
    int mismatches = 0;
    bool wrote_while_rx = false;       // a write without set_direction(true) first

    void expect(const std::string& tx, const std::string& rx = "") {
        script.push_back(Step{bytes(tx), bytes(rx)});
    }
    void expect_bytes(std::vector<uint8_t> tx, std::vector<uint8_t> rx = {}) {
        script.push_back(Step{std::move(tx), std::move(rx)});
    }
    void inject(const std::vector<uint8_t>& rx) { rx_.insert(rx_.end(), rx.begin(), rx.end()); }

    size_t read(uint8_t* buf, size_t max) override {
        size_t n = 0;
        while (n < max && !rx_.empty()) {
            buf[n++] = rx_.front();
            rx_.pop_front();
        }
        return n;
    }
    size_t write(const uint8_t* buf, size_t len) override {
        if (!dir_tx) wrote_while_rx = true;
        const size_t n = len < write_limit ? len : write_limit;
        for (size_t i = 0; i < n; ++i) {
            written.push_back(buf[i]);
            pending_.push_back(buf[i]);
            if (echo) rx_.push_back(buf[i]);
        }
        busy_ = tx_busy_polls;
        return n;
    }
    size_t available() override {
        match();
        return rx_.size();
    }
    void set_direction(bool tx) override {
        dir_tx = tx;
        directions.push_back(tx);
    }
    bool tx_done() override {
        if (busy_ > 0) {
            --busy_;
            return false;
        }
        return true;
    }
    bool done() const { return script.empty() && pending_.empty(); }
    std::string written_str() const { return std::string(written.begin(), written.end()); }

private:
    void match() {
        // Replies are released only once the direction is back to RX, as on a real bus.
        if (script.empty() || pending_.empty() || dir_tx) return;
        const Step& s = script.front();
        if (pending_.size() < s.expect.size()) return;
        if (pending_ != s.expect) ++mismatches;
        rx_.insert(rx_.end(), s.reply.begin(), s.reply.end());
        pending_.clear();
        script.pop_front();
    }

    std::deque<uint8_t> rx_;
    std::vector<uint8_t> pending_;
    int busy_ = 0;
};

}  // namespace fakes
