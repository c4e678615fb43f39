// The Feetech status byte (the ERR byte of every status packet, and register 65), per the
// published memory table. Any of these bits is a servo fault: the controller latches it,
// reports the bits and stops driving that servo (one place: Controller::on_read).
#pragma once

#include <stdint.h>

namespace miura {

constexpr uint8_t kStatusVoltage = 1u << 0;      // input voltage outside its limits
constexpr uint8_t kStatusEncoder = 1u << 1;      // magnetic encoder (angle sensor) error
constexpr uint8_t kStatusOverheat = 1u << 2;     // temperature above its limit
constexpr uint8_t kStatusOvercurrent = 1u << 3;  // current above its limit
constexpr uint8_t kStatusOverload = 1u << 5;     // the overload protection has tripped
constexpr uint8_t kStatusFaultMask =
    kStatusVoltage | kStatusEncoder | kStatusOverheat | kStatusOvercurrent | kStatusOverload;

inline bool servo_status_fault(uint8_t status) { return (status & kStatusFaultMask) != 0; }

}  // namespace miura
