// Byte-exact exchanges of the servo codecs and the bus state machine, written from the
// protocols' documentation (platform-notes.md), not from the code under test.
#define DOCTEST_CONFIG_IMPLEMENT_WITH_MAIN
#define DOCTEST_CONFIG_NO_EXCEPTIONS_BUT_WITH_ALL_ASSERTS
#include <doctest/doctest.h>

#include <math.h>

#include <string>
#include <vector>

#include "../fakes/fake_hal.h"
#include "servo/servo_bus.h"
#include "fixed.h"
#include "servo/servo_feetech.h"
#include "servo/servo_sched.h"
#include "servo/servo_zp.h"

using namespace miura;
using fakes::ScriptedBus;

namespace {

qang_t rad(double r) { return static_cast<qang_t>(lround(r * (1 << 28))); }
qang_t deg(double d) { return rad(d * M_PI / 180); }

std::string str(const uint8_t* b, size_t n) { return std::string(b, b + n); }
std::vector<uint8_t> vec(const uint8_t* b, size_t n) { return std::vector<uint8_t>(b, b + n); }

// Runs the bus until a transaction completes or max_us passes, stepping the clock by step_us.
bool run(ServoBus& bus, uint32_t* now, ServoBusCompletion* done, uint32_t max_us,
         uint32_t step_us = 100) {
    for (uint32_t t = 0; t <= max_us; t += step_us) {
        if (bus.poll(*now, done)) return true;
        *now += step_us;
    }
    return false;
}

}  // namespace

// The codecs' conversions as they were written: 64-bit division, halves away from zero.
int64_t div_round_ref(int64_t num, int64_t den) { return (num >= 0) ? (num + den / 2) / den : (num - den / 2) / den; }

TEST_CASE("div_round: the 64-bit rounded quotient, bit for bit") {
    // The codecs' own divisors (ZP 270 degrees and its 2000 pulses, STS and SCS spans, their
    // step counts), then every width, odd and even, up to the largest.
    const uint32_t dens[] = {1, 2, 3, 1000, 1024, 2000, 4096, 65535, 65536, 65537, 1264972285u, 1686629713u,
                             1405524760u, 0x7FFFFFFFu, 0x80000000u, 0xFFFFFFFFu};
    int bad = 0, n = 0;
    auto check = [&](int64_t num, uint32_t den) {
        ++n;
        if (fx_div_round(num, den) != static_cast<int32_t>(div_round_ref(num, den))) ++bad;
    };
    for (const uint32_t den : dens) {
        const int64_t d = den, h = d / 2;
        // Zero, the halves either side of it and of a large quotient, quotients at 2^31 and
        // 2^32 (cast to 32 bits as the 64-bit one is), and the largest numerators the formula takes.
        using wide = __int128;  // the edges are worked out wide: the largest fit no den
        const wide w = d;
        const wide edges[] = {0, 1, h - 1, h, h + 1, w - 1, w, w + h, 3 * w - h, w * 65536 + h,
                              w * 0x7FFFFFFF + h, w * 0x80000000LL - 1, w * 0x80000000LL,
                              w * 0xFFFFFFFFLL + h, w * 0x100000000LL, wide{INT64_MAX} - w - h, wide{INT64_MAX} - h};
        for (const wide e : edges) {
            if (e > INT64_MAX - h) continue;
            check(static_cast<int64_t>(e), den);
            check(-static_cast<int64_t>(e), den);
        }
        uint64_t x = 0x9E3779B97F4A7C15ull ^ den;
        for (int k = 0; k < 20000; ++k) {
            x ^= x << 13;
            x ^= x >> 7;
            x ^= x << 17;
            // Every size of numerator, negative every other one, a third of them at or next to a half.
            const int bits = 1 + k % 62;
            int64_t num = static_cast<int64_t>(x >> (64 - bits));
            if (k % 3 == 0) num = (num / d) * d + h - (k % 7 == 0) + (k % 5 == 0);
            check((k & 1) ? -num : num, den);
        }
    }
    for (int32_t p = -40000; p <= 40000; ++p) {  // every ZP pulse and Feetech step, and beyond
        check(static_cast<int64_t>(p) * 1264972285, 2000);
        check(static_cast<int64_t>(p) * 1686629713, 4096);
        check(static_cast<int64_t>(p) * 2000, 1264972285u);
        check(static_cast<int64_t>(p) * 4096, 1686629713u);
    }
    CHECK(n > 600000);
    CHECK(bad == 0);
}

TEST_CASE("zp: move frames, single and multi-servo") {
    ZpProtocol zp;
    uint8_t b[96];
    ServoTarget one{0, 0};
    size_t n = zp.encode_move(&one, 1, 1000, b, sizeof b);
    CHECK(str(b, n) == "#000P1500T1000!");

    // 100 us of pulse is 13.5 degrees (2000 us over 270 degrees).
    ServoTarget two[2] = {{0, 0}, {1, deg(13.5)}};
    n = zp.encode_move(two, 2, 1000, b, sizeof b);
    CHECK(str(b, n) == "{#000P1500T1000!#001P1600T1000!}");

    ServoTarget ends[2] = {{254, deg(-135)}, {7, deg(135)}};
    n = zp.encode_move(ends, 2, 20, b, sizeof b);
    CHECK(str(b, n) == "{#254P0500T0020!#007P2500T0020!}");
}

