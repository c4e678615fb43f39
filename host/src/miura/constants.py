"""Constants shared by the host and the firmware.

The firmware never types these numbers itself: ``python -m miura.codegen`` writes them into
firmware/lib/miura_core/src/model_constants_gen.h, and a host test fails when the committed
header drifts from this file.
"""

from __future__ import annotations

import math

# Reachability at the folding limits is decided with this tolerance, on both sides, so that the
# float64 host and the fixed-point firmware never disagree about a target on the boundary
# (model.md section 4). A folding angle within it outside the range is clamped onto the limit.
BOUNDARY_TOL_DEG: float = 1e-4

# Integer major version of the command protocol, reported by `hello`.
PROTO_MAJOR: int = 1

# Protocol argument ranges (protocol-core.md, "Units"): values outside are bad_arg, values
# inside that the design cannot reach are unreachable.
LENGTH_LIMIT_MM: float = 10000.0
BETA_ARG_RANGE_DEG: tuple[float, float] = (0.0, 180.0)

# The same tolerance in radians, the unit of the model's math.
BOUNDARY_TOL_RAD: float = math.radians(BOUNDARY_TOL_DEG)
