// kin_ik / kin_fk against model.md sections 3-4 evaluated in double, at every limit.
#define DOCTEST_CONFIG_IMPLEMENT_WITH_MAIN
#define DOCTEST_CONFIG_NO_EXCEPTIONS_BUT_WITH_ALL_ASSERTS  // REQUIRE under -fno-exceptions
#include <doctest/doctest.h>

#include <cmath>
#include <cstring>
#include <random>

#include "design.h"
#include "fixed.h"
#include "kinematics.h"
#include "model_constants_gen.h"

using namespace miura;

namespace {
constexpr double kPi = 3.14159265358979323846;
constexpr double kQ28 = 268435456.0;
constexpr double kQ16 = 65536.0;
const double kTol = MIURA_BOUNDARY_TOL_QANG / kQ28;
q16_t mm(double v) { return static_cast<q16_t>(std::llround(v * kQ16)); }
qang_t rad(double v) { return static_cast<qang_t>(std::llround(v * kQ28)); }
double deg(double v) { return v * kPi / 180.0; }

Design make(const DesignParams& p) {
    Design d{};
    const DesignError e = design_init(p, &d);
    REQUIRE_EQ(static_cast<int>(e), 0);
    return d;
}

DesignParams unit(int n, int m, double e_out, double h, double len, double bmin, double bmax) {
    const double dd = h * std::tan(kPi / n);
    const double a0 = (len + e_out) / 2, b0 = (len - e_out) / 2;
    return DesignParams{n, m, mm(a0), mm(b0), mm(a0 - dd), mm(b0 + dd), rad(deg(bmin)), rad(deg(bmax))};
}

// Reference model in double (model.md sections 1-4) for the design's parameters as given.
struct Ref {
    double mh, rd;
    explicit Ref(const Design& d) {
        const double half = kPi / d.p.n;
        const double e_out = (d.p.a0 - d.p.b0) / kQ16, e_in = (d.p.a1 - d.p.b1) / kQ16;
        mh = d.p.m * (e_out - e_in) / (2 * std::tan(half));
        rd = e_out / (2 * std::sin(half));
    }
    void fk(double b1, double b2, double* x, double* y) const {
        const double s1 = std::sin(b1 / 2), s2 = std::sin(b2 / 2);
        const double s = mh * (s1 + s2), th = mh * (s2 - s1) / rd;
        if (std::fabs(th) < 1e-12) {
            *x = 0;
            *y = s;
            return;
        }
        *x = s * (1 - std::cos(th)) / th;
        *y = s * std::sin(th) / th;
    }
    // Returns false when unreachable in the strict S sense (beta range not checked).
    bool ik(double x, double y, double* b1, double* b2) const {
        const double th = 2 * std::atan2(x, y), c = std::hypot(x, y), u = th / 2;
        const double s = u == 0 ? c : c * u / std::sin(u);
        const double s1 = (s - rd * th) / (2 * mh), s2 = (s + rd * th) / (2 * mh);
        if (s1 < 0 || s1 > 1 || s2 < 0 || s2 > 1) return false;
        *b1 = 2 * std::asin(s1);
        *b2 = 2 * std::asin(s2);
        return true;
    }
};

// The modified D-H chain of model.md section 3 (R-P-R), kept as an independent cross-check.
void dh_tip(double s, double th, double* x, double* y) {
    const double theta1 = (kPi - th) / 2;
    const double d2 = std::fabs(th) < 1e-12 ? s : 2 * s / th * std::sin(th / 2);
    *y = d2 * std::sin(theta1);  // first component: axial
    *x = d2 * std::cos(theta1);  // third component: lateral
}

IkStatus ik(const Design& d, double x, double y, double* b1 = nullptr, double* b2 = nullptr) {
    qang_t q1 = 0, q2 = 0;
    const IkStatus st = kin_ik(d, mm(x), mm(y), &q1, &q2);
    if (b1) *b1 = q1 / kQ28;
    if (b2) *b2 = q2 / kQ28;
    return st;
}

// Target for folding angles (b1, b2) from the reference FK.
IkStatus ik_of(const Design& d, double b1, double b2, double* g1 = nullptr, double* g2 = nullptr) {
    double x, y;
    Ref(d).fk(b1, b2, &x, &y);
    return ik(d, x, y, g1, g2);
}

#define CHECK_STATUS(expr, want) CHECK_EQ(static_cast<int>(expr), static_cast<int>(IkStatus::want))
}  // namespace

