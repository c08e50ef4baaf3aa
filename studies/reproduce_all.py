r"""Reproduce every source paper: run each study, then write ``results/REPORT.md`` and
``results/report.html`` with each paper's headline results beside ours (paper value, our value,
agreement), the figures, the benchmark ratios and the tuning results (the README's main job).

The studies are found, not listed: every script under ``studies/`` (but this one and
``_private`` files) that declares a ``STUDY`` (``maglev_jax.study.Study``: its paper, kind, place
in the report, mode and extra arguments) is one, and its report rows come from its own
``headline(summary)``, beside the code that computes them.

Each study runs in its own Python process (``studies/<name>.py --out results/<name>``), in its
default mode, or in ``--smoke`` mode where the default run is too long for a laptop (said so in
the report). ``--jobs`` studies run at once (default 2: most of a study's time is a sequential
ODE solve that keeps one core busy), the longest of the last run first; the benchmarks run
afterwards, one at a time with nothing beside them, so that their timings are their own. Its
output is shown live, indented under a ``[k/n] name`` line with the elapsed time. A study
that fails (non-zero exit, time-out, or a summary the report cannot read) is reported in the
report and in the exit code (1), and the others still run.

The agreement column is computed, not written by hand: each row names its tolerance (a
relative band, an absolute range, or a qualitative statement the study's numbers either satisfy
or not), and says "yes" or "no" with the measured difference. A band around a number of a paper
follows the precision the paper gives it: ± one unit of its last printed digit (± 0.1 mm for
"±1.2 mm", ± 1 mm for "±4 mm"), or the step it rounds to where that is coarser (± 5 % points for
"85 %"); "an order of magnitude" is read as 10× within a factor 2.

Each row declares its kind, and only one kind is counted:

* *reproduced* — an independent prediction of a number or statement of the paper: the headline
  "N of M reproduced results agree" counts these rows only;
* *calibrated* — a model parameter was set from this very number (or the number is read off a
  curve fitted to it): shown with its fit residual, listed apart, never counted as agreement;
  the row's note says which parameter was fitted and where that is documented;
* *own check* — an internal consistency check (time against frequency domain, autodiff against
  finite differences, our model's own analytic value, a benchmark, our own tuning): pass/fail;
* *reported* — a number of ours with no paper value and no test.

Usage::

    python studies/reproduce_all.py                 # everything, 2 studies at a time
    python studies/reproduce_all.py --jobs 1        # one study at a time
    python studies/reproduce_all.py --only nagai_active_suspension ems_switch_resonance
    python studies/reproduce_all.py --smoke         # every study in smoke mode (for tests)
    python studies/reproduce_all.py --report-only   # rebuild the report from existing results
"""

from __future__ import annotations

import argparse
import html
import importlib.util
import json
import os
import subprocess
import sys
import threading
import time
from collections.abc import Callable
from dataclasses import dataclass, field
from pathlib import Path

from maglev_jax.study import CALIBRATED, KIND_MEANING, REPRODUCED, Row, Study, tally

HERE = Path(__file__).resolve().parent
ROOT = HERE.parent

PAPERS = {
    "ga": "GA Urban Maglev (EDS, Halbach arrays): ride quality, take-off stability, six-dof "
    "(docs/PAPERS.md §1)",
    "nagai": "Nagai, Moran & Tanaka 1990: optimal active secondary suspension (docs/PAPERS.md §2)",
    "transrapid": "Hägele & Dignath 2008: Transrapid vertical dynamics over elastic-supported "
    "girders (docs/PAPERS.md §3)",
    "kimm": "KIMM urban maglev: inter-car yaw damper in curves (docs/PAPERS.md §4)",
    "ems_switch": "EMS vehicle over an elastic segmented switch, Korea (docs/PAPERS.md §5)",
    "tools": "Benchmarks and general tools (no paper)",
}


# ---------------------------------------------------------------------------------------------
# the studies: every script under studies/ that declares a STUDY


