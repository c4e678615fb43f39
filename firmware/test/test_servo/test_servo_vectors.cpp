// protocol/vectors/servos.json against the drivers: each vector's request is what the codec
// encodes, its reply is what the codec decodes into the expected result. The same file drives
// the simulated servos (host/tests/test_sim_servo_vectors.py), so driver and simulator are both
// held to the documents rather than to each other.
#define DOCTEST_CONFIG_NO_EXCEPTIONS_BUT_WITH_ALL_ASSERTS
#include <doctest/doctest.h>

#include <math.h>
#include <stdio.h>

#include <string>
#include <vector>

#include "../support/json_flat.h"
#include "servo/servo_feetech.h"
#include "servo/servo_status.h"
#include "servo/servo_zp.h"

using namespace miura;

namespace {

std::string vectors_text() {
    // __FILE__ is this file's path as the build named it (absolute, or from the project
    // directory, which is where the test runs).
    std::string here = __FILE__;
    const size_t cut = here.rfind("firmware/test/");
    std::string path = (cut == std::string::npos ? std::string("../") : here.substr(0, cut)) + "protocol/vectors/servos.json";
    FILE* f = fopen(path.c_str(), "rb");
    if (f == nullptr) {
        path = "../protocol/vectors/servos.json";
        f = fopen(path.c_str(), "rb");
    }
    std::string s;
    if (f == nullptr) return s;
    char buf[4096];
    size_t n = 0;
    while ((n = fread(buf, 1, sizeof buf, f)) > 0) s.append(buf, n);
    fclose(f);
    return s;
}

std::vector<uint8_t> bytes_of(const std::string& family, const std::string& text) {
    std::vector<uint8_t> out;
    if (family == "zp") return std::vector<uint8_t>(text.begin(), text.end());
    for (size_t i = 0; i + 1 < text.size(); ++i) {
        if (text[i] == ' ') continue;
        out.push_back(static_cast<uint8_t>(strtoul(text.substr(i, 2).c_str(), nullptr, 16)));
        ++i;
    }
    return out;
}

qang_t deg(double d) { return static_cast<qang_t>(llround(d * M_PI / 180 * (1 << 28))); }

const char* name_of(ServoParse p) {
    switch (p) {
    case ServoParse::ok: return "ok";
    case ServoParse::garbled: return "garbled";
    case ServoParse::other_id: return "other_id";
    default: return "incomplete";
    }
}

struct Vectors {
    testjson::Flat f;
    bool ok = false;
    Vectors() { ok = testjson::parse(vectors_text(), &f); }
    bool has(const std::string& k) const { return f.count(k) != 0; }
    std::string str(const std::string& k) const { return has(k) ? f.at(k).text : std::string(); }
    double num(const std::string& k) const { return has(k) ? f.at(k).num : 0.0; }
};

void run_family(const Vectors& v, const std::string& family, const ServoProtocol& p) {
    int count = 0;
    for (int i = 0;; ++i) {
        const std::string at = family + "[" + std::to_string(i) + "].";
        if (!v.has(at + "op")) break;
        ++count;
        const std::string op = v.str(at + "op"), name = v.str(at + "name");
        CAPTURE(name);
        const uint8_t id = static_cast<uint8_t>(v.num(at + "id"));
        const std::vector<uint8_t> req = bytes_of(family, v.str(at + "request"));
        std::vector<uint8_t> rep = bytes_of(family, v.str(at + "reply"));
        if (v.has(at + "crlf") && v.f.at(at + "crlf").text == "true") {
            rep.push_back('\r');
            rep.push_back('\n');
        }
        uint8_t b[96];
        size_t n = 0;
        if (op == "ping") n = p.encode_ping(id, b, sizeof b);
        if (op == "read") n = p.encode_read(id, b, sizeof b);
        if (op == "version") n = p.encode_version(id, b, sizeof b);
        if (op == "mode") n = p.encode_mode(id, b, sizeof b);
        if (op == "torque_on" || op == "torque_off") {
            uint8_t ids[4];
            size_t k = 0;
            // Feetech groups torque of several servos in one frame; the vector lists them in the frame.
            for (size_t j = 7; family == "sts" && j + 2 < req.size() && k < 4; j += 2) ids[k++] = req[j];
            if (k == 0) ids[k++] = id;
            n = p.encode_torque(ids, k, op == "torque_on", b, sizeof b);
        }
        if (op == "move") {
            ServoTarget t[4];
            size_t k = 0;
            for (; k < 4 && v.has(at + "targets[" + std::to_string(k) + "][0]"); ++k) {
                const std::string tk = at + "targets[" + std::to_string(k) + "]";
                t[k] = ServoTarget{static_cast<uint8_t>(v.num(tk + "[0]")), deg(v.num(tk + "[1]"))};
            }
            n = p.encode_move(t, k, static_cast<uint16_t>(v.num(at + "time_ms")), b, sizeof b);
        }
        if (!req.empty()) CHECK(std::vector<uint8_t>(b, b + n) == req);
        const std::string want = v.str(at + "expect.result");
        if (want == "none") continue;  // no reply is expected of this frame
        // The reply as the bus engine hands it over: from a frame start, up to frame_len.
        const size_t s = p.frame_sync(rep.data(), rep.size());
        const size_t len = rep.size() - s;
        const size_t fl = p.frame_len(rep.data() + s, len);
        const uint8_t* r = rep.data() + s;
        const size_t m = fl > 0 ? fl : len;
        ServoParse got = ServoParse::incomplete;
        ServoReading rd{};
        char text[kServoVersionMax] = {};
        uint8_t mode = 0xFF;
        if (op == "ping") got = p.parse_ping(id, r, m);
        if (op == "read") got = p.parse_read(id, r, m, &rd);
        if (op == "version") got = p.parse_version(id, r, m, text);
        if (op == "mode") got = p.parse_mode(id, r, m, &mode);
        CHECK(std::string(name_of(got)) == want);
        if (got != ServoParse::ok) continue;
        if (v.has(at + "expect.q_deg")) CHECK(fabs(rd.q - deg(v.num(at + "expect.q_deg"))) <= deg(0.15));
        if (v.has(at + "expect.load")) CHECK(rd.load == static_cast<int>(v.num(at + "expect.load")));
        if (v.has(at + "expect.status")) {
            CHECK(rd.status == static_cast<int>(v.num(at + "expect.status")));
            CHECK(servo_status_fault(rd.status) == v.has(at + "expect.fault"));
        }
        if (v.has(at + "expect.text")) CHECK(std::string(text) == v.str(at + "expect.text"));
        if (v.has(at + "expect.mode")) CHECK(mode == static_cast<int>(v.num(at + "expect.mode")));
    }
    CHECK(count >= 8);
}

}  // namespace

TEST_CASE("servo vectors: ZP exchanges of the command sheet and the bench log") {
    const Vectors v;
    REQUIRE(v.ok);
    run_family(v, "zp", ZpProtocol());
}

TEST_CASE("servo vectors: Feetech STS exchanges of the protocol manual and memory table") {
    const Vectors v;
    REQUIRE(v.ok);
    run_family(v, "sts", FeetechProtocol(feetech_format_sts()));
}
