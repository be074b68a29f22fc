"""`ccr-replay export` (placeholder until the io package lands; replaced by the io work)."""
import typer


def register(app: typer.Typer) -> None:
    """Register the command."""

    @app.command()
    def export(log: str) -> None:
        """Describe a log."""
        raise typer.Exit(1)
