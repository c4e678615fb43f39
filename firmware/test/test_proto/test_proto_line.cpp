// Line assembly: limits counted with the newline, CRLF, and recovery after an overlong line.
#define DOCTEST_CONFIG_NO_EXCEPTIONS_BUT_WITH_ALL_ASSERTS
#include <doctest/doctest.h>

#include <string>
#include <vector>

#include "proto/proto_line.h"

using namespace miura;

namespace {

struct Feed {
    std::vector<std::string> lines;
    int too_long = 0;
};

Feed feed(ProtoLine& l, const std::string& bytes) {
    Feed f;
    for (char c : bytes) {
        const ProtoLineEvent e = proto_line_put(l, static_cast<uint8_t>(c));
        if (e == ProtoLineEvent::line) f.lines.emplace_back(l.buf, l.len);
        if (e == ProtoLineEvent::too_long) f.lines.emplace_back("<too long>"), ++f.too_long;
    }
    return f;
}

}  // namespace

TEST_CASE("lines split on LF; CRLF loses its CR; empty lines are handed out too") {
    ProtoLine l;
    proto_line_reset(l);
    const Feed f = feed(l, "a\nbc\r\n\n\r\nd");
    REQUIRE(f.lines.size() == 4);
    CHECK(f.lines[0] == "a");
    CHECK(f.lines[1] == "bc");
    CHECK(f.lines[2] == "");
    CHECK(f.lines[3] == "");
    const Feed g = feed(l, "e\n");  // "d" carried over to the next call
    REQUIRE(g.lines.size() == 1);
    CHECK(g.lines[0] == "de");
}

TEST_CASE("max_line counts the newline: 255 bytes fit, 256 do not") {
    ProtoLine l;
    proto_line_reset(l);
    const std::string fit(PROTO_MAX_LINE - 1, 'x');
    Feed f = feed(l, fit + "\n");
    REQUIRE(f.lines.size() == 1);
    CHECK(f.lines[0] == fit);
    f = feed(l, fit + "x\nok\n");
    REQUIRE(f.lines.size() == 2);
    CHECK(f.too_long == 1);
    CHECK(f.lines[1] == "ok");
}

TEST_CASE("a very long line is reported once, when its newline arrives") {
    ProtoLine l;
    proto_line_reset(l);
    Feed f = feed(l, std::string(5000, 'y'));
    CHECK(f.lines.empty());
    f = feed(l, "zz\nnext\n");
    REQUIRE(f.lines.size() == 2);
    CHECK(f.lines[0] == "<too long>");
    CHECK(f.lines[1] == "next");
}
