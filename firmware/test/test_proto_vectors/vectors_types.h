// Shapes of the generated golden vectors (vectors_gen.h).
#pragma once

struct GoldenVector {
    const char* name;
    const char* request;
    const char* reply;
    const char* msg_has[3];
    const char* absent[2];
    const char* ignore[3];
};

// One step of a scripted sequence: send a line and match its reply (expect: a JSON object whose
// fields must all be in the reply), or let time pass, or poll status until it matches.
struct SeqStep {
    const char* send;
    const char* expect;
    int advance_ms;
    const char* until;
    int within_ms;
};

struct Sequence {
    const char* name;
    const char* rig;
    const SeqStep* steps;
    int nsteps;
};
