// libFuzzer target (the fast one) for the CAN mapping: frames (can_checks.h) through
// can_handle_frame against a controller stub (controller_stub.h), no servo simulation. Input:
// one header byte (bit 0: continuum rig, else gripper; bits 1..4: the length of the stub's
// answer script that follows), the script, then the frames. Beside the reply checks: what the
// controller accepted is never answered as refused, and what it refused never as ok.
// Dictionary: can.dict (tools/gen_protocol.py).
#include <stdint.h>

#include "can_checks.h"
#include "controller_stub.h"

extern "C" int LLVMFuzzerTestOneInput(const uint8_t* data, size_t size) {
    if (size < 1 || size > 1024) return 0;
    static miura::Controller ctl;
    const size_t nscript = ((data[0] >> 1) & 15) < size - 1 ? ((data[0] >> 1) & 15) : size - 1;
    stubctl::reset(ctl, (data[0] & 1) ? miura::RigKind::continuum : miura::RigKind::gripper, data + 1, nscript);
    miura::Proto proto;
    miura::proto_init(proto, ctl, "fuzz-fw", "fuzz");
    const uint8_t node = 1;
    uint32_t now_ms = 1000;
    fuzzcheck::for_frames(data + 1 + nscript, size - 1 - nscript, [&](const miura::CanFrame& f) {
        const stubctl::Counts before = stubctl::counts();
        miura::CanFrame out[miura::CAN_MAX_FRAMES];
        const size_t n = miura::can_handle_frame(proto, node, f, out, miura::CAN_MAX_FRAMES, now_ms);
        const int status = fuzzcheck::check_can_reply(f, node, out, n);
        if (status < 0) return;
        const stubctl::Counts after = stubctl::counts();
        if (status != 0 && after.accepted != before.accepted)
            fuzzcheck::fail_frame("the controller accepted a change the reply calls refused", f);
        if (status == 0 && after.refused != before.refused) fuzzcheck::fail_frame("the controller refused, the reply says ok", f);
        now_ms += 1;
    });
    return 0;
}
