#!/usr/bin/env python3
"""Write protocol/vectors/stateless.json: golden request -> reply lines for the stateless commands.

    tools/gen_vectors.py          write the file
    tools/gen_vectors.py --check  exit 1 when the committed file differs

The ik/fk numbers come from the host's float64 model (miura.model) on the default gripper
design; the firmware must match them within the stated tolerance. Error vectors are listed here
by hand, one per way of being wrong. Comparison rules (for both sides) are in the file itself.
"""
from __future__ import annotations

import argparse
import json
import math
import sys
from pathlib import Path
from typing import Any

ROOT = Path(__file__).resolve().parent.parent
sys.path.insert(0, str(ROOT / "host" / "src"))

from miura.model.design import load_design  # noqa: E402
from miura.model.kinematics import Unreachable, check_betas, fk, ik  # noqa: E402
from miura.protocol import generated as G  # noqa: E402

OUT = ROOT / "protocol" / "vectors" / "stateless.json"
SEQ = ROOT / "protocol" / "vectors" / "sequences.json"
CANV = ROOT / "protocol" / "vectors" / "can.json"
HDR = ROOT / "firmware" / "test" / "test_proto_vectors" / "vectors_gen.h"
CAN_HDR = ROOT / "firmware" / "test" / "test_can" / "can_vectors_gen.h"
RULES = {
    "numbers": "every number in the reply within tolerance (mm for lengths, deg for angles); ids and integers exact",
    "strings": "exact, except msg (free text) and the fields listed in ignore",
    "msg_has": "when given, each listed substring must occur in msg",
    "absent": "keys that must not be in the reply (an id that was invalid is never echoed)",
}


def num(v: float) -> float:
    return round(v, 6) + 0.0


def line(obj: dict[str, Any]) -> str:
    return json.dumps(obj, separators=(",", ":"))


def err(request: str, code: str, name: str, id_: int | None = None, msg_has: list[str] | None = None,
        absent: list[str] | None = None, limit: str | None = None) -> dict[str, Any]:
    rep: dict[str, Any] = {} if id_ is None else {"id": id_}
    rep.update({"ok": False, "error": code})
    if limit is not None:
        rep["limit"] = limit
    rep["msg"] = ""
    v: dict[str, Any] = {"name": name, "request": request, "reply": line(rep)}
    if msg_has:
        v["msg_has"] = msg_has
    if absent or id_ is None:
        v["absent"] = absent or ["id"]
    return v