@dataclass
class Entry:
    """A discovered study script: its declaration (``STUDY``), its path and the functions that
    turn its summary into report rows (``headline``) and extra lines (``notes``, optional)."""

    study: Study
    path: Path
    headline: Callable[[dict], list[Row]]
    notes: Callable[[dict], list[str]] | None = None

    @property
    def name(self) -> str:
        return self.study.name


def load_entry(path: Path) -> Entry | None:
    """The study declared by the script at ``path``, or ``None`` if it declares none (no
    ``STUDY``). Raises ``TypeError`` for a script whose ``STUDY`` is not a
    ``maglev_jax.study.Study``, names another file, or comes without ``headline(summary)``."""
    name = path.stem
    spec = importlib.util.spec_from_file_location(name, path)
    mod = importlib.util.module_from_spec(spec)
    sys.modules[name] = mod  # dataclasses resolve a script's annotations through it
    spec.loader.exec_module(mod)
    st = getattr(mod, "STUDY", None)
    if st is None:
        return None
    where = f"studies/{path.name}"
    if not isinstance(st, Study):
        raise TypeError(f"{where}: STUDY must be a maglev_jax.study.Study; got {type(st).__name__}")
    if st.name != name:
        raise TypeError(f"{where}: STUDY is named {st.name!r}; it must be named after its file")
    if st.paper not in PAPERS:
        raise TypeError(f"{where}: STUDY.paper {st.paper!r} is not one of {sorted(PAPERS)}")
    head = getattr(mod, "headline", None)
    if not callable(head):
        raise TypeError(f"{where} declares STUDY but no headline(summary) -> list[study.Row]")
    notes = getattr(mod, "notes", None)
    return Entry(st, path, head, notes if callable(notes) else None)


def discover(folder: Path = HERE) -> list[Entry]:
    """Every study under ``folder``: each ``*.py`` but this script and ``_private`` files that
    defines ``STUDY``, in the report's order (the papers' order of ``PAPERS``, then
    ``STUDY.order``, then the name)."""
    paths = [p for p in sorted(folder.glob("*.py")) if p.stem != Path(__file__).stem]
    entries = [e for p in paths if not p.name.startswith("_") and (e := load_entry(p))]
    papers = list(PAPERS)
    return sorted(entries, key=lambda e: (papers.index(e.study.paper), e.study.order, e.name))


# ---------------------------------------------------------------------------------------------
# running


@dataclass
class Outcome:
    entry: Entry
    mode: str
    ok: bool = False
    seconds: float = 0.0
    error: str = ""
    rows: list[Row] = field(default_factory=list)
    notes: list[str] = field(default_factory=list)
    figures: list[Path] = field(default_factory=list)
    log: Path | None = None

    @property
    def study(self) -> Study:
        return self.entry.study


def _stream(proc, log_file, echo: bool, prefix: str = ""):
    for line in proc.stdout:
        log_file.write(line)
        log_file.flush()
        if echo:
            print("    │ " + prefix + line.rstrip("\n"), flush=True)


def run_study(entry: Entry, out_root: Path, smoke: bool, echo: bool, prefix: str = "") -> Outcome:
    st = entry.study
    mode = "smoke" if smoke or st.smoke_by_default else "default"
    out = out_root / st.name
    out.mkdir(parents=True, exist_ok=True)
    log = out / "run.log"
    cmd = [sys.executable, str(entry.path), "--out", str(out), *st.args]
    if mode == "smoke":
        cmd.append("--smoke")
    res = Outcome(entry, mode, log=log)
    t0 = time.perf_counter()
    env = dict(os.environ, PYTHONUNBUFFERED="1")
    # XLA's large buffers on transparent huge pages (docs/performance.md); numpy's already are
    tunables = [t for t in env.get("GLIBC_TUNABLES", "").split(":") if t]
    if not any(t.startswith("glibc.malloc.hugetlb=") for t in tunables):
        env["GLIBC_TUNABLES"] = ":".join([*tunables, "glibc.malloc.hugetlb=1"])
    try:
        with open(log, "w") as fh:
            fh.write("$ " + " ".join(cmd) + "\n")
            proc = subprocess.Popen(
                cmd, cwd=ROOT, stdout=subprocess.PIPE, stderr=subprocess.STDOUT, text=True, env=env
            )
            reader = threading.Thread(target=_stream, args=(proc, fh, echo, prefix), daemon=True)
            reader.start()
            try:
                rc = proc.wait(timeout=st.timeout_s)
            except subprocess.TimeoutExpired:
                proc.kill()
                rc = None
            reader.join(timeout=10)
    except OSError as e:
        res.error = f"could not start: {e}"
        return res
    res.seconds = time.perf_counter() - t0
    if rc is None:
        res.error = f"timed out after {st.timeout_s:.0f} s"
    elif rc != 0:
        res.error = f"exit code {rc}: " + _tail(log)
    else:
        res.ok = True
    collect(res, out)
    return res


