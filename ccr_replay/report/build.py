"""Build the report (HTML + PDF) of a results archive (DESIGN §9).

`build_report(archive)` turns an `Archive` into report sections (figures and tables), writes the
figures to `figures/*.png`, a self-contained `report.html` (figures embedded as base64 PNG, CSS
inline, no script, no external resource) and `report.pdf` (a summary page, then one page per
figure or table, in the same order as the HTML). A section whose data is absent (no camera, no
oracle, no estimator stage) still appears, saying why it is empty.

Friction cone figures (Fig. 5-4) come from `ccr_replay.report.friction_figures` and camera
frame overlays of the vision heuristic from `ccr_replay.report.vision_figures` when those modules
provide them; the rest is drawn by `ccr_replay.report.figures`.
"""

from __future__ import annotations

import base64
import dataclasses
import datetime as _dt
import importlib
import io
from importlib import resources
from pathlib import Path
from typing import Any

import cv2
import jinja2
import numpy as np
from matplotlib.backends.backend_pdf import PdfPages
from matplotlib.figure import Figure

from ccr_replay.report import figures as figs
from ccr_replay.report.archive import Archive, atomic_write_bytes
from ccr_replay.report.errors import ReportError

__all__ = ["ReportOutputs", "Section", "Table", "build_report", "build_sections"]

_DPI = 110
_CONTACTS = ("hand", "ground", "wall_left", "wall_right")
_SHORT = {"gt": "GT", "oracle": "oracle", "fr": "friction", "vis": "vision",
          "kin": "kinematics"}
_ACTIVE_LABELS = ("stick", "slide_positive", "slide_negative", "point", "flush")


@dataclasses.dataclass
class Table:
    """A small table: caption, header cells and rows of already formatted strings."""

    caption: str
    header: list[str]
    rows: list[list[str]]


@dataclasses.dataclass
class Section:
    """One report section: figures (name, Figure), tables, and why data is missing if it is."""

    id: str
    title: str
    intro: str = ""
    figures: list[tuple[str, Figure]] = dataclasses.field(default_factory=list)
    tables: list[Table] = dataclasses.field(default_factory=list)
    missing: list[str] = dataclasses.field(default_factory=list)


@dataclasses.dataclass(frozen=True)
class ReportOutputs:
    """Paths written by `build_report`."""

    html: Path
    pdf: Path
    figures: tuple[Path, ...]


def _fmt(v: Any, unit: str = "", scale: float = 1.0, digits: int = 3) -> str:
    if v is None:
        return "–"
    if isinstance(v, bool):
        return "yes" if v else "no"
    if isinstance(v, int):
        return f"{v}{unit}"
    if isinstance(v, float):
        return f"{v * scale:.{digits}g}{unit}"
    return str(v)


def _sources(ts_cols: list[str]) -> set[str]:
    return {c.split("_", 1)[0] for c in ts_cols if "_" in c}


def _truth_source(cols: list[str], ts: Any = None) -> str | None:
    """"gt" if the camera ground truth has values, else "oracle" if logged, else None."""
    for src in ("gt", "oracle"):
        mine = [c for c in cols if c.startswith(f"{src}_")]
        if not mine:
            continue
        if ts is None or any(ts[c].notna().any() for c in mine):
            return src
    return None


