"""Entry point of the `ccr-replay` command line.

Each sub-command lives in its own module of this package and exposes `register(app)`. Errors
derived from `ccr_replay.errors.CcrReplayError` become one line on stderr and exit code 2.
"""

from __future__ import annotations

import importlib
import sys

import typer

from ccr_replay.errors import CcrReplayError

app = typer.Typer(
    name="ccr-replay",
    help="Replay and score contact configuration regulation estimators on robot logs.",
    no_args_is_help=True,
    add_completion=False,
    pretty_exceptions_enable=False,
)

# Command modules, in the order `--help` lists them.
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

for _name in _COMMAND_MODULES:
    importlib.import_module(f"ccr_replay_cli.{_name}").register(app)


def run() -> None:
    """Console-script entry: run the app, mapping library errors to exit code 2."""
    try:
        app(standalone_mode=False)
    except CcrReplayError as exc:
        print(f"ccr-replay: error: {exc}", file=sys.stderr)
        sys.exit(2)
    except KeyboardInterrupt:
        print("ccr-replay: interrupted", file=sys.stderr)
        sys.exit(130)
    except SystemExit:
        raise
    except Exception as exc:  # click usage errors arrive here in non-standalone mode
        import click

        if isinstance(exc, click.exceptions.Exit):
            sys.exit(exc.exit_code)
        if isinstance(exc, click.ClickException):
            exc.show()
            sys.exit(2)
        if isinstance(exc, click.exceptions.Abort):
            print("ccr-replay: aborted", file=sys.stderr)
            sys.exit(130)
        raise


if __name__ == "__main__":
    run()