def _tail(log: Path, n=12) -> str:
    try:
        return "\n".join(log.read_text().splitlines()[-n:])
    except OSError:
        return ""


def collect(res: Outcome, out: Path) -> None:
    """Read the study's summary.json into report rows with the study's ``headline`` (and its
    ``notes``, if any); a failure to read is a study failure."""
    res.figures = sorted(out.glob("*.png"))
    path = out / "summary.json"
    if not path.exists():
        if res.ok:
            res.ok, res.error = False, "no summary.json written"
        return
    try:
        summary = json.loads(path.read_text())
        rows = res.entry.headline(summary)
        bad = [type(r).__name__ for r in rows if not isinstance(r, Row)]
        if bad:
            raise TypeError(f"headline(summary) must give study.Row rows; got {bad}")
        res.rows = list(rows)
        res.notes = list(res.entry.notes(summary)) if res.entry.notes else []
        if "smoke" in summary:  # the mode the summary was written in
            res.mode = "smoke" if summary["smoke"] else "default"
    except Exception as e:  # noqa: BLE001 - any unreadable summary is reported, not raised
        res.ok = False
        res.error = (res.error + "; " if res.error else "") + f"summary unreadable: {e!r}"


# ---------------------------------------------------------------------------------------------
# the report


COLUMNS = ("quantity", "kind", "paper", "ours", "agrees", "note")


def _cells(r: Row) -> list[str]:
    return [r.quantity, r.kind, r.paper, r.ours, r.verdict, r.note]


def _md_table(rows: list[Row]) -> list[str]:
    out = ["| " + " | ".join(COLUMNS) + " |", "|" + " --- |" * len(COLUMNS)]
    for r in rows:
        out.append("| " + " | ".join(c.replace("|", "\\|") for c in _cells(r)) + " |")
    return out


def headline(outcomes: list[Outcome]) -> str:
    """The report's lead sentence: the count of reproduced rows that agree (only those), with
    the calibrated rows, own checks and failures said apart."""
    n_fail = sum(not o.ok for o in outcomes)
    t = tally([r for o in outcomes for r in o.rows])
    return (
        f"{len(outcomes) - n_fail} of {len(outcomes)} studies ran, {n_fail} failed. "
        f"{t['agree']} of {t['reproduced']} reproduced results agree with the papers within the "
        f"tolerance each row states. Not counted: {len(t['calibrated'])} calibrated rows (a model "
        "parameter was set from the paper's number; listed below), "
        f"{t['checks']} own checks ({t['checks_pass']} pass) and {t['reported']} reported numbers."
    )


def _calibrated(outcomes: list[Outcome]) -> list[tuple[Outcome, Row]]:
    return [(o, r) for o in outcomes for r in o.rows if r.kind == CALIBRATED]


