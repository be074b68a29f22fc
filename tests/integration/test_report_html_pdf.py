"""Report v1: the self-contained HTML opens in headless Chromium with every image loaded and no
console error, stays readable at phone width, references nothing external; the PDF renders with
pdftoppm, one page per figure after the text pages; a camera-less run says why parts are missing.

The camera report is `make demo`'s: the demo fixture through the real pipeline. The camera-less
archive is built directly from the scripted story of `tests/regression/scripted_log.py` (real
friction estimator), so that part does not depend on the log reader.
"""

from __future__ import annotations

import importlib.util
import json
import re
import shutil
import subprocess
import sys
from pathlib import Path

import numpy as np
import pandas as pd
import pytest

from ccr_replay.friction import FrictionEstimator, FrictionParams, WrenchSample
from ccr_replay.metrics import score_source
from ccr_replay.report import Archive, build_report, load_archive

_SPEC = importlib.util.spec_from_file_location(
    "scripted_log", Path(__file__).resolve().parents[1] / "regression" / "scripted_log.py"
)
scripted = sys.modules.setdefault("scripted_log", importlib.util.module_from_spec(_SPEC))
if not hasattr(scripted, "write_scripted_log"):
    _SPEC.loader.exec_module(scripted)

CHROMIUM = shutil.which("chromium") or "/usr/bin/chromium"
PDFTOPPM = shutil.which("pdftoppm") or "/usr/bin/pdftoppm"


def _archive(root: Path, camera: bool) -> Archive:
    t = np.arange(0.0, scripted.DURATION, 0.01)
    rows = [scripted.state_at(float(x)) for x in t]
    est = FrictionEstimator(FrictionParams())
    fr = []
    for x, r in zip(t, rows, strict=True):
        e = est.update(
            WrenchSample(float(x), r["f_x"], r["f_y"], r["tau"], r["f_normal"], r["f_tangent"])
        )
        fr.append((e.mu_hand, e.hand_mode, e.ground_mode))
    cols: dict[str, object] = {"t": t}
    for k in ("f_x", "f_y", "tau", "f_normal", "f_tangent", "x_h", "y_h", "theta_h"):
        cols[k] = [r[k] for r in rows]
    for k in ("theta_o", "s_hand", "s_ground"):
        cols[f"oracle_{k}"] = [r[k] for r in rows]
        if camera:
            cols[f"gt_{k}"] = [r[k] + 1e-3 * np.sin(7 * x) for r, x in zip(rows, t, strict=True)]
    for c in ("hand", "ground"):
        for kind in ("mode", "geometry"):
            cols[f"oracle_{c}_{kind}"] = [r[f"{c}_{kind}"] for r in rows]
            if camera:
                cols[f"gt_{c}_{kind}"] = [r[f"{c}_{kind}"] for r in rows]
    cols["fr_mu_hand"] = [f[0] for f in fr]
    cols["fr_hand_mode"] = [f[1] for f in fr]
    cols["fr_ground_mode"] = [f[2] for f in fr]
    ts = pd.DataFrame(cols)
    truth = "gt" if camera else "oracle"
    scores = {f"fr_vs_{truth}": score_source(ts, "fr", truth)}
    if camera:
        scores["gt_vs_oracle"] = score_source(ts, "gt", "oracle")
    frames, cam = [], None
    root.mkdir(parents=True)
    commands = [
        {
            "index": i,
            "primitive": p.primitive,
            "t_start": p.t0,
            "t_stop": p.t1,
            "delta_theta_o": p.d_theta,
            "delta_s_hand": p.d_s_hand,
            "delta_s_ground": p.d_s_ground,
        }
        for i, p in enumerate(scripted.PHASES)
        if p.primitive
    ]
    results = {
        "schema": "ccr-replay-results/1",
        "metrics": {
            "truth": truth,
            "scores": scores,
            "friction": {
                "mu_hand_estimate": est.estimate.mu_hand,
                "mu_hand_true": scripted.MU_HAND,
            },
        },
        "config": {"pipeline": {"profile": "sim", "clock": "header", "stages": ["friction"]}},
        "config_hash": "0123456789ab",
        "provenance": {
            "input": {"path": "scripted.mcap", "sha256": "ab" * 32},
            "tool": {"ccr-replay": "0.1.0"},
            "command_line": ["ccr-replay", "run"],
        },
        "timings": {
            "stages": {
                "read log": {"seconds": 0.5, "calls": 2400},
                "friction": {"seconds": 0.2, "calls": 1200},
            },
            "total_s": 1.0,
            "log_duration_s": 6.0,
            "realtime_factor": 6.0,
        },
        "log": {"path": "scripted.mcap", "format": "mcap", "duration_s": 6.0},
        "commands": commands,
        "stages": {
            "friction": {"status": "ok"},
            "groundtruth": {"status": "ok"}
            if camera
            else {"status": "skipped", "reason": "the log has no camera"},
        },
        "notes": [] if camera else ["the log has no camera: friction part only"],
        "frames": frames,
        "camera": cam,
        "friction": {"mu_hand": est.estimate.mu_hand},
    }
    arc = Archive(root=root, results=results, timeseries=ts)
    arc.write()
    return arc


