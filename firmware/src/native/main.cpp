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
#include <arpa/inet.h>
#include <errno.h>
#include <fcntl.h>
#include <netinet/in.h>
#include <netinet/tcp.h>
#include <poll.h>
#include <signal.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <sys/socket.h>
#include <termios.h>
#include <time.h>
#include <unistd.h>

#include "sil_api.h"
#include "slcan.h"

namespace {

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

void set_nonblock(int fd) { fcntl(fd, F_SETFL, fcntl(fd, F_GETFL) | O_NONBLOCK); }

void set_nodelay(int fd) {
    int one = 1;
    setsockopt(fd, IPPROTO_TCP, TCP_NODELAY, &one, sizeof one);
}

// Where a byte link is served: a pty (kept open on our side, see open_pty) or a TCP port that
// takes one client at a time.
struct EndpointSpec {
    bool on = false;
    bool tcp = false;
    int tcp_port = 0;
};

bool parse_endpoint(const char* v, EndpointSpec* e) {
    e->on = true;
    if (!strcmp(v, "pty")) {
        e->tcp = false;
        return true;
    }
    if (!strncmp(v, "tcp:", 4)) {
        e->tcp = true;
        e->tcp_port = atoi(v + 4);
        return true;
    }
    return false;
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

// A pty whose slave we keep open ourselves: the master then never reports a hang-up when the
// client closes it, and a new client can open the same path again.
int open_pty(char* path, size_t cap, int* slave) {
    const int m = posix_openpt(O_RDWR | O_NOCTTY);
    if (m < 0 || grantpt(m) != 0 || unlockpt(m) != 0) return -1;
    const char* name = ptsname(m);
    if (name == nullptr) return -1;
    snprintf(path, cap, "%s", name);
    *slave = open(name, O_RDWR | O_NOCTTY);
    if (*slave < 0) return -1;
    termios t;
    tcgetattr(*slave, &t);
    cfmakeraw(&t);
    tcsetattr(*slave, TCSANOW, &t);
    set_nonblock(m);
    return m;
}

int listen_tcp(int port, int* bound) {
    const int fd = socket(AF_INET, SOCK_STREAM, 0);
    if (fd < 0) return -1;
    int one = 1;
    setsockopt(fd, SOL_SOCKET, SO_REUSEADDR, &one, sizeof one);
    sockaddr_in a{};
    a.sin_family = AF_INET;
    a.sin_port = htons(static_cast<uint16_t>(port));
    a.sin_addr.s_addr = htonl(INADDR_LOOPBACK);
    if (bind(fd, reinterpret_cast<sockaddr*>(&a), sizeof a) != 0 || listen(fd, 1) != 0) return -1;
    socklen_t len = sizeof a;
    getsockname(fd, reinterpret_cast<sockaddr*>(&a), &len);
    *bound = ntohs(a.sin_port);
    set_nonblock(fd);
    return fd;
}

int connect_tcp(const char* host, int port) {
    const int fd = socket(AF_INET, SOCK_STREAM, 0);
    if (fd < 0) return -1;
    sockaddr_in a{};
    a.sin_family = AF_INET;
    a.sin_port = htons(static_cast<uint16_t>(port));
    if (inet_pton(AF_INET, host, &a.sin_addr) != 1) return -1;
    if (connect(fd, reinterpret_cast<sockaddr*>(&a), sizeof a) != 0) return -1;
    set_nodelay(fd);
    set_nonblock(fd);
    return fd;
}

// Writes what the peer takes now; the rest is dropped, as a UART nobody listens to drops it.
void put(int fd, const uint8_t* p, size_t n) {
    while (fd >= 0 && n > 0) {
        const ssize_t k = write(fd, p, n);
        if (k <= 0) return;
        p += k;
        n -= static_cast<size_t>(k);
    }
}

struct Endpoint {
    bool tcp = false;
    int fd = -1;        // the data descriptor: pty master or the accepted client
    int listener = -1;  // tcp only
    int slave = -1;     // pty only
    char url[128];

    bool open(const EndpointSpec& spec) {
        tcp = spec.tcp;
        if (tcp) {
            int port = 0;
            listener = listen_tcp(spec.tcp_port, &port);
            if (listener < 0) return false;
            snprintf(url, sizeof url, "socket://127.0.0.1:%d", port);
        } else {
            fd = open_pty(url, sizeof url, &slave);
            if (fd < 0) return false;
        }
        return true;
    }
    // Adds this endpoint's descriptor to fds; returns its index or -1.
    int arm(pollfd* fds, int* n) const {
        const int d = fd >= 0 ? fd : listener;
        if (d < 0) return -1;
        fds[*n] = {d, POLLIN, 0};
        return (*n)++;
    }
    // Reads what arrived (accepting a new client first); returns the byte count, 0 if none.
    size_t service(const pollfd* fds, int i, uint8_t* buf, size_t cap) {
        if (i < 0 || !(fds[i].revents)) return 0;
        if (fd < 0) {
            fd = accept(listener, nullptr, nullptr);
            if (fd >= 0) {
                set_nodelay(fd);
                set_nonblock(fd);
            }
            return 0;
        }
        const ssize_t k = read(fd, buf, cap);
        if (k > 0) return static_cast<size_t>(k);
        if (tcp && (k == 0 || (errno != EAGAIN && errno != EINTR))) {
            close(fd);  // the client went away; the watchdog decides what that means
            fd = -1;
        }
        return 0;
    }
    void close_all() {
        if (fd >= 0) close(fd);
        if (listener >= 0) close(listener);
        if (slave >= 0) close(slave);
    }
};

uint8_t g_storage[4096];

void save_storage(sil_t* s, const char* path) {
    if (path == nullptr) return;
    const int32_t n = sil_storage_save(s, g_storage, sizeof g_storage);
    FILE* f = fopen(path, "wb");
    if (f == nullptr || n < 0) return;
    fwrite(g_storage, 1, static_cast<size_t>(n), f);
    fclose(f);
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

    // 30 ms instead of a wire's 10: the servos answer from another process through TCP, and
    // on a loaded host that process is sometimes late by more than a servo ever is.
    sil_config cfg{o.rig, o.bus, 0, 0, 30000};
    sil_t* s = sil_create(&cfg);
    if (s == nullptr) {
        fprintf(stderr, "miura_sil: the controller refused its configuration\n");
        return 1;
    }
    if (o.storage != nullptr) {
        FILE* f = fopen(o.storage, "rb");
        if (f != nullptr) {
            const size_t n = fread(g_storage, 1, sizeof g_storage, f);
            fclose(f);
            sil_storage_load(s, g_storage, n);
        }
    }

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