def write_report(
    outcomes: list[Outcome], out_root: Path, wall_s: float, jobs: int = 1
) -> tuple[Path, Path]:
    lead = headline(outcomes)
    head = [
        "# maglev_jax — reproductions of the source papers",
        "",
        f"**{lead}**",
        "",
        f"{len(outcomes)} studies in {wall_s:.0f} s ({time.strftime('%Y-%m-%d %H:%M')}, "
        f"{os.cpu_count()} CPU cores, {jobs} studies at a time, the benchmarks alone: a study's "
        "time below is its own wall time, shared cores included). Regenerate with "
        "`python studies/reproduce_all.py`.",
        "",
        "Each row declares its kind:",
        "",
        *(f"- *{k}*: {v}" for k, v in KIND_MEANING.items()),
        "",
        "| study | paper | mode | time [s] | status |",
        "| --- | --- | --- | --- | --- |",
    ]
    for o in outcomes:
        status = "ok" if o.ok else "**FAILED**"
        head.append(
            f"| `{o.study.name}` | {o.study.paper} | {o.mode} | {o.seconds:.0f} | {status} |"
        )
    md = head + [""]
    cal = _calibrated(outcomes)
    if cal:
        md += ["## Calibrated rows (shown, not counted as agreement)", ""]
        md += ["| study | quantity | paper | ours | fit | why |", "|" + " --- |" * 6]
        for o, r in cal:
            cells = [f"`{o.study.name}`", r.quantity, r.paper, r.ours, r.verdict, r.note]
            md.append("| " + " | ".join(c.replace("|", "\\|") for c in cells) + " |")
        md += [""]
    for key, title in PAPERS.items():
        group = [o for o in outcomes if o.study.paper == key]
        if not group:
            continue
        md += [f"## {title}", ""]
        for o in group:
            md += [f"### `{o.study.name}` ({o.study.kind}, {o.mode} mode, {o.seconds:.0f} s)", ""]
            if o.study.smoke_by_default:
                md += [f"_Smoke mode: {o.study.smoke_by_default}_", ""]
            if not o.ok:
                md += ["**FAILED**: " + o.error.splitlines()[0] if o.error else "**FAILED**", ""]
                if "\n" in o.error:
                    md += ["```", *o.error.splitlines()[1:], "```", ""]
            if o.rows:
                md += _md_table(o.rows) + [""]
            if o.notes:
                md += [f"- {n}" for n in o.notes] + [""]
            for fig in o.figures:
                rel_path = fig.relative_to(out_root)
                md += [f"![{fig.stem}]({rel_path.as_posix()})", ""]
    md_path = out_root / "REPORT.md"
    md_path.write_text("\n".join(md) + "\n")
    html_path = out_root / "report.html"
    html_path.write_text(_html(outcomes, out_root, lead, head[4]))
    return md_path, html_path


def _row_class(r: Row) -> str:
    if r.agrees is None:
        return r.kind.replace(" ", "-")
    if r.kind == REPRODUCED:
        return "yes" if r.agrees else "no"
    return r.kind.replace(" ", "-") + (" pass" if r.agrees else " fail-row")