def _summary_section(res: dict[str, Any]) -> Section:
    log = res.get("log") or {}
    prov = res.get("provenance") or {}
    tim = res.get("timings") or {}
    cfg = res.get("config") or {}
    pipe = cfg.get("pipeline") or {}
    inp = prov.get("input") or {}
    rows = [
        ["log", str(log.get("path", inp.get("path", "–")))],
        ["format", str(log.get("format", "–"))],
        ["duration", _fmt(log.get("duration_s"), " s")],
        ["profile / clock", f"{pipe.get('profile', '–')} / {pipe.get('clock', '–')}"],
        ["shape", str(pipe.get("shape") or "–")],
        ["input sha256", str(inp.get("sha256", "–"))[:16] + "…"],
        ["config hash", str(res.get("config_hash", "–"))],
        ["enabled stages", ", ".join(pipe.get("stages", []))],
        ["processing time", _fmt(tim.get("total_s"), " s") + (
            "" if "report" in (tim.get("stages") or {}) else " (before building this report)")],
        ["real-time factor", _fmt(tim.get("realtime_factor"), "×")],
        ["created", str(prov.get("created_utc", "–"))],
        ["command line", " ".join(prov.get("command_line") or []) or "–"],
    ]
    tables = [Table("Run", ["item", "value"], rows)]
    rates = log.get("topics") or []
    if rates:
        tables.append(Table("Topics", ["topic", "type", "messages", "rate [Hz]"], [
            [str(t.get("topic")), str(t.get("msgtype", "")), _fmt(t.get("count")),
             _fmt(t.get("rate_hz"))] for t in rates]))
    stages = res.get("stages") or {}
    if stages:
        tables.append(Table("Stages", ["stage", "status", "note"], [
            [k, str(v.get("status", "")), str(v.get("reason") or "")] for k, v in stages.items()]))
    vers = {**(prov.get("tool") or {}), **(prov.get("dependencies") or {})}
    if vers:
        tables.append(Table("Versions", ["package", "version"],
                            [[k, str(v)] for k, v in vers.items()]))
    sec = Section("summary", "Run summary", tables=tables)
    sec.missing = [str(n) for n in res.get("notes") or []]
    return sec


def _stats_table(caption: str, errors: dict[str, Any]) -> Table | None:
    if not errors:
        return None
    units = {"theta_o": ("deg", 180.0 / np.pi), "s_hand": ("mm", 1e3), "s_ground": ("mm", 1e3),
             "vertices": ("mm", 1e3)}
    rows = []
    for q, st in errors.items():
        u, s = units.get(q, ("", 1.0))
        rows.append([f"{q} [{u}]", _fmt(st.get("n"))] + [
            _fmt(st.get(k), scale=s) for k in ("rmse", "mean", "median", "std", "p95", "max")])
    return Table(caption, ["quantity", "n", "rmse", "mean", "median", "std", "p95", "max"], rows)


def _traces_section(arc: Archive) -> Section:
    ts, res = arc.timeseries, arc.results
    sec = Section("traces", "Time traces (Fig. 5-3a)",
                  "Object angle θ_o, hand sliding s_h and ground sliding s_g. Truth black, "
                  "estimates blue; grey bands: the primitive commanded that variable to change.")
    cols = list(ts.columns)
    truth = _truth_source(cols, ts)
    ests = [s for s in ("kin", "vis") if f"{s}_theta_o" in cols or f"{s}_s_hand" in cols]
    if truth is None:
        sec.missing.append("no ground truth: the log has no camera frames with the object tag, "
                           "and no simulator oracle")
    else:
        if truth == "oracle":
            sec.missing.append("no camera ground truth in this log: the simulator oracle is "
                               "plotted as the truth instead")
        fig = figs.traces_figure(ts, res.get("commands") or [], truth, ests)
        if fig is None:
            sec.missing.append(f"{figs.source_name(truth)} has no θ_o/s_h/s_g values")
        else:
            sec.figures.append(("traces", fig))
    if not ests:
        sec.missing.append("no θ_o/s_h/s_g estimate in this run (the kinematic estimator is "
                           "not enabled or not available yet; the vision heuristic estimates "
                           "vertices only): truth traces only")
    if truth is not None and ests:
        fig = figs.error_boxplot_figure(ts, [(e, truth) for e in ests])
        if fig is not None:
            sec.figures.append(("error_boxplot", fig))
    scores = (res.get("metrics") or {}).get("scores") or {}
    for key, sc in scores.items():
        cand = key.split("_vs_")[0]
        if cand in ("kin", "vis"):
            t = _stats_table(f"|error| of {figs.source_name(cand)} vs {key.split('_vs_')[1]}",
                             sc.get("errors") or {})
            if t:
                sec.tables.append(t)
    return sec


