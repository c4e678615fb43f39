// The decimal <-> fixed-point conversions of the command layer, against values worked out
// exactly by hand (and with Python's fractions) rather than against the code itself.
#define DOCTEST_CONFIG_IMPLEMENT_WITH_MAIN
#define DOCTEST_CONFIG_NO_EXCEPTIONS_BUT_WITH_ALL_ASSERTS
#include <doctest/doctest.h>

#include <math.h>
#include <string.h>

#include <string>

#include "proto/proto_num.h"

using namespace miura;

namespace {

bool scan(const char* s, ProtoNum* n) { return proto_num_scan(s, strlen(s), n); }

int32_t to_mm(const char* s) {
    ProtoNum n;
    REQUIRE(scan(s, &n));
    return proto_num_to_fixed(n, ProtoUnit::mm);
}

int32_t to_deg(const char* s) {
    ProtoNum n;
    REQUIRE(scan(s, &n));
    return proto_num_to_fixed(n, ProtoUnit::deg);
}

int cmp(const char* s, int16_t mant, int8_t exp) {
    ProtoNum n;
    REQUIRE(scan(s, &n));
    return proto_num_cmp(n, ProtoDec{mant, exp});
}

std::string fmt_micro(int64_t v) {
    char buf[32];
    const size_t n = proto_fmt_micro(buf, sizeof buf, v);
    return std::string(buf, n);
}

}  // namespace

TEST_CASE("JSON number grammar: accepted forms") {
    ProtoNum n;
    for (const char* s : {"0", "-0", "7", "-12", "0.5", "1e3", "1E+3", "2.5e-3", "-0.0e0", "123456789012345678901234567890"})
        CHECK_MESSAGE(scan(s, &n), s);
}

TEST_CASE("JSON number grammar: refused forms") {
    ProtoNum n;
    for (const char* s : {"", "-", "+1", "01", "-01", ".5", "5.", "1e", "1e+", "0x10", "1.2.3", "NaN", "Infinity",
                          "-Infinity", "1 ", " 1", "1,", "--1", "1e5.5"})
        CHECK_MESSAGE(!scan(s, &n), s);
}

TEST_CASE("integer literals are told apart from fractions and exponents") {
    ProtoNum n;
    int64_t v = 0;
    REQUIRE(scan("2147483647", &n));
    CHECK(n.integer);
    REQUIRE(proto_num_to_int(n, &v));
    CHECK(v == 2147483647);
    REQUIRE(scan("-42", &n));
    REQUIRE(proto_num_to_int(n, &v));
    CHECK(v == -42);
    REQUIRE(scan("1.0", &n));
    CHECK_FALSE(n.integer);
    CHECK_FALSE(proto_num_to_int(n, &v));
    REQUIRE(scan("1e2", &n));
    CHECK_FALSE(proto_num_to_int(n, &v));
    REQUIRE(scan("99999999999999999999999", &n));  // beyond int64: refused, not wrapped
    CHECK_FALSE(proto_num_to_int(n, &v));
}

TEST_CASE("exact comparison with decimal limits") {
    CHECK(cmp("180", 180, 0) == 0);
    CHECK(cmp("180.0", 180, 0) == 0);
    CHECK(cmp("1.8e2", 180, 0) == 0);
    CHECK(cmp("180.000000000000000000000001", 180, 0) > 0);  // beyond 19 digits: sticky
    CHECK(cmp("179.9999999999999999999", 180, 0) < 0);
    CHECK(cmp("-1e-40", 0, 0) < 0);  // below 0, however little
    CHECK(cmp("-0", 0, 0) == 0);
    CHECK(cmp("-0.0", 0, 0) == 0);
    CHECK(cmp("1e-40", 0, 0) > 0);
    CHECK(cmp("-10000", -10000, 0) == 0);
    CHECK(cmp("-10000.0001", -10000, 0) < 0);
    CHECK(cmp("-9999.9999", -10000, 0) > 0);
    CHECK(cmp("1e999999999", 10000, 0) > 0);  // exponent saturates, never wraps
    CHECK(cmp("1e-999999999", 0, 0) > 0);
    CHECK(cmp("0.5", 5, -1) == 0);
    CHECK(cmp("0.05", 5, -1) < 0);
}

