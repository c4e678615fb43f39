// tendon_status_text, alone in its translation unit: a unit's string literals are linked or dropped
// together, so an image that never prints this text (the AVR one, where literals take RAM)
// links none of it.
#include "tendon.h"

namespace miura {

const char* tendon_status_text(TendonStatus s) {
    switch (s) {
        case TendonStatus::ok: return "ok";
        case TendonStatus::beta_below_min: return "beta below beta_min";
        case TendonStatus::beta_above_max: return "beta above beta_max";
        case TendonStatus::beta1_below_min: return "beta1 below beta_min";
        case TendonStatus::beta1_above_max: return "beta1 above beta_max";
        case TendonStatus::beta2_below_min: return "beta2 below beta_min";
        case TendonStatus::beta2_above_max: return "beta2 above beta_max";
        case TendonStatus::servo_below_min: return "servo angle below its minimum";
        case TendonStatus::servo_above_max: return "servo angle above its maximum";
        case TendonStatus::slack: return "tendon would have to push (slack)";
        case TendonStatus::servo_cal: return "invalid servo calibration";
    }
    return "unknown tendon status";
}

}  // namespace miura