TEST_CASE("zp: refuses what it cannot encode") {
    ZpProtocol zp;
    uint8_t b[96];
    ServoTarget far{1, deg(136)};
    CHECK(zp.encode_move(&far, 1, 100, b, sizeof b) == 0);
    ServoTarget bad_id{255, 0};  // 255 is the broadcast id, not a servo
    CHECK(zp.encode_move(&bad_id, 1, 100, b, sizeof b) == 0);
    ServoTarget ok{1, 0};
    CHECK(zp.encode_move(&ok, 1, 10000, b, sizeof b) == 0);
    CHECK(zp.encode_move(&ok, 1, 100, b, 10) == 0);  // does not fit
}

TEST_CASE("zp: read, torque and ping frames; reply parsing") {
    ZpProtocol zp;
    uint8_t b[96];
    CHECK(str(b, zp.encode_read(0, b, sizeof b)) == "#000PRAD!");
    CHECK(str(b, zp.encode_ping(12, b, sizeof b)) == "#012PID!");
    CHECK(str(b, zp.encode_version(12, b, sizeof b)) == "#012PVER!");
    CHECK(str(b, zp.encode_mode(12, b, sizeof b)) == "#012PMOD!");
    const uint8_t ids[3] = {1, 2, 3};
    CHECK(str(b, zp.encode_torque(ids, 3, false, b, sizeof b)) == "#001PULK!#002PULK!#003PULK!");
    CHECK(str(b, zp.encode_torque(ids, 1, true, b, sizeof b)) == "#001PULR!");
    CHECK(str(b, zp.encode_stop(ids, 2, b, sizeof b)) == "#001PDST!#002PDST!");
    CHECK(zp.encode_torque(ids, 3, false, b, 20) == 0);  // does not fit: nothing, not a part

    ServoReading r{};
    const std::string ok = "#000P1500!";
    CHECK(zp.parse_read(0, (const uint8_t*)ok.data(), ok.size(), &r) == ServoParse::ok);
    CHECK(r.q == 0);
    const std::string p1600 = "#003P1600!";
    CHECK(zp.parse_read(3, (const uint8_t*)p1600.data(), p1600.size(), &r) == ServoParse::ok);
    CHECK(fabs(r.q / double(1 << 28) - 13.5 * M_PI / 180) < 1e-8);
    CHECK(zp.parse_read(3, (const uint8_t*)p1600.data(), 6, &r) == ServoParse::incomplete);

    // Another servo's well-formed answer is not ours to judge: the bus drops it as stale.
    const std::string other = "#001P1600!";
    CHECK(zp.parse_read(3, (const uint8_t*)other.data(), other.size(), &r) == ServoParse::other_id);
    const char* bad[] = {"#003P16x0!", "#003P2600!", "#003Q1600!", "#003P160!", "X003P1600!"};
    for (const char* s : bad) {
        CAPTURE(s);
        CHECK(zp.parse_read(3, (const uint8_t*)s, strlen(s), &r) == ServoParse::garbled);
    }
    const uint8_t noise[] = {'#', '0', 0x00, 0xFF};
    CHECK(zp.parse_read(0, noise, sizeof noise, &r) == ServoParse::garbled);
    const std::string pid = "#012P!";
    CHECK(zp.parse_ping(12, (const uint8_t*)pid.data(), pid.size()) == ServoParse::ok);
    CHECK(zp.parse_ping(13, (const uint8_t*)pid.data(), pid.size()) == ServoParse::other_id);
    const std::string nodigits = "#0x2P!";
    CHECK(zp.parse_ping(12, (const uint8_t*)nodigits.data(), nodigits.size()) == ServoParse::garbled);
    const std::string ver = "#012PV2.31!";
    char text[kServoVersionMax];
    CHECK(zp.parse_version(12, (const uint8_t*)ver.data(), ver.size(), text) == ServoParse::ok);
    CHECK(std::string(text) == "PV2.31");
    // An acknowledgement is nobody's position: dropped as stale, never a garble.
    const std::string ack = "#OK!";
    CHECK(zp.parse_read(12, (const uint8_t*)ack.data(), ack.size(), &r) == ServoParse::other_id);
    CHECK(zp.frame_len((const uint8_t*)ack.data(), ack.size()) == 4);
    uint8_t mode = 0;
    const std::string mod = "#012PMOD4!";
    CHECK(zp.parse_mode(12, (const uint8_t*)mod.data(), mod.size(), &mode) == ServoParse::ok);
    CHECK(mode == 4);
    const std::string mod9 = "#012PMOD9!";
    CHECK(zp.parse_mode(12, (const uint8_t*)mod9.data(), mod9.size(), &mode) == ServoParse::garbled);
}

TEST_CASE("zp: framing for resynchronisation") {
    ZpProtocol zp;
    auto sync = [&](const std::string& s) { return zp.frame_sync((const uint8_t*)s.data(), s.size()); };
    auto flen = [&](const std::string& s) { return zp.frame_len((const uint8_t*)s.data(), s.size()); };
    CHECK(sync("#001P1500!") == 0);
    CHECK(sync("500!#001P1500!") == 4);    // the tail of a frame cut by a flush
    CHECK(sync("#001P1#001P1500!") == 6);  // a cut-off frame and then a whole one
    CHECK(sync("xyz") == 3);               // no frame start at all
    CHECK(sync("ab#00") == 2);             // a frame start, the rest still to come
    CHECK(flen("#001P1500!#002") == 10);
    CHECK(flen("#001P15") == 0);
}

