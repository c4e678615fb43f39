// Constant tables in program memory. On AVR (Harvard: flash and RAM are separate address
// spaces) a plain `const` table is copied into RAM at start-up, and the protocol's tables alone
// would take more than half of a Mega 2560's 8 KB; MIURA_ROM places them in flash instead, where
// they can only be read through the accessors below (LPM). Everywhere else MIURA_ROM is empty and
// the accessors are plain reads, so the same code runs unchanged.
//
// A string in such a table is a RomStr, never a bare const char*: the distinct type makes the
// compiler (also on the host, where both would work) refuse to hand a flash address to code
// that reads RAM.
#ifndef MIURA_ROM_H
#define MIURA_ROM_H

#include <stddef.h>
#include <stdint.h>
#include <string.h>

#if defined(__AVR__)
#include <avr/pgmspace.h>
#define MIURA_ROM PROGMEM
#else
#define MIURA_ROM
#endif

namespace miura {

// A NUL-terminated string in MIURA_ROM memory.
struct RomStr {
    const char* p;
};

// A string literal as a RomStr, inside a function (PSTR's idea on AVR: a literal there would
// otherwise be copied into RAM at start-up, like every table). Not PSTR itself: avr-g++ 5.4
// leaves PSTR's static undefined at link time when it sits inside a braced initializer.
//
// On AVR each literal gets its own section (so that --gc-sections still drops the unused ones)
// of the mergeable-strings kind: the flags after the name, the rest of the directive GCC writes
// turned into a comment (';' on AVR). The linker then keeps one copy of each text however many
// functions name it, and a string that ends another shares its tail.
#if defined(__AVR__)
#define MIURA_STR_SECTION2(n) ".progmem.miura_str." #n ",\"aMS\",@progbits,1 ;"
#define MIURA_STR_SECTION(n) MIURA_STR_SECTION2(n)
#define MIURA_STR(s)                                          \
    (__extension__({                                          \
        static const char miura_str_[] __attribute__((        \
            section(MIURA_STR_SECTION(__COUNTER__)))) = (s);  \
        ::miura::RomStr r_ = {&miura_str_[0]};                \
        r_;                                                   \
    }))
#else
#define MIURA_STR(s) (::miura::RomStr{s})
#endif

// One named string of a generated table's string pool (file scope). On AVR a flash array, merged
// like MIURA_STR's literals; elsewhere a pointer to a plain literal, which the linker merges with
// every equal literal (and suffix) in the image, such as the field names handlers write through
// MIURA_STR.
#if defined(__AVR__)
#define MIURA_ROM_NAME(id, text) \
    static const char id[] __attribute__((section(MIURA_STR_SECTION(__COUNTER__)))) = text
#else
#define MIURA_ROM_NAME(id, text) static constexpr const char* id = text
#endif

// A copy of one object (table entry, pointer, number) stored with MIURA_ROM.
template <class T>
inline T rom_get(const T& src) {
#if defined(__AVR__)
    T v;
    memcpy_P(&v, &src, sizeof v);
    return v;
#else
    return src;
#endif
}

// Byte i of a MIURA_ROM string.
inline char rom_char(RomStr s, size_t i) {
#if defined(__AVR__)
    return static_cast<char>(pgm_read_byte(s.p + i));
#else
    return s.p[i];
#endif
}

// Copies s into dst[0..cap) NUL-terminated, truncating; returns the length copied.
inline size_t rom_copy(char* dst, size_t cap, RomStr s) {
    if (cap == 0) return 0;
    size_t n = 0;
    for (char c; n + 1 < cap && (c = rom_char(s, n)) != '\0'; ++n) dst[n] = c;
    dst[n] = '\0';
    return n;
}

// True when s equals ram[0..n) exactly.
inline bool rom_eq(RomStr s, const char* ram, size_t n) {
    for (size_t i = 0; i < n; ++i)
        if (rom_char(s, i) != ram[i] || ram[i] == '\0') return false;
    return rom_char(s, n) == '\0';
}

// Longest name in the generated tables, with its NUL: room for a RAM copy of one.
constexpr size_t ROM_NAME_MAX = 32;

}  // namespace miura

#endif
