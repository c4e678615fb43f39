// POSIX plumbing of the miura_sil program: where its byte links are served (a pty kept open on
// our side, or a TCP port taking one client at a time) and the servo-bus connection. Only the
// program uses it (main*.cpp stays out of libmiura_sil.so).
#pragma once

#include <poll.h>
#include <stddef.h>
#include <stdint.h>

namespace simio {

void set_nonblock(int fd);
void set_nodelay(int fd);

struct EndpointSpec {
    bool on = false;
    bool tcp = false;
    int tcp_port = 0;
};

// "pty" or "tcp:PORT" (0 = any free port).
bool parse_endpoint(const char* v, EndpointSpec* e);

int connect_tcp(const char* host, int port);

// Writes what the peer takes now; the rest is dropped, as a UART nobody listens to drops it.
void put(int fd, const uint8_t* p, size_t n);

struct Endpoint {
    bool tcp = false;
    int fd = -1;        // the data descriptor: pty master or the accepted client
    int listener = -1;  // tcp only
    int slave = -1;     // pty only
    char url[128] = {};

    bool open(const EndpointSpec& spec);
    // Adds this endpoint's descriptor to fds; returns its index or -1.
    int arm(pollfd* fds, int* n) const;
    // Reads what arrived (accepting a new client first); returns the byte count, 0 if none.
    size_t service(const pollfd* fds, int i, uint8_t* buf, size_t cap);
    void close_all();
};

}  // namespace simio
