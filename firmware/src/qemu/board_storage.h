// The emulated board's settings memory, kept in a host file across runs (the board file): the
// whole image is read at start-up and written back whole on every change, through semihosting.
// The file's name is given by the host at __host_input + kPathOffset (NUL-terminated, at most
// kPathMax bytes); none given, the image lives in RAM only and each boot starts erased.
#pragma once

#include <stddef.h>
#include <stdint.h>

#include "hal.h"
#include "semihost.h"

namespace qemu {

template <size_t N>
class BoardFileStorage final : public miura::Storage {
public:
    static constexpr size_t kPathOffset = 0x100;
    static constexpr size_t kPathMax = 255;

    // path: the host input block's name, or nullptr. Returns false when the file exists but
    // cannot be read whole (the image then starts erased).
    bool begin(const char* path) {
        for (size_t i = 0; i < N; ++i) image_[i] = 0xFF;
        path_len_ = 0;
        if (path == nullptr) return true;
        while (path_len_ < kPathMax && path[path_len_] != '\0') ++path_len_;
        if (path_len_ == 0 || path_len_ == kPathMax) {
            path_len_ = 0;
            return path[0] == '\0';
        }
        path_ = path;
        const int32_t h = open(kOpenReadBinary);
        if (h < 0) return true;  // no file yet: an erased board
        static volatile uint32_t p[3];
        p[0] = static_cast<uint32_t>(h);
        p[1] = reinterpret_cast<uint32_t>(image_);
        p[2] = N;
        const int32_t left = semihost_call(kSysRead, p);
        close(h);
        if (left == 0) return true;
        for (size_t i = 0; i < N; ++i) image_[i] = 0xFF;
        return false;
    }

    size_t size() override { return N; }

    bool read(size_t off, uint8_t* buf, size_t len) override {
        if (off > N || len > N - off) return false;
        for (size_t i = 0; i < len; ++i) buf[i] = image_[off + i];
        return true;
    }

    bool write(size_t off, const uint8_t* buf, size_t len) override {
        if (off > N || len > N - off) return false;
        for (size_t i = 0; i < len; ++i) image_[off + i] = buf[i];
        if (path_len_ == 0) return true;
        const int32_t h = open(kOpenWriteBinary);
        if (h < 0) return false;
        static volatile uint32_t p[3];
        p[0] = static_cast<uint32_t>(h);
        p[1] = reinterpret_cast<uint32_t>(image_);
        p[2] = N;
        const int32_t left = semihost_call(kSysWrite, p);
        close(h);
        return left == 0;
    }

private:
    int32_t open(uint32_t mode) {
        static volatile uint32_t p[3];
        p[0] = reinterpret_cast<uint32_t>(path_);
        p[1] = mode;
        p[2] = static_cast<uint32_t>(path_len_);
        return semihost_call(kSysOpen, p);
    }
    static void close(int32_t h) {
        static volatile uint32_t p[1];
        p[0] = static_cast<uint32_t>(h);
        semihost_call(kSysClose, p);
    }

    uint8_t image_[N];
    const char* path_ = nullptr;
    size_t path_len_ = 0;
};

}  // namespace qemu
