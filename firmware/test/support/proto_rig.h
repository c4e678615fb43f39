// A whole controller behind the command layer, on simulated servos and a settable clock: what
// the protocol tests and the fuzz harness drive with request lines.
#pragma once

#include <string.h>

#include <string>
#include <vector>

#include "../fakes/fake_hal.h"
#include "../fakes/sim_servo_bus.h"
#include "config.h"
#include "controller.h"
#include "proto/proto.h"
#include "settings/settings.h"

namespace testrig {

class LineSink final : public miura::ProtoSink {
public:
    std::vector<std::string> lines;
    void write(const char* line, size_t len) override { lines.emplace_back(line, len); }
};

struct ProtoRig {
    fakes::FakeClock clock;
    fakes::SimServoBus bus;
    fakes::MemStorage storage;
    LineSink events;     // event lines
    miura::ProtoEventWriter evw;
    miura::Controller ctl;
    miura::Proto proto;
    char reply[PROTO_MAX_REPLY];
    bool began = false;

    // rig: "gripper" (default configuration) or "continuum" (stored continuum defaults).
    explicit ProtoRig(const char* rig = "gripper")
        : bus(&clock, fakes::SimServoBus::Kind::zp), storage(4096) {
        const bool cont = strcmp(rig, "continuum") == 0;
        miura::Config c{};
        miura::config_defaults(&c, cont ? miura::RigKind::continuum : miura::RigKind::gripper);
        for (uint8_t i = 0; i < c.nservo; ++i) bus.servo[c.servo[i].id] = fakes::SimServo{};
        if (cont) miura::settings_save(storage, c);
        clock.us = 1000000;
        evw.attach(&events);
        began = ctl.begin(clock, bus, storage, evw);
        miura::proto_init(proto, ctl, "test-fw", "test-build");
        run_ms(300);  // servos answer their first reads
    }

    void run_ms(uint32_t ms) {
        for (uint32_t i = 0; i < ms * 4; ++i) {
            clock.advance_us(250);
            ctl.tick(clock.now_ms());
        }
    }

    // One request line in, its reply line out ("" when the line gets none).
    std::string send(const std::string& line) {
        const size_t n = miura::proto_handle_line(proto, line.data(), line.size(), reply, sizeof reply, clock.now_ms());
        return std::string(reply, n);
    }

    // The state a refused request must not touch (every configuration field, every segment
    // target), as text to compare, read straight from the controller.
    std::string snapshot() {
        const miura::Config& c = ctl.config();
        std::string s;
        for (uint8_t f = 0; f < PROTO_CONFIG_COUNT; ++f)
            for (uint8_t k = 0; k < (miura::proto_config_fields[f].servo ? MIURA_MAX_SERVO : 1); ++k)
                s += std::to_string(miura::proto_config_read(c, f, k)) + ",";
        miura::Status st;
        ctl.status(&st);
        for (uint8_t i = 0; i < st.nseg; ++i)
            s += std::to_string(st.seg[i].target[0]) + "," + std::to_string(st.seg[i].target[1]) + ";";
        return s;
    }
};

}  // namespace testrig
