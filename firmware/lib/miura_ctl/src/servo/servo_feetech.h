// Feetech SCS/STS bus servos: FF FF ID LEN INSTR PARAMS CHK, CHK = ~(ID+LEN+INSTR+PARAMS),
// LEN = params + 2. Sync write 0x83 moves every servo in one frame, and writes the goal
// position together with its timing: STS acceleration (41), position (42), time (44) and
// speed (46); SCS (no acceleration register) position, time and speed. The speed is never 0:
// whether goal speed 0 means "fastest" or "stop" depends on bit 3 of the phase register (18),
// which someone else may have left either way. Acceleration 0 is no ramp of the servo's own
// (our trajectory ramps) and time 0 leaves the speed in charge.
// Read 0x02 of present position (56) .. load (60) answers position, speed and load at once.
// Load is the motor drive duty, 0..1000 = 0..100 % of the supply voltage.
// STS: little-endian, sign in bit 15 (position) or bit 10 (load). SCS: big-endian, position
// unsigned, load sign in bit 10. Version: registers 0-1 (major, minor); mode (STS only):
// register 33 (0 = position servo, the only one this driver commands).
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
    bool has_acc;         // STS: register 41 is the acceleration of a move
    uint16_t speed_full;  // goal speed that is at or above the servo's top speed
    bool has_mode;        // STS: register 33 is the operating mode (SCS: not asked)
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
    size_t encode_version(uint8_t id, uint8_t* buf, size_t cap) const override;
    size_t encode_mode(uint8_t id, uint8_t* buf, size_t cap) const override;
    ServoParse parse_version(uint8_t id, const uint8_t* buf, size_t len,
                             char* text) const override;
    ServoParse parse_mode(uint8_t id, const uint8_t* buf, size_t len,
                          uint8_t* mode) const override;
    uint8_t mode_expected() const override { return 0; }
    bool torque_grouped() const override { return true; }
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
    // data: dlen bytes per servo, in ids order.
    size_t sync_write(uint8_t addr, uint8_t dlen, const uint8_t* ids, const uint8_t* data,
                      size_t n, uint8_t* buf, size_t cap) const;
    size_t read_regs(uint8_t id, uint8_t addr, uint8_t count, uint8_t* buf, size_t cap) const;
    void put_word(uint8_t* p, uint16_t w) const;
    FeetechFormat f_;
};

}  // namespace miura
