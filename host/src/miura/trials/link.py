"""The controller a trial talks to: any link URL, or an in-process simulated rig with seeded
imperfections (``sim:continuum``, ``sim:gripper``, optionally ``:zp``/``:sts``).

On a simulated rig the seed drives the plant's imperfections (Imperfections.realistic), so
that the ``sim`` tip source scatters reproducibly; a design that differs from the packaged one is
built into the plant and pushed to the controller, as ``miura sim --design`` does.
"""

from __future__ import annotations

from dataclasses import dataclass

from miura.client import Client
from miura.config_sync import push_design
from miura.model.design import Design, load_design
from miura.sim.lockstep import LockstepSim
from miura.sim.plant import Imperfections
from miura.sim.world import RIGS, WorldConfig
from miura.transport import open_transport
from miura.transport.inproc import InprocTransport

SIM_DEFAULT_RIG = "gripper"


@dataclass
class Link:
    client: Client
    url: str
    sim: LockstepSim | None  # the in-process simulation, None on anything else

    @property
    def simulated(self) -> bool:
        return self.sim is not None

    def close(self) -> None:
        self.client.t.close()


def sim_rig(url: str) -> str | None:
    """The rig kind of a ``sim[:RIG[:SERVO]]`` URL, None for any other link."""
    if url != "sim" and not url.startswith("sim:"):
        return None
    parts = url.split(":")
    return parts[1] if len(parts) > 1 and parts[1] else SIM_DEFAULT_RIG


def open_link(url: str, design: Design, seed: int = 0, obj: str | None = None, timeout: float = 1.0) -> Link:
    """Connect (hello) to ``url``; ``can:IF:CH`` for CAN. On ``sim:RIG`` build the world first."""
    rig = sim_rig(url)
    sim: LockstepSim | None = None
    if rig is None:
        transport = open_transport(url)
    else:
        if rig not in RIGS:
            raise ValueError(f"unknown simulated rig {rig!r}; known: {', '.join(RIGS)}")
        parts = url.split(":")
        servo = parts[2] if len(parts) > 2 else "zp"
        packaged = load_design(None, kind=rig)
        cfg = WorldConfig(rig=rig, servo=servo, obj=obj, imperfections=Imperfections.realistic(seed), seed=seed,
                          custom_design=None if design == packaged else design)
        inproc = InprocTransport(cfg=cfg)
        sim, transport = inproc.sim, inproc
    client = Client(transport, timeout=timeout)
    try:
        client.connect()
        if sim is not None and sim.cfg.custom_design is not None:
            push_design(client, design)
    except BaseException:
        transport.close()
        raise
    return Link(client, url, sim)
