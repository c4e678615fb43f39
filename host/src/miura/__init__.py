"""Host side of the Miura-ori origami continuum gripper stack (Liu et al.).

The model (``miura.model``) knows nothing of transports; the CLI (``miura.cli``) is a thin
front end over it.
"""

from __future__ import annotations

__version__ = "0.1.0"
