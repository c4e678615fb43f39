#include "proto_line.h"

namespace miura {

void proto_line_reset(ProtoLine& l) {
    l.len = 0;
    l.discarding = false;
    l.handed_out = false;
}

ProtoLineEvent proto_line_put(ProtoLine& l, uint8_t c) {
    if (l.handed_out) {
        l.len = 0;
        l.handed_out = false;
    }
    if (c == '\n') {
        if (l.discarding) {
            proto_line_reset(l);
            return ProtoLineEvent::too_long;
        }
        if (l.len > 0 && l.buf[l.len - 1] == '\r') --l.len;
        l.handed_out = true;
        return ProtoLineEvent::line;
    }
    if (l.discarding) return ProtoLineEvent::none;
    // max_line counts the newline (and a '\r' before it), so PROTO_MAX_LINE - 1 bytes fit.
    if (l.len >= sizeof l.buf - 1) {
        l.discarding = true;
        l.len = 0;
        return ProtoLineEvent::none;
    }
    l.buf[l.len++] = static_cast<char>(c);
    return ProtoLineEvent::none;
}

}  // namespace miura
