// One interface for every bus-servo family: frame encoders and reply decoders, no I/O.
// servo_bus.h does the talking (half-duplex turn-around, echo, timeouts, retries), so a new
// servo family is one codec file and nothing else.
#pragma once

#include <stddef.h>
#include <stdint.h>

#include "fixed.h"

namespace miura {

struct ServoTarget {
    uint8_t id;
    qang_t q;   // servo angle, rad, 0 = the servo's centre
};

struct ServoReading {
    qang_t q;
    // Signed, 0..1000. Feetech: the motor drive duty in 0.1 % of the supply voltage (the PWM
    // the servo applies), not a fraction of stall torque. 0 when the family has no load feedback.
    int16_t load;
    uint8_t status;  // the servo's own error byte (Feetech, servo_status.h), 0 on ZP
};

// Longest firmware version text kept from a servo (ZP banners run to 34 characters), NUL included.
constexpr size_t kServoVersionMax = 40;

// other_id: a complete, well-formed reply from a servo other than the one asked (a late answer
// to an earlier query on the shared bus). It says nothing about the servo asked, so the bus
// drops it and keeps listening, instead of counting it against that servo.
enum class ServoParse : uint8_t { incomplete, ok, garbled, other_id };

class ServoProtocol {
public:
    // Each encoder returns the frame length, or 0 when an argument cannot be encoded (an id
    // or angle outside the family's range, or a frame longer than cap): nothing is sent then.

    // All targets in one frame (ZP {..}, Feetech sync write); no reply.
    virtual size_t encode_move(const ServoTarget* t, size_t n, uint16_t time_ms, uint8_t* buf,
                               size_t cap) const = 0;
    // Torque on/off for the listed servos; no reply.
    virtual size_t encode_torque(const uint8_t* ids, size_t n, bool on, uint8_t* buf,
                                 size_t cap) const = 0;
    // Position (and load where there is one) query of one servo.
    virtual size_t encode_read(uint8_t id, uint8_t* buf, size_t cap) const = 0;
    // Presence query (scan).
    virtual size_t encode_ping(uint8_t id, uint8_t* buf, size_t cap) const = 0;
    // Firmware version and operating mode queries (scan, and the mode before enable); 0 from
    // encode_mode: the family has no mode to ask, and its servos are taken as mode_expected().
    virtual size_t encode_version(uint8_t id, uint8_t* buf, size_t cap) const = 0;
    virtual size_t encode_mode(uint8_t id, uint8_t* buf, size_t cap) const = 0;

    // Framing, for the bus to resynchronise on a line that carries leftovers of earlier
    // exchanges. frame_sync: offset of the first byte that can start a reply frame (len when
    // none does; what lies before it cannot belong to any reply). frame_len: with buf at a
    // frame start, the length of that frame once it is complete, else 0.
    virtual size_t frame_sync(const uint8_t* buf, size_t len) const = 0;
    virtual size_t frame_len(const uint8_t* buf, size_t len) const = 0;

    // Decoders see one frame from its start: the received bytes up to frame_len, or all of
    // them while the frame is incomplete (echo already removed). other_id only for a
    // complete frame, so that frame_len tells the bus how much to drop.
    virtual ServoParse parse_read(uint8_t id, const uint8_t* buf, size_t len,
                                  ServoReading* out) const = 0;
    virtual ServoParse parse_ping(uint8_t id, const uint8_t* buf, size_t len) const = 0;
    // text: NUL-terminated, at most kServoVersionMax bytes with the NUL.
    virtual ServoParse parse_version(uint8_t id, const uint8_t* buf, size_t len,
                                     char* text) const = 0;
    virtual ServoParse parse_mode(uint8_t id, const uint8_t* buf, size_t len,
                                  uint8_t* mode) const = 0;

    // The operating mode the angle scaling of this driver is written for; a servo in another
    // mode would turn the wrong way or by the wrong angle, so enable refuses it.
    virtual uint8_t mode_expected() const = 0;
    // Torque commands that a servo may acknowledge must go one servo per frame, with the bus'
    // gap after each, so that an answer never collides with the next command (ZP #OK!).
    virtual bool torque_grouped() const = 0;

    virtual bool has_load() const = 0;
    virtual uint8_t max_id() const = 0;
    // Servo angles the family can be commanded to.
    virtual qang_t q_lo() const = 0;
    virtual qang_t q_hi() const = 0;

protected:
    ~ServoProtocol() = default;
};

}  // namespace miura
