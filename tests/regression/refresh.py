"""Refresh the regression suite's golden metrics on purpose (see regression_metrics.py).

    .venv/bin/python tests/regression/refresh.py [NAME ...]

NAME is a fixture's file stem (e.g. triangle_mixed_short) or `scripted` (the scripted log of
scripted_log.py); no NAME refreshes all. Review the diff of tests/regression/golden/ before
committing it: every change there is a change of behaviour.
"""

from __future__ import annotations

import sys
import tempfile
from pathlib import Path

sys.path.insert(0, str(Path(__file__).resolve().parent))

from regression_metrics import SCRIPTED, fixtures, run_log, write_golden
from scripted_log import write_scripted_log


def main(argv: list[str]) -> int:
    logs = fixtures()
    names = argv or [SCRIPTED, *logs]
    with tempfile.TemporaryDirectory() as tmp:
        for name in names:
            if name == SCRIPTED:
                log = write_scripted_log(Path(tmp) / "scripted.mcap")
            elif name in logs:
                log = logs[name]
            else:
                print(f"refresh: unknown fixture {name!r} (known: {SCRIPTED}, "
                      f"{', '.join(logs)})", file=sys.stderr)
                return 2
            res = run_log(log, Path(tmp) / f"out_{name}")
            print(f"refresh: wrote {write_golden(name, log, res)}")
    return 0


if __name__ == "__main__":
    sys.exit(main(sys.argv[1:]))
