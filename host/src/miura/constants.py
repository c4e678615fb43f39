"""Constants shared by the host and the firmware.

The firmware never types these numbers itself: ``python -m miura.codegen`` writes them into
firmware/lib/miura_core/src/model_constants_gen.h, and a host test fails when the committed
header drifts from this file.
"""

from __future__ import annotations

import math

from miura.protocol import generated as _protocol_generated

# Reachability at the folding limits is decided with this tolerance, on both sides, so that the
# float64 host and the fixed-point firmware never disagree about a target on the boundary
# (model.md section 4). A folding angle within it outside the range is clamped onto the limit.
BOUNDARY_TOL_DEG: float = 1e-4

# The largest bending range a design may have: Theta_max widened by the boundary tolerance (the
# IK's first check, kinematics.theta_limit) must not exceed it. The firmware evaluates u/sin(u),
# u = Theta/2, as a polynomial valid for |u| <= 2 rad (fixmath.h FX_ARC_U_MAX), i.e. |Theta| <= 4 rad
# = 229.18 deg; 229 deg keeps inside that after rounding. Host and firmware refuse the same designs.
THETA_MAX_LIMIT_DEG: float = 229.0
# What both sides say when refusing such a design (parameter beta_max; design.cpp's theta_max text).
THETA_MAX_LIMIT_TEXT: str = f"bending range Theta_max exceeds {THETA_MAX_LIMIT_DEG:g} deg (firmware IK domain)"

# a0 + b0 = a1 + b1 (the unit is a rectangle) is checked on the lengths as the controller holds
# them (Q16.16 mm), to this many LSB = 4.6e-5 mm: four decimal inputs each rounded by up to half
# an LSB never fail it, so a design exact in decimal is never refused for its rounding.
RECTANGLE_TOL_Q16: int = 3

# Integer major version of the command protocol, reported by `hello`: protocol/commands.toml is
# its one source (through the generated module), re-exported here for the model's codegen.
PROTO_MAJOR: int = _protocol_generated.PROTO_MAJOR

# Protocol argument ranges (protocol-core.md, "Units"): values outside are bad_arg, values
# inside that the design cannot reach are unreachable.
LENGTH_LIMIT_MM: float = 10000.0
BETA_ARG_RANGE_DEG: tuple[float, float] = (0.0, 180.0)

# The same tolerance in radians, the unit of the model's math.
BOUNDARY_TOL_RAD: float = math.radians(BOUNDARY_TOL_DEG)
