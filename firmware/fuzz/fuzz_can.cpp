// libFuzzer target for the CAN mapping (the deep one): each input is a run of frames
// (can_checks.h) handed to can_handle_frame on a whole controller on simulated servos. Beside
// the reply checks: a refused request changes neither the configuration nor a target.
#include <stdint.h>
#include <stdlib.h>

#include <string>

#include "../test/support/proto_rig.h"
#include "can_checks.h"

extern "C" int LLVMFuzzerTestOneInput(const uint8_t* data, size_t size) {
    if (size > 1024) return 0;
    testrig::ProtoRig rig("gripper");
    if (!rig.began) abort();
    const uint8_t node = 1;
    fuzzcheck::for_frames(data, size, [&](const miura::CanFrame& f) {
        const std::string before = rig.snapshot();
        miura::CanFrame out[miura::CAN_MAX_FRAMES];
        const size_t n = miura::can_handle_frame(rig.proto, node, f, out, miura::CAN_MAX_FRAMES, rig.clock.now_ms());
        const int status = fuzzcheck::check_can_reply(f, node, out, n);
        if (status < 0) return;
        if (status != 0 && rig.snapshot() != before) fuzzcheck::fail_frame("a refused request changed state", f);
        rig.run_ms(1);
    });
    return 0;
}
