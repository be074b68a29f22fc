"""The regression suite's machinery: which metrics are golden, their tolerances, comparison,
and running the pipeline on a fixture (metrics-only archive).

Golden files live in `tests/regression/golden/<name>.json`; refresh them on purpose with

    .venv/bin/python tests/regression/refresh.py            # every fixture
    .venv/bin/python tests/regression/refresh.py scripted   # one (name = file stem)

Tolerances. The replay is deterministic (one process, no threads, the vision heuristic's RNG is
seeded), so on one machine a rerun reproduces every metric exactly. The tolerances only absorb
what differs between machines and library versions: floating-point summation order (BLAS,
NumPy), JPEG decoding (±1 grey level → ~0.01 px tag-corner shifts → ~1e-5 m), which can flip a
handful of samples that sit on a classification threshold. Hence:

- counts (`.n`, `.rows`, frames): 2 % of the golden value (+2);
- rates in [0, 1] (accuracy, conservative rate, recall, detection rate): ±0.02;
- position errors [m] (rmse, p95 of s_hand, s_ground): 5 % + 0.1 mm;
- angle errors [rad] (theta_o): 5 % + 2e-4 rad (0.011°);
- friction coefficients: ±0.005 (the filter moves μ by ~1e-3 per rebuild near convergence);
- realised/commanded ratios (Fig. 5-5): ±0.02; final control errors: 5 % + 2e-4 (rad or m).

Anything larger is a behaviour change, which is what the suite is for.
"""

from __future__ import annotations

import json
import math
import os
import tomllib
from collections.abc import Iterable, Mapping
from pathlib import Path
from typing import Any

from ccr_replay.pipeline import parse_override, resolve_config, run_pipeline

ROOT = Path(__file__).resolve().parents[2]
GOLDEN_DIR = Path(__file__).resolve().parent / "golden"
SCRIPTED = "scripted"

# Stage settings of the regression runs: metrics only, vision on every 3rd frame (its cost
# dominates; 150 frames per 15 s fixture still exercise it fully).
RUN_OVERRIDES = ("pipeline.report=false", "pipeline.vision_every=3")


def fixtures() -> dict[str, Path]:
    """name → log path for every row of datasets/manifest.toml that exists on disk."""
    out: dict[str, Path] = {}
    manifest = ROOT / "datasets" / "manifest.toml"
    if manifest.is_file():
        rows = tomllib.loads(manifest.read_text(encoding="utf-8")).get("fixtures") or []
        for row in rows:
            p = ROOT / "datasets" / str(row["file"])
            if p.exists():
                out[Path(str(row["file"])).name.split(".")[0]] = p
    return out


def run_log(log: Path, out: Path, extra: Iterable[str] = ()) -> dict[str, Any]:
    """Run the pipeline (regression settings plus `extra` KEY=VALUE overrides); results dict."""
    overrides = [parse_override(o) for o in (*RUN_OVERRIDES, *extra)]
    cache = os.environ.get("CCR_REPLAY_CACHE")
    if cache:  # the detection cache of the ground truth, kept out of the user's home
        overrides.append({"pipeline": {"cache_dir": cache}})
    cfg = resolve_config(None, overrides)
    return run_pipeline(log, out, cfg, command_line=["regression"]).results


def _flatten(d: Mapping[str, Any], prefix: str = "") -> dict[str, Any]:
    out: dict[str, Any] = {}
    for k, v in d.items():
        key = f"{prefix}{k}"
        if isinstance(v, Mapping):
            out.update(_flatten(v, key + "."))
        else:
            out[key] = v
    return out


# Depend on the machine's state (a warm detection cache), not on behaviour.
_NOT_BEHAVIOUR = frozenset({"ground_truth.detector_calls"})
_KEEP_SUFFIX = (".rmse", ".p95", ".n", ".accuracy", ".conservative_rate", ".rows")


def select_metrics(results: Mapping[str, Any]) -> dict[str, float | None]:
    """The golden subset of a run's metrics, flattened to dotted keys."""
    flat = _flatten(results.get("metrics") or {})
    keep: dict[str, float | None] = {}
    for k, v in flat.items():
        if isinstance(v, bool) or not (v is None or isinstance(v, int | float)):
            continue
        if k in _NOT_BEHAVIOUR:
            continue
        score = k.startswith("scores.") and (k.endswith(_KEEP_SUFFIX) or ".recall." in k)
        if score or k.startswith(("friction.", "ground_truth.", "control.", "table51.")):
            keep[k] = v
    for name, st in (results.get("stages") or {}).items():
        keep[f"stages.{name}.ok"] = 1.0 if st.get("status") == "ok" else 0.0
    return keep


def tolerance(key: str, golden: float) -> float:
    """Allowed |actual − golden| for a metric key (see the module docstring)."""
    leaf = key.rsplit(".", 1)[-1]
    if leaf in ("n", "rows", "frames", "ok", "gt_frames", "detector_calls", "samples",
                "no_tag", "rejected", "no_image"):
        return 0.02 * abs(golden) + 2.0
    if leaf in ("accuracy", "conservative_rate", "detection_rate") or ".recall." in key:
        return 0.02
    if key.startswith("friction."):
        return 0.005
    if key.startswith("table51.") and leaf.startswith("rmse"):
        return 0.05 * abs(golden) + 1e-4  # m, as position errors
    if key.startswith("control."):
        if leaf.startswith("ratio"):
            return 0.02
        return 0.05 * abs(golden) + 2e-4  # final control error [rad or m]
    if leaf in ("rmse", "p95"):
        atol = 2e-4 if ".theta_o." in key else 1e-4
        return 0.05 * abs(golden) + atol
    return 1e-9 + 1e-6 * abs(golden)


def compare(actual: Mapping[str, Any], golden: Mapping[str, Any]) -> list[str]:
    """Differences beyond tolerance, one line each (empty: the run matches its golden file)."""
    problems = []
    for key, g in golden.items():
        a = actual.get(key, "missing")
        if a == "missing":
            problems.append(f"{key}: missing (golden {g})")
        elif g is None or a is None:
            if (g is None) != (a is None):
                problems.append(f"{key}: {a} (golden {g})")
        elif not (math.isfinite(a) and abs(a - g) <= tolerance(key, g)):
            problems.append(f"{key}: {a:.6g} (golden {g:.6g}, tolerance ±{tolerance(key, g):.3g})")
    for key in actual.keys() - golden.keys():
        problems.append(f"{key}: new metric {actual[key]} (not in the golden file)")
    return problems


def golden_path(name: str) -> Path:
    return GOLDEN_DIR / f"{name}.json"


def load_golden(name: str) -> dict[str, Any]:
    return json.loads(golden_path(name).read_text(encoding="utf-8"))


def write_golden(name: str, log: Path, results: Mapping[str, Any]) -> Path:
    GOLDEN_DIR.mkdir(exist_ok=True)
    data = {
        "log": str(log.relative_to(ROOT)) if log.is_relative_to(ROOT) else log.name,
        "sha256": results["provenance"]["input"]["sha256"],
        "config_hash": results["config_hash"],
        "metrics": select_metrics(results),
    }
    path = golden_path(name)
    tmp = path.with_name(f".{path.name}.tmp")
    tmp.write_text(json.dumps(data, indent=1, sort_keys=True) + "\n", encoding="utf-8")
    tmp.replace(path)
    return path
