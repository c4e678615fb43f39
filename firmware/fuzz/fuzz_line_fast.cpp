// libFuzzer target (the fast one): the line assembler, JSON parser, argument conversion,
// dispatcher and reply writer against a controller stub (controller_stub.h), no servo
// simulation behind. Input: one header byte (bit 0: continuum rig, else gripper; bits 1..4: the
// length of the stub's answer script that follows), the script, then the request bytes, of which
// the first two lines count. Beside the reply checks of line_checks.h: what the controller
// accepted is never answered as refused, and what it refused is never answered ok. Dictionary: line.dict (tools/gen_protocol.py).
#include <stdint.h>

#include <string>

#include "controller_stub.h"
#include "line_checks.h"

namespace {

bool says_ok(const std::string& reply) { return reply.find("\"ok\":true") != std::string::npos; }

constexpr size_t kLinesMax = 2;

}  // namespace

extern "C" int LLVMFuzzerTestOneInput(const uint8_t* data, size_t size) {
    if (size < 1 || size > 4096) return 0;
    static miura::Controller ctl;  // its state is reset per input: no servo loop to rebuild
    const size_t nscript = ((data[0] >> 1) & 15) < size - 1 ? ((data[0] >> 1) & 15) : size - 1;
    stubctl::reset(ctl, (data[0] & 1) ? miura::RigKind::continuum : miura::RigKind::gripper, data + 1, nscript);
    miura::Proto proto;
    miura::proto_init(proto, ctl, "fuzz-fw", "fuzz");
    fuzzcheck::Lines out;
    miura::ProtoStream stream;
    miura::proto_stream_init(stream, proto, out);
    uint32_t now_ms = 1000;
    stubctl::Counts before = stubctl::counts();
    // A request or two: behind the stub no state carries from line to line, so further lines
    // would only repeat the work of one (their cost, not new paths, is what they add).
    const uint8_t* req = data + 1 + nscript;
    size_t nreq = size - 1 - nscript;
    for (size_t i = 0, lines = 0; i < nreq; ++i)
        if (req[i] == '\n' && ++lines == kLinesMax) {
            nreq = i + 1;
            break;
        }
    fuzzcheck::feed_lines(stream, out, req, nreq, [&] { return now_ms; },
                          [&](const std::string& line, const std::string& reply) {
                              const stubctl::Counts now = stubctl::counts();
                              if (!says_ok(reply) && now.accepted != before.accepted)
                                  fuzzcheck::fail("the controller accepted a change the reply calls refused", line, reply);
                              if (says_ok(reply) && now.refused != before.refused)
                                  fuzzcheck::fail("the controller refused, the reply says ok", line, reply);
                              before = now;
                              now_ms += 2;
                          });
    return 0;
}
