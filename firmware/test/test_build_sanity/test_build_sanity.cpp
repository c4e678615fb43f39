// Proves the native test chain (PlatformIO custom runner + Debian's doctest) and pins down the
// integer behaviour that the fixed-point code (lib/miura_core) relies on. Each of these is
// implementation-defined or easy to get wrong before C++20, so a compiler that differs must
// fail here rather than in a kinematics test.
#define DOCTEST_CONFIG_IMPLEMENT_WITH_MAIN
#include <doctest/doctest.h>

#include <stdint.h>

#include <climits>
#include <type_traits>

namespace {

// Through volatile so that the compiler cannot fold the operations at compile time and the
// test exercises the generated code.
template <typename T>
T opaque(T v) {
    volatile T x = v;
    return x;
}

}  // namespace

TEST_CASE("right shift of a negative int32 is arithmetic (rounds toward -inf)") {
    CHECK((opaque<int32_t>(-1) >> 1) == -1);
    CHECK((opaque<int32_t>(-3) >> 1) == -2);
    CHECK((opaque<int32_t>(-65536) >> 16) == -1);
    CHECK((opaque<int32_t>(-65537) >> 16) == -2);
    CHECK((opaque<int32_t>(INT32_MIN) >> 31) == -1);
}

TEST_CASE("right shift of a negative int64 is arithmetic") {
    CHECK((opaque<int64_t>(-1) >> 40) == -1);
    CHECK((opaque<int64_t>(-(int64_t{1} << 40) - 1) >> 40) == -2);
    CHECK((opaque<int64_t>(INT64_MIN) >> 63) == -1);
}

TEST_CASE("int32 x int32 widened to int64 keeps the full product") {
    const int32_t a = opaque<int32_t>(INT32_MAX);
    const int32_t b = opaque<int32_t>(INT32_MIN);
    CHECK(static_cast<int64_t>(a) * a == INT64_C(4611686014132420609));
    CHECK(static_cast<int64_t>(b) * b == INT64_C(4611686018427387904));
    CHECK(static_cast<int64_t>(a) * b == INT64_C(-4611686016279904256));
    // 208 mm in Q16.16, squared: the chord^2 of the default workspace, beyond 32 bits.
    const int32_t x = opaque<int32_t>(208 << 16);
    CHECK(static_cast<int64_t>(x) * x == INT64_C(185817465094144));
}

TEST_CASE("Q16.16 multiply with rounding shift") {
    const int64_t p = static_cast<int64_t>(opaque<int32_t>(3 << 16)) * opaque<int32_t>(-(5 << 15));
    CHECK((p >> 16) == -(15 << 15));          // 3 * -2.5 = -7.5
    CHECK(((p + (1 << 15)) >> 16) == -(15 << 15));
    // -0.5 ulp rounds up (toward +inf) with add-half-then-shift.
    CHECK(((opaque<int64_t>(-(1 << 15)) + (1 << 15)) >> 16) == 0);
    CHECK(((opaque<int64_t>(-(1 << 15) - 1) + (1 << 15)) >> 16) == -1);
}

TEST_CASE("conversions between widths are two's complement") {
    CHECK(static_cast<int32_t>(opaque<int64_t>(INT64_C(0x1FFFFFFFF))) == -1);
    CHECK(static_cast<uint32_t>(opaque<int32_t>(-1)) == UINT32_MAX);
    CHECK(static_cast<int32_t>(opaque<uint32_t>(0x80000000u)) == INT32_MIN);
}

TEST_CASE("integer division truncates toward zero") {
    CHECK(opaque<int32_t>(-7) / 2 == -3);
    CHECK(opaque<int32_t>(-7) % 2 == -1);
    CHECK(opaque<int64_t>(-7) / 2 == -3);
}

TEST_CASE("type sizes the formats assume") {
    CHECK(sizeof(int32_t) == 4);
    CHECK(sizeof(int64_t) == 8);
    CHECK(CHAR_BIT == 8);
    CHECK(std::is_same<decltype(int32_t{} * int32_t{}), int32_t>::value);
}
