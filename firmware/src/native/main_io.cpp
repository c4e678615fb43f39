#include "main_io.h"

#include <arpa/inet.h>
#include <errno.h>
#include <fcntl.h>
#include <netinet/in.h>
#include <netinet/tcp.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <sys/socket.h>
#include <termios.h>
#include <unistd.h>

namespace simio {

void set_nonblock(int fd) { fcntl(fd, F_SETFL, fcntl(fd, F_GETFL) | O_NONBLOCK); }

void set_nodelay(int fd) {
    int one = 1;
    setsockopt(fd, IPPROTO_TCP, TCP_NODELAY, &one, sizeof one);
}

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

namespace {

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

}  // namespace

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

void put(int fd, const uint8_t* p, size_t n) {
    while (fd >= 0 && n > 0) {
        const ssize_t k = write(fd, p, n);
        if (k <= 0) return;
        p += k;
        n -= static_cast<size_t>(k);
    }
}

bool Endpoint::open(const EndpointSpec& spec) {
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

int Endpoint::arm(pollfd* fds, int* n) const {
    const int d = fd >= 0 ? fd : listener;
    if (d < 0) return -1;
    fds[*n] = {d, POLLIN, 0};
    return (*n)++;
}

size_t Endpoint::service(const pollfd* fds, int i, uint8_t* buf, size_t cap) {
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

void Endpoint::close_all() {
    if (fd >= 0) close(fd);
    if (listener >= 0) close(listener);
    if (slave >= 0) close(slave);
}

}  // namespace simio
