#include "settings.h"

#include <stddef.h>
#include <string.h>

#include "miura_rom.h"

namespace miura {

namespace {

constexpr uint8_t kMagic0 = 'M';
constexpr uint8_t kMagic1 = 'C';
constexpr size_t kHeader = 10;  // magic, version, length, sequence number
constexpr size_t kCrc = 4;
// Design 8*4, kind..nservo 3, servos 6*16, pulley..beta_rest 13, bus..retries 9,
// loop..telemetry 28, gap..follow 8: see put_config.
constexpr size_t kPayload = 32 + 3 + MIURA_MAX_SERVO * 16 + 13 + 9 + 28 + 8;
constexpr size_t kImage = kHeader + kPayload + kCrc;
constexpr size_t kSlots = 2;

struct Writer {
    uint8_t* p;
    size_t n;
    void u8(uint8_t v) { p[n++] = v; }
    void u16(uint16_t v) {
        u8(static_cast<uint8_t>(v));
        u8(static_cast<uint8_t>(v >> 8));
    }
    void u32(uint32_t v) {
        u16(static_cast<uint16_t>(v));
        u16(static_cast<uint16_t>(v >> 16));
    }
    void i32(int32_t v) { u32(static_cast<uint32_t>(v)); }
};

struct Reader {
    const uint8_t* p;
    size_t n;
    uint8_t u8() { return p[n++]; }
    uint16_t u16() {
        const uint16_t lo = u8();
        return static_cast<uint16_t>(lo | (static_cast<unsigned>(u8()) << 8));
    }
    uint32_t u32() {
        const uint32_t lo = u16();
        return lo | (static_cast<uint32_t>(u16()) << 16);
    }
    int32_t i32() { return static_cast<int32_t>(u32()); }
};

// The image's fields in order, each as wide there as in the struct (little-endian): a table
// that one loop writes and one reads, instead of a call per field twice over (about 1.6 KB of
// code on AVR). bus_echo, the one bool, is marked so that reading it gives exactly 0 or 1.
struct Field {
    uint8_t off;
    uint8_t size;  // 1, 2 or 4; kBool: a bool in one byte
};
constexpr uint8_t kBool = 0;
#define MIURA_FIELD(T, m) {static_cast<uint8_t>(offsetof(T, m)), static_cast<uint8_t>(sizeof(static_cast<T*>(nullptr)->m))}
static_assert(sizeof(Config) < 256, "Field offsets are one byte");
constexpr Field kHead[] MIURA_ROM = {
    MIURA_FIELD(Config, design.n), MIURA_FIELD(Config, design.m), MIURA_FIELD(Config, design.a0),
    MIURA_FIELD(Config, design.b0), MIURA_FIELD(Config, design.a1), MIURA_FIELD(Config, design.b1),
    MIURA_FIELD(Config, design.beta_min), MIURA_FIELD(Config, design.beta_max), MIURA_FIELD(Config, kind),
    MIURA_FIELD(Config, nseg), MIURA_FIELD(Config, nservo)};
constexpr Field kServo[] MIURA_ROM = {
    MIURA_FIELD(ServoConfig, id), MIURA_FIELD(ServoConfig, seg), MIURA_FIELD(ServoConfig, side),
    MIURA_FIELD(ServoConfig, sign), MIURA_FIELD(ServoConfig, q0), MIURA_FIELD(ServoConfig, q_min),
    MIURA_FIELD(ServoConfig, q_max)};
constexpr Field kTail[] MIURA_ROM = {
    MIURA_FIELD(Config, pulley_r), MIURA_FIELD(Config, base_radius), MIURA_FIELD(Config, routing),
    MIURA_FIELD(Config, beta_rest), MIURA_FIELD(Config, bus), MIURA_FIELD(Config, bus_baud),
    {static_cast<uint8_t>(offsetof(Config, bus_echo)), kBool}, MIURA_FIELD(Config, reply_timeout_us),
    MIURA_FIELD(Config, retries), MIURA_FIELD(Config, loop_hz), MIURA_FIELD(Config, vel_max),
    MIURA_FIELD(Config, acc_max), MIURA_FIELD(Config, contact_err), MIURA_FIELD(Config, contact_load),
    MIURA_FIELD(Config, preload), MIURA_FIELD(Config, stall_ms), MIURA_FIELD(Config, grasp_ms),
    MIURA_FIELD(Config, watchdog_ms), MIURA_FIELD(Config, telemetry_ms), MIURA_FIELD(Config, bus_gap_us),
    MIURA_FIELD(Config, follow_err), MIURA_FIELD(Config, follow_ms)};
#undef MIURA_FIELD

// Writes (put) or reads (!put) the fields of table f[0..n) of the struct at base.
void fields(uint8_t* img, size_t* pos, uint8_t* base, const Field* f, size_t n, bool put) {
    for (size_t k = 0; k < n; ++k) {
        const Field d = rom_get(f[k]);
        uint8_t* at = base + d.off;
        const size_t w = d.size == kBool ? 1 : d.size;
        uint32_t v = 0;
        if (put) {
            if (w == 1) v = *at;
            if (w == 2) {
                uint16_t x;
                memcpy(&x, at, 2);
                v = x;
            }
            if (w == 4) memcpy(&v, at, 4);
            for (size_t i = 0; i < w; ++i) img[(*pos)++] = static_cast<uint8_t>(v >> (8 * i));
            continue;
        }
        for (size_t i = 0; i < w; ++i) v |= static_cast<uint32_t>(img[(*pos)++]) << (8 * i);
        if (d.size == kBool) {
            const bool b = v != 0;
            memcpy(at, &b, 1);
        }
        if (d.size == 1) *at = static_cast<uint8_t>(v);
        if (w == 2) {
            const uint16_t x = static_cast<uint16_t>(v);
            memcpy(at, &x, 2);
        }
        if (w == 4) memcpy(at, &v, 4);
    }
}

// The configuration's part of the image at img[*pos...], written (put) or read.
void config_fields(uint8_t* img, size_t* pos, Config* c, bool put) {
    uint8_t* base = reinterpret_cast<uint8_t*>(c);
    fields(img, pos, base, kHead, sizeof kHead / sizeof kHead[0], put);
    for (ServoConfig& s : c->servo)
        fields(img, pos, reinterpret_cast<uint8_t*>(&s), kServo, sizeof kServo / sizeof kServo[0], put);
    fields(img, pos, base, kTail, sizeof kTail / sizeof kTail[0], put);
}

void put_config(Writer& w, const Config& c) { config_fields(w.p, &w.n, const_cast<Config*>(&c), true); }

void get_config(Reader& r, Config* c) { config_fields(const_cast<uint8_t*>(r.p), &r.n, c, false); }

}  // namespace

uint32_t settings_crc32(uint32_t crc, const uint8_t* p, size_t n) {
    crc = ~crc;
    for (size_t i = 0; i < n; ++i) {
        crc ^= p[i];
        for (int b = 0; b < 8; ++b) crc = (crc >> 1) ^ (0xEDB88320u & (0u - (crc & 1u)));
    }
    return ~crc;
}

size_t settings_image_size() { return kImage; }

namespace {

// One slot's image: its result and, when ok, its configuration and sequence number.
SettingsLoad load_slot(Storage& st, size_t slot, Config* out, uint32_t* seq) {
    uint8_t img[kImage];
    if (!st.read(slot * kImage, img, kImage)) return SettingsLoad::io;
    bool blank = true;
    for (size_t i = 0; i < kImage && blank; ++i) blank = (img[i] == 0xFF || img[i] == 0x00);
    if (blank) return SettingsLoad::blank;
    Reader r{img, 0};
    if (r.u8() != kMagic0 || r.u8() != kMagic1) return SettingsLoad::corrupt;
    const uint16_t version = r.u16();
    const uint16_t len = r.u16();
    // Another version may have another length: it is foreign, not corrupt.
    if (version != MIURA_CONFIG_VERSION) return SettingsLoad::version;
    const uint32_t crc = settings_crc32(0, img, kHeader + kPayload);
    Reader rc{img, kHeader + kPayload};
    if (len != kPayload || crc != rc.u32()) return SettingsLoad::corrupt;
    *seq = r.u32();
    get_config(r, out);
    if (!config_validate(*out, nullptr, 0)) return SettingsLoad::invalid;
    return SettingsLoad::ok;
}

// Sequence a is newer than b (serial-number arithmetic: correct across the wrap).
bool newer(uint32_t a, uint32_t b) { return static_cast<int32_t>(a - b) > 0; }

// The slot holding the newest valid image (kSlots when none), and each slot's result.
__attribute__((noinline)) size_t newest_slot(Storage& st, uint32_t* seq, SettingsLoad* res) {
    size_t best = kSlots;
    for (size_t k = 0; k < kSlots; ++k) {
        Config c{};
        uint32_t q = 0;
        res[k] = load_slot(st, k, &c, &q);
        if (res[k] != SettingsLoad::ok || (best != kSlots && !newer(q, *seq))) continue;
        best = k;
        *seq = q;
    }
    return best;
}

}  // namespace

namespace {

// Writes and reads back one slot. Not inlined into settings_save: its image buffer and the
// slot scan's never share the stack (the AVR's deepest frame is a config_save request).
__attribute__((noinline)) bool write_slot(Storage& st, size_t slot, uint32_t seq, const Config& c) {
    uint8_t img[kImage];
    Writer w{img, 0};
    w.u8(kMagic0);
    w.u8(kMagic1);
    w.u16(MIURA_CONFIG_VERSION);
    w.u16(static_cast<uint16_t>(kPayload));
    w.u32(seq);
    put_config(w, c);
    if (w.n != kHeader + kPayload) return false;
    w.u32(settings_crc32(0, img, kHeader + kPayload));
    if (!st.write(slot * kImage, img, kImage)) return false;
    // Read back: EEPROM and flash fail silently more often than they report it.
    uint8_t back[16];
    for (size_t off = 0; off < kImage; off += sizeof back) {
        const size_t n = kImage - off < sizeof back ? kImage - off : sizeof back;
        if (!st.read(slot * kImage + off, back, n)) return false;
        for (size_t i = 0; i < n; ++i)
            if (back[i] != img[off + i]) return false;
    }
    return true;
}

}  // namespace

// The image goes to the slot that does not hold the newest valid one, with the next sequence
// number: a save cut short by a reset spoils only that slot, and the previous image still wins.
bool settings_save(Storage& st, const Config& c) {
    if (st.size() < kSlots * kImage) return false;
    uint32_t seq = 0;
    SettingsLoad res[kSlots];
    const size_t cur = newest_slot(st, &seq, res);
    if (cur == kSlots) return write_slot(st, 0, 1u, c);
    return write_slot(st, (cur + 1) % kSlots, seq + 1u, c);
}

// The newest valid slot wins. With none valid, the first slot's verdict that is not blank says
// why (io, corrupt, foreign version, invalid).
SettingsLoad settings_load(Storage& st, Config* out) {
    if (st.size() < kSlots * kImage) return SettingsLoad::io;
    uint32_t seq = 0;
    SettingsLoad res[kSlots];
    const size_t best = newest_slot(st, &seq, res);
    if (best != kSlots) {
        // Read again into a copy: one Config on the stack at a time (the AVR's RAM is short).
        Config c{};
        const SettingsLoad r = load_slot(st, best, &c, &seq);
        if (r == SettingsLoad::ok) *out = c;
        return r;
    }
    for (const SettingsLoad r : res)
        if (r != SettingsLoad::blank) return r;
    return SettingsLoad::blank;
}

}  // namespace miura