TEST_CASE("sts: frames as the Feetech documentation writes them") {
    FeetechProtocol sts(feetech_format_sts());
    uint8_t b[96];
    // Ping id 1: FF FF 01 02 01 FB
    CHECK(vec(b, sts.encode_ping(1, b, sizeof b)) == std::vector<uint8_t>{0xFF, 0xFF, 0x01, 0x02, 0x01, 0xFB});
    // Read 6 bytes from 56 (position, speed, load) of id 1: sum 1+4+2+56+6 = 69, ~ = 0xBA
    CHECK(vec(b, sts.encode_read(1, b, sizeof b)) ==
          std::vector<uint8_t>{0xFF, 0xFF, 0x01, 0x04, 0x02, 0x38, 0x06, 0xBA});
    // Sync write from acceleration (41): acc 0, goal position, time 0, speed 3400 (0x0D48),
    // id 1 -> 2048 (centre), id 2 -> 1024 (-90 degrees)
    ServoTarget t[2] = {{1, 0}, {2, deg(-90)}};
    CHECK(vec(b, sts.encode_move(t, 2, 20, b, sizeof b)) ==
          std::vector<uint8_t>{0xFF, 0xFF, 0xFE, 0x14, 0x83, 0x29, 0x07, 0x01, 0x00, 0x00, 0x08, 0x00, 0x00,
                               0x48, 0x0D, 0x02, 0x00, 0x00, 0x04, 0x00, 0x00, 0x48, 0x0D, 0x81});
    // Torque on for ids 1, 2, 3 (register 40, one byte each)
    const uint8_t ids[3] = {1, 2, 3};
    CHECK(vec(b, sts.encode_torque(ids, 3, true, b, sizeof b)) ==
          std::vector<uint8_t>{0xFF, 0xFF, 0xFE, 0x0A, 0x83, 0x28, 0x01, 0x01, 0x01, 0x02, 0x01,
                               0x03, 0x01, 0x42});
}

TEST_CASE("sts vs scs: byte order and sign encodings") {
    FeetechProtocol sts(feetech_format_sts());
    FeetechProtocol scs(feetech_format_scs());
    // STS: sign-magnitude in bit 15 for position, bit 10 for load; little-endian.
    CHECK(sts.encode_word(-5, 15) == 0x8005);
    CHECK(sts.encode_word(300, 10) == 300);
    const uint8_t le_neg[2] = {0x05, 0x80};
    CHECK(sts.decode_word(le_neg, 15) == -5);
    const uint8_t load_neg[2] = {0x2C, 0x05};  // 0x052C = bit 10 | 300
    CHECK(sts.decode_word(load_neg, 10) == -300);
    // SCS: big-endian; the same two bytes read the other way round.
    const uint8_t be[2] = {0x05, 0x2C};
    CHECK(scs.decode_word(be, 10) == -300);
    CHECK(scs.decode_word(be, 0) == 0x052C);

    uint8_t b[96];
    // SCS centre is step 512 = 0x0200, big-endian 02 00; no acceleration register, so from
    // goal position (42): position, time 0, speed 1500 = 05 DC
    ServoTarget t{1, 0};
    CHECK(vec(b, scs.encode_move(&t, 1, 0, b, sizeof b)) ==
          std::vector<uint8_t>{0xFF, 0xFF, 0xFE, 0x0B, 0x83, 0x2A, 0x06, 0x01, 0x02, 0x00, 0x00, 0x00, 0x05, 0xDC, 0x5F});
    ServoTarget neg{1, deg(-200)};  // below SCS step 0
    CHECK(scs.encode_move(&neg, 1, 0, b, sizeof b) == 0);
}

