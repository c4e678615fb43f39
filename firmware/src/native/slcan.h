// An slcan (Lawicel ASCII) adapter in front of the simulated controller's CAN port, so that
// any slcan client (python-can's `slcan` interface on a pty or socket://) reaches it as it
// would reach a board through a USB-CAN adapter. Commands end with '\r'; the adapter answers
// '\r' (ok) or '\a' (error), 'z\r' after a transmitted frame, and sends received frames as
// "tIIILDD..\r" (standard) or "TIIIIIIIILDD..\r" (extended).
#pragma once

#include <stddef.h>
#include <stdint.h>

#include "hal.h"

namespace simhw {

class Slcan {
public:
    // Takes bytes from the host. For every complete command, a frame the host transmits is
    // stored in *frame (returns true once per such frame through `take_frame`), and the
    // adapter's answer is appended to the reply buffer.
    void feed(const uint8_t* p, size_t n);
    bool take_frame(miura::CanFrame* f);
    // The adapter's answers and the frames it received from the bus, as ASCII.
    size_t take_output(uint8_t* buf, size_t cap);
    // A frame from the bus (the controller's) to pass up to the host.
    void frame_to_host(const miura::CanFrame& f);

private:
    void command(const char* line, size_t n);
    void out(const char* s, size_t n);

    char line_[40];
    size_t len_ = 0;
    bool overflow_ = false;
    bool open_ = false;
    miura::CanFrame frames_[16];
    size_t fhead_ = 0, fcount_ = 0;
    uint8_t out_[2048];
    size_t out_len_ = 0;
};

}  // namespace simhw
