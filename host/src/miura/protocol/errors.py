"""Error codes of the protocol and the host's reaction to a controller's reply."""
from __future__ import annotations

from typing import Any

from miura.protocol import generated as G

ERROR_CODES: tuple[str, ...] = tuple(G.ERRORS)
LIMITS: tuple[str, ...] = tuple(G.LIMITS)


class ProtocolError(RuntimeError):
    """A controller refused a request: ``code`` is one of ERROR_CODES, ``limit`` names the
    limit an unreachable target crosses (or is None)."""

    def __init__(self, code: str, msg: str = "", limit: str | None = None, request_id: int | None = None) -> None:
        super().__init__(f"{code}: {msg}" + (f" [{limit}]" if limit else ""))
        self.code = code
        self.msg = msg
        self.limit = limit
        self.request_id = request_id


class VersionMismatch(ProtocolError):
    """The controller speaks another major version of the protocol."""


def raise_for_reply(reply: dict[str, Any]) -> dict[str, Any]:
    """Returns a successful reply, raises ProtocolError for a failed one."""
    if reply.get("ok") is True:
        return reply
    code = str(reply.get("error", "internal"))
    raise ProtocolError(code, str(reply.get("msg", "")), reply.get("limit"), reply.get("id"))


def check_hello(reply: dict[str, Any], major: int = G.PROTO_MAJOR) -> dict[str, Any]:
    """The versioning rule: a controller whose proto major differs from ours is refused."""
    raise_for_reply(reply)
    proto = reply.get("proto")
    if proto != major:
        raise VersionMismatch("version", f"controller speaks protocol {proto}, this host speaks {major}")
    return reply