def _control_section(arc: Archive) -> Section:
    from ccr_replay.metrics import commanded_motions

    ts, res = arc.timeseries, arc.results
    sec = Section("control", "Commanded motions (Fig. 5-5)",
                  "Control error (target − truth) during each primitive that commanded Δθ_o, "
                  "Δs_h or Δs_g, and how much of each commanded increment was realised.")
    commands = res.get("commands") or []
    truth = _truth_source(list(ts.columns), ts)
    if not commands:
        sec.missing.append("no commands (/ccr/command) in this log")
        return sec
    if truth is None:
        sec.missing.append("no truth (camera ground truth or oracle) to measure motions on")
        return sec
    traces = {q: ts[f"{truth}_{q}"].to_numpy(float) for q in ("theta_o", "s_hand", "s_ground")
              if f"{truth}_{q}" in ts.columns}
    motions = commanded_motions(ts["t"].to_numpy(float), traces, commands)
    fig = figs.control_figure(motions)
    if fig is None:
        sec.missing.append(f"no commanded motion with {figs.source_name(truth)} at both ends")
        return sec
    sec.figures.append(("control", fig))
    summ = (res.get("metrics") or {}).get("control") or {}
    units = {"theta_o": ("deg", 180.0 / np.pi), "s_hand": ("mm", 1e3), "s_ground": ("mm", 1e3)}
    rows = [[f"{q} [{units[q][0]}]", _fmt(v.get("n")), _fmt(v.get("ratio_median")),
             _fmt(v.get("ratio_mean")), _fmt(v.get("final_error_median"), scale=units[q][1])]
            for q, v in summ.items() if q in units]
    if rows:
        sec.tables.append(Table(f"Realised / commanded ({figs.source_name(truth)})",
                                ["quantity", "motions", "median ratio", "mean ratio",
                                 "median |final error|"], rows))
    return sec


def _table51_section(arc: Archive) -> Section | None:
    from ccr_replay.metrics.table51 import TABLE51_THESIS_CM

    t51 = (arc.results.get("metrics") or {}).get("table51")
    if not t51:
        return None
    trial = str(t51.get("trial", ""))
    sec = Section("table51", "Table 5.1 — wall trial",
                  "Contact-location error where the ground line, the wall line and the object "
                  "give ground truth (thesis §5.2; definitions in ccr_replay.metrics.table51). "
                  "RMSE over camera frames in wall contact.")
    if t51.get("note"):
        sec.missing.append(str(t51["note"]))

    def cell(src: str) -> str:
        r = t51.get(src)
        if not r or r.get("rmse") is None:
            return "–"
        extra = ""
        if r.get("rmse_x") is not None:
            extra = f" (x {100 * r['rmse_x']:.2f}, y {100 * r['rmse_y']:.2f})"
        return f"{100 * r['rmse']:.2f} cm{extra}, n = {r['n']}"

    thesis = TABLE51_THESIS_CM.get(trial)
    rows = [["this run", cell("vis"), cell("kin"), "–"]]
    if thesis:
        rows.append(["thesis", *(f"{v:.2f} cm" for v in thesis)])
    sec.tables.append(Table(f"{trial.replace('_', ' ')}", ["", "V only", "K+V", "K only"], rows))
    if not t51.get("kin"):
        sec.missing.append("K+V and K only need the kinematic estimator (not in this run)")
    return sec


def _optional_module(name: str) -> Any | None:
    try:
        return importlib.import_module(f"ccr_replay.report.{name}")
    except ImportError:
        return None


def _friction_section(arc: Archive) -> Section:
    res = arc.results
    sec = Section("friction", "Friction cones (Fig. 5-4)",
                  "Estimated hand (F_t vs F_n) and ground (F_x vs F_y) friction cone boundaries, "
                  "measured wrenches coloured by the true contact mode: grey stick, blue slide.")
    stage = (res.get("stages") or {}).get("friction") or {}
    if stage.get("status") != "ok":
        sec.missing.append(f"friction stage did not run: {stage.get('reason') or 'not enabled'}")
        return sec
    mod = _optional_module("friction_figures")
    fn = getattr(mod, "cone_figures_from_archive", None) if mod else None
    if fn is None:
        sec.missing.append("friction cone figures unavailable (ccr_replay.report."
                           "friction_figures does not provide cone_figures_from_archive yet)")
    else:
        try:
            for name, fig in fn(arc.timeseries, res.get("friction") or {}):
                sec.figures.append((name, fig))
        except Exception as exc:  # a bug in one figure must not lose the whole report
            sec.missing.append(f"friction cone figure failed: {type(exc).__name__}: {exc}")
    fr = res.get("friction") or {}
    m = (res.get("metrics") or {}).get("friction") or {}
    rows = [["μ_h estimated (final)", _fmt(fr.get("mu_hand"))],
            ["μ_h true (oracle)", _fmt(m.get("mu_hand_true"))],
            ["μ_h error", _fmt(m.get("mu_hand_error"))],
            ["μ_g estimated (final)", _fmt(fr.get("mu_ground"))],
            ["μ_g true (oracle)", _fmt(m.get("mu_ground_true"))],
            ["wrench samples", _fmt(m.get("samples"))]]
    sec.tables.append(Table("Friction estimate", ["quantity", "value"], rows))
    return sec


