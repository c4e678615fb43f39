"""The protocol's single source and what is generated from it; host-side errors and versioning."""
from __future__ import annotations

import json
import subprocess
import sys
from pathlib import Path

import pytest

from miura import constants
from miura.model.kinematics import IkStatus
from miura.protocol import generated as G
from miura.protocol.errors import ProtocolError, VersionMismatch, check_hello, raise_for_reply
from miura.protocol.schema import SchemaError, validate, validate_event, validate_reply, validate_request

ROOT = Path(__file__).resolve().parents[2]


@pytest.mark.parametrize("tool", ["gen_protocol.py", "gen_vectors.py"])
def test_generated_files_are_up_to_date(tool: str) -> None:
    r = subprocess.run([sys.executable, str(ROOT / "tools" / tool), "--check"], capture_output=True, text=True)
    assert r.returncode == 0, r.stdout + r.stderr


def test_host_constants_agree_with_the_protocol_source() -> None:
    assert constants.PROTO_MAJOR == G.PROTO_MAJOR
    assert constants.LENGTH_LIMIT_MM == G.LENGTH_LIMIT_MM
    assert tuple(constants.BETA_ARG_RANGE_DEG) == G.BETA_ARG_RANGE_DEG


def test_limit_names_are_the_kinematics_status_names() -> None:
    names = [s.name for s in IkStatus if s is not IkStatus.ok]
    assert names == G.LIMITS
    assert [int(IkStatus[n]) for n in G.LIMITS] == list(range(1, len(G.LIMITS) + 1))


def test_core_commands_and_errors_are_present() -> None:
    core = {"hello", "ik", "fk", "enable", "disable", "move", "beta", "stop", "clear", "bend", "grasp", "status"}
    assert core <= set(G.COMMANDS)
    assert {"parse_error", "line_too_long", "unknown_cmd", "bad_arg", "unreachable", "disabled", "busy",
            "fault"} <= set(G.ERRORS)
    assert G.PROTO_MAX_LINE >= 256
    assert {"close", "open"} <= set(G.COMMANDS["grasp"]["args"][0]["values"])


def test_every_argument_range_respects_the_core_limits() -> None:
    for name, c in G.COMMANDS.items():
        for a in c["args"]:
            if a["type"] == "mm":
                assert -G.LENGTH_LIMIT_MM <= float(a["min"]) and float(a["max"]) <= G.LENGTH_LIMIT_MM, (name, a)
            if a["type"] == "deg2":
                assert (float(a["min"]), float(a["max"])) == G.BETA_ARG_RANGE_DEG, (name, a)
            if a["name"] == "id":
                pytest.fail("id is reserved")


def test_a_failed_reply_raises_with_its_code_and_limit() -> None:
    assert raise_for_reply({"ok": True, "x": 1})["x"] == 1
    with pytest.raises(ProtocolError) as e:
        raise_for_reply({"id": 3, "ok": False, "error": "unreachable", "limit": "origin", "msg": "no"})
    assert (e.value.code, e.value.limit, e.value.request_id) == ("unreachable", "origin", 3)


def test_the_host_refuses_another_major_version() -> None:
    hello = {"ok": True, "proto": G.PROTO_MAJOR, "minor": 0, "segments": 3, "max_line": 256, "kind": "gripper",
             "fw": "x"}
    assert check_hello(hello) is hello
    with pytest.raises(VersionMismatch):
        check_hello(dict(hello, proto=G.PROTO_MAJOR + 1))
    with pytest.raises(VersionMismatch):
        check_hello(dict(hello, proto=None))


def test_schemas_accept_good_and_refuse_bad_messages() -> None:
    validate_request({"id": 1, "cmd": "ik", "seg": 0, "x": 1.5, "y": 120})
    validate_request({"cmd": "move", "seg": 0, "x": 0, "y": 100, "ms": 500})
    for bad in ({"cmd": "ik", "seg": 0, "x": 1}, {"cmd": "ik", "seg": 0, "x": 1, "y": 2, "z": 3},
                {"cmd": "ik", "seg": 0, "x": 10001, "y": 2}, {"cmd": "fk", "seg": 0, "beta": [1]},
                {"cmd": "fk", "seg": 0, "beta": [1, 181]}, {"id": -1, "cmd": "hello"},
                {"id": 2**31, "cmd": "hello"}, {"cmd": "grasp", "action": "squeeze"}):
        with pytest.raises(SchemaError):
            validate_request(bad)
    validate_reply("ik", {"id": 1, "ok": True, "beta": [60, 60]})
    validate_reply("ik", {"ok": False, "error": "unreachable", "limit": "origin", "msg": "x"})
    with pytest.raises(SchemaError):
        validate_reply("ik", {"ok": True, "beta": [60]})
    with pytest.raises(SchemaError):
        validate_reply("ik", {"ok": False, "error": "nonsense", "msg": "x"})
    validate_event({"evt": "grasp", "phase": "acquire"})
    with pytest.raises(SchemaError):
        validate_event({"evt": "grasp", "phase": "dancing"})
    with pytest.raises(SchemaError):
        validate("nosuch.request", {})


def test_every_golden_reply_and_valid_request_fits_its_schema() -> None:
    doc = json.loads((ROOT / "protocol" / "vectors" / "stateless.json").read_text())
    checked = 0
    for v in doc["vectors"]:
        reply = json.loads(v["reply"])
        try:
            req = json.loads(v["request"])
        except json.JSONDecodeError:
            req = None
        cmd = req.get("cmd") if isinstance(req, dict) else None
        if reply["ok"]:
            assert isinstance(cmd, str)
            validate_request(req)
            reply["msg"] = reply.get("msg", "")
            reply.pop("msg")
            validate_reply(cmd, reply)
        else:
            reply["msg"] = "x"
            validate("error.reply", reply)
        checked += 1
    assert checked == len(doc["vectors"]) > 80


def test_sequences_send_only_well_formed_requests_or_intended_errors() -> None:
    doc = json.loads((ROOT / "protocol" / "vectors" / "sequences.json").read_text())
    for sq in doc["sequences"]:
        assert sq["rig"] in ("gripper", "continuum")
        for st in sq["steps"]:
            if "send" in st:
                req = json.loads(st["send"])
                if st["expect"].get("ok", True) and st["expect"].get("error") is None and req["cmd"] in G.COMMANDS:
                    validate_request(req)
