// A simulated servo bus for controller tests: servos that follow their goals at a finite
// speed, can be blocked by an object (position stops, load rises), can go mute or answer
// garbage. Speaks ZP ASCII or Feetech STS/SCS binary, decoded here independently of the
// firmware's codecs (with doubles), so that a codec bug shows up as a failing test.
#pragma once

#include <math.h>
#include <stdint.h>

#include <deque>
#include <map>
#include <string>
#include <vector>

#include "fake_hal.h"

namespace fakes {

struct SimServo {
    double q = 0;            // rad
    double goal = 0;
    bool torque = false;
    bool mute = false;       // never answers
    bool garble = false;     // answers with a corrupted frame
    bool has_block = false;  // an object stops it at block_q when moving toward block_dir
    double block_q = 0;
    int block_dir = +1;
    double force_q = NAN;    // reports this position whatever it does (a broken pot)
    double stiffness = 20;   // load per rad that the goal lies past the block
    bool stuck_load = false; // blocked: full load whatever the goal (a jammed object)
    double load = 0;         // -1..1
    int reads = 0;
    int moves = 0;
    int mode = 1;            // ZP PMOD (1 = 270 degrees forward); Feetech register 33 (0 = servo)
    uint8_t status = 0;      // Feetech status bits it reports
    bool ignore_goals = false;  // accepts goals, never moves (STS goal speed 0 with phase bit 3 clear)
    double speed_scale = 1;     // of the bus' speed: 0.5 = a servo at half speed
    bool has_stop = false;      // stops for good once it reaches stop_q (a slipping horn)
    double stop_q = 0;
    uint32_t moved_us = 0;      // time of its last move command (ZP dead window)
    int missed = 0;             // queries it missed inside the dead window
};

class SimServoBus final : public miura::HalfDuplex {
public:
    enum class Kind { zp, sts, scs };

    SimServoBus(FakeClock* clock, Kind kind)
        : reply_delay_us(kind == Kind::zp ? 6000 : 500), clock_(clock), kind_(kind) {}
    double goal_min = 1e9, goal_max = -1e9;  // every goal ever commanded, rad

    std::map<int, SimServo> servo;
    double speed = 6.0;        // rad/s each servo can turn
    uint32_t reply_delay_us;   // the servo's turn-around before its reply starts
    // ZP: a query within this long after a move command to a servo goes unanswered (a bench
    // log: a read right after a position command timed out, 20 ms later it was answered).
    uint32_t dead_after_move_us = 15000;
    bool zp_ack = false;       // ZP torque commands answered with #OK!
    int frames = 0;
    int move_frames = 0;
    int read_frames = 0;
    int bad_frames = 0;        // frames the sim could not decode (a firmware bug)
    std::vector<uint32_t> move_times_us;

    size_t read(uint8_t* buf, size_t max) override {
        step();
        size_t n = 0;
        while (n < max && !rx_.empty() && static_cast<int32_t>(clock_->us - rx_.front().first) >= 0) {
            buf[n++] = rx_.front().second;
            rx_.pop_front();
        }
        return n;
    }
    size_t write(const uint8_t* buf, size_t len) override {
        step();
        for (size_t i = 0; i < len; ++i) tx_.push_back(buf[i]);
        // The wire takes time: the frame is "sent" once its bytes have left.
        tx_end_us_ = clock_->us + static_cast<uint32_t>(len * 10 * 1000000ull / baud());
        return len;
    }
    size_t available() override {
        step();
        size_t n = 0;
        for (const auto& b : rx_) {
            if (static_cast<int32_t>(clock_->us - b.first) < 0) break;
            ++n;
        }
        return n;
    }
    void set_direction(bool tx) override {
        step();
        dir_tx_ = tx;
    }
    bool tx_done() override {
        step();
        return static_cast<int32_t>(clock_->us - tx_end_us_) >= 0;
    }

private:
    uint32_t baud() const { return kind_ == Kind::zp ? 115200 : 1000000; }

    template <class It>
    void send_reply(It b, It e) {
        uint32_t t = clock_->us + reply_delay_us;
        const uint32_t byte_us = static_cast<uint32_t>(10 * 1000000ull / baud());
        for (It i = b; i != e; ++i) {
            t += byte_us;
            rx_.push_back({t, static_cast<uint8_t>(*i)});
        }
    }

    void note_goal(double g) {
        goal_min = g < goal_min ? g : goal_min;
        goal_max = g > goal_max ? g : goal_max;
    }

