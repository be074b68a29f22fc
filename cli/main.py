"""Entry point of the `ccr-replay` command line.

Each sub-command lives in its own module of this package, named as the command, and exposes
`register(app)`. Modules are imported only when their command runs (or for `--help`), so that a
command does not pay for the imports of all the others (matplotlib, MuJoCo, GTSAM, ...). Errors
derived from `ccr_replay.errors.CcrReplayError` become one line on stderr and exit code 2.
"""

from __future__ import annotations

import importlib
import sys
from typing import Any

import typer
import typer.core

from ccr_replay.errors import CcrReplayError

# Command modules (module name = command name), in the order `--help` lists them.
_COMMAND_MODULES = (
    "info",
    "export",
    "feasibility",
    "shapes",
    "run",
    "report",
    "vision",
    "simulate",
    "friction",
    "groundtruth",
    "calibrate",
)


class _LazyCommandGroup(typer.core.TyperGroup):
    """A command group that imports a command's module only when the command is looked up."""

    def list_commands(self, ctx: typer.Context) -> list[str]:
        return list(_COMMAND_MODULES)

    def get_command(self, ctx: typer.Context, cmd_name: str) -> Any:
        if cmd_name not in _COMMAND_MODULES:
            return None
        single = typer.Typer(add_completion=False, pretty_exceptions_enable=False)
        importlib.import_module(f"ccr_replay_cli.{cmd_name}").register(single)
        return typer.main.get_command(single)


app = typer.Typer(
    cls=_LazyCommandGroup,
    name="ccr-replay",
    help="Replay and score contact configuration regulation estimators on robot logs.",
    no_args_is_help=True,
    add_completion=False,
    pretty_exceptions_enable=False,
)


@app.callback()
def _main() -> None:
    """Replay and score contact configuration regulation estimators on robot logs."""


def run() -> None:
    """Console-script entry: run the app, mapping library errors to exit code 2."""
    try:
        # In non-standalone mode a command's `typer.Exit(code)` (and an interrupt that the
        # framework caught) comes back as the return value: pass it on as the exit status.
        status = app(standalone_mode=False)
    except CcrReplayError as exc:
        print(f"ccr-replay: error: {exc}", file=sys.stderr)
        sys.exit(2)
    except KeyboardInterrupt:
        print("ccr-replay: interrupted", file=sys.stderr)
        sys.exit(130)
    except SystemExit:
        raise
    except typer.Exit as exc:
        sys.exit(exc.exit_code)
    except typer.Abort:
        print("ccr-replay: aborted", file=sys.stderr)
        sys.exit(130)
    except Exception as exc:
        # Usage errors (typer's vendored click exceptions) arrive here in non-standalone mode;
        # they carry their own message and exit code.
        if hasattr(exc, "show") and hasattr(exc, "exit_code"):
            exc.show()
            sys.exit(2)
        raise
    if isinstance(status, int) and status != 0:
        sys.exit(status)


if __name__ == "__main__":
    run()
