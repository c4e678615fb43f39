// Composition root of the Arduino boards (Mega 2560 first): USB serial for commands,
// Serial1 as the half-duplex servo bus with its transceiver's direction pin, EEPROM for the
// configuration. The Mega has no CAN controller, so there is no CAN link here; a board with
// one adds a CanPort and the can/ bridge in its own root.
#include <Arduino.h>

#include "arduino_hal.h"
#include "controller.h"
#include "proto/proto.h"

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

}  // namespace

void setup() {
    Serial.begin(MIURA_CMD_BAUD);
    g_events.attach(&g_sink);
    g_ok = g_ctl.begin(g_clock, g_bus, g_storage, g_events);
    g_bus.begin(g_ctl.config().bus_baud);
    miura::proto_init(g_proto, g_ctl, MIURA_FW_VERSION);
    miura::proto_stream_init(g_stream, g_proto, g_sink);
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
}