TEST_CASE("straight tube: Theta = 0 gives equal angles and x = 0") {
    const Design d = make(design_default_params());
    int bad = 0, n = 0;
    double worst = 0;
    for (double b = deg(5); b <= deg(120); b += deg(0.5), ++n) {
        const double y = 2 * Ref(d).mh * std::sin(b / 2);
        qang_t q1 = 0, q2 = 0;
        bad += kin_ik(d, 0, mm(y), &q1, &q2) != IkStatus::ok;
        bad += q1 != q2;
        worst = std::fmax(worst, std::fabs(q1 / kQ28 - b));
        q16_t x, yy;
        qang_t th;
        q16_t s;
        kin_fk(d, q1, q2, &x, &yy, &th, &s);
        bad += x != 0 || th != 0 || std::abs(yy - mm(y)) > 2 || s != yy;
    }
    CHECK(n == 231);
    CHECK(bad == 0);
    CHECK(worst < 2e-7);  // the target's own Q16.16 rounding
}

TEST_CASE("sign convention: x > 0 exactly when beta2 > beta1, down to one LSB") {
    const Design d = make(design_default_params());
    for (q16_t y : {mm(60), mm(120), mm(200)}) {
        for (q16_t x : {1, 2, 7, 100, 6553, 65536}) {
            qang_t a1 = 0, a2 = 0;
            CHECK_STATUS(kin_ik(d, x, y, &a1, &a2), ok);
            CHECK(a2 > a1);
            CHECK_STATUS(kin_ik(d, -x, y, &a1, &a2), ok);
            CHECK(a1 > a2);
        }
    }
}

TEST_CASE("mirror symmetry in x is exact") {
    const Design d = make(design_default_params());
    std::mt19937_64 rng(11);
    std::uniform_real_distribution<double> ub(deg(5), deg(120));
    int checked = 0, asymmetric = 0;
    for (int i = 0; i < 5000; ++i) {
        double x, y;
        Ref(d).fk(ub(rng), ub(rng), &x, &y);
        qang_t a1 = 0, a2 = 0, c1 = 0, c2 = 0;
        const IkStatus s1 = kin_ik(d, mm(x), mm(y), &a1, &a2);
        const IkStatus s2 = kin_ik(d, -mm(x), mm(y), &c1, &c2);
        if (s1 != IkStatus::ok) continue;
        ++checked;
        q16_t fx1, fy1, fx2, fy2;
        qang_t t1, t2;
        kin_fk(d, a1, a2, &fx1, &fy1, &t1, nullptr);
        kin_fk(d, a2, a1, &fx2, &fy2, &t2, nullptr);
        asymmetric += s2 != IkStatus::ok || a1 != c2 || a2 != c1 || fx1 != -fx2 || fy1 != fy2 || t1 != -t2;
    }
    CHECK(checked > 4900);
    CHECK(asymmetric == 0);
}