    void step() {
        const uint32_t now = clock_->us;
        const double dt = (now - last_us_) * 1e-6;
        last_us_ = now;
        for (auto& kv : servo) {
            SimServo& s = kv.second;
            if (!s.torque) {
                s.load = 0;
                continue;
            }
            if (s.ignore_goals || (s.has_stop && fabs(s.q - s.stop_q) < 1e-9)) {
                s.load = 0.05;
                continue;
            }
            double target = s.goal;
            bool blocked = false;
            if (s.has_block) {
                if (s.block_dir > 0 && target > s.block_q) {
                    target = s.block_q;
                    blocked = true;
                }
                if (s.block_dir < 0 && target < s.block_q) {
                    target = s.block_q;
                    blocked = true;
                }
            }
            const double d = target - s.q;
            double lim = speed * s.speed_scale * dt;
            if (s.has_stop && ((d > 0 && s.q < s.stop_q && s.q + lim >= s.stop_q) ||
                               (d < 0 && s.q > s.stop_q && s.q - lim <= s.stop_q))) {
                lim = fabs(s.stop_q - s.q);
            }
            s.q += d > lim ? lim : (d < -lim ? -lim : d);
            if (blocked && fabs(s.q - target) < 1e-9) {
                double l = s.stuck_load ? 0.9 : 0.05 + s.stiffness * fabs(s.goal - s.block_q);
                l = l > 1 ? 1 : l;
                s.load = s.block_dir > 0 ? l : -l;
            } else {
                s.load = 0.05;
            }
        }
        // A frame is processed when it has been fully sent and the line turned around.
        if (!tx_.empty() && !dir_tx_ && static_cast<int32_t>(now - tx_end_us_) >= 0) {
            process();
        }
    }

    // ----- ZP ------------------------------------------------------------------
    static int zp_pulse(double q) { return static_cast<int>(lround(1500 + q * 2000 / (1.5 * M_PI))); }
    static double zp_q(int pulse) { return (pulse - 1500) * 1.5 * M_PI / 2000; }

    void zp_one(const std::string& f) {
        // #iii....!
        if (f.size() < 6 || f[0] != '#') {
            ++bad_frames;
            return;
        }
        const int id = std::stoi(f.substr(1, 3));
        const std::string body = f.substr(4, f.size() - 5);
        auto it = servo.find(id);
        if (body.size() == 10 && body[0] == 'P' && body[5] == 'T') {
            ++move_frames;
            if (it == servo.end()) return;
            it->second.goal = zp_q(std::stoi(body.substr(1, 4)));
            note_goal(it->second.goal);
            it->second.moves++;
            it->second.moved_us = clock_->us;
            return;
        }
        if (body == "PULK" || body == "PULR") {
            if (it == servo.end()) return;
            it->second.torque = (body == "PULR");
            it->second.moved_us = clock_->us;
            if (zp_ack) {
                const std::string ok = "#OK!";
                send_reply(ok.begin(), ok.end());
            }
            return;
        }
        if (body == "PRAD" || body == "PVER" || body == "PID" || body == "PMOD") {
            ++read_frames;
            if (it == servo.end() || it->second.mute) return;
            SimServo& s = it->second;
            if (clock_->us - s.moved_us < dead_after_move_us && s.moves > 0) {
                ++s.missed;
                return;
            }
            s.reads++;
            char out[48];
            if (body == "PVER") {
                snprintf(out, sizeof out, "#%03d@ ZL-ZServo_AD_CBM V2.1.16STG!\r\n", id);
            } else if (body == "PID") {
                snprintf(out, sizeof out, "#%03dP!", id);
            } else if (body == "PMOD") {
                snprintf(out, sizeof out, "#%03dPMOD%d!", id, s.mode);
            } else {
                const double q = isnan(s.force_q) ? s.q : s.force_q;
                snprintf(out, sizeof out, "#%03dP%04d!", id, zp_pulse(q));
            }
            std::string r(out);
            if (s.garble) r[4] = 'X';
            send_reply(r.begin(), r.end());
            return;
        }
        ++bad_frames;
    }

    void zp_process(const std::string& all) {
        std::string s = all;
        if (!s.empty() && s.front() == '{') {
            if (s.back() != '}') {
                ++bad_frames;
                return;
            }
            s = s.substr(1, s.size() - 2);
        }
        size_t pos = 0;
        while (pos < s.size()) {
            const size_t end = s.find('!', pos);
            if (end == std::string::npos) {
                ++bad_frames;
                return;
            }
            zp_one(s.substr(pos, end - pos + 1));
            pos = end + 1;
        }
    }

    // ----- Feetech ---------------------------------------------------------------
    bool big() const { return kind_ == Kind::scs; }
    double steps() const { return kind_ == Kind::scs ? 1024 : 4096; }
    double span() const { return kind_ == Kind::scs ? 300.0 / 180 * M_PI : 2 * M_PI; }
    double centre() const { return kind_ == Kind::scs ? 512 : 2048; }

