// Byte stream -> lines -> replies.
#include "proto.h"
#include "proto_write.h"

namespace miura {

void proto_stream_init(ProtoStream& s, Proto& p, ProtoSink& sink) {
    s.proto = &p;
    s.sink = &sink;
    s.overrun = false;
    proto_line_reset(s.line);
}

void proto_stream_overrun(ProtoStream& s) { s.overrun = true; }

namespace {

// An error reply with no id, apart from the feed loop: the writer (its message buffer included)
// in the feed's frame put the loop's own variables past avr-gcc's 63-byte reach.
MIURA_OWN_FRAME size_t refusal(ProtoStream& s, ProtoErr e, RomStr text) {
    ProtoJsonOut out(s.reply, sizeof s.reply);
    return out.error_line(-1, e, text);
}

}  // namespace

size_t proto_stream_feed(ProtoStream& s, const uint8_t* data, size_t len, uint32_t now_ms) {
    size_t replies = 0;
    for (size_t i = 0; i < len; ++i) {
        const ProtoLineEvent ev = proto_line_put(s.line, data[i]);
        size_t n = 0;
        if (ev != ProtoLineEvent::none && s.overrun) {
            s.overrun = false;
            n = refusal(s, ProtoErr::overrun, MIURA_STR("receive buffer overflowed; line discarded"));
        } else if (ev == ProtoLineEvent::too_long) {
            n = refusal(s, ProtoErr::line_too_long, MIURA_STR("line longer than max_line"));
        } else if (ev == ProtoLineEvent::line) {
            n = proto_handle_line(*s.proto, s.line.buf, s.line.len, s.reply, sizeof s.reply, now_ms);
        }
        if (n != 0) {
            s.sink->write(s.reply, n);
            ++replies;
            proto_line_reset(s.line);  // the reply overwrote it; it had ended anyway
        }
    }
    return replies;
}

}  // namespace miura