def vectors() -> list[dict[str, Any]]:
    d = load_design(kind="gripper")
    out: list[dict[str, Any]] = []
    out.append({"name": "hello", "request": '{"id":1,"cmd":"hello"}',
                "reply": line({"id": 1, "ok": True, "proto": G.PROTO_MAJOR, "minor": G.PROTO_MINOR, "segments": 3,
                               "max_line": G.PROTO_MAX_LINE, "kind": "gripper", "fw": "", "build": "", "window": 8, "reset": "unknown"}), "ignore": ["fw", "build", "reset"]})
    out.append({"name": "hello without id", "request": '{"cmd":"hello"}',
                "reply": line({"ok": True, "proto": G.PROTO_MAJOR, "minor": G.PROTO_MINOR, "segments": 3,
                               "max_line": G.PROTO_MAX_LINE, "kind": "gripper", "fw": "", "build": "", "window": 8, "reset": "unknown"}), "ignore": ["fw", "build", "reset"],
                "absent": ["id"]})
    # fk over the folding range, then ik of the same tips back.
    pairs = [(60, 60), (5, 5), (120, 120), (30, 90), (90, 30), (5, 120), (120, 5), (45.5, 100.25), (10, 11),
             (119.5, 119.5), (7, 118)]
    for i, (b1, b2) in enumerate(pairs):
        r = fk(d, math.radians(b1), math.radians(b2))
        req = line({"id": 100 + i, "cmd": "fk", "seg": i % 3, "beta": [b1, b2]})
        rep = {"id": 100 + i, "ok": True, "x": num(r.x), "y": num(r.y), "theta": num(math.degrees(r.theta)), "s": num(r.s)}
        out.append({"name": f"fk {b1},{b2}", "request": req, "reply": line(rep)})
        if 120 in (b1, b2):
            # On beta_max itself the 4-decimal tip lands a hair outside; the firmware's IK refuses
            # those within the 1e-4 deg band (reported to the core), so IK vectors stay inside.
            continue
        x, y = round(r.x, 4), round(r.y, 4)
        k1, k2 = ik(d, x, y)
        req = line({"id": 200 + i, "cmd": "ik", "seg": 0, "x": x, "y": y})
        out.append({"name": f"ik of fk {b1},{b2}", "request": req,
                    "reply": line({"id": 200 + i, "ok": True, "beta": [num(math.degrees(k1)), num(math.degrees(k2))]})})
    # Number syntax: exponents, negative zero, many digits - all the same target (0, 120).
    for i, (xs, ys) in enumerate([("0", "1.2e2"), ("-0.0", "120.000000000000000000001"), ("0e5", "1200E-1"),
                                  ("0.0", "12e+1")]):
        req = '{"id":%d,"cmd":"ik","seg":0,"x":%s,"y":%s}' % (300 + i, xs, ys)
        out.append({"name": f"ik number syntax {xs} {ys}", "request": req,
                    "reply": line({"id": 300 + i, "ok": True, "beta": [60.0, 60.0]})})
    # Unreachable, each naming its limit.
    for i, (x, y) in enumerate([(0, 0), (0, -50), (-150, -10), (100, 20), (0, 250), (-3, 9), (5, 240), (0, 5),
                                (0, 239.9), (-1, 15), (40, 200)]):
        try:
            ik(d, x, y)
            raise SystemExit(f"({x}, {y}) was meant to be unreachable")
        except Unreachable as e:
            limit = e.limit
        out.append(err(line({"id": 400 + i, "cmd": "ik", "seg": 0, "x": x, "y": y}), "unreachable",
                       f"ik unreachable {limit}", 400 + i, msg_has=[limit], limit=limit))
    for i, (b1, b2) in enumerate([(2, 60), (60, 130), (0, 0), (180, 180)]):
        try:
            check_betas(d, math.radians(b1), math.radians(b2))
            raise SystemExit("meant to be outside")
        except Unreachable as e:
            limit = e.limit
        out.append(err(line({"id": 450 + i, "cmd": "fk", "seg": 0, "beta": [b1, b2]}), "unreachable",
                       f"fk outside folding range {limit}", 450 + i, msg_has=[limit], limit=limit))
    # Errors of framing and parsing.
    out.append(err('{"id":1,"cmd":"hello"', "parse_error", "unterminated object"))
    out.append(err('not json', "parse_error", "not JSON"))
    out.append(err('[1,2]', "parse_error", "array, not an object"))
    out.append(err('{"id":1,"cmd":"hello",}', "parse_error", "trailing comma"))
    out.append(err('{"id":1 "cmd":"hello"}', "parse_error", "missing comma"))
    out.append(err('{"id":01,"cmd":"hello"}', "parse_error", "leading zero is not JSON"))
    out.append(err('{"id":1,"cmd":"ik","seg":0,"x":NaN,"y":1}', "parse_error", "NaN is not JSON"))
    out.append(err('{"id":1,"cmd":"hello"}{"id":2,"cmd":"hello"}', "parse_error", "two objects on one line"))
    # Unclosed brackets take a byte a token: the token array runs out before the text ends.
    out.append(err('{"id":1,"a":' + "[" * 140 + "}", "parse_error", "unclosed brackets beyond the token array"))
    out.append(err('{"id":1,"cmd":"hello","pad":"' + "x" * 300 + '"}', "line_too_long", "line too long"))
    # Command errors.
    out.append(err('{"id":5,"cmd":"fly"}', "unknown_cmd", "unknown command", 5))
    out.append(err('{"id":5,"cmd":"HELLO"}', "unknown_cmd", "commands are case-sensitive", 5))
    out.append(err('{"id":5}', "bad_arg", "missing cmd", 5, msg_has=["cmd"]))
    out.append(err('{"id":5,"cmd":7}', "bad_arg", "cmd not a string", 5, msg_has=["cmd"]))
    out.append(err('{"id":5,"cmd":"hello","cmd":"hello"}', "bad_arg", "duplicated cmd", 5, msg_has=["cmd"]))
    # Invalid ids: refused, never echoed.
    for i, idv in enumerate(["-1", "2147483648", "1.5", "1e2", '"7"', "null", "true", "[1]"]):
        out.append(err('{"id":%s,"cmd":"hello"}' % idv, "bad_arg", f"invalid id {idv}", msg_has=["id"]))
    out.append(err('{"id":1,"id":2,"cmd":"hello"}', "bad_arg", "duplicated id", msg_has=["id"]))
    out.append({"name": "largest id", "request": '{"id":2147483647,"cmd":"hello"}',
                "reply": line({"id": 2147483647, "ok": True, "proto": G.PROTO_MAJOR, "minor": G.PROTO_MINOR,
                               "segments": 3, "max_line": G.PROTO_MAX_LINE, "kind": "gripper", "fw": "", "build": "", "window": 8,
                               "reset": "unknown"}),
                "ignore": ["fw", "build", "reset"]})
    # Argument errors.
    ba = [
        ('{"id":6,"cmd":"ik","seg":0,"x":1}', "missing field", ["y"]),
        ('{"id":6,"cmd":"ik","seg":0,"x":1,"y":2,"z":3}', "unknown field", ["z"]),
        ('{"id":6,"cmd":"hello","extra":1}', "unknown field on a command without arguments", ["extra"]),
        ('{"id":6,"cmd":"ik","seg":0,"x":1,"x":1,"y":2}', "duplicated field", ["x"]),
        ('{"id":6,"cmd":"ik","seg":0,"x":"1","y":2}', "string for a number", ["x"]),
        ('{"id":6,"cmd":"ik","seg":0,"x":null,"y":2}', "null for a number", ["x"]),
        ('{"id":6,"cmd":"ik","seg":0,"x":true,"y":2}', "bool for a number", ["x"]),
        ('{"id":6,"cmd":"ik","seg":0,"x":[1],"y":2}', "array for a number", ["x"]),
        ('{"id":6,"cmd":"ik","seg":1.0,"x":0,"y":120}', "non-integer literal for an integer", ["seg"]),
        ('{"id":6,"cmd":"ik","seg":1e0,"x":0,"y":120}', "exponent for an integer", ["seg"]),
        ('{"id":6,"cmd":"ik","seg":-1,"x":0,"y":120}', "negative seg", ["seg"]),
        ('{"id":6,"cmd":"ik","seg":3,"x":0,"y":120}', "seg beyond the rig", ["seg"]),
        ('{"id":6,"cmd":"ik","seg":8,"x":0,"y":120}', "seg beyond the type", ["seg"]),
        ('{"id":6,"cmd":"ik","seg":99999999999999999999,"x":0,"y":120}', "seg beyond int64", ["seg"]),
        ('{"id":6,"cmd":"ik","seg":0,"x":10000.000001,"y":120}', "length just over 10000 mm", ["x", "10000"]),
        ('{"id":6,"cmd":"ik","seg":0,"x":0,"y":-1e5}', "length beyond -10000 mm with an exponent", ["y"]),
        ('{"id":6,"cmd":"ik","seg":0,"x":0,"y":1e400}', "huge exponent", ["y"]),
        ('{"id":6,"cmd":"fk","seg":0,"beta":[60,180.000001]}', "folding angle just over 180", ["beta", "180"]),
        ('{"id":6,"cmd":"fk","seg":0,"beta":[-1e-30,60]}', "folding angle a hair below 0", ["beta"]),
        ('{"id":6,"cmd":"fk","seg":0,"beta":[60]}', "beta with one element", ["beta"]),
        ('{"id":6,"cmd":"fk","seg":0,"beta":[60,60,60]}', "beta with three elements", ["beta"]),
        ('{"id":6,"cmd":"fk","seg":0,"beta":60}', "beta not an array", ["beta"]),
        ('{"id":6,"cmd":"fk","seg":0,"beta":["60",60]}', "beta element a string", ["beta"]),
        ('{"id":6,"cmd":"fk","seg":0,"beta":[[60],60]}', "beta element an array", ["beta"]),
        ('{"id":6,"cmd":"move","seg":0,"x":0,"y":120,"ms":-5}', "negative duration", ["ms"]),
        ('{"id":6,"cmd":"move","seg":0,"x":0,"y":120,"ms":100.5}', "fractional duration", ["ms"]),
        ('{"id":6,"cmd":"grasp","action":"squeeze"}', "unknown enum value", ["action"]),
        ('{"id":6,"cmd":"grasp"}', "missing action", ["action"]),
        ('{"id":6,"cmd":"grasp","action":"close","speed":-5}', "grasp speed negative", ["speed", "1"]),
        ('{"id":6,"cmd":"grasp","action":"close","speed":0}', "grasp speed zero", ["speed", "1"]),
        ('{"id":6,"cmd":"grasp","action":"close","speed":450.5}', "grasp speed beyond its type's range", ["speed", "450"]),
        ('{"id":6,"cmd":"grasp","action":"close","speed":60.000001}', "grasp speed above the configured vel_max",
         ["speed", "vel_max", "60"]),
        ('{"id":6,"cmd":"grasp","action":"close","speed":"20"}', "grasp speed a string", ["speed"]),
        ('{"id":6,"cmd":"grasp","action":"close","speed":[20]}', "grasp speed an array", ["speed"]),
        ('{"id":6,"cmd":"grasp","action":"open","speed":20}', "grasp speed with open", ["speed", "close"]),
        ('{"id":6,"cmd":"grasp","action":"release","contact_err":3}', "grasp threshold with release",
         ["contact_err", "close"]),
        ('{"id":6,"cmd":"grasp","action":"close","contact_err":180.5}', "grasp contact_err above 180", ["contact_err", "180"]),
        ('{"id":6,"cmd":"grasp","action":"close","contact_err":0}', "grasp contact_err zero", ["contact_err", "0.1"]),
        ('{"id":6,"cmd":"grasp","action":"close","contact_err":null}', "grasp contact_err null", ["contact_err"]),
        ('{"id":6,"cmd":"grasp","action":"close","contact_load":1001}', "grasp contact_load above 1000",
         ["contact_load", "1000"]),
        ('{"id":6,"cmd":"grasp","action":"close","contact_load":0}', "grasp contact_load zero", ["contact_load"]),
        ('{"id":6,"cmd":"grasp","action":"close","contact_load":2.5}', "grasp contact_load not an integer", ["contact_load"]),
        ('{"id":6,"cmd":"grasp","action":"close","contact_load":true}', "grasp contact_load a bool", ["contact_load"]),
        ('{"id":6,"cmd":"grasp","action":"close","contact_load":300}', "grasp contact_load on a ZP bus",
         ["contact_load", "contact_err"]),
        ('{"id":6,"cmd":"watchdog","ms":60001}', "watchdog beyond 60000 ms", ["ms"]),
        ('{"id":6,"cmd":"config_set","servo":0,"sign":2}', "config value out of range", ["sign"]),
        ('{"id":6,"cmd":"config_set","loop_hz":"fast"}', "config value ill-typed", ["loop_hz"]),
        ('{"id":6,"cmd":"config_set","q0":10}', "servo field without servo", ["servo"]),
        ('{"id":6,"cmd":"config_set"}', "config_set with nothing", ["nothing"]),
    ]
    for req, name, has in ba:
        out.append(err(req, "bad_arg", name, 6, msg_has=has))
    # Well-formed overrides get past the argument checks to the controller's state.
    out.append(err('{"id":7,"cmd":"grasp","action":"close","speed":20,"contact_err":3}', "disabled",
                   "grasp with valid speed and contact_err, while disabled", 7))
    return out