TEST_CASE("FK(IK(p)) = p and IK matches the double model over the folding box") {
    struct Case { DesignParams p; const char* name; };
    const Case cases[] = {
        {design_default_params(), "default"},
        {unit(3, 8, 42.5, 5.0, 60.0, 5, 120), "n=3"},
        {unit(12, 8, 42.5, 15.0, 60.0, 5, 120), "n=12"},
        {unit(6, 1, 42.5, 15.0, 60.0, 5, 120), "m=1"},
        {unit(6, 13, 42.5, 15.0, 60.0, 5, 120), "m=13 (216 deg)"},
        {unit(8, 4, 30.0, 20.0, 50.0, 0, 170), "range [0, 170]"},
    };
    for (const Case& c : cases) {
        const Design d = make(c.p);
        const Ref ref(d);
        std::mt19937_64 rng(12);
        const double lo = c.p.beta_min / kQ28, hi = c.p.beta_max / kQ28;
        std::uniform_real_distribution<double> ub(lo, hi);
        double worst_beta = 0, worst_tip = 0, worst_fk = 0, worst_dh = 0;
        int refused = 0;
        for (int i = 0; i < 20000; ++i) {
            const double b1 = ub(rng), b2 = ub(rng);
            double x, y;
            ref.fk(b1, b2, &x, &y);
            double r1, r2;
            if (!ref.ik(x / 1.0, y, &r1, &r2)) continue;
            qang_t q1 = 0, q2 = 0;
            if (kin_ik(d, mm(x), mm(y), &q1, &q2) != IkStatus::ok) {
                ++refused;
                continue;
            }
            // Against the double IK of the same (rounded) target.
            ref.ik(mm(x) / kQ16, mm(y) / kQ16, &r1, &r2);
            worst_beta = std::fmax(worst_beta, std::fmax(std::fabs(q1 / kQ28 - r1), std::fabs(q2 / kQ28 - r2)));
            double tx, ty;
            ref.fk(q1 / kQ28, q2 / kQ28, &tx, &ty);
            worst_tip = std::fmax(worst_tip, std::hypot(tx - mm(x) / kQ16, ty - mm(y) / kQ16));
            q16_t fx, fy;
            qang_t th;
            q16_t s;
            kin_fk(d, q1, q2, &fx, &fy, &th, &s);
            worst_fk = std::fmax(worst_fk, std::hypot(fx / kQ16 - tx, fy / kQ16 - ty));
            double dx, dy;
            dh_tip(s / kQ16, th / kQ28, &dx, &dy);
            worst_dh = std::fmax(worst_dh, std::hypot(dx - fx / kQ16, dy - fy / kQ16));
        }
        CHECK(worst_dh < 1e-4);  // the D-H chain of the fixed-point arc lands on the same tip
        MESSAGE(doctest::String(c.name) << ": beta err " << worst_beta * 180 / kPi << " deg, IK tip err " << worst_tip
                       << " mm, FK err " << worst_fk << " mm, refused " << refused);
        CHECK(worst_beta < deg(1e-4));
        CHECK(worst_tip < 1e-4);
        CHECK(worst_fk < 1e-4);
        CHECK(refused == 0);
    }
}

TEST_CASE("origin and behind the base are unreachable, outputs untouched") {
    const Design d = make(design_default_params());
    qang_t b1 = 12345, b2 = -6789;
    CHECK_STATUS(kin_ik(d, 0, 0, &b1, &b2), origin);
    CHECK_STATUS(kin_ik(d, 0, -mm(100), &b1, &b2), behind_base);
    CHECK_STATUS(kin_ik(d, 0, -1, &b1, &b2), behind_base);
    CHECK_STATUS(kin_ik(d, 1, -mm(100), &b1, &b2), theta_max);
    CHECK_STATUS(kin_ik(d, mm(100), -mm(1), &b1, &b2), theta_max);
    CHECK(b1 == 12345);
    CHECK(b2 == -6789);
}

