// libFuzzer target for the CAN mapping: each input is a run of frames (1 byte id-low, 1 byte
// id-high & length, up to 8 data bytes) handed to can_handle_frame on a whole controller.
// Checks: a reply only for requests to our node or broadcast; reply frames carry the reply id,
// indices 0..n-1 with the last-frame bit exactly on the last, at least a status byte; a known
// status code; and a refused request changes neither the configuration nor a target.
#include <stdint.h>
#include <stdio.h>
#include <stdlib.h>

#include <string>

#include "../test/support/proto_rig.h"
#include "can/can_map.h"

namespace {

[[noreturn]] void fail(const char* what, const miura::CanFrame& f) {
    fprintf(stderr, "INVARIANT: %s (request id 0x%03x len %u)\n", what, static_cast<unsigned>(f.id), f.len);
    abort();
}

}  // namespace

extern "C" int LLVMFuzzerTestOneInput(const uint8_t* data, size_t size) {
    if (size > 1024) return 0;
    testrig::ProtoRig rig("gripper");
    if (!rig.began) abort();
    const uint8_t node = 1;
    size_t i = 0;
    while (i + 2 <= size) {
        miura::CanFrame f{};
        f.id = static_cast<uint32_t>(data[i] | ((data[i + 1] & 0x07) << 8));
        f.len = static_cast<uint8_t>((data[i + 1] >> 3) % 9);
        i += 2;
        for (uint8_t k = 0; k < f.len && i < size; ++k) f.data[k] = data[i++];
        const std::string before = rig.snapshot();
        miura::CanFrame out[miura::CAN_MAX_FRAMES];
        const size_t n = miura::can_handle_frame(rig.proto, node, f, out, miura::CAN_MAX_FRAMES, rig.clock.now_ms());
        const uint32_t to = f.id & 15, type = f.id >> 4;
        const bool request = (to == node || to == 0) && type >= 1 && type < PROTO_CAN_EVENT_BASE - PROTO_CAN_REPLY_BASE;
        if (!request) {
            if (n != 0) fail("answered a frame that is no request for us", f);
            continue;
        }
        if (n == 0) fail("a request without a reply", f);
        for (size_t k = 0; k < n; ++k) {
            if (out[k].id != (((type + PROTO_CAN_REPLY_BASE) << 4) | node)) fail("reply id", f);
            if (out[k].len < 1 || out[k].len > 8) fail("reply length", f);
            if ((out[k].data[0] & 0x7F) != k || ((out[k].data[0] & 0x80) != 0) != (k + 1 == n)) fail("frame header", f);
        }
        if (out[0].len < 2) fail("no status byte", f);
        const uint8_t status = out[0].data[1];
        if (status > PROTO_ERR_MAX) fail("unknown status code", f);
        if (status != 0 && rig.snapshot() != before) fail("a refused request changed state", f);
        rig.run_ms(1);
    }
    return 0;
}
