// What the CAN fuzz targets share (fuzz_can: a whole controller; fuzz_can_fast: the mapping on
// a controller stub): how an input becomes frames (1 byte id-low, 1 byte id-high & length, up
// to 8 data bytes, repeated), and the checks of each answer: a reply only for requests to our
// node or broadcast; reply frames carry the reply id, indices 0..n-1 with the last-frame bit
// exactly on the last, at least a status byte; a known status code. Any violation aborts.
#pragma once

#include <stdint.h>
#include <stdio.h>
#include <stdlib.h>

#include "can/can_map.h"
#include "proto/proto.h"

namespace fuzzcheck {

[[noreturn]] inline void fail_frame(const char* what, const miura::CanFrame& f) {
    fprintf(stderr, "INVARIANT: %s (request id 0x%03x len %u)\n", what, static_cast<unsigned>(f.id), f.len);
    abort();
}

// Calls each(frame) for every frame of the input.
template <class Each>
void for_frames(const uint8_t* data, size_t size, Each each) {
    size_t i = 0;
    while (i + 2 <= size) {
        miura::CanFrame f{};
        f.id = static_cast<uint32_t>(data[i] | ((data[i + 1] & 0x07) << 8));
        f.len = static_cast<uint8_t>((data[i + 1] >> 3) % 9);
        i += 2;
        for (uint8_t k = 0; k < f.len && i < size; ++k) f.data[k] = data[i++];
        each(f);
    }
}

// Checks the n reply frames `out` to request f; returns the reply's status code, or -1 when f
// is no request for `node` (and so must have no reply).
inline int check_can_reply(const miura::CanFrame& f, uint8_t node, const miura::CanFrame* out, size_t n) {
    const uint32_t to = f.id & 15, type = f.id >> 4;
    const bool request = (to == node || to == 0) && type >= 1 && type < PROTO_CAN_EVENT_BASE - PROTO_CAN_REPLY_BASE;
    if (!request) {
        if (n != 0) fail_frame("answered a frame that is no request for us", f);
        return -1;
    }
    if (n == 0) fail_frame("a request without a reply", f);
    for (size_t k = 0; k < n; ++k) {
        if (out[k].id != (((type + PROTO_CAN_REPLY_BASE) << 4) | node)) fail_frame("reply id", f);
        if (out[k].len < 1 || out[k].len > 8) fail_frame("reply length", f);
        if ((out[k].data[0] & 0x7F) != k || ((out[k].data[0] & 0x80) != 0) != (k + 1 == n)) fail_frame("frame header", f);
    }
    if (out[0].len < 2) fail_frame("no status byte", f);
    const uint8_t status = out[0].data[1];
    if (status > PROTO_ERR_MAX) fail_frame("unknown status code", f);
    return status;
}

}  // namespace fuzzcheck
