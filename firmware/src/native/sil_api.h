// The software-in-the-loop controller as a small C ABI: the same controller core as on a
// board, with its command link, servo bus and CAN port turned into byte queues and its clock
// into a counter that the caller advances.
//
// One ABI, two users: main.cpp (the `miura_sil` program, real time: it polls the link and
// the bus sockets and advances the clock by the wall time that passed) and libmiura_sil.so
// (loaded by the host through ctypes: lockstep, the test driver advances the clock, so runs
// are deterministic and faster than real time). Nothing here allocates after sil_create.
#pragma once

#include <stddef.h>
#include <stdint.h>

#ifdef __cplusplus
extern "C" {
#endif

#define SIL_ABI_VERSION 3
#define SIL_MAX_INSTANCES 8

enum sil_rig { SIL_RIG_CONTINUUM = 0, SIL_RIG_GRIPPER = 1 };
enum sil_bus { SIL_BUS_ZP = 0, SIL_BUS_STS = 1 };

typedef struct sil_config {
    int32_t rig;          // sil_rig
    int32_t bus;          // sil_bus
    uint32_t bus_baud;    // 0 = the family's default (ZP 115200, STS 1000000)
    uint32_t start_us;    // initial value of the clock
    uint32_t reply_timeout_us;  // 0 = the firmware's default; the real-time program widens it,
                                // its "wire" being a TCP hop to a simulator on a busy host
} sil_config;

typedef struct sil sil_t;

uint32_t sil_abi_version(void);

// A controller with the given rig's default configuration, or NULL when every instance slot is
// taken or the configuration is refused. The stored settings start empty (RAM) unless
// sil_storage_load gives them.
sil_t* sil_create(const sil_config* cfg);
void sil_destroy(sil_t* s);

// Persistent storage image (the EEPROM of a board): load before the first sil_advance, save
// whenever wanted. Both return the byte count, or -1 when it does not fit.
int32_t sil_storage_size(sil_t* s);
int32_t sil_storage_load(sil_t* s, const uint8_t* buf, size_t len);
int32_t sil_storage_save(sil_t* s, uint8_t* buf, size_t cap);

// Command link (the host's side of the UART / USB serial): bytes in, bytes out.
size_t sil_feed_link(sil_t* s, const uint8_t* buf, size_t len);
size_t sil_read_link(sil_t* s, uint8_t* buf, size_t cap);

// Servo bus (the servos' side of the half-duplex wire): what the controller sent, and the
// servos' replies.
size_t sil_read_bus(sil_t* s, uint8_t* buf, size_t cap);
size_t sil_feed_bus(sil_t* s, const uint8_t* buf, size_t len);

// CAN port (the bus side of the controller's CAN controller; node id 1). id is 11-bit, or
// 29-bit with bit 31 set; len 0..8. feed: 1 queued, 0 queue full, -1 bad frame.
// read: 1 when a frame was taken, 0 when none is waiting.
int32_t sil_feed_can(sil_t* s, uint32_t id, const uint8_t* data, uint8_t len);
int32_t sil_read_can(sil_t* s, uint32_t* id, uint8_t* data, uint8_t* len);

// Advance the clock by us microseconds, running the controller as a board's main loop would
// (one pass per millisecond of simulated time at least).
void sil_advance(sil_t* s, uint32_t us);

// Real time: the clock jumps by us and the controller runs one pass, as a board's main loop
// does after the OS (or an interrupt storm) held it up. The caller moves the bytes after
// every pass, so a query never waits in a queue while simulated time runs past its timeout.
void sil_tick(sil_t* s, uint32_t us);
uint64_t sil_now_us(sil_t* s);

#ifdef __cplusplus
}
#endif
