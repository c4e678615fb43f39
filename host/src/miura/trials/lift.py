"""One grasp-and-hold rep, shared by the load and grasp trials.

close the grasp, wait until it holds, lift (on a simulated rig: the payload leaves the table),
hold for ``hold_s`` feeding the watchdog, ask the judge, open, wait until idle. On a simulated rig
each rep gets a fresh payload whose friction is drawn from the rep's own seeded generator.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Any

from miura.sim.payload import Payload
from miura.trials.judges import JudgeRequest
from miura.trials.kind import TrialContext

GRASP_TIMEOUT_S = 60.0
FEED_S = 0.25  # heartbeat period while holding (the watchdog's default is 1 s)


@dataclass
class Rep:
    held: bool  # the judge's answer after the hold
    all_contact: bool  # every finger in contact when the grasp reached hold
    status: dict[str, Any]  # the controller's status at the end of the hold


def hold(ctx: TrialContext, seconds: float) -> dict[str, Any]:
    """Wait `seconds`, feeding the watchdog; the last status."""
    c = ctx.link.client
    end = c.t.now() + seconds
    st = c.status()
    while c.t.now() < end:
        c.t.wait(min(FEED_S, max(0.0, end - c.t.now())))
        st = c.status()
    return st


def grasp_rep(ctx: TrialContext, index: int, mass_g: float | None, label: str, hold_s: float) -> Rep:
    c = ctx.link.client
    sim = ctx.link.sim
    assert ctx.judge is not None
    req = JudgeRequest(index=index, mass_g=mass_g, label=label, sim=sim)
    payload: Payload | None = None
    if sim is not None:
        mass = mass_g if mass_g is not None else (sim.world.obj.mass_g if sim.world.obj is not None else 50.0)
        payload = Payload.calibrated(sim.world.design, mass, ctx.rng(index), resting=True)
        sim.world.payload = sim.world.plant.payload = payload
    ctx.judge.before(req)
    c.grasp("close")
    st = c.wait_idle(timeout=GRASP_TIMEOUT_S, poll=0.05)
    if st.get("state") == "fault":
        raise ConnectionAbortedError(f"the controller faulted while closing: {st.get('fault')}")
    all_contact = st.get("phase") == "hold" and all(bool(s.get("contact")) for s in st.get("segs", []))
    if payload is not None and sim is not None:
        payload.lift(sim.now, sim.world.plant)
    st = hold(ctx, hold_s)
    held = ctx.judge.held(req)
    c.grasp("open")
    c.wait_idle(timeout=GRASP_TIMEOUT_S, poll=0.05)
    return Rep(held, all_contact, st)
