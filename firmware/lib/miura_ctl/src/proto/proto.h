// The command layer's entry points: one request line in, exactly one reply line out
// (proto_handle_line), and a byte-stream feeder that assembles lines and sends replies and
// events through a sink (proto_stream_feed). Simulation, fuzzing and boards all use these.
#pragma once

#include <stddef.h>
#include <stdint.h>

#include "controller.h"
#include "proto_board.h"
#include "proto_gen.h"
#include "proto_line.h"

namespace miura {

// Where finished lines go (a UART, a pty, a test buffer). Each call is one whole line.
// write() carries replies, which must never be lost (one reply per request, in order);
// offer() carries events, which a full sink may refuse (false): the writer counts them.
class ProtoSink {
public:
    virtual void write(const char* line, size_t len) = 0;
    virtual bool offer(const char* line, size_t len) {
        write(line, len);
        return true;
    }

protected:
    ~ProtoSink() = default;
};

// What handlers see: the controller and the time of the request.
struct ProtoCtx {
    Controller* ctl;
    const char* fw;
    const char* build;  // build id (tools/build_id.py)
    uint32_t now_ms;
    ResetCause reset;  // why the board last reset (hello), as its root read it at start-up
};

// Formats the controller's events as {"evt": ...} lines into its own buffer, so an event
// raised while a reply is being built never mixes with it.
//
// Deferred (defer(true), around the servo pass: Node::tick), an event is queued as it is and
// formatted when flush() writes it, after the pass: formatting text is the link's work, not the
// servo loop's. Nothing is reordered: an event written at once (not deferred) first flushes the
// queue, and the root flushes after every pass, before it reads the next request. A telemetry
// event is queued without its status and formatted from status_of's status at flush (nothing
// changes between the end of a pass and its flush); a scan result (its text lives only during
// emit) and an event that finds the queue full are written at once, inside the pass.
class ProtoEventWriter final : public EventSink {
public:
    ProtoEventWriter() : sink_(nullptr) {}
    void attach(ProtoSink* sink, Controller* status_of = nullptr) {
        sink_ = sink;
        status_of_ = status_of;
    }
    void emit(const Event& e) override;
    uint32_t dropped() const override { return dropped_; }
    // Formats without sending (tests, CAN bridge); returns the line length, 0 when the event
    // has no JSON form.
    size_t format(const Event& e, char* buf, size_t cap) const;
    void defer(bool on) { defer_ = on; }
    // Writes the queued events, oldest first.
    void flush();
    uint8_t queued() const { return count_; }

private:
    void write(const Event& e);

    ProtoSink* sink_;
    Controller* status_of_ = nullptr;
    uint32_t dropped_ = 0;
    bool defer_ = false;
    uint8_t head_ = 0;
    uint8_t count_ = 0;
    Event queue_[MIURA_PROTO_EVENT_QUEUE];
#if !MIURA_PROTO_EVENT_ON_STACK
    char buf_[MIURA_PROTO_EVENT_CAP];
#endif
};

struct Proto {
    ProtoCtx ctx;
};

void proto_init(Proto& p, Controller& ctl, const char* fw, const char* build,
                ResetCause reset = ResetCause::unknown);

// Handles one line (without its newline; a trailing '\r' is ignored) and writes the reply line,
// newline included, into reply[0..cap). Returns the reply length; 0 for an empty or whitespace
// line, which gets no reply. cap must be at least MIURA_PROTO_REPLY_CAP (proto_board.h); a reply
// that does not fit is answered as internal "reply too long". reply may be the line's own
// memory: the line is read in full before the first byte of the reply is written.
size_t proto_handle_line(Proto& p, const char* line, size_t len, char* reply, size_t cap, uint32_t now_ms);

// A serial link: bytes in, one reply per non-empty line out through sink.
struct ProtoStream {
    Proto* proto;
    ProtoSink* sink;
    bool overrun;  // bytes of the line in progress were lost: answer overrun, run nothing
    // A reply is written only once its line has ended, and the line starts again after it, so
    // the two share their memory (a Mega 2560 has 8 KB of RAM in all).
    union {
        ProtoLine line;
        char reply[MIURA_PROTO_REPLY_CAP];
    };
};

void proto_stream_init(ProtoStream& s, Proto& p, ProtoSink& sink);
// Feeds received bytes; returns the number of replies sent.
size_t proto_stream_feed(ProtoStream& s, const uint8_t* data, size_t len, uint32_t now_ms);
// The link lost bytes after those fed so far (its receive buffer was full): the line in
// progress is answered with overrun once its newline comes, and none of it is executed.
void proto_stream_overrun(ProtoStream& s);

}  // namespace miura