TEST_CASE("just inside and just outside each folding limit") {
    const Design d = make(design_default_params());
    const double lo = d.p.beta_min / kQ28, hi = d.p.beta_max / kQ28, mid = deg(60);
    double g1, g2;
    // On the limit and within the tolerance: reachable, clamped onto the limit exactly.
    CHECK_STATUS(ik_of(d, lo, mid, &g1, &g2), ok);
    CHECK_STATUS(ik_of(d, lo - 0.5 * kTol, mid, &g1, &g2), ok);
    CHECK(rad(g1) == d.p.beta_min);
    CHECK_STATUS(ik_of(d, mid, hi + 0.5 * kTol, &g1, &g2), ok);
    CHECK(rad(g2) == d.p.beta_max);
    CHECK_STATUS(ik_of(d, hi + 0.5 * kTol, mid, &g1, &g2), ok);
    CHECK(rad(g1) == d.p.beta_max);
    CHECK_STATUS(ik_of(d, mid, lo - 0.5 * kTol, &g1, &g2), ok);
    CHECK(rad(g2) == d.p.beta_min);
    // Just beyond the tolerance.
    CHECK_STATUS(ik_of(d, lo - 2 * kTol, mid), beta1_below_min);
    CHECK_STATUS(ik_of(d, hi + 2 * kTol, mid), beta1_above_max);
    CHECK_STATUS(ik_of(d, mid, lo - 2 * kTol), beta2_below_min);
    CHECK_STATUS(ik_of(d, mid, hi + 2 * kTol), beta2_above_max);
    // Just inside the range.
    CHECK_STATUS(ik_of(d, lo + 2 * kTol, hi - 2 * kTol, &g1, &g2), ok);
    CHECK(std::fabs(g1 - (lo + 2 * kTol)) < 0.2 * kTol);
    CHECK(std::fabs(g2 - (hi - 2 * kTol)) < 0.2 * kTol);
    // Both folding-limit corners (Theta = +-Theta_max) are reachable.
    CHECK_STATUS(ik_of(d, lo, hi), ok);
    CHECK_STATUS(ik_of(d, hi, lo), ok);
}

TEST_CASE("S limits and Theta_max name the limit crossed") {
    const Design d = make(design_default_params());
    const double mh = Ref(d).mh, rd = Ref(d).rd;
    // Target of a pair of S values (possibly outside [0, 1]) through s and Theta.
    auto target = [&](double s1, double s2, double* x, double* y) {
        const double s = mh * (s1 + s2), th = mh * (s2 - s1) / rd;
        *x = s * (1 - std::cos(th)) / th;
        *y = s * std::sin(th) / th;
    };
    double x, y;
    target(-0.01, 0.6, &x, &y);
    CHECK_STATUS(ik(d, x, y), s1_below_0);
    target(1.01, 0.6, &x, &y);
    CHECK_STATUS(ik(d, x, y), s1_above_1);
    target(0.6, -0.01, &x, &y);
    CHECK_STATUS(ik(d, x, y), s2_below_0);
    target(0.6, 1.01, &x, &y);
    CHECK_STATUS(ik(d, x, y), s2_above_1);
    // Below beta_min but S >= 0: beta1 limit.
    target(0.01, 0.6, &x, &y);
    CHECK_STATUS(ik(d, x, y), beta1_below_min);
    // Theta just beyond the widened Theta_max, on a ray: refused before any polynomial.
    const double tl = d.theta_lim / kQ28;
    const double u_out = tl / 2 + 1e-6, u_in = d.theta_max / kQ28 / 2 - 1e-6;
    CHECK_STATUS(ik(d, 50 * std::sin(u_out), 50 * std::cos(u_out)), theta_max);
    CHECK_STATUS(ik(d, -50 * std::sin(u_out), 50 * std::cos(u_out)), theta_max);
    CHECK(ik(d, 50 * std::sin(u_in), 50 * std::cos(u_in)) != IkStatus::theta_max);
    // Far targets saturate to a status, never wrap into a reachable one.
    qang_t b1 = 1, b2 = 2;
    CHECK_STATUS(kin_ik(d, INT32_MAX, INT32_MAX, &b1, &b2), s1_above_1);
    CHECK_STATUS(kin_ik(d, INT32_MIN, INT32_MAX, &b1, &b2), s1_above_1);
    CHECK_STATUS(kin_ik(d, 0, INT32_MAX, &b1, &b2), s1_above_1);
    CHECK_STATUS(kin_ik(d, INT32_MIN, INT32_MIN, &b1, &b2), theta_max);
    CHECK_STATUS(kin_ik(d, 0, INT32_MIN, &b1, &b2), behind_base);
    CHECK(b1 == 1);
    CHECK(b2 == 2);
}