def _timeline_section(arc: Archive) -> Section:
    ts, res = arc.timeseries, arc.results
    sec = Section("timeline", "Contact-configuration timeline",
                  "Per contact: the true mode and geometry (camera GT, simulator oracle) against "
                  "the estimates. Blank: no value at that time.")
    cols = list(ts.columns)
    srcs = [s for s in ("gt", "oracle", "fr", "kin", "vis") if s in _sources(cols)]
    def active(c: str) -> bool:  # a contact that some source sees at some time
        for s in srcs:
            for kind in ("mode", "geometry"):
                col = f"{s}_{c}_{kind}"
                if col in cols and ts[col].isin(_ACTIVE_LABELS).any():
                    return True
        return False

    contacts = [c for c in _CONTACTS if active(c)]
    quiet = [c for c in _CONTACTS if c not in contacts]
    if quiet:
        sec.missing.append(f"never in contact in any source: {', '.join(quiet)}")
    for kind in ("mode", "geometry"):
        rows = [(f"{c} · {s}", f"{s}_{c}_{kind}") for c in contacts for s in srcs
                if f"{s}_{c}_{kind}" in cols]
        fig = figs.timeline_figure(ts, rows, kind, res.get("commands") or [])
        if fig is not None:
            sec.figures.append((f"timeline_{kind}", fig))
        else:
            sec.missing.append(f"no contact {kind} labels in this run")
    return sec


def _confusion_section(arc: Archive) -> Section:
    res = arc.results
    sec = Section("confusion", "Confusion matrices",
                  "Rows truth, columns estimate, counts of estimator steps. The conservative "
                  "rate P(GT slide | estimated stick) is the costly error (§3.1): lower is "
                  "better.")
    scores = (res.get("metrics") or {}).get("scores") or {}
    for kind, key in (("mode", "modes"), ("geometry", "geometries")):
        items = []
        for pair, sc in scores.items():
            cand, ref = pair.split("_vs_")
            for contact, d in (sc.get(key) or {}).items():
                m = np.asarray(d["matrix"])
                if m.sum() == m[0, 0]:  # only (none, none): a contact nobody ever sees
                    continue
                items.append((f"{contact} {kind}: {_SHORT.get(cand, cand)} vs "
                              f"{_SHORT.get(ref, ref)}", d))
        fig = figs.confusion_figure(items)
        if fig is not None:
            sec.figures.append((f"confusion_{kind}", fig))
            rows = []
            for title, d in items:
                prec = ", ".join(f"{k}: {_fmt(v)}" for k, v in d["precision"].items()
                                 if v is not None)
                rec = ", ".join(f"{k}: {_fmt(v)}" for k, v in d["recall"].items()
                                if v is not None)
                rows.append([title, _fmt(d.get("n")), _fmt(d.get("accuracy")),
                             _fmt(d.get("conservative_rate")), prec, rec])
            sec.tables.append(Table(f"Contact {kind}", ["pair", "n", "accuracy",
                                    "P(slide | est. stick)", "precision", "recall"], rows))
        else:
            sec.missing.append(f"no contact {kind} estimate with a truth to compare against")
    return sec


def _gt_accuracy_section(arc: Archive) -> Section:
    ts, res = arc.timeseries, arc.results
    sec = Section("gt_accuracy", "Ground-truth accuracy vs simulator oracle",
                  "How well the camera ground truth itself matches the simulator's true state.")
    cols = list(ts.columns)
    if not any(c.startswith("oracle_") for c in cols):
        sec.missing.append("no simulator oracle (/ccr/sim/state) in this log")
        return sec
    if _truth_source([c for c in cols if c.startswith("gt_")], ts) is None:
        sec.missing.append("no camera ground truth in this log (no camera, or the tag was "
                           "never detected)")
        return sec
    fig = figs.gt_accuracy_figure(ts)
    if fig is not None:
        sec.figures.append(("gt_accuracy", fig))
    fig = figs.error_boxplot_figure(ts, [("gt", "oracle")])
    if fig is not None:
        sec.figures.append(("gt_error_boxplot", fig))
    sc = ((res.get("metrics") or {}).get("scores") or {}).get("gt_vs_oracle") or {}
    t = _stats_table("|GT − oracle|", sc.get("errors") or {})
    if t:
        sec.tables.append(t)
    gt = (res.get("metrics") or {}).get("ground_truth") or {}
    if gt:
        sec.tables.append(Table("Tag detection", ["item", "value"],
                                [[k, _fmt(v)] for k, v in gt.items()]))
    return sec


