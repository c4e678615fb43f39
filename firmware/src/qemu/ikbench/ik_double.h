/* Bench-only reference: the closed-form IK of model.md section 4 in plain C double precision,
   written formula for formula (atan2, sqrt, sin, asin), with the same refusals as the fixed-point
   miura::kin_ik. It is what a straightforward port would run; tools/bench/ik_cost compares the two
   on the same Cortex-M3 with the same compiler and flags. Not part of the firmware. */
#ifndef IK_DOUBLE_H
#define IK_DOUBLE_H

#ifdef __cplusplus
extern "C" {
#endif

/* Design constants, derived on the host (model.md sections 1-3); lengths mm, angles rad. */
typedef struct {
    double mh;        /* m * h */
    double r_d;       /* tendon distance from the axis */
    double beta_min;  /* folding range */
    double beta_max;
    double theta_max; /* largest |Theta| of the folding range */
    double tol;       /* boundary tolerance, rad (the shared 1e-4 deg) */
} IkdDesign;

/* 0 = reachable; otherwise the first limit crossed: 1 origin or behind the base, 2 |Theta|,
   3 S_i outside [0, 1], 4 beta_i outside the folding range. Outputs untouched unless 0. */
int ikd_solve(const IkdDesign* d, double x, double y, double* beta1, double* beta2);

#ifdef __cplusplus
}
#endif

#endif
