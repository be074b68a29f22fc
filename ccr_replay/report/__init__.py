"""Report (DESIGN §9): results archive I/O, figures (matplotlib), HTML (Jinja2) and PDF.

`load_archive(folder)` reads a results archive; `build_report(archive)` writes `figures/`,
`report.html` (self-contained) and `report.pdf` into it.
"""

from ccr_replay.report.archive import (
    ARCHIVE_SCHEMA,
    Archive,
    atomic_directory,
    atomic_write_bytes,
    jsonable,
    load_archive,
)
from ccr_replay.report.build import ReportOutputs, Section, Table, build_report, build_sections
from ccr_replay.report.errors import ArchiveError, ReportError

__all__ = [
    "ARCHIVE_SCHEMA",
    "Archive",
    "ArchiveError",
    "ReportError",
    "ReportOutputs",
    "Section",
    "Table",
    "atomic_directory",
    "atomic_write_bytes",
    "build_report",
    "build_sections",
    "jsonable",
    "load_archive",
]