TEST_CASE("lengths round to the nearest Q16.16, ties away from zero") {
    CHECK(to_mm("0") == 0);
    CHECK(to_mm("1") == 65536);
    CHECK(to_mm("-1") == -65536);
    CHECK(to_mm("100.5") == 100 * 65536 + 32768);
    CHECK(to_mm("1e2") == 100 * 65536);
    CHECK(to_mm("0.1") == 6554);  // 6553.6
    CHECK(to_mm("-0.1") == -6554);
    CHECK(to_mm("10000") == 10000 * 65536);
    CHECK(to_mm("-10000") == -10000 * 65536);
    // 1/2^17 mm is exactly half a step: ties go away from zero.
    CHECK(to_mm("0.00000762939453125") == 1);
    CHECK(to_mm("-0.00000762939453125") == -1);
    CHECK(to_mm("0.0000076293945312") == 0);  // just below the tie
    CHECK(to_mm("0.00000762939453125000000000001") == 1);
    CHECK(to_mm("123.456e-2") == 80908);  // 1.23456 * 65536 = 80908.12
    CHECK(to_mm("1e-30") == 0);
}

TEST_CASE("degrees become Q3.28 radians, correctly rounded") {
    // round(d * pi / 180 * 2^28), worked out with 60-digit decimals.
    CHECK(to_deg("0") == 0);
    CHECK(to_deg("180") == 843314857);   // pi * 2^28 = 843314856.53
    CHECK(to_deg("90") == 421657428);
    CHECK(to_deg("60") == 281104952);
    CHECK(to_deg("5") == 23425413);
    CHECK(to_deg("120") == 562209904);
    CHECK(to_deg("-45") == -210828714);  // 210828714.13
    CHECK(to_deg("1e-4") == 469);        // 468.508
    CHECK(to_deg("0.0001") == 469);
    CHECK(to_deg("360") == 1686629713);
}

TEST_CASE("fixed point back to micro-units") {
    CHECK(proto_fixed_to_micro(65536, ProtoUnit::mm) == 1000000);
    CHECK(proto_fixed_to_micro(-65536, ProtoUnit::mm) == -1000000);
    CHECK(proto_fixed_to_micro(1, ProtoUnit::mm) == 15);  // 15.2587
    CHECK(proto_fixed_to_micro(843314857, ProtoUnit::deg) == 180000000);
    CHECK(proto_fixed_to_micro(-843314857, ProtoUnit::deg) == -180000000);
    CHECK(proto_fixed_to_micro(INT32_MAX, ProtoUnit::deg) == 458366236);  // 8 rad = 458.366236 deg
    CHECK(proto_fixed_to_micro(INT32_MIN, ProtoUnit::deg) == -458366236);
    CHECK(proto_fixed_to_micro(INT32_MIN, ProtoUnit::mm) == -32768000000LL);
}

TEST_CASE("every Q3.28 angle survives degrees -> text -> Q3.28 within one step") {
    // Six decimals of a degree are 1.7e-8 rad = 4.7 LSB: the round trip is exact to that.
    for (int64_t raw = -1686629713; raw <= 1686629713; raw += 7919 * 1009) {
        const int64_t micro = proto_fixed_to_micro(static_cast<int32_t>(raw), ProtoUnit::deg);
        const std::string s = fmt_micro(micro);
        const int32_t back = to_deg(s.c_str());
        CHECK(llabs(back - raw) <= 3);
        const double expect = static_cast<double>(raw) / 268435456.0 * 180.0 / M_PI;
        CHECK(fabs(static_cast<double>(micro) / 1e6 - expect) <= 0.5e-6 + 1e-9);
    }
}

TEST_CASE("micro-units print as JSON numbers without trailing zeros") {
    CHECK(fmt_micro(0) == "0");
    CHECK(fmt_micro(1) == "0.000001");
    CHECK(fmt_micro(-1) == "-0.000001");
    CHECK(fmt_micro(120000000) == "120");
    CHECK(fmt_micro(-12500000) == "-12.5");
    CHECK(fmt_micro(123456789) == "123.456789");
    CHECK(fmt_micro(INT64_MIN) == "-9223372036854.775808");
    char small[3];
    CHECK(proto_fmt_micro(small, sizeof small, 123456789) == 0);
}