TEST_CASE("sts: parses present position and load, refuses bad frames") {
    FeetechProtocol sts(feetech_format_sts());
    ServoReading r{};
    // id 1, err 0, pos 3072 (= +90 deg) 00 0C, speed 0, load -300 (2C 05)
    std::vector<uint8_t> f = {0xFF, 0xFF, 0x01, 0x08, 0x00, 0x00, 0x0C, 0x00, 0x00, 0x2C, 0x05};
    unsigned sum = 0;
    for (size_t i = 2; i < f.size(); ++i) sum += f[i];
    f.push_back(static_cast<uint8_t>(~sum));
    CHECK(sts.parse_read(1, f.data(), f.size(), &r) == ServoParse::ok);
    CHECK(fabs(r.q / double(1 << 28) - M_PI / 2) < 1e-8);
    CHECK(r.load == -300);
    CHECK(sts.parse_read(1, f.data(), 7, &r) == ServoParse::incomplete);
    // The checksum covers ID: a frame that passes it naming id 1 is really servo 1's.
    CHECK(sts.parse_read(2, f.data(), f.size(), &r) == ServoParse::other_id);
    std::vector<uint8_t> badsum = f;
    badsum.back() ^= 1;
    CHECK(sts.parse_read(1, badsum.data(), badsum.size(), &r) == ServoParse::garbled);
    std::vector<uint8_t> longer = f;
    longer.push_back(0);
    CHECK(sts.parse_read(1, longer.data(), longer.size(), &r) == ServoParse::garbled);
    const uint8_t status_only[] = {0xFF, 0xFF, 0x01, 0x02, 0x00, 0xFC};
    CHECK(sts.parse_ping(1, status_only, sizeof status_only) == ServoParse::ok);
    // id 1's ping answer in id 1's read window: the right servo, the wrong length.
    CHECK(sts.parse_read(1, status_only, sizeof status_only, &r) == ServoParse::garbled);
    // ... and in id 2's read window: a stale frame of another servo, whatever its length.
    CHECK(sts.parse_read(2, status_only, sizeof status_only, &r) == ServoParse::other_id);
    std::vector<uint8_t> badsum2 = f;
    badsum2.back() ^= 1;  // a corrupt frame: its id byte is no evidence of who sent it
    CHECK(sts.parse_read(2, badsum2.data(), badsum2.size(), &r) == ServoParse::garbled);

    // Framing: the last two FF of a run open a frame (no id is FF); LEN gives its length.
    const uint8_t run[] = {0x00, 0x12, 0xFF, 0xFF, 0xFF, 0x01, 0x02, 0x00, 0xFC};
    CHECK(sts.frame_sync(run, sizeof run) == 3);
    CHECK(sts.frame_len(run + 3, sizeof run - 3) == 6);
    CHECK(sts.frame_len(run + 3, 5) == 0);
    const uint8_t lone[] = {0x12, 0xFF};
    CHECK(sts.frame_sync(lone, 2) == 1);  // maybe half a start
    const uint8_t none[] = {0x12, 0x34, 0xFF, 0x00};
    CHECK(sts.frame_sync(none, 4) == 4);
}

TEST_CASE("bus: a ZP read, with the direction pin switched only after the last byte") {
    ZpProtocol zp;
    ScriptedBus io;
    io.tx_busy_polls = 3;
    io.expect("#001PRAD!", "#001P1600!");
    ServoBus bus;
    bus.begin(&io, &zp, ServoBusConfig{115200, false, 10000, 0, 0});
    uint32_t now = 0;
    REQUIRE(bus.start_read(1, now));
    CHECK(bus.busy());
    CHECK_FALSE(bus.start_read(2, now));  // one transaction at a time
    CHECK(io.dir_tx);
    ServoBusCompletion done{};
    bus.poll(now, &done);
    CHECK(io.dir_tx);  // tx not yet done: still driving the line
    REQUIRE(run(bus, &now, &done, 20000));
    CHECK(done.op == BusOp::read);
    CHECK(done.result == BusResult::ok);
    CHECK(done.id == 1);
    CHECK(done.reading.q == ZpProtocol::zp_q_from_pulse(1600));
    CHECK_FALSE(io.dir_tx);
    CHECK_FALSE(io.wrote_while_rx);
    CHECK(io.mismatches == 0);
    CHECK(io.done());
    CHECK(io.directions == std::vector<bool>{false, true, false});
}

TEST_CASE("bus: own echo is skipped on a single-wire bus") {
    ZpProtocol zp;
    ScriptedBus io;
    io.echo = true;
    io.expect("#002PRAD!", "#002P1400!");
    ServoBus bus;
    bus.begin(&io, &zp, ServoBusConfig{115200, true, 10000, 0, 0});
    uint32_t now = 0;
    ServoBusCompletion done{};
    REQUIRE(bus.start_read(2, now));
    REQUIRE(run(bus, &now, &done, 20000));
    CHECK(done.result == BusResult::ok);
    CHECK(done.reading.q == ZpProtocol::zp_q_from_pulse(1400));

    // Without echo handling, the echo would be taken for a (garbled) reply.
    ServoBus naive;
    ScriptedBus io2;
    io2.echo = true;
    io2.expect("#002PRAD!", "#002P1400!");
    naive.begin(&io2, &zp, ServoBusConfig{115200, false, 10000, 0, 0});
    REQUIRE(naive.start_read(2, now));
    REQUIRE(run(naive, &now, &done, 20000));
    CHECK(done.result == BusResult::garbled);
}

TEST_CASE("bus: partial writes are continued on later polls") {
    FeetechProtocol sts(feetech_format_sts());
    ScriptedBus io;
    io.write_limit = 3;
    ServoTarget t[2] = {{1, 0}, {2, deg(-90)}};
    io.expect_bytes({0xFF, 0xFF, 0xFE, 0x14, 0x83, 0x29, 0x07, 0x01, 0x00, 0x00, 0x08, 0x00, 0x00,
                     0x48, 0x0D, 0x02, 0x00, 0x00, 0x04, 0x00, 0x00, 0x48, 0x0D, 0x81});
    ServoBus bus;
    bus.begin(&io, &sts, ServoBusConfig{1000000, false, 2000, 0, 0});
    uint32_t now = 0;
    ServoBusCompletion done{};
    REQUIRE(bus.start_move(t, 2, 20, now));
    REQUIRE(run(bus, &now, &done, 5000, 10));
    CHECK(done.op == BusOp::move);
    CHECK(done.result == BusResult::ok);
    io.available();
    CHECK(io.mismatches == 0);
    CHECK(io.done());
}

