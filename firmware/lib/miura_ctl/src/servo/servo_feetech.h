// Feetech SCS/STS bus servos: FF FF ID LEN INSTR PARAMS CHK, CHK = ~(ID+LEN+INSTR+PARAMS),
// LEN = params + 2. Sync write 0x83 to goal position (42) moves every servo in one frame;
// read 0x02 of present position (56) .. load (60) answers position, speed and load at once.
// STS: little-endian, sign in bit 15 (position) or bit 10 (load). SCS: big-endian, position
// unsigned, load sign in bit 10.
#pragma once

#include "servo_proto.h"

namespace miura {

struct FeetechFormat {
    bool big_endian;      // SCS
    bool pos_sign_bit;    // STS: bit 15 is the sign of a position
    uint16_t steps;       // steps over span
    qang_t span;          // the angle that steps covers
    uint16_t centre;      // step of servo angle 0
    uint16_t step_max;    // highest commandable step
};

FeetechFormat feetech_format_sts();  // STS3215 and kin: 4096 steps a turn, centre 2048
FeetechFormat feetech_format_scs();  // SCS0009 and kin: 1024 steps over 300 deg, centre 512

class FeetechProtocol final : public ServoProtocol {
public:
    explicit FeetechProtocol(const FeetechFormat& f) : f_(f) {}

    size_t encode_move(const ServoTarget* t, size_t n, uint16_t time_ms, uint8_t* buf,
                       size_t cap) const override;
    size_t encode_torque(const uint8_t* ids, size_t n, bool on, uint8_t* buf,
                         size_t cap) const override;
    size_t encode_read(uint8_t id, uint8_t* buf, size_t cap) const override;
    size_t encode_ping(uint8_t id, uint8_t* buf, size_t cap) const override;
    size_t frame_sync(const uint8_t* buf, size_t len) const override;
    size_t frame_len(const uint8_t* buf, size_t len) const override;
    ServoParse parse_read(uint8_t id, const uint8_t* buf, size_t len,
                          ServoReading* out) const override;
    ServoParse parse_ping(uint8_t id, const uint8_t* buf, size_t len) const override;
    bool has_load() const override { return true; }
    uint8_t max_id() const override { return 253; }
    qang_t q_lo() const override;
    qang_t q_hi() const override;

    // Exposed for tests.
    int32_t step_from_q(qang_t q) const;
    qang_t q_from_step(int32_t step) const;
    uint16_t encode_word(int32_t v, int sign_bit) const;
    int32_t decode_word(const uint8_t* p, int sign_bit) const;

private:
    size_t sync_write(uint8_t addr, uint8_t dlen, const uint8_t* ids, const uint16_t* words,
                      size_t n, uint8_t* buf, size_t cap) const;
    FeetechFormat f_;
};

}  // namespace miura
