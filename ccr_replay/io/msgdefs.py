"""Typestores built from the message definitions a log embeds (ROS 1 / ros2msg text)."""

from __future__ import annotations

from rosbags.typesys import Stores, get_types_from_idl, get_types_from_msg, get_typestore
from rosbags.typesys.store import Typestore

from ccr_replay.io.types import typestore as default_typestore

__all__ = ["normalize_msgtype", "typestore_from_definitions"]


def normalize_msgtype(name: str) -> str:
    """``pkg/Type`` → ``pkg/msg/Type``; full names unchanged."""
    parts = name.split("/")
    if len(parts) == 2:
        return f"{parts[0]}/msg/{parts[1]}"
    return name


def typestore_from_definitions(
    definitions: dict[str, tuple[str, str]], *, ros1: bool
) -> tuple[Typestore, dict[str, str]]:
    """Build a typestore from `{msgtype: (format, text)}` with format ``msg`` or ``idl``.

    Types without a (parseable) definition fall back to our ROS 2 typestore when `ros1` is
    False. Returns the typestore and `{msgtype: reason}` for the types that could not be parsed.
    """
    ts = get_typestore(Stores.EMPTY)
    types: dict = {}
    bad: dict[str, str] = {}
    for msgtype, (fmt, text) in definitions.items():
        try:
            if fmt == "idl":
                types.update(get_types_from_idl(text))
            elif text.strip():
                types.update(get_types_from_msg(text, msgtype))
            elif not ros1 and msgtype in default_typestore().fielddefs:
                continue
            else:
                bad[msgtype] = "no message definition in the log"
        except Exception as exc:  # rosbags raises several parser errors
            bad[msgtype] = f"unparseable definition ({str(exc).splitlines()[0][:80]})"
    if not ros1:
        base = dict(default_typestore().fielddefs)
        base.update(types)
        types = base
    try:
        ts.register(types)
    except Exception as exc:
        # conflicting definitions: keep the log's own where possible, per type
        ts = get_typestore(Stores.EMPTY)
        for name, fd in types.items():
            try:
                ts.register({name: fd})
            except Exception:
                bad[name] = f"conflicting definition ({exc})"
    return ts, bad