TEST_CASE("bus: no reply times out, with retries, within a bounded time") {
    ZpProtocol zp;
    ScriptedBus io;
    io.expect("#005PRAD!", "");
    io.expect("#005PRAD!", "");
    io.expect("#005PRAD!", "");
    ServoBus bus;
    bus.begin(&io, &zp, ServoBusConfig{115200, false, 8000, 2, 0});
    uint32_t now = 0;
    ServoBusCompletion done{};
    REQUIRE(bus.start_read(5, now));
    REQUIRE(run(bus, &now, &done, 40000));
    CHECK(done.result == BusResult::no_reply);
    CHECK(io.written_str() == "#005PRAD!#005PRAD!#005PRAD!");  // 1 + 2 retries
    CHECK(now >= 3 * 8000);
    CHECK(now <= 3 * (8000 + 2000));
}

TEST_CASE("bus: a garbled reply is retried and a good one accepted") {
    ZpProtocol zp;
    ScriptedBus io;
    io.expect("#001PRAD!", "#001P15Z0!");
    io.expect("#001PRAD!", "#001P1500!");
    ServoBus bus;
    bus.begin(&io, &zp, ServoBusConfig{115200, false, 8000, 1, 0});
    uint32_t now = 0;
    ServoBusCompletion done{};
    REQUIRE(bus.start_read(1, now));
    REQUIRE(run(bus, &now, &done, 40000));
    CHECK(done.result == BusResult::ok);
    CHECK(done.reading.q == 0);

    ScriptedBus io2;
    io2.expect("#001PRAD!", "#001P15Z0!");
    bus.begin(&io2, &zp, ServoBusConfig{115200, false, 8000, 0, 0});
    REQUIRE(bus.start_read(1, now));
    REQUIRE(run(bus, &now, &done, 40000));
    CHECK(done.result == BusResult::garbled);
    // A truncated reply that never completes is garbled too, not "no reply".
    ScriptedBus io3;
    io3.expect("#001PRAD!", "#001P15");
    bus.begin(&io3, &zp, ServoBusConfig{115200, false, 8000, 0, 0});
    REQUIRE(bus.start_read(1, now));
    REQUIRE(run(bus, &now, &done, 40000));
    CHECK(done.result == BusResult::garbled);
}

TEST_CASE("bus: a stale byte before the query is dropped") {
    ZpProtocol zp;
    ScriptedBus io;
    io.inject(fakes::bytes("!#9"));
    io.expect("#001PRAD!", "#001P1500!");
    ServoBus bus;
    bus.begin(&io, &zp, ServoBusConfig{115200, false, 8000, 0, 0});
    uint32_t now = 0;
    ServoBusCompletion done{};
    REQUIRE(bus.start_read(1, now));
    REQUIRE(run(bus, &now, &done, 20000));
    CHECK(done.result == BusResult::ok);
}

// An STS status frame as the Feetech documentation writes it: FF FF ID LEN ERR params CHK.
std::vector<uint8_t> sts_status(uint8_t id, std::vector<uint8_t> params) {
    std::vector<uint8_t> f = {0xFF, 0xFF, id, static_cast<uint8_t>(params.size() + 2), 0x00};
    f.insert(f.end(), params.begin(), params.end());
    unsigned sum = 0;
    for (size_t i = 2; i < f.size(); ++i) sum += f[i];
    f.push_back(static_cast<uint8_t>(~sum));
    return f;
}
std::vector<uint8_t> sts_read_query(uint8_t id) {
    const uint8_t chk = static_cast<uint8_t>(~(id + 0x04 + 0x02 + 0x38 + 0x06));
    return {0xFF, 0xFF, id, 0x04, 0x02, 0x38, 0x06, chk};
}
std::vector<uint8_t> cat(std::vector<uint8_t> a, const std::vector<uint8_t>& b) {
    a.insert(a.end(), b.begin(), b.end());
    return a;
}

TEST_CASE("bus: a late reply to the previous query, then the right one (ZP)") {
    ZpProtocol zp;
    ScriptedBus io;
    // Servo 1 misses its window; its answer comes late: the head before the next query
    // (flushed), the tail inside servo 2's window, then a whole second copy (the retry's
    // answer), then servo 2's own.
    io.expect("#001PRAD!", "");
    io.expect("#002PRAD!", "500!#001P1500!#002P1600!");
    ServoBus bus;
    bus.begin(&io, &zp, ServoBusConfig{115200, false, 8000, 0, 0});
    uint32_t now = 0;
    ServoBusCompletion done{};
    REQUIRE(bus.start_read(1, now));
    REQUIRE(run(bus, &now, &done, 20000));
    CHECK(done.result == BusResult::no_reply);
    io.inject(fakes::bytes("#001P1"));
    REQUIRE(bus.start_read(2, now));
    const uint32_t t_query = now;
    REQUIRE(run(bus, &now, &done, 20000));
    CHECK(done.result == BusResult::ok);
    CHECK(done.id == 2);
    CHECK(done.reading.q == ZpProtocol::zp_q_from_pulse(1600));
    CHECK(now - t_query < 8000);  // accepted at once, not at the deadline
    CHECK(io.written_str() == "#001PRAD!#002PRAD!");  // no retry
    CHECK(bus.stale_replies() == 1);
    CHECK(bus.junk_bytes() == 6 + 4);  // "#001P1" flushed, "500!" skipped
    CHECK(io.mismatches == 0);
    CHECK(io.done());
}

