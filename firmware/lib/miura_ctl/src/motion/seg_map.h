// How the configuration's servos drive each segment: the glue between the rig layout
// (Config) and miura_core's tendon math (tendon.h), which this file calls and never restates.
//   continuum segment: two servos, one per tendon side, both folding angles free
//   gripper finger:    one servo, bend Theta only; antagonistic or single-tendon routing
#pragma once

#include <stdint.h>

#include "config.h"
#include "design.h"
#include "fixed.h"
#include "kinematics.h"

namespace miura {

// Servo angle that servo s needs for its segment at folding angles (b1, b2). False when the
// pose cannot be held by this servo's tendon (slack) or the math saturates.
bool segmap_servo_q(const Config& c, const Design& d, const ServoConfig& s, qang_t b1, qang_t b2, qang_t* q);

// Folding angles of segment seg estimated from its servos' angles (q indexed like
// c.servo[]). False when a needed servo angle maps outside the tube's range.
bool segmap_estimate(const Config& c, const Design& d, uint8_t seg, const qang_t* q, qang_t* b1, qang_t* b2);

// Folding angles of a one-servo finger bent by theta. ok, or the limit that refuses it
// (a bend that needs a slack tendon to push is refused as well, as s1/s2 out of range).
IkStatus segmap_finger_betas(const Config& c, const Design& d, qang_t theta, qang_t* b1, qang_t* b2);

// The bend Theta of a pair of folding angles.
qang_t segmap_theta(const Design& d, qang_t b1, qang_t b2);

// Bends a one-servo finger can take with this routing.
void segmap_finger_theta_range(const Config& c, const Design& d, qang_t* lo, qang_t* hi);

// Servo angles servo s needs at the two ends of its segment's range of motion, sorted
// (need_lo <= need_hi). False when the layout is unusable (a side that does not exist).
bool segmap_servo_travel(const Config& c, const Design& d, const ServoConfig& s, qang_t* need_lo, qang_t* need_hi);

}  // namespace miura