TEST_CASE("status texts and beta range check") {
    for (int s = 0; s <= static_cast<int>(IkStatus::beta2_above_max); ++s) {
        CHECK(std::strlen(ik_status_text(static_cast<IkStatus>(s))) > 1);
    }
    const Design d = make(design_default_params());
    const qang_t mid = rad(deg(60));
    CHECK_STATUS(kin_check_beta(d, mid, mid), ok);
    CHECK_STATUS(kin_check_beta(d, d.beta_lo, d.beta_hi), ok);
    CHECK_STATUS(kin_check_beta(d, d.beta_lo - 1, mid), beta1_below_min);
    CHECK_STATUS(kin_check_beta(d, d.beta_hi + 1, mid), beta1_above_max);
    CHECK_STATUS(kin_check_beta(d, mid, d.beta_lo - 1), beta2_below_min);
    CHECK_STATUS(kin_check_beta(d, mid, d.beta_hi + 1), beta2_above_max);
}

TEST_CASE("FK clamps angles onto the folding range, as the host does within the tolerance") {
    const Design d = make(design_default_params());
    q16_t x1, y1, x2, y2, x3, y3;
    kin_fk(d, INT32_MIN, INT32_MAX, &x1, &y1, nullptr, nullptr);
    kin_fk(d, d.p.beta_min, d.p.beta_max, &x2, &y2, nullptr, nullptr);
    kin_fk(d, d.beta_lo, d.beta_hi, &x3, &y3, nullptr, nullptr);
    CHECK(x1 == x2);
    CHECK(y1 == y2);
    CHECK(x3 == x2);
    CHECK(y3 == y2);
    CHECK(x1 > 0);
    // One LSB inside the range is not clamped.
    kin_fk(d, d.p.beta_min + (1 << 12), d.p.beta_max, &x3, &y3, nullptr, nullptr);
    CHECK(x3 != x2);
}

TEST_CASE("a folding range reaching 0 and 180 deg: reachable to the ends, resolution as documented") {
    const Design d = make(unit(8, 4, 30.0, 20.0, 50.0, 0, 180));
    const Ref ref(d);
    std::mt19937_64 rng(13);
    std::uniform_real_distribution<double> near_pi(deg(170), kPi), near_0(0, deg(10)), any(0, kPi);
    const double eps_s = 8.0 / 1073741824.0;  // S to 8 LSB
    int refused = 0, too_far = 0;
    for (int i = 0; i < 20000; ++i) {
        const double b1 = i % 3 == 0 ? near_pi(rng) : (i % 3 == 1 ? near_0(rng) : any(rng));
        const double b2 = i % 2 == 0 ? near_pi(rng) : any(rng);
        double x, y, r1, r2;
        ref.fk(b1, b2, &x, &y);
        if (!ref.ik(mm(x) / kQ16, mm(y) / kQ16, &r1, &r2)) continue;  // the rounding left [0, 1]
        qang_t q1 = 0, q2 = 0;
        if (kin_ik(d, mm(x), mm(y), &q1, &q2) != IkStatus::ok) {
            ++refused;
            continue;
        }
        const double r[2] = {r1, r2}, q[2] = {q1 / kQ28, q2 / kQ28};
        for (int k = 0; k < 2; ++k) {
            const double c = std::cos(r[k] / 2);
            const double bound = std::fmin(2 * eps_s / c, 2 * std::sqrt(2 * eps_s)) + 1e-7;
            too_far += std::fabs(q[k] - r[k]) > bound;
        }
    }
    CHECK(refused == 0);
    CHECK(too_far == 0);
    // Exactly straight and fully unfolded: S = 1 on both sides.
    qang_t q1 = 0, q2 = 0;
    CHECK_STATUS(kin_ik(d, 0, d.two_mh, &q1, &q2), ok);
    CHECK(std::abs(q1 - QANG_PI) <= 1);  // 2 * round(pi/2), one LSB from round(pi)
    CHECK(std::abs(q2 - QANG_PI) <= 1);
    CHECK_STATUS(kin_ik(d, 0, d.two_mh + 64, &q1, &q2), s1_above_1);
}
