#include "arduino_hal.h"

#include <EEPROM.h>

#if defined(__AVR__)
#include <avr/io.h>
#endif

#if defined(ARDUINO_ARCH_ESP32)
#ifndef MIURA_BUS_RX_PIN
#define MIURA_BUS_RX_PIN 16
#endif
#ifndef MIURA_BUS_TX_PIN
#define MIURA_BUS_TX_PIN 17
#endif
#endif

namespace miura {

void UartHalfDuplex::begin(uint32_t baud) {
    if (baud == baud_) return;
    if (baud_ == 0 && dir_pin_ >= 0) {
        pinMode(dir_pin_, OUTPUT);
        digitalWrite(dir_pin_, LOW);  // receive until there is something to send
    }
    if (baud_ != 0) port_.end();
#if defined(ARDUINO_ARCH_ESP32)
    // The ESP32 core's default Serial1 pins (GPIO 9/10) are the module's SPI flash lines on the
    // WROOM-32 of an esp32dev: name free ones (README, "Boards").
    port_.begin(baud, SERIAL_8N1, MIURA_BUS_RX_PIN, MIURA_BUS_TX_PIN);
#else
    port_.begin(baud);
#endif
    baud_ = baud;
}

size_t UartHalfDuplex::read(uint8_t* buf, size_t max) {
    size_t n = 0;
    while (n < max && port_.available() > 0) {
        const int c = port_.read();
        if (c < 0) break;
        buf[n++] = static_cast<uint8_t>(c);
    }
    return n;
}

size_t UartHalfDuplex::write(const uint8_t* buf, size_t len) {
    // Only what fits in the driver's buffer now: HardwareSerial::write would wait otherwise.
    size_t room = static_cast<size_t>(port_.availableForWrite());
    const size_t n = len < room ? len : room;
    for (size_t i = 0; i < n; ++i) port_.write(buf[i]);
    if (n > 0) wrote_ = true;
    return n;
}

size_t UartHalfDuplex::available() {
    const int n = port_.available();
    return n > 0 ? static_cast<size_t>(n) : 0;
}

void UartHalfDuplex::set_direction(bool tx) {
    if (dir_pin_ >= 0) digitalWrite(dir_pin_, tx ? HIGH : LOW);
}

bool UartHalfDuplex::tx_done() {
    // The driver's buffer must be empty, and then the shift register: on AVR, TXC is set
    // once the last stop bit is out (UDRE only says the data register is free). The core
    // clears TXC on every write, so a set TXC after our write is ours.
    if (port_.availableForWrite() < SERIAL_TX_BUFFER_SIZE - 1) return false;
    if (!wrote_) return true;
    if (txc_reg_ != nullptr) return (*txc_reg_ & (1u << txc_bit_)) != 0;
    // Elsewhere flush() returns once the last byte is out; the buffer is empty, so it
    // waits at most one character time.
    port_.flush();
    return true;
}

#ifndef MIURA_EEPROM_BYTES
#define MIURA_EEPROM_BYTES 1024  // the ESP32's emulated EEPROM; the settings image fits easily
#endif

bool EepromStorage::begin() {
#if defined(ARDUINO_ARCH_ESP32)
    return EEPROM.begin(MIURA_EEPROM_BYTES);
#else
    return true;
#endif
}

size_t EepromStorage::size() { return EEPROM.length(); }

bool EepromStorage::read(size_t off, uint8_t* buf, size_t len) {
    if (off + len > size() || off + len < off) return false;
    for (size_t i = 0; i < len; ++i) buf[i] = EEPROM.read(static_cast<int>(off + i));
    return true;
}

bool EepromStorage::write(size_t off, const uint8_t* buf, size_t len) {
    if (off + len > size() || off + len < off) return false;
#if defined(ARDUINO_ARCH_ESP32)
    // write() changes the RAM copy (and marks it dirty only where a byte differs); commit()
    // erases and writes the flash sector once for the whole settings image.
    for (size_t i = 0; i < len; ++i) EEPROM.write(static_cast<int>(off + i), buf[i]);
    return EEPROM.commit();
#else
    // update() skips bytes that already hold the value: EEPROM cells wear with each write.
    for (size_t i = 0; i < len; ++i) EEPROM.update(static_cast<int>(off + i), buf[i]);
    return true;
#endif
}

void SerialLineSink::write(const char* line, size_t len) {
    // A reply is never dropped: when the lines queued before it (an event, a pipelined reply)
    // leave no room, the UART takes them first, then the head of a reply wider than the ring.
    // Stream::write waits while the core's ring is full. Bounded: at most kRing + len bytes,
    // 155 ms at 115200 baud in the worst case, inside the watchdog's 500 ms.
    while (len > kRing - used_ && used_ > 0) {
        port_.write(ring_[tail_]);
        tail_ = (tail_ + 1) % kRing;
        --used_;
    }
    size_t i = 0;
    for (; len - i > kRing; ++i) port_.write(static_cast<uint8_t>(line[i]));
    push(line + i, len - i);
}

bool SerialLineSink::offer(const char* line, size_t len) {
    write(line, len);  // an event waits for room as a reply does (see the class)
    return true;
}

void SerialLineSink::push(const char* line, size_t len) {
    for (size_t i = 0; i < len && used_ < kRing; ++i) {
        ring_[head_] = static_cast<uint8_t>(line[i]);
        head_ = (head_ + 1) % kRing;
        ++used_;
    }
    pump();
}

void SerialLineSink::pump() {
    int room = port_.availableForWrite();
    while (used_ > 0 && room > 0) {
        port_.write(ring_[tail_]);
        tail_ = (tail_ + 1) % kRing;
        --used_;
        --room;
    }
}

}  // namespace miura
