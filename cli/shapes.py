"""`ccr-replay shapes`: list the bundled shape library (or show one shape / a user file)."""

from __future__ import annotations

import json

import typer
from rich.console import Console
from rich.table import Table

from ccr_replay.shapes import list_shapes, load_shape


def register(app: typer.Typer) -> None:
    """Register the `shapes` command."""

    @app.command("shapes")
    def shapes(
        name: str = typer.Argument(None, help="Show one shape (library name or JSON file)."),
        as_json: bool = typer.Option(False, "--json", help="Print JSON instead of a table."),
    ) -> None:
        """List the shape library: vertices count, size, mass, AprilTag, face colour."""
        items = [load_shape(name)] if name else [load_shape(n) for n in list_shapes()]
        if as_json:
            payload = [s.to_dict() | {"area_m2": s.polygon.area,
                                      "perimeter_m": s.polygon.perimeter} for s in items]
            typer.echo(json.dumps(payload if not name else payload[0], indent=2))
            return
        table = Table(title="ccr-replay shape library" if not name else items[0].name)
        for col in ("name", "vertices", "max side [m]", "area [cm²]", "mass [kg]", "tag id",
                    "tag size [m]", "colour (RGB)"):
            table.add_column(col)
        for s in items:
            table.add_row(
                s.name, str(s.polygon.n), f"{s.polygon.face_lengths.max():.3f}",
                f"{s.polygon.area * 1e4:.1f}", f"{s.mass:.3f}", str(s.tag_id),
                f"{s.tag_size:.3f}", "#{:02x}{:02x}{:02x}".format(*s.face_colour_rgb),
            )
        console = Console(width=max(Console().width, 110))
        console.print(table)
        if name:
            console.print(f"{items[0].description}\nsource: {items[0].source}")
