// Composition root of the Arduino boards (Mega 2560 first): USB serial for commands,
// Serial1 as the half-duplex servo bus with its transceiver's direction pin, EEPROM for the
// configuration. Boards with a CAN controller (the ESP32's TWAI, the STM32F4's bxCAN) also serve
// the CAN mapping through the same dispatcher; the Mega has none.
#include <Arduino.h>

#include "arduino_hal.h"
#include "board_watchdog.h"
#include "controller.h"
#include "proto/proto.h"
#if defined(ARDUINO_ARCH_ESP32)
#include "esp32_twai.h"
#define MIURA_HAS_CAN 1
using BoardCanPort = miura::Esp32TwaiPort;
#elif defined(MIURA_STM32_CAN)
#include "stm32_bxcan.h"
#define MIURA_HAS_CAN 1
using BoardCanPort = miura::Stm32BxCanPort;
#endif
#if defined(MIURA_HAS_CAN)
#include "can/can_map.h"
#endif

#ifndef MIURA_FW_VERSION
#define MIURA_FW_VERSION "0.1.0-arduino"
#endif
#ifndef MIURA_BUS_DIR_PIN
#define MIURA_BUS_DIR_PIN 2  // DE/RE of the bus transceiver; -1 for a plain single wire
#endif
#ifndef MIURA_CMD_BAUD
#define MIURA_CMD_BAUD 115200
#endif

namespace {

miura::ArduinoClock g_clock;
#if defined(__AVR__) && defined(UCSR1A)
miura::UartHalfDuplex g_bus(Serial1, MIURA_BUS_DIR_PIN, &UCSR1A, TXC1);  // TXC: last stop bit out
#else
miura::UartHalfDuplex g_bus(Serial1, MIURA_BUS_DIR_PIN);
#endif
miura::EepromStorage g_storage;
miura::SerialLineSink g_sink(Serial);
miura::ProtoEventWriter g_events;
miura::Controller g_ctl;
miura::Proto g_proto;
miura::ProtoStream g_stream;
bool g_ok = false;

#if defined(MIURA_HAS_CAN)
#ifndef MIURA_CAN_NODE
#define MIURA_CAN_NODE 1  // 0 is broadcast
#endif
// The controller has one event sink; the serial writer and the CAN link both want events.
class FanOut final : public miura::EventSink {
public:
    void emit(const miura::Event& e) override {
        if (a != nullptr) a->emit(e);
        if (b != nullptr) b->emit(e);
    }
    uint32_t dropped() const override {
        return (a != nullptr ? a->dropped() : 0) + (b != nullptr ? b->dropped() : 0);
    }
    miura::EventSink* a = nullptr;
    miura::EventSink* b = nullptr;
};
BoardCanPort g_can_port;
miura::CanLink g_can_link;
FanOut g_fan;
#endif

board::Watchdog g_wdog;

}  // namespace

void setup() {
    const miura::ResetCause reset = board::reset_cause();
    g_wdog.start();
    Serial.begin(MIURA_CMD_BAUD);
    g_events.attach(&g_sink);
#if defined(MIURA_HAS_CAN)
    g_fan.a = &g_events;
    g_fan.b = &g_can_link;
    g_ok = g_ctl.begin(g_clock, g_bus, g_storage, g_fan);
#else
    g_ok = g_ctl.begin(g_clock, g_bus, g_storage, g_events);
#endif
    g_bus.begin(g_ctl.config().bus_baud);
    miura::proto_init(g_proto, g_ctl, MIURA_FW_VERSION, reset);
    miura::proto_stream_init(g_stream, g_proto, g_sink);
#if defined(MIURA_HAS_CAN)
    if (g_can_port.begin()) g_can_link.begin(g_proto, g_can_port, MIURA_CAN_NODE);
#endif
}

void loop() {
    const uint32_t now = millis();
    uint8_t chunk[32];
    size_t n = 0;
    // Bounded: at most a few chunks per pass, so a flood of input cannot starve the servo loop.
    for (int k = 0; k < 4 && Serial.available() > 0; ++k) {
        n = 0;
        while (n < sizeof chunk && Serial.available() > 0) chunk[n++] = static_cast<uint8_t>(Serial.read());
        miura::proto_stream_feed(g_stream, chunk, n, now);
    }
    if (g_ok) {
        g_ctl.tick(now);
        // A config_set may have changed the bus speed.
        g_bus.begin(g_ctl.config().bus_baud);
    }
    g_sink.pump();
#if defined(MIURA_HAS_CAN)
    g_can_link.poll(now);
#endif
    if (g_ok) g_wdog.feed();  // a whole pass of a started controller: healthy
}
