// miura_sil: the simulated controller in real time. The command link is a pseudo-terminal or a
// TCP port, the servo bus a TCP connection to the servo simulator (host: miura.sim), and the
// clock the wall clock. The first line on stdout is `port: <pyserial URL>`.
//
//   miura_sil [--rig gripper|continuum] [--bus zp|sts] [--link pty|tcp:PORT]
//             [--servo-bus HOST:PORT] [--storage FILE] [--can pty|tcp:PORT]
//
// With --can the controller's CAN port (node 1) is served through an slcan adapter on a
// second pty or TCP port, announced as the second stdout line `can: <pyserial URL>`.
//
// Without --servo-bus the bus is left unconnected (every servo query times out), which is
// only useful to test the command layer.
#include <errno.h>
#include <fcntl.h>
#include <poll.h>
#include <signal.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <time.h>
#include <unistd.h>

#include "main_io.h"
#include "sil_api.h"
#include "slcan.h"

namespace {

using namespace simio;

volatile sig_atomic_t g_stop = 0;
void on_signal(int) { g_stop = 1; }

uint64_t mono_us() {
    timespec ts;
    clock_gettime(CLOCK_MONOTONIC, &ts);
    return static_cast<uint64_t>(ts.tv_sec) * 1000000u + static_cast<uint64_t>(ts.tv_nsec) / 1000u;
}

int fail(const char* what) {
    fprintf(stderr, "miura_sil: %s: %s\n", what, strerror(errno));
    return 1;
}

struct Options {
    int rig = SIL_RIG_GRIPPER;
    int bus = SIL_BUS_ZP;
    EndpointSpec link{true, false, 0};
    EndpointSpec can;
    const char* servo_host = nullptr;
    int servo_port = 0;
    const char* storage = nullptr;
};

bool parse(int argc, char** argv, Options* o) {
    for (int i = 1; i < argc; ++i) {
        const char* a = argv[i];
        const char* v = i + 1 < argc ? argv[i + 1] : nullptr;
        if (v == nullptr) return false;
        ++i;
        if (!strcmp(a, "--rig")) {
            if (!strcmp(v, "gripper")) o->rig = SIL_RIG_GRIPPER;
            else if (!strcmp(v, "continuum")) o->rig = SIL_RIG_CONTINUUM;
            else return false;
        } else if (!strcmp(a, "--bus")) {
            if (!strcmp(v, "zp")) o->bus = SIL_BUS_ZP;
            else if (!strcmp(v, "sts")) o->bus = SIL_BUS_STS;
            else return false;
        } else if (!strcmp(a, "--link")) {
            if (!parse_endpoint(v, &o->link)) return false;
        } else if (!strcmp(a, "--can")) {
            if (!parse_endpoint(v, &o->can)) return false;
        } else if (!strcmp(a, "--servo-bus")) {
            static char host[64];
            const char* colon = strrchr(v, ':');
            if (colon == nullptr || static_cast<size_t>(colon - v) >= sizeof host) return false;
            memcpy(host, v, static_cast<size_t>(colon - v));
            host[colon - v] = '\0';
            o->servo_host = host;
            o->servo_port = atoi(colon + 1);
        } else if (!strcmp(a, "--storage")) {
            o->storage = v;
        } else {
            return false;
        }
    }
    return true;
}

uint8_t g_storage[4096];

// POSIX I/O rather than stdio here: no FILE buffers allocated on the way out either.
void save_storage(sil_t* s, const char* path) {
    if (path == nullptr) return;
    const int32_t n = sil_storage_save(s, g_storage, sizeof g_storage);
    const int fd = open(path, O_WRONLY | O_CREAT | O_TRUNC, 0644);
    if (fd < 0 || n < 0) return;
    put(fd, g_storage, static_cast<size_t>(n));
    close(fd);
}

void load_storage(sil_t* s, const char* path) {
    if (path == nullptr) return;
    const int fd = open(path, O_RDONLY);
    if (fd < 0) return;  // no image yet: an erased EEPROM
    const ssize_t n = read(fd, g_storage, sizeof g_storage);
    close(fd);
    if (n > 0) sil_storage_load(s, g_storage, static_cast<size_t>(n));
}

}  // namespace

