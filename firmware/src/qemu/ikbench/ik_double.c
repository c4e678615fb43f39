#include "ik_double.h"

#include <math.h>

int ikd_solve(const IkdDesign* d, double x, double y, double* beta1, double* beta2) {
    if (x == 0.0 && y <= 0.0) {
        return 1;
    }
    const double theta = 2.0 * atan2(x, y);
    if (fabs(theta) > d->theta_max + d->tol) {
        return 2;
    }
    const double c = sqrt(x * x + y * y);
    const double s = (theta == 0.0) ? c : c * (theta / 2.0) / sin(theta / 2.0);
    const double s1 = (s - d->r_d * theta) / (2.0 * d->mh);
    const double s2 = (s + d->r_d * theta) / (2.0 * d->mh);
    if (s1 < 0.0 || s1 > 1.0 || s2 < 0.0 || s2 > 1.0) {
        return 3;
    }
    double b1 = 2.0 * asin(s1);
    double b2 = 2.0 * asin(s2);
    const double lo = d->beta_min - d->tol;
    const double hi = d->beta_max + d->tol;
    if (b1 < lo || b1 > hi || b2 < lo || b2 > hi) {
        return 4;
    }
    /* Inside the tolerance band: onto the limit, as the fixed-point solver and the host do. */
    b1 = b1 < d->beta_min ? d->beta_min : (b1 > d->beta_max ? d->beta_max : b1);
    b2 = b2 < d->beta_min ? d->beta_min : (b2 > d->beta_max ? d->beta_max : b2);
    *beta1 = b1;
    *beta2 = b2;
    return 0;
}
