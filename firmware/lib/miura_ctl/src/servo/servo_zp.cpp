#include "servo_zp.h"

#include "fixed.h"

#include "miura_rom.h"

namespace miura {

namespace {

constexpr int32_t kPulseCentre = 1500;
constexpr int32_t kPulseMin = 500;
constexpr int32_t kPulseMax = 2500;
// Longest reply we wait for before calling it garbled: the longest known version banner
// (34 characters) with room to spare.
constexpr size_t kReplyMax = 48;

// 270 degrees in Q3.28: the span of kPulseMax - kPulseMin.
constexpr int64_t kSpanQang = 3 * static_cast<int64_t>(QANG_PI) / 2;

size_t put_dec(uint8_t* p, uint32_t v, int digits) {
    for (int i = digits - 1; i >= 0; --i) {
        p[i] = static_cast<uint8_t>('0' + v % 10);
        v /= 10;
    }
    return static_cast<size_t>(digits);
}

// "#iii" + cmd + "!", the common shape of every single-servo command.
size_t put_cmd(uint8_t id, RomStr cmd, uint8_t* buf, size_t cap) {
    size_t n = 0;
    while (rom_char(cmd, n) != 0 && n < 8) ++n;
    const size_t len = 1 + 3 + n + 1;
    if (id > 254 || len > cap) return 0;
    size_t k = 0;
    buf[k++] = '#';
    k += put_dec(buf + k, id, 3);
    for (size_t i = 0; i < n; ++i) buf[k++] = static_cast<uint8_t>(rom_char(cmd, i));
    buf[k++] = '!';
    return k;
}

bool is_digit(uint8_t c) { return c >= '0' && c <= '9'; }

// Parses "#iii" at buf: the id, or -1 when the digits are not there.
int frame_id(const uint8_t* buf) {
    if (buf[0] != '#' || !is_digit(buf[1]) || !is_digit(buf[2]) || !is_digit(buf[3])) return -1;
    return (buf[1] - '0') * 100 + (buf[2] - '0') * 10 + (buf[3] - '0');
}

// Index of the frame's closing '!', or -1; garbled when a byte is not printable ASCII.
int find_end(const uint8_t* buf, size_t len, bool* bad) {
    *bad = false;
    for (size_t i = 0; i < len && i < kReplyMax; ++i) {
        if (buf[i] < 0x20 || buf[i] > 0x7E) {
            *bad = true;
            return -1;
        }
        if (buf[i] == '!') return static_cast<int>(i);
    }
    if (len >= kReplyMax) *bad = true;
    return -1;
}

// "#OK!", the acknowledgement some firmwares send to torque and setting commands.
bool is_ack(const uint8_t* buf, size_t len) {
    return len >= 4 && buf[0] == '#' && buf[1] == 'O' && buf[2] == 'K' && buf[3] == '!';
}

// The common checks of a reply to a query of servo id: incomplete, garbled, other_id (a late
// reply of another servo, or an acknowledgement), or ok with *end at the closing '!'.
ServoParse check_reply(uint8_t id, const uint8_t* buf, size_t len, int* end) {
    if (is_ack(buf, len)) return ServoParse::other_id;
    bool bad = false;
    *end = find_end(buf, len, &bad);
    if (bad) return ServoParse::garbled;
    if (*end < 0) return ServoParse::incomplete;
    const int from = *end >= 4 ? frame_id(buf) : -1;
    if (from < 0) return ServoParse::garbled;
    // Printable "#iii...!" from someone else: ZP has no checksum, so the id digits are all
    // that tell a late answer of another servo from ours.
    return from == id ? ServoParse::ok : ServoParse::other_id;
}

}  // namespace

int32_t ZpProtocol::zp_pulse_from_q(qang_t q) {
    return kPulseCentre + fx_div_round(static_cast<int64_t>(q) * (kPulseMax - kPulseMin), kSpanQang);
}

qang_t ZpProtocol::zp_q_from_pulse(int32_t pulse) {
    return fx_div_round(static_cast<int64_t>(pulse - kPulseCentre) * kSpanQang, kPulseMax - kPulseMin);
}

qang_t ZpProtocol::q_lo() const { return zp_q_from_pulse(kPulseMin); }
qang_t ZpProtocol::q_hi() const { return zp_q_from_pulse(kPulseMax); }

size_t ZpProtocol::encode_move(const ServoTarget* t, size_t n, uint16_t time_ms, uint8_t* buf,
                               size_t cap) const {
    constexpr size_t kOne = 15;  // #000P1500T1000!
    if (n == 0 || time_ms > 9999) return 0;
    const bool multi = n > 1;
    const size_t len = n * kOne + (multi ? 2 : 0);
    if (len > cap) return 0;
    size_t k = 0;
    if (multi) buf[k++] = '{';
    for (size_t i = 0; i < n; ++i) {
        // Checked as it is written: a frame that fails is not sent, whatever the buffer holds.
        const int32_t p = zp_pulse_from_q(t[i].q);
        if (t[i].id > 254 || p < kPulseMin || p > kPulseMax) return 0;
        buf[k++] = '#';
        k += put_dec(buf + k, t[i].id, 3);
        buf[k++] = 'P';
        k += put_dec(buf + k, static_cast<uint32_t>(p), 4);
        buf[k++] = 'T';
        k += put_dec(buf + k, time_ms, 4);
        buf[k++] = '!';
    }
    if (multi) buf[k++] = '}';
    return k;
}

size_t ZpProtocol::encode_torque(const uint8_t* ids, size_t n, bool on, uint8_t* buf,
                                 size_t cap) const {
    // ZP has no multi-servo torque frame; consecutive commands in one write do the same.
    size_t k = 0;
    if (n == 0) return 0;
    for (size_t i = 0; i < n; ++i) {
        const size_t m = put_cmd(ids[i], on ? MIURA_STR("PULR") : MIURA_STR("PULK"), buf + k, cap - k);
        if (m == 0) return 0;
        k += m;
    }
    return k;
}

size_t ZpProtocol::encode_stop(const uint8_t* ids, size_t n, uint8_t* buf, size_t cap) const {
    size_t k = 0;
    if (n == 0) return 0;
    for (size_t i = 0; i < n; ++i) {
        const size_t m = put_cmd(ids[i], MIURA_STR("PDST"), buf + k, cap - k);
        if (m == 0) return 0;
        k += m;
    }
    return k;
}

size_t ZpProtocol::encode_read(uint8_t id, uint8_t* buf, size_t cap) const {
    return put_cmd(id, MIURA_STR("PRAD"), buf, cap);
}

size_t ZpProtocol::encode_ping(uint8_t id, uint8_t* buf, size_t cap) const {
    return put_cmd(id, MIURA_STR("PID"), buf, cap);
}

size_t ZpProtocol::encode_version(uint8_t id, uint8_t* buf, size_t cap) const {
    return put_cmd(id, MIURA_STR("PVER"), buf, cap);
}

size_t ZpProtocol::encode_mode(uint8_t id, uint8_t* buf, size_t cap) const {
    return put_cmd(id, MIURA_STR("PMOD"), buf, cap);
}

size_t ZpProtocol::frame_sync(const uint8_t* buf, size_t len) const {
    // '#' opens every frame and never occurs inside one, so a frame starts at the last '#'
    // before the first '!' that follows one: an earlier '#' belongs to a cut-off frame.
    size_t start = len;
    for (size_t i = 0; i < len; ++i) {
        if (buf[i] == '#') {
            start = i;
        } else if (buf[i] == '!' && start < len) {
            return start;
        }
    }
    return start;
}

size_t ZpProtocol::frame_len(const uint8_t* buf, size_t len) const {
    for (size_t i = 0; i < len && i < kReplyMax; ++i)
        if (buf[i] == '!') return i + 1;
    return 0;
}

ServoParse ZpProtocol::parse_read(uint8_t id, const uint8_t* buf, size_t len,
                                  ServoReading* out) const {
    int end = -1;
    const ServoParse r = check_reply(id, buf, len, &end);
    if (r != ServoParse::ok) return r;
    // Exactly #iiiPdddd!
    if (end != 9 || buf[4] != 'P') return ServoParse::garbled;
    int32_t pulse = 0;
    for (int i = 5; i < 9; ++i) {
        if (!is_digit(buf[i])) return ServoParse::garbled;
        pulse = pulse * 10 + (buf[i] - '0');
    }
    if (pulse < kPulseMin || pulse > kPulseMax) return ServoParse::garbled;
    out->q = zp_q_from_pulse(pulse);
    out->load = 0;
    out->status = 0;
    return ServoParse::ok;
}

ServoParse ZpProtocol::parse_ping(uint8_t id, const uint8_t* buf, size_t len) const {
    int end = -1;
    const ServoParse r = check_reply(id, buf, len, &end);
    if (r != ServoParse::ok) return r;
    return (end == 5 && buf[4] == 'P') ? ServoParse::ok : ServoParse::garbled;  // #iiiP!
}

ServoParse ZpProtocol::parse_version(uint8_t id, const uint8_t* buf, size_t len,
                                     char* text) const {
    int end = -1;
    const ServoParse r = check_reply(id, buf, len, &end);
    if (r != ServoParse::ok) return r;
    // Whatever stands between the id and '!': its layout differs between firmwares.
    size_t k = 0;
    for (int i = 4; i < end && k + 1 < kServoVersionMax; ++i) text[k++] = static_cast<char>(buf[i]);
    text[k] = 0;
    return ServoParse::ok;
}

ServoParse ZpProtocol::parse_mode(uint8_t id, const uint8_t* buf, size_t len,
                                  uint8_t* mode) const {
    int end = -1;
    const ServoParse r = check_reply(id, buf, len, &end);
    if (r != ServoParse::ok) return r;
    // Exactly #iiiPMODn!, n = 1..8
    if (end != 9 || buf[4] != 'P' || buf[5] != 'M' || buf[6] != 'O' || buf[7] != 'D' ||
        buf[8] < '1' || buf[8] > '8')
        return ServoParse::garbled;
    *mode = static_cast<uint8_t>(buf[8] - '0');
    return ServoParse::ok;
}

}  // namespace miura
