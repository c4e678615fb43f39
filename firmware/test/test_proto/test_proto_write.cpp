// The reply writer: escaping, nesting, sticky overflow, and that the longest status line of a
// full rig fits max_reply.
#define DOCTEST_CONFIG_NO_EXCEPTIONS_BUT_WITH_ALL_ASSERTS
#include <doctest/doctest.h>

#include <string>

#include "../support/json_flat.h"
#include "proto/proto_write.h"
#include "proto/proto_num.h"

using namespace miura;

TEST_CASE("a reply with every kind of field is valid JSON with the values written") {
    char buf[512];
    ProtoJsonOut o(buf, sizeof buf);
    o.begin_reply(42);
    o.put_int("n", -7);
    o.put_mm("x", -65536 * 3 / 2);
    o.put_deg("a", 843314857);
    o.put_deg2("b", 0, 421657428);
    o.put_bool("t", true);
    static const RomStr names[] = {{"zero"}, {"one"}};  // a MIURA_ROM table is plain memory here
    o.put_enum("e", names, 2, 1);
    o.put_enum("bad", names, 2, 9);
    o.put_str("s", "q\"b\\\x01\xe9");
    o.list_begin("l", 2);
    o.item_begin();
    o.put_int("k", 1);
    o.item_end();
    o.item_begin();
    o.item_end();
    o.list_end();
    const size_t n = o.finish();
    REQUIRE(n > 0);
    const std::string line(buf, n);
    CHECK(line.back() == '\n');
    testjson::Flat f;
    REQUIRE(testjson::parse(line.substr(0, n - 1), &f));
    CHECK(f["id"].text == "42");
    CHECK(f["ok"].text == "true");
    CHECK(f["x"].text == "-1.5");
    CHECK(f["a"].text == "180");
    CHECK(f["b[1]"].text == "90");
    CHECK(f["e"].text == "one");
    CHECK(f["bad"].text == "unknown");
    CHECK(f["s"].text == "q\\\"b\\\\\\u0001\\u00e9");
    CHECK(f["l[0].k"].text == "1");
    CHECK(f["l[1]"].kind == testjson::Scalar::empty_object);
}

TEST_CASE("overflow is sticky and never yields a truncated line") {
    char buf[40];
    ProtoJsonOut o(buf, sizeof buf);
    o.begin_reply(1);
    for (int i = 0; i < 10; ++i) o.put_int("field", 123456);
    CHECK_FALSE(o.ok());
    CHECK(o.finish() == 0);
    // The error line replaces it and fits a small buffer.
    char small[96];
    ProtoJsonOut e(small, sizeof small);
    const size_t n = e.error_line(7, ProtoErr::internal, "reply too long");
    REQUIRE(n > 0);
    testjson::Flat f;
    CHECK(testjson::parse(std::string(small, n - 1), &f));
    CHECK(f["error"].text == "internal");
}

TEST_CASE("an unreachable error names its limit; others do not carry one") {
    char buf[256];
    ProtoJsonOut o(buf, sizeof buf);
    size_t n = o.error_line(-1, ProtoErr::unreachable, "x", 0);
    CHECK(std::string(buf, n) == "{\"ok\":false,\"error\":\"unreachable\",\"limit\":\"origin\",\"msg\":\"x\"}\n");
    n = o.error_line(3, ProtoErr::bad_arg, "y", 0);
    CHECK(std::string(buf, n) == "{\"id\":3,\"ok\":false,\"error\":\"bad_arg\",\"msg\":\"y\"}\n");
}

TEST_CASE("the widest status of a full rig fits max_reply") {
    char buf[PROTO_MAX_REPLY];
    ProtoJsonOut o(buf, sizeof buf);
    o.begin_reply(PROTO_ID_MAX);
    static const RomStr longest[] = {{"servo_out_of_range"}};
    o.put_enum("state", longest, 1, 0);
    o.put_enum("fault", longest, 1, 0);
    o.put_enum("phase", longest, 1, 0);
    o.put_bool("enabled", false);
    o.put_bool("config_defaulted", false);
    o.put_int("uptime_ms", 4294967295LL);
    o.put_int("overruns", 4294967295LL);
    o.list_begin("segs", 3);
    for (int i = 0; i < 3; ++i) {
        o.item_begin();
        o.put_deg2("beta", -2147483647, -2147483647);
        o.put_deg2("target", -2147483647, -2147483647);
        o.put_mm("x", -2147483647);
        o.put_mm("y", -2147483647);
        o.put_bool("contact", false);
        o.put_bool("moving", false);
        o.item_end();
    }
    o.list_end();
    o.list_begin("servos", 6);
    for (int i = 0; i < 6; ++i) {
        o.item_begin();
        o.put_int("id", 254);
        o.put_deg("pos", -2147483647);
        o.put_int("load", -32768);
        o.put_enum("fault", longest, 1, 0);
        o.put_bool("online", false);
        o.item_end();
    }
    o.list_end();
    const size_t n = o.finish();
    CHECK(n > 0);
    CHECK(n <= PROTO_MAX_REPLY);
}