def _frames_section(arc: Archive) -> Section:
    res = arc.results
    sec = Section("frames", "Camera frames",
                  "Frames with the GT polygon (black), the vision polygon (light blue, dashed) "
                  "when present, the palm (dark grey) and the hand wrench (blue arrow).")
    recs = res.get("frames") or []
    cam = res.get("camera")
    if not recs or not cam:
        sec.missing.append("no camera frames in this log" if not recs else
                           "no camera calibration (camera_info / camera pose) in this log")
        return sec
    images, keep = [], []
    for r in recs:
        p = arc.frame_path(r)
        img = cv2.imread(str(p), cv2.IMREAD_COLOR) if p.is_file() else None
        if img is None:
            sec.missing.append(f"{p}: frame image missing from the archive")
            continue
        images.append(img)
        keep.append(r)
    fig = figs.frames_figure(images, keep, cam)
    if fig is not None:
        sec.figures.append(("frames", fig))
    _vision_debug(sec, images, keep, cam, (res.get("config") or {}).get("vision"))
    return sec


def _vision_debug(sec: Section, images: list[np.ndarray], recs: list[dict[str, Any]],
                  cam: dict[str, Any], vision_cfg: dict[str, Any] | None) -> None:
    """App. B step figure (`ccr_replay.report.vision_figures`) on the first frame with a vision
    estimate, re-run from the archived frame, seeded at the estimate's projected centre."""
    k = next((i for i, r in enumerate(recs) if r.get("vis_vertices")), None)
    mod = _optional_module("vision_figures")
    if k is None or mod is None or not hasattr(mod, "vision_debug_figure"):
        return
    try:
        from ccr_replay.config import override
        from ccr_replay.vision import VisionParams, run_heuristic

        params = override(VisionParams(), vision_cfg or {}, prefix="vision.")
        rec = recs[k]
        verts = np.asarray(rec["vis_vertices"], dtype=float)
        centre = verts.mean(axis=0)
        # Candidate seeds on the face between the centre and each vertex (the tag sits at the
        # centre, where a seed only fills a tag cell), then the centre itself.
        cands = np.vstack([centre + 0.6 * (verts - centre), centre[None, :]])
        seed = figs.project_plane_points(cands, np.asarray(cam["K"], float),
                                         np.asarray(cam["T_plane_camera"], float),
                                         float(rec.get("z_face") or 0.0))
        result = run_heuristic(images[k], seed, params)
        sec.figures.append(("vision_steps", mod.vision_debug_figure(
            images[k], result, title=f"vision heuristic (App. B) at t = {rec['t']:.2f} s")))
    except Exception as exc:  # a debug figure must never cost the report
        sec.missing.append(f"vision step figure failed: {type(exc).__name__}: {exc}")


def _timings_section(arc: Archive) -> Section:
    tim = arc.results.get("timings") or {}
    sec = Section("timings", "Timings",
                  "Wall-clock time per stage; the real-time factor is the log duration divided "
                  "by the total processing time (higher is faster).")
    fig = figs.timings_figure(tim)
    if fig is not None:
        sec.figures.append(("timings", fig))
    rows = [[k, _fmt(v.get("seconds"), " s"), _fmt(v.get("calls")),
             _fmt(v.get("ms_per_call"), " ms")] for k, v in (tim.get("stages") or {}).items()]
    rows.append(["total", _fmt(tim.get("total_s"), " s"), "", ""])
    sec.tables.append(Table("Per stage", ["stage", "time", "calls", "per call"], rows))
    return sec


def build_sections(arc: Archive) -> list[Section]:
    """All report sections of an archive, in report order."""
    sections = [
        _summary_section(arc.results),
        _traces_section(arc),
        _control_section(arc),
        _friction_section(arc),
        _timeline_section(arc),
        _confusion_section(arc),
        _table51_section(arc),
        _gt_accuracy_section(arc),
        _frames_section(arc),
        _timings_section(arc),
    ]
    return [s for s in sections if s is not None]


