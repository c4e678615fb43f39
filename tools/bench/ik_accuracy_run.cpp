// Runs the firmware core's fixed-point kin_ik / kin_fk on the cases of a reference-vector file and
// writes what it computed; tools/bench/ik_accuracy compares that with the float64 model.
//
//   ik_accuracy_run REFVECTORS.csv RESULTS.csv [N M A0 B0 A1 B1 BETA_MIN BETA_MAX]
//
// The optional design is given as raw fixed-point integers (lengths Q16.16, angles Q3.28), as the
// configuration layer would hand it over; without it the firmware default design is used.
//
// Input: the CSV of `python -m miura.refvectors` (format 1, documented in
// host/src/miura/refvectors.py): header
//   case,x_mm,y_mm,beta1_deg,beta2_deg,theta_deg,s_mm,status,tag
// then one case a line, reals as %.17g or "nan". The design is the firmware default
// (model_constants_gen.h), the same gripper.toml that the generator uses by default.
// Output: header "row,case,status,x_mm,y_mm,beta1_deg,beta2_deg", one line per input case (row =
// 0-based case index): for ik the firmware status and, when 0, its angles; for fk its tip. Values
// are the fixed-point results converted exactly to double and printed with %.17g. Inputs are
// rounded to the nearest Q16.16 / Q3.28 value, as the command layer does.
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <cstring>

#include "design.h"
#include "fixed.h"
#include "kinematics.h"

using namespace miura;

namespace {
constexpr double kPi = 3.14159265358979323846;

int32_t to_fixed(double v, double one) {
    const double r = std::nearbyint(v * one);
    return r > 2147483647.0 ? INT32_MAX : (r < -2147483648.0 ? INT32_MIN : static_cast<int32_t>(r));
}

// Splits a CSV line in place; returns the field count (at most max).
int split(char* line, char** f, int max) {
    int n = 0;
    char* p = line;
    while (n < max) {
        f[n++] = p;
        char* c = std::strchr(p, ',');
        if (!c) break;
        *c = '\0';
        p = c + 1;
    }
    char* nl = std::strpbrk(f[n - 1], "\r\n");
    if (nl) *nl = '\0';
    return n;
}
}  // namespace

int main(int argc, char** argv) {
    if (argc != 3 && argc != 11) {
        std::fprintf(stderr, "usage: %s REFVECTORS.csv RESULTS.csv [N M A0 B0 A1 B1 BETA_MIN BETA_MAX]\n", argv[0]);
        return 2;
    }
    DesignParams p = design_default_params();
    if (argc == 11) {
        int32_t v[8];
        for (int i = 0; i < 8; ++i) v[i] = static_cast<int32_t>(std::strtol(argv[3 + i], nullptr, 10));
        p = DesignParams{v[0], v[1], v[2], v[3], v[4], v[5], v[6], v[7]};
    }
    FILE* in = std::fopen(argv[1], "r");
    FILE* out = std::fopen(argv[2], "w");
    if (!in || !out) {
        std::fprintf(stderr, "ik_accuracy_run: cannot open %s or %s\n", argv[1], argv[2]);
        return 2;
    }
    Design d{};
    const DesignError de = design_init(p, &d);
    if (de != DesignError::ok) {
        std::fprintf(stderr, "ik_accuracy_run: design refused: %s\n", design_error_text(de));
        return 2;
    }
    static char line[1024];
    if (!std::fgets(line, sizeof line, in) || std::strncmp(line, "case,x_mm,y_mm,beta1_deg,beta2_deg", 34) != 0) {
        std::fprintf(stderr, "ik_accuracy_run: %s is not a refvectors file (format 1)\n", argv[1]);
        return 2;
    }
    std::fprintf(out, "row,case,status,x_mm,y_mm,beta1_deg,beta2_deg\n");
    long row = 0;
    while (std::fgets(line, sizeof line, in)) {
        char* f[9];
        if (split(line, f, 9) != 9) {
            std::fprintf(stderr, "ik_accuracy_run: row %ld has the wrong field count\n", row);
            return 2;
        }
        const double x = std::strtod(f[1], nullptr), y = std::strtod(f[2], nullptr);
        const double b1 = std::strtod(f[3], nullptr), b2 = std::strtod(f[4], nullptr);
        if (std::strcmp(f[0], "ik") == 0) {
            qang_t q1 = 0, q2 = 0;
            const IkStatus st = kin_ik(d, to_fixed(x, 65536.0), to_fixed(y, 65536.0), &q1, &q2);
            const double r1 = q1 / 268435456.0 * 180.0 / kPi, r2 = q2 / 268435456.0 * 180.0 / kPi;
            std::fprintf(out, "%ld,ik,%d,nan,nan,%.17g,%.17g\n", row, static_cast<int>(st), r1, r2);
        } else if (std::strcmp(f[0], "fk") == 0) {
            const qang_t q1 = to_fixed(b1 * kPi / 180.0, 268435456.0);
            const qang_t q2 = to_fixed(b2 * kPi / 180.0, 268435456.0);
            const int st = static_cast<int>(kin_check_beta(d, q1, q2));
            q16_t fx = 0, fy = 0;
            kin_fk(d, q1, q2, &fx, &fy, nullptr, nullptr);
            std::fprintf(out, "%ld,fk,%d,%.17g,%.17g,nan,nan\n", row, st, fx / 65536.0, fy / 65536.0);
        } else {
            std::fprintf(stderr, "ik_accuracy_run: row %ld: unknown case '%s'\n", row, f[0]);
            return 2;
        }
        ++row;
    }
    std::fclose(in);
    std::fclose(out);
    return 0;
}
