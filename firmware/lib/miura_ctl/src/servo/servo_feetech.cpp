#include "servo_feetech.h"

#include "miura_rom.h"
#include "fixed.h"

namespace miura {

namespace {

constexpr uint8_t kInstPing = 0x01;
constexpr uint8_t kInstRead = 0x02;
constexpr uint8_t kInstSyncWrite = 0x83;
constexpr uint8_t kBroadcast = 0xFE;
constexpr uint8_t kRegVersion = 0;   // firmware major 0, minor 1
constexpr uint8_t kRegMode = 33;
constexpr uint8_t kRegTorque = 40;
constexpr uint8_t kRegAcc = 41;      // STS only; then goal position 42, time 44, speed 46
constexpr uint8_t kRegGoal = 42;
constexpr uint8_t kRegPresent = 56;   // position 56, speed 58, load 60
constexpr uint8_t kPresentLen = 6;
constexpr size_t kMaxServos = 16;

uint8_t checksum(const uint8_t* frame, size_t len) {
    // Over ID .. last parameter: frame[2] .. frame[len - 2].
    uint32_t sum = 0;
    for (size_t i = 2; i + 1 < len; ++i) sum += frame[i];
    return static_cast<uint8_t>(~sum);
}

size_t finish(uint8_t* buf, size_t len) {
    buf[len - 1] = checksum(buf, len);
    return len;
}

// Checks a status reply frame at buf (FF FF ID LEN ERR params CHK) that should come from id
// with nparams parameters. The checksum covers ID, so a frame that passes it but names
// another servo is a real frame from that servo: other_id, not garbled.
ServoParse check_reply(uint8_t id, const uint8_t* buf, size_t len, size_t nparams) {
    for (size_t i = 0; i < len && i < 2; ++i)
        if (buf[i] != 0xFF) return ServoParse::garbled;
    if (len < 4) return ServoParse::incomplete;
    if (buf[3] < 2) return ServoParse::garbled;  // ERR and CHK at least
    const size_t flen = 4u + buf[3];
    // Ours with the wrong length fails now rather than at the timeout.
    if (buf[2] == id && flen != 6 + nparams) return ServoParse::garbled;
    if (len < flen) return ServoParse::incomplete;
    if (len > flen) return ServoParse::garbled;
    if (checksum(buf, flen) != buf[flen - 1]) return ServoParse::garbled;
    return buf[2] == id ? ServoParse::ok : ServoParse::other_id;
}

}  // namespace

// In MIURA_ROM: as initializers the two would be copied into an AVR's RAM at start-up.
// 3400 steps/s is above an STS3215's top speed (about 3000 steps/s unloaded at 12 V).
static const FeetechFormat kSts MIURA_ROM = {false, true, 4096, 2 * QANG_PI, 2048, 4095, true, 3400, true};
// 1500: the vendor's own examples call it the SCS maximum speed.
static const FeetechFormat kScs MIURA_ROM = {true, false, 1024, 5 * (QANG_PI / 3), 512, 1023, false, 1500, false};

FeetechFormat feetech_format_sts() { return rom_get(kSts); }

FeetechFormat feetech_format_scs() { return rom_get(kScs); }

int32_t FeetechProtocol::step_from_q(qang_t q) const {
    return f_.centre + fx_div_round(static_cast<int64_t>(q) * f_.steps, static_cast<uint32_t>(f_.span));
}

qang_t FeetechProtocol::q_from_step(int32_t step) const {
    return fx_div_round(static_cast<int64_t>(step - f_.centre) * f_.span, f_.steps);
}

qang_t FeetechProtocol::q_lo() const { return q_from_step(0); }
qang_t FeetechProtocol::q_hi() const { return q_from_step(f_.step_max); }

uint16_t FeetechProtocol::encode_word(int32_t v, int sign_bit) const {
    if (sign_bit > 0 && v < 0) return static_cast<uint16_t>(static_cast<uint32_t>(-v) | (1u << sign_bit));
    return static_cast<uint16_t>(v);
}

int32_t FeetechProtocol::decode_word(const uint8_t* p, int sign_bit) const {
    // Unsigned arithmetic throughout: a byte shifted by 8 overflows a 16-bit int (AVR).
    const uint16_t hi = f_.big_endian ? p[0] : p[1], lo = f_.big_endian ? p[1] : p[0];
    const uint16_t w = static_cast<uint16_t>((static_cast<unsigned>(hi) << 8) | lo);
    if (sign_bit > 0 && (w & (1u << sign_bit)) != 0)
        return -static_cast<int32_t>(w & ~(1u << sign_bit) & 0xFFFFu);
    return w;
}

void FeetechProtocol::put_word(uint8_t* p, uint16_t w) const {
    const uint8_t hi = static_cast<uint8_t>(w >> 8), lo = static_cast<uint8_t>(w);
    p[0] = f_.big_endian ? hi : lo;
    p[1] = f_.big_endian ? lo : hi;
}

size_t FeetechProtocol::sync_write(uint8_t addr, uint8_t dlen, const uint8_t* ids,
                                   const uint8_t* data, size_t n, uint8_t* buf,
                                   size_t cap) const {
    if (n == 0 || n > kMaxServos || dlen == 0) return 0;
    const size_t len = 8 + n * (1u + dlen);  // FF FF FE LEN 83 ADDR DLEN [ID D..]* CHK
    if (len > cap || len - 4 > 0xFF) return 0;
    size_t k = 0;
    buf[k++] = 0xFF;
    buf[k++] = 0xFF;
    buf[k++] = kBroadcast;
    buf[k++] = static_cast<uint8_t>((dlen + 1u) * n + 4);
    buf[k++] = kInstSyncWrite;
    buf[k++] = addr;
    buf[k++] = dlen;
    for (size_t i = 0; i < n; ++i) {
        if (ids[i] > max_id()) return 0;
        buf[k++] = ids[i];
        for (size_t j = 0; j < dlen; ++j) buf[k++] = data[i * dlen + j];
    }
    return finish(buf, k + 1);
}

size_t FeetechProtocol::encode_move(const ServoTarget* t, size_t n, uint16_t time_ms,
                                    uint8_t* buf, size_t cap) const {
    // The trajectory is ours: each setpoint is followed at the servo's top speed, so the goal
    // time is 0 and the interval between setpoints (time_ms) is not the servo's business.
    (void)time_ms;
    if (n == 0 || n > kMaxServos) return 0;
    constexpr uint8_t kMoveLen = 7;  // [acc] pos time speed
    const uint8_t dlen = f_.has_acc ? kMoveLen : kMoveLen - 1;
    uint8_t ids[kMaxServos];
    uint8_t data[kMaxServos * kMoveLen];
    const int32_t lo = f_.pos_sign_bit ? -32767 : 0;
    for (size_t i = 0; i < n; ++i) {
        const int32_t s = step_from_q(t[i].q);
        if (s < lo || s > f_.step_max) return 0;
        ids[i] = t[i].id;
        uint8_t* d = data + i * dlen;
        if (f_.has_acc) *d++ = 0;
        put_word(d, encode_word(s, f_.pos_sign_bit ? 15 : 0));
        put_word(d + 2, 0);
        put_word(d + 4, f_.speed_full);
    }
    return sync_write(f_.has_acc ? kRegAcc : kRegGoal, dlen, ids, data, n, buf, cap);
}

size_t FeetechProtocol::encode_torque(const uint8_t* ids, size_t n, bool on, uint8_t* buf,
                                      size_t cap) const {
    if (n == 0 || n > kMaxServos) return 0;
    uint8_t data[kMaxServos];
    for (size_t i = 0; i < n; ++i) data[i] = on ? 1 : 0;
    return sync_write(kRegTorque, 1, ids, data, n, buf, cap);
}

size_t FeetechProtocol::read_regs(uint8_t id, uint8_t addr, uint8_t count, uint8_t* buf,
                                  size_t cap) const {
    if (id > max_id() || cap < 8) return 0;
    buf[0] = 0xFF;
    buf[1] = 0xFF;
    buf[2] = id;
    buf[3] = 4;
    buf[4] = kInstRead;
    buf[5] = addr;
    buf[6] = count;
    return finish(buf, 8);
}

size_t FeetechProtocol::encode_read(uint8_t id, uint8_t* buf, size_t cap) const {
    return read_regs(id, kRegPresent, kPresentLen, buf, cap);
}

size_t FeetechProtocol::encode_version(uint8_t id, uint8_t* buf, size_t cap) const {
    return read_regs(id, kRegVersion, 2, buf, cap);
}

size_t FeetechProtocol::encode_mode(uint8_t id, uint8_t* buf, size_t cap) const {
    return f_.has_mode ? read_regs(id, kRegMode, 1, buf, cap) : 0;
}

size_t FeetechProtocol::encode_ping(uint8_t id, uint8_t* buf, size_t cap) const {
    if (id > max_id() || cap < 6) return 0;
    buf[0] = 0xFF;
    buf[1] = 0xFF;
    buf[2] = id;
    buf[3] = 2;
    buf[4] = kInstPing;
    return finish(buf, 6);
}

size_t FeetechProtocol::frame_sync(const uint8_t* buf, size_t len) const {
    // A frame opens with FF FF; no id is FF, so in a longer run of FF the last two open it.
    for (size_t i = 0; i < len; ++i) {
        if (buf[i] != 0xFF) continue;
        if (i + 1 == len) return i;  // maybe the first half of a start
        if (buf[i + 1] != 0xFF) continue;
        if (i + 2 < len && buf[i + 2] == 0xFF) continue;
        return i;
    }
    return len;
}

size_t FeetechProtocol::frame_len(const uint8_t* buf, size_t len) const {
    if (len < 4) return 0;
    const size_t flen = 4u + buf[3];
    return len >= flen ? flen : 0;
}

ServoParse FeetechProtocol::parse_read(uint8_t id, const uint8_t* buf, size_t len,
                                       ServoReading* out) const {
    const ServoParse r = check_reply(id, buf, len, kPresentLen);
    if (r != ServoParse::ok) return r;
    out->status = buf[4];
    out->q = q_from_step(decode_word(buf + 5, f_.pos_sign_bit ? 15 : 0));
    const int32_t load = decode_word(buf + 9, 10);
    if (load < -1000 || load > 1000) return ServoParse::garbled;
    out->load = static_cast<int16_t>(load);
    return ServoParse::ok;
}

ServoParse FeetechProtocol::parse_ping(uint8_t id, const uint8_t* buf, size_t len) const {
    return check_reply(id, buf, len, 0);
}

ServoParse FeetechProtocol::parse_version(uint8_t id, const uint8_t* buf, size_t len,
                                          char* text) const {
    const ServoParse r = check_reply(id, buf, len, 2);
    if (r != ServoParse::ok) return r;
    // "major.minor", each 0..255: at most 8 characters.
    size_t k = 0;
    for (int part = 0; part < 2; ++part) {
        const uint8_t v = buf[5 + part];
        if (v >= 100) text[k++] = static_cast<char>('0' + v / 100);
        if (v >= 10) text[k++] = static_cast<char>('0' + v / 10 % 10);
        text[k++] = static_cast<char>('0' + v % 10);
        if (part == 0) text[k++] = '.';
    }
    text[k] = 0;
    return ServoParse::ok;
}

ServoParse FeetechProtocol::parse_mode(uint8_t id, const uint8_t* buf, size_t len,
                                       uint8_t* mode) const {
    const ServoParse r = check_reply(id, buf, len, 1);
    if (r != ServoParse::ok) return r;
    *mode = buf[5];
    return ServoParse::ok;
}

}  // namespace miura