int main(int argc, char** argv) {
    Options o;
    if (!parse(argc, argv, &o)) {
        fprintf(stderr,
                "usage: miura_sil [--rig gripper|continuum] [--bus zp|sts] [--link pty|tcp:PORT]\n"
                "                 [--servo-bus HOST:PORT] [--storage FILE] [--can pty|tcp:PORT]\n");
        return 2;
    }
    signal(SIGINT, on_signal);
    signal(SIGTERM, on_signal);
    signal(SIGPIPE, SIG_IGN);

    // 25 ms instead of a wire's 10: the servos answer from another process through TCP, and
    // on a loaded host that process is sometimes late by more than a servo ever is.
    sil_config cfg{o.rig, o.bus, 0, 0, 25000};
    sil_t* s = sil_create(&cfg);
    if (s == nullptr) {
        fprintf(stderr, "miura_sil: the controller refused its configuration\n");
        return 1;
    }
    load_storage(s, o.storage);

    Endpoint link, canlink;
    if (!link.open(o.link)) return fail("command link");
    if (o.can.on && !canlink.open(o.can)) return fail("can link");
    int bus = -1;
    if (o.servo_host != nullptr) {
        bus = connect_tcp(o.servo_host, o.servo_port);
        if (bus < 0) return fail("servo bus");
    }
    printf("port: %s\n", link.url);
    if (o.can.on) printf("can: %s\n", canlink.url);
    fflush(stdout);

    static simhw::Slcan slcan;
    uint8_t buf[4096];
    uint64_t last = mono_us();
    while (!g_stop) {
        pollfd fds[3];
        int n = 0;
        const int li = link.arm(fds, &n);
        const int ci = o.can.on ? canlink.arm(fds, &n) : -1;
        const int bi = bus >= 0 ? n : -1;
        if (bus >= 0) fds[n++] = {bus, POLLIN, 0};
        // Wake at least every millisecond: the servo loop runs on time, not on traffic.
        poll(fds, static_cast<nfds_t>(n), 1);

        size_t k = link.service(fds, li, buf, sizeof buf);
        if (k > 0) sil_feed_link(s, buf, k);
        k = canlink.service(fds, ci, buf, sizeof buf);
        if (k > 0) slcan.feed(buf, k);
        if (bi >= 0 && fds[bi].revents) {
            const ssize_t r = read(bus, buf, sizeof buf);
            if (r > 0) sil_feed_bus(s, buf, static_cast<size_t>(r));
            else if (r == 0) {
                fprintf(stderr, "miura_sil: the servo simulator closed the bus\n");
                break;
            }
        }
        miura::CanFrame f;
        while (slcan.take_frame(&f)) sil_feed_can(s, f.id, f.data, f.len);

        const uint64_t now = mono_us();
        const uint64_t dt = now - last;
        last = now;
        sil_tick(s, static_cast<uint32_t>(dt > 100000 ? 100000 : dt));

        while ((k = sil_read_link(s, buf, sizeof buf)) > 0) put(link.fd, buf, k);
        while ((k = sil_read_bus(s, buf, sizeof buf)) > 0) put(bus, buf, k);
        uint32_t id;
        uint8_t len;
        while (sil_read_can(s, &id, f.data, &len) == 1) {
            f.id = id;
            f.len = len;
            slcan.frame_to_host(f);
        }
        while ((k = slcan.take_output(buf, sizeof buf)) > 0) put(canlink.fd, buf, k);
    }
    save_storage(s, o.storage);
    sil_destroy(s);
    link.close_all();
    canlink.close_all();
    return 0;
}
