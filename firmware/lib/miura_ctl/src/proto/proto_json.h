// The one module that sees jsmn: tokenises a request line into a fixed token array and checks
// what jsmn leaves unchecked (separators, trailing commas, primitives, control characters), so
// that every other module may assume one well-formed JSON object.
#pragma once

#include <stddef.h>
#include <stdint.h>

#include "proto_board.h"
#include "proto_gen.h"

namespace miura {

enum class ProtoJsonType : uint8_t { object, array, string, primitive };

struct ProtoTok {
    ProtoJsonType type;
    int16_t start;   // strings: after the opening quote
    int16_t end;     // strings: at the closing quote
    int16_t size;    // objects: key count; arrays: element count; keys: 1
    int16_t parent;  // -1 for the root
};

enum class ProtoJsonStatus : uint8_t { ok, malformed, too_many_tokens };

// The parse's working memory per token, in one place so that no second token array sits on the
// stack beneath it (on an AVR the parse is the deepest call chain): room for jsmn's own token
// (five ints: type, start, end, size, parent; checked against jsmn in proto_json.cpp), which is
// converted in place into tok, and for tok plus the two int16 working arrays of the grammar check.
constexpr size_t PROTO_JSON_RAW_TOK = 5 * sizeof(int);
constexpr size_t PROTO_JSON_CHECK_TOK = sizeof(ProtoTok) + 2 * sizeof(int16_t);
constexpr size_t PROTO_JSON_WORK =
    MIURA_PROTO_TOKENS * (PROTO_JSON_RAW_TOK > PROTO_JSON_CHECK_TOK ? PROTO_JSON_RAW_TOK : PROTO_JSON_CHECK_TOK);

struct ProtoJson {
    const char* src;
    size_t len;
    int ntok;
    union {
        ProtoTok tok[MIURA_PROTO_TOKENS];
        alignas(int) unsigned char work[PROTO_JSON_WORK];  // proto_json_parse's only
    };
};

// Parses src[0..len) (len < 32768). ok only for exactly one JSON object with nothing but
// whitespace around it.
ProtoJsonStatus proto_json_parse(ProtoJson* j, const char* src, size_t len);

// Index of the first token after token i and everything nested in it.
int proto_json_skip(const ProtoJson& j, int i);

// True when token i (a string or primitive) is exactly lit. Strings compare raw bytes.
bool proto_json_eq(const ProtoJson& j, int i, const char* lit);
bool proto_json_eq(const ProtoJson& j, int i, RomStr lit);

// A primitive's kind.
bool proto_json_is_true(const ProtoJson& j, int i);
bool proto_json_is_false(const ProtoJson& j, int i);
bool proto_json_is_number(const ProtoJson& j, int i);

}  // namespace miura