# Injected first in <head>: records failed resource loads, script errors and console.error
# calls, then (after load) per-image status and the page's horizontal overflow into a <pre>.
_PROBE = """<script>
window.__probe = {errors: [], console: []};
window.addEventListener('error', function (e) {
  var el = e.target;
  window.__probe.errors.push(el && el.tagName ? ('load failed: ' + el.tagName) : String(e.message));
}, true);
var _ce = console.error;
console.error = function () { window.__probe.console.push([].join.call(arguments, ' '));
  _ce.apply(console, arguments); };
window.addEventListener('load', function () {
  var imgs = [].slice.call(document.images);
  var out = {images: imgs.length,
    broken: imgs.filter(function (i) { return !(i.complete && i.naturalWidth > 0); }).length,
    errors: window.__probe.errors, console: window.__probe.console,
    overflow: document.documentElement.scrollWidth - window.innerWidth};
  var pre = document.createElement('pre'); pre.id = 'probe';
  pre.textContent = JSON.stringify(out); document.body.appendChild(pre);
});
</script>"""


def _chromium_probe(html: Path, tmp: Path, width: int) -> tuple[dict, str]:
    probed = tmp / f"probe_{width}.html"
    probed.write_text(
        html.read_text(encoding="utf-8").replace("<head>", "<head>" + _PROBE, 1), encoding="utf-8"
    )
    prof = tmp / f"chromium-profile-{width}"
    cmd = [
        CHROMIUM,
        "--headless",
        "--no-sandbox",
        "--disable-gpu",
        "--disable-quic",
        "--no-first-run",
        "--disable-background-networking",
        "--disable-component-update",
        "--disable-sync",
        f"--user-data-dir={prof}",
        "--enable-logging=stderr",
        "--v=0",
        # any network access would fail loudly: the report must not need it
        "--host-resolver-rules=MAP * ~NOTFOUND",
        f"--window-size={width},900",
        "--virtual-time-budget=5000",
        "--dump-dom",
        probed.as_uri(),
    ]
    p = subprocess.run(cmd, capture_output=True, text=True, timeout=120)
    assert p.returncode == 0, p.stderr[-2000:]
    m = re.search(r'<pre id="probe">(.*?)</pre>', p.stdout, re.S)
    assert m, "probe did not run: " + p.stdout[-500:]
    return json.loads(m.group(1).replace("&quot;", '"').replace("&amp;", "&")), p.stderr


DEMO_LOG = Path(__file__).resolve().parents[2] / "datasets/fixtures/triangle_mixed_short.mcap"


