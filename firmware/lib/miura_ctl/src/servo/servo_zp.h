// Zhongling ZP bus servos: ASCII frames on a 115200 8N1 half-duplex UART.
//   move  #000P1500T1000!      several in one frame {#000P1500T1000!#001P1600T1000!}
//   read  #000PRAD!  ->  #000P1500!
//   torque off/on #000PULK! / #000PULR!, stop #000PDST!
//   presence #000PID!  ->  #000P!        (the documented query; its answer is the same everywhere)
//   version  #000PVER! ->  #000PV1.10!  or a banner such as  #000@ ZL-ZServo_AD_CBM V2.1.16STG!
//   mode     #000PMOD! ->  #000PMOD1!
// Some firmwares end a reply with CR LF, and the command sheet has torque and setting commands
// answer #OK! while other firmwares say nothing: CR LF is dropped before a frame start, #OK!
// names no servo and is dropped as a stale frame, never taken for a garbled reply.
// Mode 1 (the factory mode, and the one this scaling is for): pulse 500..2500 us spans about
// 270 degrees, 1500 at the centre, turning forward. Modes 3 and 4 span 180 degrees, 2 and 4
// turn the other way, 5..8 are motor modes. No checksum, no load.
#pragma once

#include "servo_proto.h"

namespace miura {

class ZpProtocol final : public ServoProtocol {
public:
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
    uint8_t mode_expected() const override { return 1; }
    bool torque_grouped() const override { return false; }
    bool has_load() const override { return false; }
    uint8_t max_id() const override { return 254; }
    qang_t q_lo() const override;
    qang_t q_hi() const override;

    // Stop where they are now (#000PDST!): ZP only, for tools; the controller's stop holds
    // its setpoint instead, which works on every family.
    size_t encode_stop(const uint8_t* ids, size_t n, uint8_t* buf, size_t cap) const;

    // Exposed for tests: the pulse <-> angle map (rounded to the nearest us / unit).
    static int32_t zp_pulse_from_q(qang_t q);
    static qang_t zp_q_from_pulse(int32_t pulse);
};

}  // namespace miura