def _png(fig: Figure) -> bytes:
    buf = io.BytesIO()
    fig.savefig(buf, format="png", dpi=_DPI)
    return buf.getvalue()


def _template() -> jinja2.Template:
    text = resources.files("ccr_replay.report").joinpath("templates", "report.html.j2")
    env = jinja2.Environment(autoescape=jinja2.select_autoescape(["html", "j2"]),
                             undefined=jinja2.StrictUndefined)
    return env.from_string(text.read_text(encoding="utf-8"))


def _text_page(pdf: PdfPages, title: str, blocks: list[tuple[str, list[str]]]) -> None:
    """A4-portrait page(s) of monospaced text blocks (tables, notes)."""
    lines: list[str] = []
    for head, body in blocks:
        lines.append(f"## {head}")
        lines.extend(body)
        lines.append("")
    per_page = 62
    for start in range(0, max(1, len(lines)), per_page):
        fig = Figure(figsize=(8.27, 11.69))
        fig.text(0.06, 0.965, title, fontsize=13, weight="bold", va="top")
        fig.text(0.06, 0.93, "\n".join(lines[start:start + per_page]), fontsize=7,
                 family="monospace", va="top")
        pdf.savefig(fig)


def _table_lines(t: Table, width: int = 110) -> list[str]:
    cols = [t.header, *t.rows]
    widths = [min(48, max(len(r[i]) for r in cols if i < len(r))) for i in range(len(t.header))]
    out = []
    for r in cols:
        cells = [(r[i] if i < len(r) else "")[: widths[i]].ljust(widths[i])
                 for i in range(len(widths))]
        out.append("  ".join(cells)[:width])
    return out


def build_report(arc: Archive, title: str | None = None) -> ReportOutputs:
    """Write `figures/`, `report.html` and `report.pdf` into the archive folder.

    Each output file is written to a temporary name and renamed, so a failure leaves the
    previous report (if any) intact.
    """
    root = arc.root
    if not root.is_dir():
        raise ReportError(f"{root}: archive folder does not exist")
    sections = build_sections(arc)
    log = arc.results.get("log") or {}
    title = title or f"ccr-replay report — {Path(str(log.get('path', root.name))).name}"
    fig_dir = root / "figures"
    fig_dir.mkdir(exist_ok=True)
    fig_paths: list[Path] = []
    html_sections = []
    for sec in sections:
        embedded = []
        for name, fig in sec.figures:
            data = _png(fig)
            p = fig_dir / f"{sec.id}_{name}.png" if not name.startswith(sec.id) else \
                fig_dir / f"{name}.png"
            atomic_write_bytes(p, data)
            fig_paths.append(p)
            embedded.append({"name": name, "alt": f"{sec.title}: {name.replace('_', ' ')}",
                         "b64": base64.b64encode(data).decode("ascii")})
        html_sections.append({"id": sec.id, "title": sec.title, "intro": sec.intro,
                              "figures": embedded, "tables": sec.tables, "missing": sec.missing})
    created = _dt.datetime.now(_dt.UTC).strftime("%Y-%m-%d %H:%M UTC")
    html = _template().render(title=title, sections=html_sections, created=created)
    html_path = root / "report.html"
    atomic_write_bytes(html_path, html.encode("utf-8"))

    pdf_path = root / "report.pdf"
    tmp_pdf = root / ".report.pdf.tmp"
    try:
        with PdfPages(tmp_pdf, metadata={"Title": title, "Creator": "ccr-replay"}) as pdf:
            for sec in sections:
                blocks = []
                if sec.intro:
                    blocks.append(("about", [sec.intro]))
                for t in sec.tables:
                    blocks.append((t.caption, _table_lines(t)))
                if sec.missing:
                    blocks.append(("missing / notes", [f"- {m}" for m in sec.missing]))
                if blocks:
                    _text_page(pdf, title if sec.id == "summary" else sec.title, blocks)
                for name, fig in sec.figures:
                    fig.suptitle(f"{sec.title} — {name.replace('_', ' ')}", fontsize=10)
                    pdf.savefig(fig)
        tmp_pdf.replace(pdf_path)
    except BaseException:
        tmp_pdf.unlink(missing_ok=True)
        raise
    return ReportOutputs(html=html_path, pdf=pdf_path, figures=tuple(fig_paths))