    int word(const uint8_t* p, int sign_bit) const {
        const unsigned w = big() ? (p[0] << 8 | p[1]) : (p[1] << 8 | p[0]);
        if (sign_bit && (w & (1u << sign_bit))) return -static_cast<int>(w & ~(1u << sign_bit));
        return static_cast<int>(w);
    }
    void put_word(std::vector<uint8_t>& v, int x, int sign_bit) const {
        unsigned w = (sign_bit && x < 0) ? (static_cast<unsigned>(-x) | (1u << sign_bit)) : static_cast<unsigned>(x);
        if (big()) {
            v.push_back(static_cast<uint8_t>(w >> 8));
            v.push_back(static_cast<uint8_t>(w));
        } else {
            v.push_back(static_cast<uint8_t>(w));
            v.push_back(static_cast<uint8_t>(w >> 8));
        }
    }
    static uint8_t chk(const std::vector<uint8_t>& f) {
        unsigned sum = 0;
        for (size_t i = 2; i < f.size(); ++i) sum += f[i];
        return static_cast<uint8_t>(~sum);
    }
    void reply(int id, const std::vector<uint8_t>& params, uint8_t err = 0) {
        std::vector<uint8_t> f = {0xFF, 0xFF, static_cast<uint8_t>(id),
                                  static_cast<uint8_t>(params.size() + 2), err};
        f.insert(f.end(), params.begin(), params.end());
        f.push_back(chk(f));
        if (servo[id].garble) f.back() ^= 0x55;
        send_reply(f.begin(), f.end());
    }

    void ft_process(std::vector<uint8_t> f) {
        if (f.size() < 6 || f[0] != 0xFF || f[1] != 0xFF || f[3] + 4u != f.size()) {
            ++bad_frames;
            return;
        }
        std::vector<uint8_t> body(f.begin(), f.end() - 1);
        if (chk(body) != f.back()) {
            ++bad_frames;
            return;
        }
        const int id = f[2];
        const uint8_t inst = f[4];
        if (inst == 0x83) {
            const int addr = f[5], dlen = f[6];
            for (size_t k = 7; k + dlen < f.size(); k += 1 + dlen) {
                auto it = servo.find(f[k]);
                if (it == servo.end()) continue;
                // STS: acceleration, position, time, speed from 41; SCS: position, time,
                // speed from 42. Speed 0 would leave the servo to its phase register.
                const bool sts = kind_ == Kind::sts;
                if ((sts && addr == 41 && dlen == 7) || (!sts && addr == 42 && dlen == 6)) {
                    ++move_frames;
                    const uint8_t* d = &f[k + 1 + (sts ? 1 : 0)];
                    const int st = word(d, sts ? 15 : 0);
                    if (word(d + 4, 15) == 0) ++bad_frames;
                    it->second.goal = (st - centre()) * span() / steps();
                    note_goal(it->second.goal);
                    it->second.moves++;
                } else if (addr == 40 && dlen == 1) {
                    it->second.torque = f[k + 1] != 0;
                } else {
                    ++bad_frames;
                }
            }
            return;
        }
        auto it = servo.find(id);
        if (inst == 0x01 || inst == 0x02) ++read_frames;
        if (it == servo.end() || it->second.mute) return;
        SimServo& s = it->second;
        if (inst == 0x01) {
            reply(id, {}, s.status);
        } else if (inst == 0x02 && f[5] == 0 && f[6] == 2) {
            reply(id, {3, 6}, s.status);
        } else if (inst == 0x02 && f[5] == 33 && f[6] == 1) {
            reply(id, {static_cast<uint8_t>(s.mode)}, s.status);
        } else if (inst == 0x02 && f[5] == 56 && f[6] == 6) {
            s.reads++;
            const double q = isnan(s.force_q) ? s.q : s.force_q;
            std::vector<uint8_t> p;
            put_word(p, static_cast<int>(lround(centre() + q * steps() / span())), kind_ == Kind::sts ? 15 : 0);
            put_word(p, 0, 15);
            put_word(p, static_cast<int>(lround(s.load * 1000)), 10);
            reply(id, p, s.status);
        } else {
            ++bad_frames;
        }
    }

    void process() {
        ++frames;
        if (kind_ == Kind::zp) {
            zp_process(std::string(tx_.begin(), tx_.end()));
        } else {
            // Several frames may have been written back to back.
            std::vector<uint8_t> all(tx_.begin(), tx_.end());
            size_t pos = 0;
            while (pos + 4 <= all.size()) {
                const size_t len = all[pos + 3] + 4u;
                if (pos + len > all.size()) {
                    ++bad_frames;
                    break;
                }
                ft_process(std::vector<uint8_t>(all.begin() + pos, all.begin() + pos + len));
                pos += len;
            }
        }
        tx_.clear();
    }

    FakeClock* clock_;
    Kind kind_;
    std::deque<std::pair<uint32_t, uint8_t>> rx_;  // byte and the time it has arrived
    std::vector<uint8_t> tx_;
    bool dir_tx_ = false;
    uint32_t tx_end_us_ = 0;
    uint32_t last_us_ = 0;
};

}  // namespace fakes
