"""`ccr-replay info` (placeholder until the io package lands; replaced by the io work)."""
import typer


def register(app: typer.Typer) -> None:
    """Register the command."""

    @app.command()
    def info(log: str) -> None:
        """Describe a log."""
        raise typer.Exit(1)