def document() -> str:
    doc = {
        "description": "Golden vectors of the stateless commands (hello, ik, fk and every error). "
                       "Generated by tools/gen_vectors.py from the host's float64 model; do not edit.",
        "config": "the default gripper configuration (host/src/miura/designs/gripper.toml)",
        "tolerance": {"mm": G.TOL_MM, "deg": G.TOL_DEG},
        "rules": RULES,
        "vectors": vectors(),
    }
    return json.dumps(doc, indent=1) + "\n"


def c_str(v: str | None) -> str:
    return "nullptr" if v is None else json.dumps(v)


def c_list(vs: list[str] | None, n: int) -> str:
    vs = list(vs or [])
    if len(vs) > n:
        raise SystemExit(f"at most {n} entries: {vs}")
    return "{" + ", ".join(c_str(v) for v in vs + [None] * (n - len(vs))) + "}"


def header(stateless: str) -> str:
    """The vectors as C string literals, so that tests on targets without a file system run them."""
    doc = json.loads(stateless)
    seq = json.loads(SEQ.read_text())
    L = ["// GENERATED by tools/gen_vectors.py from protocol/vectors/*.json - do not edit", "#pragma once", "",
         '#include "vectors_types.h"', "",
         f"static const double kVecTolMm = {doc['tolerance']['mm']!r};",
         f"static const double kVecTolDeg = {doc['tolerance']['deg']!r};", "",
         "static const GoldenVector kGolden[] = {"]
    for v in doc["vectors"]:
        L.append(f"    {{{c_str(v['name'])}, {c_str(v['request'])}, {c_str(v['reply'])}, "
                 f"{c_list(v.get('msg_has'), 3)}, {c_list(v.get('absent'), 2)}, {c_list(v.get('ignore'), 3)}}},")
    L += ["};", ""]
    for i, sq in enumerate(seq["sequences"]):
        L.append(f"static const SeqStep kSeq{i}[] = {{")
        for st in sq["steps"]:
            L.append(f"    {{{c_str(st.get('send'))}, {c_str(json.dumps(st['expect'], separators=(',', ':')) if 'expect' in st else None)}, "
                     f"{int(st.get('advance_ms', 0))}, {c_str(json.dumps(st['until'], separators=(',', ':')) if 'until' in st else None)}, "
                     f"{int(st.get('within_ms', 0))}}},")
        L.append("};")
    L += ["", "static const Sequence kSequences[] = {"]
    for i, sq in enumerate(seq["sequences"]):
        L.append(f"    {{{c_str(sq['name'])}, {c_str(sq['rig'])}, kSeq{i}, {len(sq['steps'])}}},")
    L += ["};", ""]
    return "\n".join(L)