@pytest.fixture(scope="module")
def camera_report(tmp_path_factory):
    """The demo fixture (`make demo`'s log: camera, oracle, commands) through the real
    pipeline; vision on every 3rd frame to keep the test short."""
    from ccr_replay.pipeline import parse_override, resolve_config, run_pipeline
    from ccr_replay.report import ReportOutputs

    tmp = tmp_path_factory.mktemp("rep")
    cfg = resolve_config(None, [parse_override("pipeline.vision_every=3"),
                                {"pipeline": {"cache_dir": str(tmp / "cache")}}])
    run = run_pipeline(DEMO_LOG, tmp / "demo", cfg, command_line=["test"])
    arc = load_archive(run.out_dir)
    figs = tuple(sorted((run.out_dir / "figures").glob("*.png")))
    return arc, ReportOutputs(html=run.html, pdf=run.pdf, figures=figs)


def test_html_self_contained_images_load_no_console_errors(camera_report, tmp_path):
    _, out = camera_report
    html = out.html.read_text(encoding="utf-8")
    # No external resource: every src/href is inline data or an in-page anchor; no CSS url().
    refs = re.findall(r'(?:src|href)\s*=\s*"([^"]*)"', html)
    assert refs and all(r.startswith(("data:", "#")) for r in refs), [
        r[:60] for r in refs if not r.startswith(("data:", "#"))
    ]
    assert "url(" not in html and "@import" not in html
    assert '<meta name="viewport"' in html
    n_imgs = html.count("<img ")
    # traces, 2 cones, timeline ×2, confusion ×2, GT accuracy ×2, frames, timings
    assert n_imgs >= 10
    assert n_imgs == len(out.figures)
    # Laptop, and the narrowest window headless Chromium lays out (500 CSS px; narrower
    # --window-size values are clamped to it), i.e. a large phone.
    for width in (1280, 500):
        probe, stderr = _chromium_probe(out.html, tmp_path, width)
        assert probe["images"] == n_imgs
        assert probe["broken"] == 0, probe
        assert probe["errors"] == [] and probe["console"] == [], probe
        assert not re.search(r"CONSOLE.*(error|Uncaught)", stderr, re.I), stderr[-2000:]
        # Readable on a phone: the page itself never scrolls sideways (wide tables scroll
        # inside their own wrapper); 1 px slack for sub-pixel rounding.
        assert probe["overflow"] <= 1, probe


def test_pdf_renders_one_figure_per_page(camera_report, tmp_path):
    _, out = camera_report
    p = subprocess.run(
        [PDFTOPPM, "-r", "20", "-png", str(out.pdf), str(tmp_path / "pg")],
        capture_output=True,
        text=True,
        timeout=120,
    )
    assert p.returncode == 0, p.stderr
    pages = sorted(tmp_path.glob("pg*.png"))
    # Each figure on its own page, plus at least the summary text page.
    assert len(pages) >= len(out.figures) + 1
    from PIL import Image

    for pg in pages:  # every page is a real, non-blank rendering
        im = np.asarray(Image.open(pg).convert("L"), dtype=float)
        assert im.std() > 1.0, pg.name
    assert len(pages) <= len(out.figures) + 12  # and only a few text pages


def test_no_camera_report_keeps_friction_and_says_why(tmp_path):
    arc = _archive(tmp_path / "nocam", camera=False)
    out = build_report(arc)
    html = out.html.read_text(encoding="utf-8")
    assert "the log has no camera" in html
    assert "no camera frames in this log" in html
    assert "no camera ground truth in this log" in html
    # Friction section still there with its estimate; traces fall back to the oracle.
    assert 'id="friction"' in html and "μ_h estimated (final)" in html
    assert any("traces" in p.name for p in out.figures)
    assert not any("frames" in p.name for p in out.figures)
    # `ccr-replay report` path: the report rebuilds from the archive folder alone.
    n_imgs = html.count("<img ")
    out.html.unlink()
    again = build_report(load_archive(arc.root))
    assert again.html.read_text(encoding="utf-8").count("<img ") == n_imgs