TEST_CASE("bus: a late reply to the previous query, then the right one (STS)") {
    FeetechProtocol sts(feetech_format_sts());
    ScriptedBus io;
    // Servo 1's read answer (pos 2048, speed 0, load 0), then servo 2's (pos 3072, load 5).
    const auto late = sts_status(1, {0x00, 0x08, 0x00, 0x00, 0x00, 0x00});
    const auto ours = sts_status(2, {0x00, 0x0C, 0x00, 0x00, 0x05, 0x00});
    io.expect_bytes(sts_read_query(2), cat(late, ours));
    ServoBus bus;
    bus.begin(&io, &sts, ServoBusConfig{1000000, false, 2000, 0, 0});
    uint32_t now = 0;
    ServoBusCompletion done{};
    REQUIRE(bus.start_read(2, now));
    REQUIRE(run(bus, &now, &done, 5000, 10));
    CHECK(done.result == BusResult::ok);
    CHECK(done.id == 2);
    CHECK(done.reading.q == sts.q_from_step(3072));
    CHECK(done.reading.load == 5);
    CHECK(bus.stale_replies() == 1);
    CHECK(io.mismatches == 0);
    CHECK(io.done());
}

TEST_CASE("bus: leading junk in the window is skipped up to the frame start") {
    ZpProtocol zp;
    ScriptedBus io;
    io.expect("#003PRAD!", std::string("\x00\xFF~P1!", 6) + "#003P1400!");
    ServoBus bus;
    bus.begin(&io, &zp, ServoBusConfig{115200, false, 8000, 0, 0});
    uint32_t now = 0;
    ServoBusCompletion done{};
    REQUIRE(bus.start_read(3, now));
    REQUIRE(run(bus, &now, &done, 20000));
    CHECK(done.result == BusResult::ok);
    CHECK(done.reading.q == ZpProtocol::zp_q_from_pulse(1400));
    CHECK(bus.junk_bytes() == 6);
    CHECK(bus.stale_replies() == 0);

    FeetechProtocol sts(feetech_format_sts());
    ScriptedBus io2;
    const auto ours = sts_status(1, {0x00, 0x08, 0x00, 0x00, 0x00, 0x00});
    io2.expect_bytes(sts_read_query(1), cat({0x00, 0x12, 0xFF}, ours));  // FF FF FF 01 ..
    bus.begin(&io2, &sts, ServoBusConfig{1000000, false, 2000, 0, 0});
    REQUIRE(bus.start_read(1, now));
    REQUIRE(run(bus, &now, &done, 5000, 10));
    CHECK(done.result == BusResult::ok);
    CHECK(done.reading.q == 0);
    CHECK(bus.junk_bytes() == 3);
    CHECK(io2.mismatches == 0);
}

TEST_CASE("bus: only other servos answering is no reply, not garbled, at the deadline") {
    ZpProtocol zp;
    ScriptedBus io;
    io.expect("#004PRAD!", "#001P1500!");
    io.expect("#004PRAD!", "#002PV1.0!");  // a late ping answer is stale just the same
    ServoBus bus;
    bus.begin(&io, &zp, ServoBusConfig{115200, false, 8000, 1, 0});
    uint32_t now = 0;
    ServoBusCompletion done{};
    REQUIRE(bus.start_read(4, now));
    REQUIRE(run(bus, &now, &done, 40000));
    CHECK(done.result == BusResult::no_reply);
    CHECK(io.written_str() == "#004PRAD!#004PRAD!");  // 1 + 1 retry, bounded
    CHECK(now >= 2 * 8000);                          // each attempt listened to its deadline
    CHECK(now <= 2 * (8000 + 2000));
    CHECK(bus.stale_replies() == 2);
    CHECK(io.done());

    FeetechProtocol sts(feetech_format_sts());
    ScriptedBus io2;
    io2.expect_bytes(sts_read_query(4), sts_status(1, {0x00, 0x08, 0x00, 0x00, 0x00, 0x00}));
    bus.begin(&io2, &sts, ServoBusConfig{1000000, false, 2000, 0, 0});
    REQUIRE(bus.start_read(4, now));
    REQUIRE(run(bus, &now, &done, 5000, 10));
    CHECK(done.result == BusResult::no_reply);
    CHECK(bus.stale_replies() == 1);
}

TEST_CASE("bus: a corrupt reply from the servo asked is still garbled") {
    ZpProtocol zp;
    ScriptedBus io;
    // A stale answer first must not hide the corrupt one that follows.
    io.expect("#003PRAD!", "#001P1500!#003P15Z0!");
    ServoBus bus;
    bus.begin(&io, &zp, ServoBusConfig{115200, false, 8000, 0, 0});
    uint32_t now = 0;
    ServoBusCompletion done{};
    REQUIRE(bus.start_read(3, now));
    const uint32_t t_query = now;
    REQUIRE(run(bus, &now, &done, 20000));
    CHECK(done.result == BusResult::garbled);
    CHECK(now - t_query < 8000);  // decided when it came, not at the deadline
    CHECK(bus.stale_replies() == 1);

    FeetechProtocol sts(feetech_format_sts());
    ScriptedBus io2;
    auto bad = sts_status(3, {0x00, 0x08, 0x00, 0x00, 0x00, 0x00});
    bad.back() ^= 0x55;  // checksum wrong
    io2.expect_bytes(sts_read_query(3), cat(sts_status(1, {0x00, 0x08, 0x00, 0x00, 0x00, 0x00}), bad));
    bus.begin(&io2, &sts, ServoBusConfig{1000000, false, 2000, 0, 0});
    REQUIRE(bus.start_read(3, now));
    REQUIRE(run(bus, &now, &done, 5000, 10));
    CHECK(done.result == BusResult::garbled);
    CHECK(bus.stale_replies() == 1);

    // A frame from the servo asked that never ends fills the buffer: garbled, not a hang.
    ScriptedBus io3;
    io3.expect("#003PRAD!", "#003P" + std::string(120, '5'));
    bus.begin(&io3, &zp, ServoBusConfig{115200, false, 8000, 0, 0});
    REQUIRE(bus.start_read(3, now));
    REQUIRE(run(bus, &now, &done, 20000));
    CHECK(done.result == BusResult::garbled);
}