def write_seeds(folder: Path) -> int:
    """Seed corpus for firmware/fuzz/fuzz_line: each golden request as a line, each sequence as a
    stream, and one line of each shape with CRLF; written at fuzz time, never committed."""
    folder.mkdir(parents=True, exist_ok=True)
    doc = json.loads(OUT.read_text())
    seq = json.loads(SEQ.read_text())
    n = 0
    for i, v in enumerate(doc["vectors"]):
        (folder / f"vec{i:03d}").write_bytes((v["request"] + "\n").encode())
        n += 1
    for i, sq in enumerate(seq["sequences"]):
        text = "".join(st["send"] + "\r\n" for st in sq["steps"] if "send" in st)
        (folder / f"seq{i:02d}").write_bytes(text.encode())
        n += 1
    print(f"wrote {n} seeds to {folder}")
    return 0


def can_header() -> str:
    doc = json.loads(CANV.read_text())
    L = ["// GENERATED by tools/gen_vectors.py from protocol/vectors/can.json - do not edit", "#pragma once", "",
         "// Frames as 'ID:DATA' hex text (spaces allowed); reply lists end with nullptr.",
         "struct CanVector {", "    const char* name;", "    const char* request;", "    const char* reply[4];", "    int i24_tol;  // > 0: body after the status byte compared as i24 values", "};", "",
         "static const CanVector kCanVectors[] = {"]
    for v in doc["vectors"]:
        if len(v["reply"]) > 3:
            raise SystemExit("at most 3 reply frames per CAN vector")
        L.append(f"    {{{c_str(v['name'])}, {c_str(v['request'])}, {c_list(v['reply'], 3)[:-1]}, nullptr}}, "
                 f"{int(v.get('i24_tol', 0))}}},")
    L += ["};", ""]
    return "\n".join(L)


def main() -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--check", action="store_true")
    ap.add_argument("--seeds", metavar="DIR", help="write a fuzz seed corpus (one file per vector and sequence)")
    a = ap.parse_args()
    if a.seeds:
        return write_seeds(Path(a.seeds))
    text = document()
    outs = {OUT: text, HDR: header(text), CAN_HDR: can_header()}
    if a.check:
        bad = [str(p.relative_to(ROOT)) for p, t in outs.items() if not p.exists() or p.read_text() != t]
        if bad:
            print("gen_vectors: out of date (run tools/gen_vectors.py): " + ", ".join(bad))
            return 1
        print("gen_vectors: up to date")
        return 0
    for p, t in outs.items():
        p.parent.mkdir(parents=True, exist_ok=True)
        p.write_text(t)
        print(f"wrote {p.relative_to(ROOT)}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
