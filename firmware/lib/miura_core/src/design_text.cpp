// design_error_text, alone in its translation unit: a unit's string literals are linked or dropped
// together, so an image that never prints this text (the AVR one, where literals take RAM)
// links none of it.
#include "design.h"
#include "model_constants_gen.h"

namespace miura {

const char* design_error_text(DesignError e) {
    switch (e) {
        case DesignError::ok: return "ok";
        case DesignError::n: return "n must be in [3, 64]";
        case DesignError::m: return "m must be in [1, 1000]";
        case DesignError::a0: return "a0 must be in (0, 2048] mm";
        case DesignError::b0: return "b0 must be in (0, 2048] mm";
        case DesignError::a1: return "a1 must be in (0, 2048] mm";
        case DesignError::b1: return "b1 must be in (0, 2048] mm";
        case DesignError::rectangle: return "a0 + b0 must equal a1 + b1 (the unit is a rectangle)";
        case DesignError::e_in: return "inner edge a1 - b1 must be positive";
        case DesignError::e_out_le_e_in: return "outer edge a0 - b0 must exceed inner edge a1 - b1";
        case DesignError::beta_min: return "beta_min must be in [0, 180] deg";
        case DesignError::beta_max: return "beta_max must be in [0, 180] deg";
        case DesignError::beta_range: return "beta_min must be below beta_max";
        case DesignError::size: return "tube length 2*m*h must be in [1, 4096] mm";
        case DesignError::radius: return "outer radius r_d = (a0 - b0) / (2 sin(pi/n)) must be in [1, 4096] mm";
        case DesignError::theta_max: return MIURA_THETA_MAX_LIMIT_TEXT;  // the host's message too
    }
    return "unknown design error";
}

}  // namespace miura