def _html(outcomes, out_root: Path, lead: str, when: str = "") -> str:
    e = html.escape
    parts = [
        "<!doctype html><html><head><meta charset='utf-8'><title>maglev_jax report</title>",
        "<style>body{font-family:sans-serif;max-width:1200px;margin:2em auto;padding:0 1em}"
        "table{border-collapse:collapse;margin:1em 0}td,th{border:1px solid #bbb;padding:3px 8px;"
        "text-align:left;vertical-align:top}.yes{background:#e4f6e4}.no{background:#fbe3e3}"
        ".calibrated{background:#eeeeee;color:#444;font-style:italic}"
        ".own-check.pass{background:#e6eef8}.own-check.fail-row{background:#f8ece0}"
        ".lead{font-size:1.15em;font-weight:bold}"
        "img{max-width:100%;border:1px solid #ddd;margin:.5em 0}.fail{color:#b00;font-weight:bold}"
        "</style></head><body>",
        "<h1>maglev_jax — reproductions of the source papers</h1>",
        f"<p class='lead'>{e(lead)}</p><p>{e(when)}</p><ul>",
        *(f"<li><em>{e(k)}</em>: {e(v)}</li>" for k, v in KIND_MEANING.items()),
        "</ul><table><tr><th>study</th><th>mode</th><th>time [s]</th><th>status</th></tr>",
    ]
    for o in outcomes:
        status = "ok" if o.ok else "<span class='fail'>FAILED</span>"
        parts.append(
            f"<tr><td>{e(o.study.name)}</td><td>{o.mode}</td>"
            f"<td>{o.seconds:.0f}</td><td>{status}</td></tr>"
        )
    parts.append("</table>")
    cal = _calibrated(outcomes)
    if cal:
        heads = ("study", "quantity", "paper", "ours", "fit", "why")
        parts.append(
            "<h2>Calibrated rows (shown, not counted as agreement)</h2><table><tr>"
            + "".join(f"<th>{c}</th>" for c in heads)
            + "</tr>"
        )
        for o, r in cal:
            cells = (o.study.name, r.quantity, r.paper, r.ours, r.verdict, r.note)
            parts.append(
                "<tr class='calibrated'>" + "".join(f"<td>{e(c)}</td>" for c in cells) + "</tr>"
            )
        parts.append("</table>")
    for key, title in PAPERS.items():
        group = [o for o in outcomes if o.study.paper == key]
        if not group:
            continue
        parts.append(f"<h2>{e(title)}</h2>")
        for o in group:
            parts.append(
                f"<h3>{e(o.study.name)} ({o.study.kind}, {o.mode} mode, {o.seconds:.0f} s)</h3>"
            )
            if o.study.smoke_by_default:
                parts.append(f"<p><em>Smoke mode: {e(o.study.smoke_by_default)}</em></p>")
            if not o.ok:
                parts.append(f"<pre class='fail'>FAILED: {e(o.error)}</pre>")
            if o.rows:
                parts.append("<table><tr>" + "".join(f"<th>{c}</th>" for c in COLUMNS) + "</tr>")
                for r in o.rows:
                    parts.append(
                        f"<tr class='{_row_class(r)}'>"
                        + "".join(f"<td>{e(c)}</td>" for c in _cells(r))
                        + "</tr>"
                    )
                parts.append("</table>")
            if o.notes:
                parts.append("<ul>" + "".join(f"<li>{e(n)}</li>" for n in o.notes) + "</ul>")
            for fig in o.figures:
                src = fig.relative_to(out_root).as_posix()
                parts.append(f"<a href='{e(src)}'><img src='{e(src)}' alt='{e(fig.stem)}'></a>")
    parts.append("</body></html>")
    return "\n".join(parts)


def run_all(todo: list[Entry], out_root: Path, smoke: bool, echo: bool, jobs: int, t0: float):
    """Run the studies, ``jobs`` at a time, then the benchmarks one at a time with nothing
    beside them (their timings must not share the cores); the outcomes in ``todo``'s order."""
    n = len(todo)
    index = {e.name: k for k, e in enumerate(todo, 1)}
    done: dict[str, Outcome] = {}
    lock = threading.Lock()

    def one(entry: Entry, alone: bool) -> None:
        k = index[entry.name]
        mode = "smoke" if smoke or entry.study.smoke_by_default else "default"
        with lock:
            print(f"[{k}/{n}] {entry.name} ({mode}) …", flush=True)
        prefix = "" if alone else f"{entry.name}: "
        res = run_study(entry, out_root, smoke, echo=echo, prefix=prefix)
        status = "ok" if res.ok else "FAILED: " + res.error.splitlines()[0] if res.error else "?"
        with lock:
            done[entry.name] = res
            print(f"[{k}/{n}] {entry.name}: {status} in {res.seconds:.0f} s "
                  f"(total {time.perf_counter() - t0:.0f} s)", flush=True)  # fmt: skip

    studies = [e for e in todo if e.study.kind != "benchmark"]
    benchmarks = [e for e in todo if e.study.kind == "benchmark"]
    if jobs == 1:
        for e in studies:
            one(e, True)
    else:
        from concurrent.futures import ThreadPoolExecutor

        # the longest first, so that the last ones running are short (the last run's times)
        studies_by_cost = sorted(studies, key=lambda e: -expected_seconds(e, out_root))
        with ThreadPoolExecutor(max_workers=jobs) as pool:
            for f in [pool.submit(one, e, False) for e in studies_by_cost]:
                f.result()
    for e in benchmarks:
        one(e, True)
    return [done[e.name] for e in todo]