TEST_CASE("bus: a transmitter that never finishes fails the transaction") {
    ZpProtocol zp;
    ScriptedBus io;
    io.tx_busy_polls = 1000000;
    ServoBus bus;
    bus.begin(&io, &zp, ServoBusConfig{115200, false, 8000, 3, 0});
    uint32_t now = 0;
    ServoBusCompletion done{};
    REQUIRE(bus.start_read(1, now));
    REQUIRE(run(bus, &now, &done, 20000));
    CHECK(done.result == BusResult::tx_fail);
    CHECK_FALSE(io.dir_tx);  // the line is released
    CHECK(io.written_str() == "#001PRAD!");  // a dead transmitter is not retried
}

TEST_CASE("bus: wire time") {
    ServoBus bus;
    ZpProtocol zp;
    ScriptedBus io;
    bus.begin(&io, &zp, ServoBusConfig{115200, false, 8000, 0, 0});
    CHECK(bus.wire_us(1) == 87);
    CHECK(bus.wire_us(47) == 4080);  // the three-servo move frame: about 4 ms
}

TEST_CASE("scheduler: torque first, then grouped moves taking turns with round-robin reads") {
    ZpProtocol zp;
    ScriptedBus io;
    // Torque is sent twice (not every firmware acknowledges it), one servo per frame (an
    // acknowledging one answers #OK!: two commands in one burst would collide with it), then
    // the move, the modes nobody knows yet, then reads in turn.
    io.expect("#001PULR!");
    io.expect("#002PULR!");
    io.expect("#001PULR!", "#OK!");
    io.expect("#002PULR!", "#OK!");
    io.expect("{#001P1600T0010!#002P1400T0010!}");
    io.expect("#001PMOD!", "#001PMOD1!");
    io.expect("#002PMOD!", "#002PMOD3!");
    io.expect("#001PRAD!", "#001P1598!");
    io.expect("#002PRAD!", "#002P1401!");
    ServoBus bus;
    bus.begin(&io, &zp, ServoBusConfig{115200, false, 10000, 0, 0});
    ServoScheduler sch;
    const uint8_t ids[2] = {1, 2};
    sch.begin(&bus, 2, ids);
    sch.torque(true);
    const qang_t q[2] = {ZpProtocol::zp_q_from_pulse(1600), ZpProtocol::zp_q_from_pulse(1400)};
    sch.set_targets(q);
    uint32_t now = 0;
    int reads = 0;
    for (int k = 0; k < 400 && reads < 2; ++k, now += 100) {
        SchedReport r{};
        sch.poll(now, &r);
        if (r.news == SchedNews::read) ++reads;
    }
    CHECK(reads == 2);
    CHECK(io.mismatches == 0);
    CHECK(sch.feedback(0).online);
    CHECK(sch.feedback(0).q == ZpProtocol::zp_q_from_pulse(1598));
    CHECK(sch.feedback(1).q == ZpProtocol::zp_q_from_pulse(1401));
    CHECK(sch.feedback(0).mode == 1);
    CHECK(sch.feedback(1).mode == 3);
    CHECK(bus.junk_bytes() == 8);  // the two acknowledgements
}

TEST_CASE("scheduler: torque off goes out back to back, no read in between") {
    ZpProtocol zp;
    ScriptedBus io;
    io.expect("#001PULK!");
    io.expect("#002PULK!");
    io.expect("#001PULK!");
    io.expect("#002PULK!");
    io.expect("#001PMOD!", "#001PMOD1!");
    ServoBus bus;
    bus.begin(&io, &zp, ServoBusConfig{115200, false, 10000, 0, 20000});
    ServoScheduler sch;
    const uint8_t ids[2] = {1, 2};
    sch.begin(&bus, 2, ids);
    sch.torque(false);
    uint32_t now = 0;
    int torque_frames = 0;
    for (int k = 0; k < 2000 && io.written_str().find("PMOD") == std::string::npos; ++k, now += 100) {
        SchedReport r{};
        sch.poll(now, &r);
    }
    CAPTURE(io.written_str());
    for (size_t at = 0; (at = io.written_str().find("PULK", at)) != std::string::npos; ++at) ++torque_frames;
    CHECK(torque_frames == 4);
    CHECK(io.mismatches == 0);
    CHECK(now <= 4 * 21000 + 2000);  // four frames, each followed by its gap, and nothing else
}

