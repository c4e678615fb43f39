// The jsmn wrapper: what must be refused as not-JSON (jsmn itself lets much of it through) and
// what must be accepted.
#define DOCTEST_CONFIG_NO_EXCEPTIONS_BUT_WITH_ALL_ASSERTS
#include <doctest/doctest.h>

#include <string.h>

#include <string>

#include "proto/proto_json.h"

using namespace miura;

namespace {

ProtoJsonStatus parse(const std::string& s) {
    static ProtoJson j;
    return proto_json_parse(&j, s.data(), s.size());
}

}  // namespace

TEST_CASE("well-formed objects are accepted") {
    for (const char* s : {"{}", " { } ", "{\"a\":1}", "{\"a\" : 1 , \"b\":[1, 2.5e3, -0]}", "{\"a\":{\"b\":{\"c\":[]}}}",
                          "{\"a\":\"x\\\"y\\\\z\\u00e9\"}", "{\"a\":true,\"b\":false,\"c\":null}", "\t{\"a\":[[],[{}]]}\r",
                          "{\"a\":\"\xc3\xa9\"}"})
        CHECK_MESSAGE(parse(s) == ProtoJsonStatus::ok, s);
}

TEST_CASE("malformed text is refused") {
    for (const char* s : {"", " ", "[]", "1", "\"a\"", "{", "}", "{\"a\":1", "{\"a\":1}}", "{\"a\":1}{}", "{\"a\":1} x",
                          "{\"a\"}", "{\"a\":}", "{\"a\" 1}", "{\"a\":1,}", "{,\"a\":1}", "{\"a\":1,,\"b\":2}",
                          "{\"a\":1 \"b\":2}", "{\"a\":[1 2]}", "{\"a\":[1,]}", "{\"a\":[,1]}", "{1:2}", "{a:1}",
                          "{\"a\":tru}", "{\"a\":nul}", "{\"a\":01}", "{\"a\":+1}", "{\"a\":.5}", "{\"a\":NaN}",
                          "{\"a\":Infinity}", "{\"a\":\"b\":\"c\"}", "{\"a\":[\"b\":1]}", "{\"a\":\"\\x\"}",
                          "{\"a\":\"\\u12\"}", "{\"a\":\"tab\there\"}", "{\"a\":1]", "{\"a\":[1}", "{'a':1}",
                          "{\"a\":1}\x01", "{\"a\":\xff}"})
        CHECK_MESSAGE(parse(s) == ProtoJsonStatus::malformed, s);
}

TEST_CASE("an embedded NUL is refused rather than silently ending the line") {
    const std::string s("{\"a\":1}\0{", 9);
    CHECK(parse(s) == ProtoJsonStatus::malformed);
}

TEST_CASE("more values than the token array holds is its own status") {
    std::string s = "{\"a\":[";
    for (int i = 0; i < PROTO_MAX_TOKENS; ++i) s += i ? ",1" : "1";
    s += "]}";
    CHECK(parse(s) == ProtoJsonStatus::too_many_tokens);
}

TEST_CASE("skip and compare walk the token tree") {
    ProtoJson j;
    const std::string s = "{\"a\":[1,{\"x\":2}],\"cmd\":\"hello\"}";
    REQUIRE(proto_json_parse(&j, s.data(), s.size()) == ProtoJsonStatus::ok);
    CHECK(j.tok[0].size == 2);
    CHECK(proto_json_eq(j, 1, "a"));
    const int next_key = proto_json_skip(j, 2);
    CHECK(proto_json_eq(j, next_key, "cmd"));
    CHECK(proto_json_eq(j, next_key + 1, "hello"));
    CHECK_FALSE(proto_json_eq(j, next_key + 1, "hell"));
    CHECK_FALSE(proto_json_eq(j, next_key + 1, "hello!"));
}
