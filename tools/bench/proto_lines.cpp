// Throughput of the command layer on the host: request lines through proto_handle_line (JSON
// parse, fixed-point conversion, handler, reply formatting) on a whole simulated controller.
#include <stdio.h>
#include <time.h>

#include <string>

#include "../../firmware/test/support/proto_rig.h"

int main() {
    testrig::ProtoRig rig("gripper");
    if (!rig.began) return 1;
    const char* lines[] = {
        "{\"id\":1,\"cmd\":\"ik\",\"seg\":0,\"x\":64.0718,\"y\":87.3471}",
        "{\"id\":2,\"cmd\":\"fk\",\"seg\":1,\"beta\":[45.5,100.25]}",
        "{\"id\":3,\"cmd\":\"status\"}",
        "{\"id\":4,\"cmd\":\"ik\",\"seg\":0,\"x\":0,\"y\":1e400}",
        "{\"id\":5,\"cmd\":\"heartbeat\"}",
    };
    const int n = 200000;
    size_t bytes = 0;
    timespec a, b;
    clock_gettime(CLOCK_MONOTONIC, &a);
    for (int i = 0; i < n; ++i) {
        const std::string l = lines[i % 5];
        bytes += miura::proto_handle_line(rig.proto, l.data(), l.size(), rig.reply, sizeof rig.reply, 0);
    }
    clock_gettime(CLOCK_MONOTONIC, &b);
    const double s = (b.tv_sec - a.tv_sec) + 1e-9 * (b.tv_nsec - a.tv_nsec);
    printf("proto_reply_bytes %zu bytes\n", bytes);
    printf("proto_us_per_line %.3f us\n", 1e6 * s / n);
    printf("proto_lines_per_s %.0f lines/s\n", n / s);
    return 0;
}