TEST_CASE("bus: a frame without reply is followed by the configured gap") {
    ZpProtocol zp;
    ScriptedBus io;
    io.expect("#001P1600T0020!", "#OK!");
    io.expect("#001PRAD!", "#001P1600!");
    ServoBus bus;
    bus.begin(&io, &zp, ServoBusConfig{115200, false, 10000, 0, 20000});
    const ServoTarget t{1, ZpProtocol::zp_q_from_pulse(1600)};
    uint32_t now = 0;
    ServoBusCompletion done{};
    REQUIRE(bus.start_move(&t, 1, 20, now));
    REQUIRE(run(bus, &now, &done, 5000));
    CHECK(done.op == BusOp::move);
    const uint32_t sent = now;
    // Reported at once, but nothing else goes out until the gap has passed.
    CHECK(bus.busy());
    CHECK_FALSE(bus.start_read(1, now));
    while (bus.busy() && now - sent < 30000) {
        now += 100;
        bus.poll(now, &done);
    }
    CHECK(now - sent >= 20000);
    CHECK(now - sent <= 20200);
    REQUIRE(bus.start_read(1, now));
    REQUIRE(run(bus, &now, &done, 20000));
    CHECK(done.result == BusResult::ok);
    CHECK(bus.junk_bytes() == 4);  // #OK! inside the gap
    CHECK(io.mismatches == 0);
}

TEST_CASE("scheduler: with a bus gap, every servo is queried once between two moves") {
    ZpProtocol zp;
    ScriptedBus io;
    io.expect("{#001P1600T0010!#002P1400T0010!}");
    io.expect("#001PMOD!", "#001PMOD1!");
    io.expect("#002PMOD!", "#002PMOD1!");
    io.expect("{#001P1601T0020!#002P1400T0020!}");
    io.expect("#001PRAD!", "#001P1598!");
    io.expect("#002PRAD!", "#002P1401!");
    io.expect("{#001P1601T0020!#002P1400T0020!}");
    ServoBus bus;
    bus.begin(&io, &zp, ServoBusConfig{115200, false, 10000, 0, 20000});
    ServoScheduler sch;
    const uint8_t ids[2] = {1, 2};
    sch.begin(&bus, 2, ids);
    qang_t q[2] = {ZpProtocol::zp_q_from_pulse(1600), ZpProtocol::zp_q_from_pulse(1400)};
    sch.set_targets(q);
    uint32_t now = 0;
    int reads = 0;
    for (int k = 0; k < 2000 && reads < 2; ++k, now += 100) {
        SchedReport r{};
        sch.poll(now, &r);
        if (r.news == SchedNews::read) ++reads;
        // New setpoints every poll: still no move before both servos have been read.
        q[0] = ZpProtocol::zp_q_from_pulse(1600 + (k & 1));
        sch.set_targets(q);
    }
    CHECK(reads == 2);
    CAPTURE(io.written_str());
    CHECK(sch.move_frames() == 3);
    CHECK(io.mismatches == 0);
}

TEST_CASE("scheduler: a scan pings every id once and reports what answered") {
    FeetechProtocol sts(feetech_format_sts());
    ScriptedBus io;
    for (int id = 0; id <= 3; ++id) {
        const uint8_t u = static_cast<uint8_t>(id);
        std::vector<uint8_t> ping = {0xFF, 0xFF, u, 0x02, 0x01, static_cast<uint8_t>(~(id + 3))};
        std::vector<uint8_t> ans;
        if (id == 1 || id == 3) ans = {0xFF, 0xFF, u, 0x02, 0x00, static_cast<uint8_t>(~(id + 2))};
        io.expect_bytes(ping, ans);
        if (ans.empty()) continue;
        // Each servo found is asked its version (registers 0-1) and mode (33).
        io.expect_bytes({0xFF, 0xFF, u, 0x04, 0x02, 0x00, 0x02, static_cast<uint8_t>(~(id + 8))},
                        {0xFF, 0xFF, u, 0x04, 0x00, 0x03, static_cast<uint8_t>(id + 5),
                         static_cast<uint8_t>(~(id + 4 + 3 + id + 5))});
        io.expect_bytes({0xFF, 0xFF, u, 0x04, 0x02, 0x21, 0x01, static_cast<uint8_t>(~(id + 40))},
                        {0xFF, 0xFF, u, 0x03, 0x00, 0x00, static_cast<uint8_t>(~(id + 3))});
    }
    ServoBus bus;
    bus.begin(&io, &sts, ServoBusConfig{1000000, false, 1000, 3, 0});
    ServoScheduler sch;
    sch.begin(&bus, 0, nullptr);
    REQUIRE(sch.scan(3));
    CHECK_FALSE(sch.scan(3));
    std::vector<int> found;
    std::vector<std::string> versions;
    int done = -1;
    for (uint32_t now = 0; now < 100000 && done < 0; now += 50) {
        SchedReport r{};
        sch.poll(now, &r);
        if (r.news == SchedNews::scan_found) {
            found.push_back(r.id);
            versions.push_back(r.text);
            CHECK(r.mode == 0);
        }
        if (r.news == SchedNews::scan_done) done = r.count;
    }
    CHECK(found == std::vector<int>{1, 3});
    CHECK(versions == std::vector<std::string>{"3.6", "3.8"});
    CHECK(done == 2);
    CHECK(io.mismatches == 0);
    CHECK(io.done());  // one ping per id: no retries during a scan
    CHECK_FALSE(sch.scanning());
}
