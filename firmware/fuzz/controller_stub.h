// A stand-in for miura::Controller for the fast fuzz targets: the command layer (line
// assembler, JSON parsing, argument conversion, dispatcher, reply writer, CAN mapping) runs
// against it with no servo loop, bus or plant behind, so an input costs microseconds.
// controller_stub.cpp defines Controller's public methods in place of controller.cpp (link one
// or the other). Each call answers from a script taken from the input, so every refusal path
// of the handlers is reached, and the status reports scripted states and numbers. The stub
// checks what the command layer hands it (segment in range, ms >= -1, a valid configuration,
// a known grasp action) and counts what it accepted and refused, for the targets' checks that
// a refused request changed nothing and that an accepted change is never answered as refused.
#pragma once

#include <stddef.h>
#include <stdint.h>

#include "controller.h"

namespace stubctl {

struct Counts {
    uint32_t accepted;  // calls that would change the controller, and that it accepted
    uint32_t refused;   // calls that the stub refused (Err != ok)
};

// Starts a new input: the controller of `kind` at its defaults, answering from script[0..n)
// (cycled; an empty script accepts everything).
void reset(miura::Controller& ctl, miura::RigKind kind, const uint8_t* script, size_t n);

Counts counts();

}  // namespace stubctl
