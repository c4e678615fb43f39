#include "slcan.h"

#include <string.h>

namespace simhw {

namespace {

int hex(char c) {
    if (c >= '0' && c <= '9') return c - '0';
    if (c >= 'A' && c <= 'F') return c - 'A' + 10;
    if (c >= 'a' && c <= 'f') return c - 'a' + 10;
    return -1;
}

// Parses n hex digits; -1 on a bad digit.
int64_t hexn(const char* p, size_t n) {
    int64_t v = 0;
    for (size_t i = 0; i < n; ++i) {
        const int d = hex(p[i]);
        if (d < 0) return -1;
        v = v * 16 + d;
    }
    return v;
}

const char kHex[] = "0123456789ABCDEF";

}  // namespace

void Slcan::out(const char* s, size_t n) {
    // A host that reads nothing for long loses the oldest answers, not the newest.
    if (n > sizeof out_) return;
    if (out_len_ + n > sizeof out_) out_len_ = 0;
    memcpy(out_ + out_len_, s, n);
    out_len_ += n;
}

void Slcan::feed(const uint8_t* p, size_t n) {
    for (size_t i = 0; i < n; ++i) {
        const char c = static_cast<char>(p[i]);
        if (c == '\r' || c == '\n') {
            if (overflow_) out("\a", 1);
            else if (len_ > 0) command(line_, len_);
            len_ = 0;
            overflow_ = false;
        } else if (len_ < sizeof line_) {
            line_[len_++] = c;
        } else {
            overflow_ = true;
        }
    }
}

void Slcan::command(const char* l, size_t n) {
    switch (l[0]) {
        case 'O':
        case 'L':
            open_ = true;
            out("\r", 1);
            return;
        case 'C':
            open_ = false;
            out("\r", 1);
            return;
        case 'S':
        case 's':
        case 'Z':
        case 'M':
        case 'm':
        case 'X':
        case 'W':
        case 'Q':
            out("\r", 1);  // bit rates, filters, time stamps: nothing to set on a simulated bus
            return;
        case 'V':
            out("V1013\r", 6);
            return;
        case 'v':
            out("vSIL\r", 5);
            return;
        case 'N':
            out("NSIL1\r", 6);
            return;
        case 'F':
            out("F00\r", 4);
            return;
        case 't':
        case 'T': {
            const bool ext = l[0] == 'T';
            const size_t idn = ext ? 8 : 3;
            if (!open_ || n < 1 + idn + 1) break;
            const int64_t id = hexn(l + 1, idn);
            const int dlc = hex(l[1 + idn]);
            if (id < 0 || dlc < 0 || dlc > 8 || n != 1 + idn + 1 + 2 * static_cast<size_t>(dlc)) break;
            miura::CanFrame f{};
            f.id = static_cast<uint32_t>(id) | (ext ? miura::CAN_ID_EXTENDED : 0u);
            f.len = static_cast<uint8_t>(dlc);
            for (int i = 0; i < dlc; ++i) {
                const int64_t b = hexn(l + 2 + idn + 2 * i, 2);
                if (b < 0) {
                    out("\a", 1);
                    return;
                }
                f.data[i] = static_cast<uint8_t>(b);
            }
            if (fcount_ == sizeof frames_ / sizeof frames_[0]) break;  // adapter buffer full
            frames_[(fhead_ + fcount_) % (sizeof frames_ / sizeof frames_[0])] = f;
            ++fcount_;
            out(ext ? "Z\r" : "z\r", 2);
            return;
        }
        default:
            break;
    }
    out("\a", 1);
}

bool Slcan::take_frame(miura::CanFrame* f) {
    if (fcount_ == 0) return false;
    *f = frames_[fhead_];
    fhead_ = (fhead_ + 1) % (sizeof frames_ / sizeof frames_[0]);
    --fcount_;
    return true;
}

void Slcan::frame_to_host(const miura::CanFrame& f) {
    if (!open_) return;  // a closed adapter passes nothing up
    char s[32];
    size_t k = 0;
    const bool ext = (f.id & miura::CAN_ID_EXTENDED) != 0;
    const uint32_t id = f.id & ~miura::CAN_ID_EXTENDED;
    s[k++] = ext ? 'T' : 't';
    for (int sh = ext ? 28 : 8; sh >= 0; sh -= 4) s[k++] = kHex[(id >> sh) & 0xF];
    const uint8_t len = f.len > 8 ? 8 : f.len;
    s[k++] = kHex[len];
    for (uint8_t i = 0; i < len; ++i) {
        s[k++] = kHex[f.data[i] >> 4];
        s[k++] = kHex[f.data[i] & 0xF];
    }
    s[k++] = '\r';
    out(s, k);
}

size_t Slcan::take_output(uint8_t* buf, size_t cap) {
    const size_t n = out_len_ < cap ? out_len_ : cap;
    memcpy(buf, out_, n);
    memmove(out_, out_ + n, out_len_ - n);
    out_len_ -= n;
    return n;
}

}  // namespace simhw
