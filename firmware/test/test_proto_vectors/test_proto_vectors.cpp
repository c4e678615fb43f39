// The golden vectors of protocol/vectors/ against the firmware's command layer and a whole
// controller on simulated servos: stateless request -> reply pairs (numbers within the stated
// tolerance), then the scripted sequences of the stateful commands.
#define DOCTEST_CONFIG_IMPLEMENT_WITH_MAIN
#define DOCTEST_CONFIG_NO_EXCEPTIONS_BUT_WITH_ALL_ASSERTS
#include <doctest/doctest.h>

#include <string>

#include "../support/json_flat.h"
#include "../support/proto_rig.h"
#include "vectors_gen.h"

namespace {

const double kTol = kVecTolMm < kVecTolDeg ? kVecTolMm : kVecTolDeg;

bool listed(const char* const* xs, int n, const std::string& k) {
    for (int i = 0; i < n; ++i)
        if (xs[i] != nullptr && k == xs[i]) return true;
    return false;
}

// A reply line: one JSON object, newline-terminated, nothing else.
testjson::Flat reply_of(const std::string& line) {
    testjson::Flat f;
    REQUIRE_MESSAGE(line.size() >= 3, "no reply");
    CHECK_MESSAGE(line.back() == '\n', line);
    CHECK_MESSAGE(line.find('\n') == line.size() - 1, line);
    CHECK_MESSAGE(testjson::parse(line.substr(0, line.size() - 1), &f), line);
    return f;
}

}  // namespace

TEST_CASE("stateless golden vectors") {
    testrig::ProtoRig rig("gripper");
    REQUIRE(rig.began);
    int n = 0;
    for (const GoldenVector& v : kGolden) {
        ++n;
        const std::string name = v.name, request = v.request;
        CAPTURE(name);
        CAPTURE(request);
        const std::string got_line = rig.send(v.request);
        CAPTURE(got_line);
        const testjson::Flat got = reply_of(got_line);
        testjson::Flat want;
        REQUIRE(testjson::parse(v.reply, &want));
        std::string why;
        auto skip = [&](const std::string& k) { return k == "msg" || listed(v.ignore, 3, k); };
        CHECK_MESSAGE(testjson::match(want, got, kTol, false, skip, &why), why);
        if (want.count("msg") || got.count("msg")) {
            REQUIRE(got.count("msg") == 1);
            CHECK(!got.at("msg").text.empty());
            for (const char* s : v.msg_has)
                if (s != nullptr) CHECK_MESSAGE(got.at("msg").text.find(s) != std::string::npos, s);
        }
        for (const char* k : v.absent)
            if (k != nullptr) CHECK_FALSE(testjson::has(got, k));
    }
    CHECK(n > 80);
}

TEST_CASE("scripted sequences of the stateful commands") {
    for (const Sequence& sq : kSequences) {
        const std::string seq_name = sq.name;
        CAPTURE(seq_name);
        testrig::ProtoRig rig(sq.rig);
        REQUIRE(rig.began);
        for (int i = 0; i < sq.nsteps; ++i) {
            const SeqStep& st = sq.steps[i];
            CAPTURE(i);
            if (st.advance_ms > 0) rig.run_ms(static_cast<uint32_t>(st.advance_ms));
            if (st.send != nullptr) {
                const std::string send = st.send;
                CAPTURE(send);
                const std::string line = rig.send(st.send);
                CAPTURE(line);
                const testjson::Flat got = reply_of(line);
                testjson::Flat want;
                REQUIRE(testjson::parse(st.expect, &want));
                std::string why;
                CHECK_MESSAGE(testjson::match(want, got, 1e-2, true, [](const std::string&) { return false; }, &why), why);
                rig.run_ms(1);
            }
            if (st.until != nullptr) {
                testjson::Flat want;
                REQUIRE(testjson::parse(st.until, &want));
                bool seen = false;
                std::string why, last;
                for (int t = 0; t <= st.within_ms && !seen; t += 10) {
                    last = rig.send("{\"cmd\":\"status\"}");
                    seen = testjson::match(want, reply_of(last), 1e-2, true, [](const std::string&) { return false; }, &why);
                    if (!seen) rig.run_ms(10);
                }
                CHECK_MESSAGE(seen, std::string(st.until) << " never seen; last " << last);
            }
        }
    }
}
