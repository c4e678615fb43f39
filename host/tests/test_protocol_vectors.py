"""The stateless golden vectors against the host's float64 model: the same numbers within the
stated tolerance, and the same verdict (reachable or the same limit) for every ik/fk request."""
from __future__ import annotations

import json
import math
from pathlib import Path
from typing import Any

import pytest

from miura.model.design import load_design
from miura.model.kinematics import Unreachable, check_betas, fk, ik

ROOT = Path(__file__).resolve().parents[2]
DOC = json.loads((ROOT / "protocol" / "vectors" / "stateless.json").read_text())
TOL_MM = DOC["tolerance"]["mm"]
TOL_DEG = DOC["tolerance"]["deg"]


def _kin_vectors() -> list[dict[str, Any]]:
    out = []
    for v in DOC["vectors"]:
        try:
            req = json.loads(v["request"])
        except json.JSONDecodeError:
            continue
        if isinstance(req, dict) and req.get("cmd") in ("ik", "fk"):
            rep = json.loads(v["reply"])
            if rep["ok"] or rep.get("error") == "unreachable":
                out.append(v)
    return out


KIN = _kin_vectors()


def test_there_are_ik_fk_vectors_of_both_verdicts() -> None:
    oks = [v for v in KIN if json.loads(v["reply"])["ok"]]
    assert len(oks) >= 15 and len(KIN) - len(oks) >= 12


@pytest.mark.parametrize("v", KIN, ids=[v["name"] for v in KIN])
def test_host_model_reproduces_the_vector(v: dict[str, Any]) -> None:
    d = load_design(kind="gripper")
    req, rep = json.loads(v["request"]), json.loads(v["reply"])
    if req["cmd"] == "ik":
        if not rep["ok"]:
            with pytest.raises(Unreachable) as e:
                ik(d, req["x"], req["y"])
            assert e.value.limit == rep["limit"]
            return
        b1, b2 = ik(d, req["x"], req["y"])
        assert math.degrees(b1) == pytest.approx(rep["beta"][0], abs=TOL_DEG)
        assert math.degrees(b2) == pytest.approx(rep["beta"][1], abs=TOL_DEG)
        return
    b1, b2 = (math.radians(b) for b in req["beta"])
    if not rep["ok"]:
        with pytest.raises(Unreachable) as e:
            check_betas(d, b1, b2)
        assert e.value.limit == rep["limit"]
        return
    r = fk(d, b1, b2)
    assert r.x == pytest.approx(rep["x"], abs=TOL_MM)
    assert r.y == pytest.approx(rep["y"], abs=TOL_MM)
    assert r.s == pytest.approx(rep["s"], abs=TOL_MM)
    assert math.degrees(r.theta) == pytest.approx(rep["theta"], abs=TOL_DEG)
