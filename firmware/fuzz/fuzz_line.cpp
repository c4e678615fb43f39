// libFuzzer target (the deep one): arbitrary bytes through the line assembler and the
// dispatcher of a whole controller on simulated servos, a fresh one per input (about 700
// inputs/s). Beside the reply checks of line_checks.h: a refused request changes nothing
// (configuration and segment targets are unchanged), and time runs between lines, so
// motions, grasps and faults started by earlier lines are in progress for later ones.
#include <stdint.h>
#include <stdlib.h>

#include <string>

#include "../test/support/proto_rig.h"
#include "line_checks.h"

extern "C" int LLVMFuzzerTestOneInput(const uint8_t* data, size_t size) {
    if (size > 4096) return 0;  // bounded work per input
    // A fresh controller per input keeps findings reproducible from their input alone.
    testrig::ProtoRig rig("gripper");
    if (!rig.began) abort();
    fuzzcheck::Lines out;
    miura::ProtoStream stream;
    miura::proto_stream_init(stream, rig.proto, out);
    std::string before = rig.snapshot();
    fuzzcheck::feed_lines(stream, out, data, size, [&] { return rig.clock.now_ms(); },
                          [&](const std::string& line, const std::string& reply) {
                              if (reply.find("\"ok\":false") != std::string::npos && rig.snapshot() != before)
                                  fuzzcheck::fail("a refused request changed the configuration or a target", line, reply);
                              rig.run_ms(2);
                              before = rig.snapshot();
                          });
    return 0;
}
