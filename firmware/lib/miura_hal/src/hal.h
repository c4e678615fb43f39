// Hardware abstraction: pure-virtual interfaces only. Each platform folder (src/arduino,
// src/native, src/qemu) implements them; the controller core sees nothing else of the board.
#pragma once

#include <stddef.h>
#include <stdint.h>

namespace miura {

// Monotonic time. Both counters wrap (ms after ~49 days, us after ~71 min); callers compare
// with unsigned differences so that a wrap is harmless.
class Clock {
public:
    virtual uint32_t now_ms() = 0;
    virtual uint32_t now_us() = 0;

protected:
    ~Clock() = default;
};

// A non-blocking byte pipe. read/write move what they can right now and return the count;
// they never wait.
class ByteStream {
public:
    virtual size_t read(uint8_t* buf, size_t max) = 0;
    virtual size_t write(const uint8_t* buf, size_t len) = 0;
    virtual size_t available() = 0;

protected:
    ~ByteStream() = default;
};

// A half-duplex bus (one wire shared by TX and RX, e.g. a servo bus). Transceivers need their
// direction switched only once the last stop bit has left the shift register: tx_done() says so
// (on AVR the TXC flag, not UDRE).
class HalfDuplex : public ByteStream {
public:
    virtual void set_direction(bool tx) = 0;
    virtual bool tx_done() = 0;

protected:
    ~HalfDuplex() = default;
};

struct CanFrame {
    uint32_t id;      // 11-bit standard id (29-bit extended ids have bit 31 set)
    uint8_t len;      // 0..8
    uint8_t data[8];
};

static constexpr uint32_t CAN_ID_EXTENDED = 0x80000000u;

// Non-blocking CAN: send queues one frame (false when the mailbox is full), recv takes one
// received frame (false when there is none).
class CanPort {
public:
    virtual bool send(const CanFrame& f) = 0;
    virtual bool recv(CanFrame* f) = 0;

protected:
    ~CanPort() = default;
};

// Why the board last came out of reset, as its reset controller (or the root's own record of
// a watchdog or software reset) tells it. Same order as hello's `reset` names.
enum class ResetCause : uint8_t { unknown, power, watchdog, software, pin, brownout };

// The MCU's own watchdog, fed by the main loop only while the loop is healthy: a loop that
// stalls ends in a reset, after which every servo starts with torque off.
class HwWatchdog {
public:
    virtual void feed() = 0;

protected:
    ~HwWatchdog() = default;
};

// Byte-addressed persistent storage (EEPROM, a flash page, a file in simulation).
// read/write return false for an out-of-range span or a device error; a failed write may
// have changed part of the span, which is why stored images carry a CRC.
class Storage {
public:
    virtual size_t size() = 0;
    virtual bool read(size_t off, uint8_t* buf, size_t len) = 0;
    virtual bool write(size_t off, const uint8_t* buf, size_t len) = 0;

protected:
    ~Storage() = default;
};

}  // namespace miura
