// CAN on the ESP32's built-in TWAI controller (needs an external transceiver such as an
// SN65HVD230). Only compiled for ESP32 boards; its frames go to the same dispatcher as the
// serial link through can/can_map.h.
//
// Not compile-checked on the project's CI machines: the espressif32 platform cannot be
// downloaded there. It uses only the documented ESP-IDF driver/twai.h calls that the Arduino
// core for ESP32 ships (install, start, transmit and receive with a zero timeout).
#pragma once

#if defined(ARDUINO_ARCH_ESP32)

#include <driver/twai.h>
#include <string.h>

#include "hal.h"

#ifndef MIURA_CAN_TX_PIN
#define MIURA_CAN_TX_PIN 5
#endif
#ifndef MIURA_CAN_RX_PIN
#define MIURA_CAN_RX_PIN 4
#endif

namespace miura {

class Esp32TwaiPort final : public CanPort {
public:
    // 500 kbit/s, every standard id accepted: the CAN link filters by node itself.
    bool begin() {
        const twai_general_config_t g = TWAI_GENERAL_CONFIG_DEFAULT(
            static_cast<gpio_num_t>(MIURA_CAN_TX_PIN), static_cast<gpio_num_t>(MIURA_CAN_RX_PIN),
            TWAI_MODE_NORMAL);
        const twai_timing_config_t t = TWAI_TIMING_CONFIG_500KBITS();
        const twai_filter_config_t f = TWAI_FILTER_CONFIG_ACCEPT_ALL();
        ok_ = twai_driver_install(&g, &t, &f) == ESP_OK && twai_start() == ESP_OK;
        return ok_;
    }

    // Zero timeouts: the servo tick must never wait on the CAN bus.
    bool send(const CanFrame& f) override {
        if (!ok_ || f.len > 8) return false;
        twai_message_t m;
        memset(&m, 0, sizeof m);
        m.extd = (f.id & CAN_ID_EXTENDED) != 0 ? 1 : 0;
        m.identifier = f.id & ~CAN_ID_EXTENDED;
        m.data_length_code = f.len;
        memcpy(m.data, f.data, f.len);
        return twai_transmit(&m, 0) == ESP_OK;
    }

    bool recv(CanFrame* f) override {
        if (!ok_) return false;
        twai_message_t m;
        if (twai_receive(&m, 0) != ESP_OK) return false;
        if (m.rtr || m.data_length_code > 8) return false;  // no remote frames in the mapping
        f->id = m.identifier | (m.extd ? CAN_ID_EXTENDED : 0u);
        f->len = m.data_length_code;
        memcpy(f->data, m.data, f->len);
        return true;
    }

private:
    bool ok_ = false;
};

}  // namespace miura

#endif  // ARDUINO_ARCH_ESP32
