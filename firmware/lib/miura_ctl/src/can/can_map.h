// The CAN 2.0 mapping of the command protocol (protocol/can.md): a request frame is decoded
// into the same validated arguments as a JSON line, runs the same handler, and its results
// are laid out by the generated tables (proto_gen.h) into one or more reply frames.
//   11-bit id = (type << 4) | node; request types 0x01..0x2F, reply = request + 0x40,
//   events 0x70..0x7F. Reply and event frames: byte 0 = frame index | 0x80 on the last one.
#pragma once

#include <stddef.h>
#include <stdint.h>

#include "controller.h"
#include "hal.h"
#include "proto/proto.h"

namespace miura {

// Longest reply or event body (status byte included): the status reply of a full rig.
constexpr size_t CAN_MAX_BODY = 192;
constexpr size_t CAN_MAX_FRAMES = (CAN_MAX_BODY + 6) / 7;

// Handles one received frame addressed to `node` (or broadcast to node 0). Writes the reply
// frames into out[0..max) and returns their count; 0 when the frame is not a request for us.
size_t can_handle_frame(Proto& p, uint8_t node, const CanFrame& req, CanFrame* out, size_t max, uint32_t now_ms);

// Event -> frames (same framing as replies); 0 when the event has no CAN form or does not fit.
size_t can_encode_event(uint8_t node, const Event& e, CanFrame* out, size_t max);

// A CAN port served by the dispatcher: receives requests, queues replies and events, and
// sends them as the port accepts them. One request is handled at a time: the next is only
// read once the previous reply has left, so a slow bus pushes back instead of dropping.
class CanLink final : public EventSink {
public:
    void begin(Proto& p, CanPort& port, uint8_t node);
    // Call every loop pass.
    void poll(uint32_t now_ms);
    // Controller events (telemetry, grasp phases, ...) as event frames; dropped, and counted in
    // dropped(), when they would take the room a reply needs: replies are never dropped.
    void emit(const Event& e) override;
    uint32_t dropped() const override { return dropped_; }
    // Replies that found no room (0 by construction; kept as evidence for the tests).
    uint32_t lost_replies() const { return lost_replies_; }

private:
    // Queues n frames if they fit with keep_free frames still free afterwards.
    bool push(const CanFrame* f, size_t n, size_t keep_free);

    Proto* proto_ = nullptr;
    CanPort* port_ = nullptr;
    uint8_t node_ = 1;
    CanFrame q_[2 * CAN_MAX_FRAMES];
    size_t head_ = 0, count_ = 0;
    uint32_t dropped_ = 0;
    uint32_t lost_replies_ = 0;
};

}  // namespace miura
