// The configuration's persistent image behind the Storage interface, in two slots (offsets 0
// and settings_image_size()) so that a save cut short by a reset never loses the stored one:
//   "MC" | version u16 | payload length u16 | sequence u32 | payload | CRC-32 of everything before it
// A save writes the slot not holding the newest valid image, with the next sequence number;
// a load takes the newest valid image.
// The payload is written field by field, little-endian, so an image does not depend on the
// compiler's struct layout (an AVR and a PC read the same bytes). A blank, corrupt, foreign
// or invalid image is never applied: the caller falls back to the defaults and says so.
#pragma once

#include <stddef.h>
#include <stdint.h>

#include "config.h"
#include "hal.h"

namespace miura {

enum class SettingsLoad : uint8_t { ok, blank, corrupt, version, invalid, io };

// Bytes one slot's image occupies; the storage needs two of them from offset 0.
size_t settings_image_size();

// False when the storage is too small or a write fails.
bool settings_save(Storage& st, const Config& c);

// *out is written only when the result is ok.
SettingsLoad settings_load(Storage& st, Config* out);

// CRC-32 (IEEE 802.3, reflected, init and final xor 0xFFFFFFFF); crc is the running value,
// start with 0.
uint32_t settings_crc32(uint32_t crc, const uint8_t* p, size_t n);

}  // namespace miura