#: the longest studies' times in the main job on two cores [s] (2026-12-25), for the order of a
#: first run, when ``--out`` holds no earlier summary: scheduling only (longest first, so that
#: the short ones fill the end), never reported
TYPICAL_SECONDS = {
    "ems_switch_contact_speed": 200.0,
    "kimm_yaw_damper_curving": 155.0,
    "transrapid_elastic_girders": 145.0,
    "ems_switch_resonance": 125.0,
    "nagai_active_suspension": 96.0,
    "ems_guideway_stability": 95.0,
    "tune_bearing_damping": 56.0,
}


def expected_seconds(entry: Entry, out_root: Path) -> float:
    """How long ``entry`` should take [s]: its last run's time in ``out_root``, else
    :data:`TYPICAL_SECONDS` (0 for a study in neither)."""
    return _last_seconds(out_root / entry.name) or TYPICAL_SECONDS.get(entry.name, 0.0)


def _last_seconds(out: Path) -> float:
    """The study's total time in its last summary in ``out`` [s] (0 when there is none)."""
    try:
        return float(json.loads((out / "summary.json").read_text()).get("total_time_s", 0.0))
    except (OSError, ValueError, TypeError, AttributeError):
        return 0.0


def main(argv=None):
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument(
        "--out",
        type=Path,
        default=Path("results"),
        help="results folder: results/<study>/ and REPORT.md (default results/)",
    )
    ap.add_argument("--smoke", action="store_true", help="run every study in smoke mode")
    ap.add_argument("--only", nargs="+", metavar="STUDY", help="run only these studies")
    ap.add_argument(
        "--report-only",
        action="store_true",
        help="do not run; rebuild the report from the summaries in --out",
    )
    ap.add_argument("--quiet", action="store_true", help="do not echo the studies' output")
    ap.add_argument(
        "--jobs",
        type=int,
        default=min(2, os.cpu_count() or 1),
        help="studies run at once (default: 2, or 1 on one core); benchmarks always run alone",
    )
    args = ap.parse_args(argv)
    if args.jobs < 1:
        ap.error(f"--jobs must be >= 1; got {args.jobs}")
    studies = discover()
    names = {s.name for s in studies}
    if args.only:
        unknown = sorted(set(args.only) - names)
        if unknown:
            ap.error(f"--only: unknown studies {unknown}; choose from {sorted(names)}")
    todo = [s for s in studies if not args.only or s.name in args.only]
    out_root = args.out.resolve()
    out_root.mkdir(parents=True, exist_ok=True)
    t0 = time.perf_counter()
    if args.report_only:
        outcomes = []
        for entry in todo:
            mode = "smoke" if args.smoke or entry.study.smoke_by_default else "default"
            res = Outcome(entry, mode, ok=True)
            collect(res, out_root / entry.name)
            outcomes.append(res)
    else:
        outcomes = run_all(todo, out_root, args.smoke, not args.quiet, args.jobs, t0)
    wall = time.perf_counter() - t0
    md, html_path = write_report(outcomes, out_root, wall, 1 if args.report_only else args.jobs)
    n_fail = sum(not o.ok for o in outcomes)
    t = tally([r for o in outcomes for r in o.rows])
    print(f"\n{len(outcomes)} studies in {wall:.0f} s. {headline(outcomes)}")
    print(f"wrote {md} and {html_path}")
    return {
        "outcomes": outcomes,
        "failed": n_fail,
        "wall_s": wall,
        "report": str(md),
        "tally": t,
    }


if __name__ == "__main__":
    sys.exit(1 if main()["failed"] else 0)
