"""Link traffic as MCAP (``--record FILE.mcap``): every request, reply and event with host receive
timestamps, and the controller's status stream, on JSON-schema'd channels that Foxglove opens.

    rec = Recorder(path)            # or attach(transport, path): records until the transport closes
    transport.taps.append(rec.tap)
    summarize_file(path)            # counts per channel, time span, errors seen
"""

from __future__ import annotations

from miura.traffic.recorder import CHANNELS, Recorder, attach
from miura.traffic.summary import summarize_file

__all__ = ["CHANNELS", "Recorder", "attach", "summarize_file"]
