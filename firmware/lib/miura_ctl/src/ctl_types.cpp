// The defaults of the request types in ctl_types.h (apart from controller.cpp, so that the
// command layer links without the controller: the fast fuzz targets' stub).
#include "ctl_types.h"

namespace miura {

void grasp_params_default(GraspParams* p) {
    p->cycle_ms = -1;
    p->preload = -1;
    p->open_theta = 0;
    p->close_theta = GRASP_CLOSE_AT_LIMIT;
    p->fingers = 0;
    p->speed = -1;
    p->contact_err = -1;
    p->contact_load = -1;
}

}  // namespace miura
