r"""The shared frame of a study: its command line, float64, timing, ``summary.json``, a
central difference to check autodiff gradients against, and the headline rows a report shows.

A study is a script under ``studies/`` (or a user's own) that declares itself and its rows
beside the code that computes them::

    from maglev_jax import study

    STUDY = study.Study("my_study", paper="ga", kind="reproduction")

    def run(args) -> dict:            # args.out (a Path), args.smoke (bool), own options
        ...                           # compute, plot into args.out, print
        return {"peak_hz": 11.9}      # the summary (JSON-able: numpy/JAX scalars are converted)

    def headline(s: dict) -> list[study.Row]:
        return [study.near("primary resonance", "~11 Hz", 11.0, 1.0, s["peak_hz"], "Hz")]

    if __name__ == "__main__":
        study.main(STUDY, run, headline=headline, doc=__doc__)

:func:`main` turns float64 on before ``run`` creates any array, parses ``--out`` (default
``results/<name>``), ``--smoke`` and the study's own options, times ``run``, writes
``summary.json`` (with ``smoke`` and ``total_time_s``) and prints the headline rows.
``studies/reproduce_all.py`` finds every script with a ``STUDY``, runs it in its own process and
builds its report section from the script's ``headline(summary)``.

Rows declare their *kind* (``docs/design-notes.md``, "Report rows"): *reproduced* (an independent
prediction of the paper's number or statement; the only kind a report counts as agreement),
*calibrated* (a model parameter was set from this very number: shown with its fit, never counted),
*own check* (a consistency check, benchmark or our own tuning: pass/fail) and *reported* (a number
of ours, no test). The agreement is computed from the tolerance each row states, never written by
hand. No physical units of its own: each row carries the unit its quantity is in.
"""

from __future__ import annotations

import argparse
import json
import math
import time
from collections.abc import Callable, Sequence
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import numpy as np

from .sweep._args import _jsonable

__all__ = [
    "REPRODUCED", "CALIBRATED", "OWN_CHECK", "REPORTED", "KINDS", "KIND_MEANING",
    "Row", "rel", "within", "near", "holds", "check", "ours_only", "tally", "fmt",
    "pearson", "monotonic", "Study", "main", "to_json", "central_difference",
]  # fmt: skip

#: An independent prediction of the paper's number or statement: counted in the headline.
REPRODUCED = "reproduced"
#: A model parameter was set from this very number (or the number is read off a curve that was
#: fitted to it): shown with its fit residual, never counted as agreement.
CALIBRATED = "calibrated"
#: An internal consistency check (time against frequency domain, autodiff against finite
#: differences, a benchmark, our own tuning): pass or fail, not an agreement with a paper.
OWN_CHECK = "own check"
#: A number of ours shown for information: no paper value and no test.
REPORTED = "reported"
KINDS = (REPRODUCED, CALIBRATED, OWN_CHECK, REPORTED)
KIND_MEANING = {
    REPRODUCED: "an independent prediction of the paper's number or statement (counted)",
    CALIBRATED: "a model parameter was set from this number: shown, not counted as agreement",
    OWN_CHECK: "an internal consistency check, benchmark or our own tuning (pass/fail)",
    REPORTED: "a number of ours shown for information (no paper value, no test)",
}
_WORDS = {REPRODUCED: ("yes", "no"), CALIBRATED: ("fits", "misses"), OWN_CHECK: ("pass", "fail")}


# ---------------------------------------------------------------------------------------------
# rows: paper value, ours, agreement computed from the stated tolerance, kind


@dataclass
class Row:
    """One headline result: the paper's value (text), ours (text), whether they agree by the
    stated tolerance (``None`` for a reported number), the tolerance (``how``), the row's kind
    and a note (required for calibrated rows: which parameter was fitted, and where that is
    documented). Text only: no physical units of its own (each value's text carries its unit).
    Source: the report conventions of docs/design-notes.md ("The main job")."""

    quantity: str
    paper: str
    ours: str
    agrees: bool | None  # None: reported only (no paper value to compare with)
    how: str = ""  # the tolerance or test behind "agrees"
    kind: str = REPRODUCED
    note: str = ""  # why the row has its kind (required for calibrated rows)

    def __post_init__(self):
        if self.kind not in KINDS:
            raise ValueError(f"row {self.quantity!r}: kind {self.kind!r} not in {KINDS}")
        if self.kind == REPORTED and self.agrees is not None:
            raise ValueError(f"row {self.quantity!r}: a reported row has no verdict")
        if self.kind == REPRODUCED and self.agrees is None:
            raise ValueError(f"row {self.quantity!r}: a reproduced row needs a verdict")
        if self.kind == CALIBRATED and not self.note:
            raise ValueError(f"row {self.quantity!r}: a calibrated row must say what was fitted")
        if self.agrees is not None:
            self.agrees = bool(self.agrees)

    @property
    def counted(self) -> bool:
        """Whether the row enters the headline count (reproduced rows only)."""
        return self.kind == REPRODUCED and self.agrees is not None

    @property
    def verdict(self) -> str:
        """The verdict with its tolerance: "yes"/"no" (reproduced), "fits"/"misses"
        (calibrated), "pass"/"fail" (own check) or "—"."""
        if self.agrees is None:
            return "—"
        yes, no = _WORDS[self.kind]
        word = yes if self.agrees else no
        if self.kind == CALIBRATED:
            word += ", not counted"
        return word + (f" ({self.how})" if self.how else "")


def fmt(x, digits=3) -> str:
    """A number to ``digits`` significant digits, a bool as yes/no, anything else as ``str``
    (text: no physical units).
    Source: the report conventions of docs/design-notes.md ("The main job")."""
    if isinstance(x, bool):
        return "yes" if x else "no"
    if isinstance(x, (int, float)):
        if not math.isfinite(x):
            return str(x)
        return f"{x:.{digits}g}"
    return str(x)


def rel(quantity, paper, ours, tol, unit="", digits=3, *, kind=REPRODUCED, note="") -> Row:
    """Agreement when |ours/paper − 1| ≤ ``tol`` [-].
    Source: the report conventions of docs/design-notes.md ("The main job")."""
    d = ours / paper - 1.0
    u = f" {unit}" if unit else ""
    return Row(
        quantity,
        f"{fmt(paper, digits)}{u}",
        f"{fmt(ours, digits)}{u}",
        abs(d) <= tol,
        f"{d:+.0%}, tol ±{tol:.0%}",
        kind,
        note,
    )


def within(
    quantity, paper_text, ours, lo, hi, unit="", digits=3, *, basis="", kind=REPRODUCED, note=""
) -> Row:
    """Agreement when lo ≤ ours ≤ hi (the paper's value or statement as text); ``basis`` says
    where the band comes from (it is printed with the band). ``lo``, ``hi`` and ``ours`` in the
    quantity's unit ``unit``.
    No physical units. Source: the report conventions of docs/design-notes.md ("The main job")."""
    u = f" {unit}" if unit else ""
    ok = ours is not None and math.isfinite(ours) and lo <= ours <= hi
    sep = " to " if lo < 0 else "–"  # "-1.8 to -1.6 mm", not "-1.8–-1.6 mm"
    how = f"band {fmt(lo)}{sep}{fmt(hi)}{u}" + (f": {basis}" if basis else "")
    ours_text = "none" if ours is None else f"{fmt(ours, digits)}{u}"
    return Row(quantity, paper_text, ours_text, ok, how, kind, note)


def near(quantity, paper_text, value, step, ours, unit="", digits=3, **kw) -> Row:
    """Agreement within ± ``step`` of the paper's ``value``: one unit of the last digit the paper
    prints (the precision it states its number to; the step it rounds to where that is
    coarser, e.g. 5 for "85 %"); ``value``, ``step`` and ``ours`` in the unit ``unit``.
    No physical units. Source: the report conventions of docs/design-notes.md ("The main job")."""
    return within(
        quantity,
        paper_text,
        ours,
        value - step,
        value + step,
        unit,
        digits,
        basis=f"± {fmt(step)}{' ' + unit if unit else ''}, the precision of the paper's number",
        **kw,
    )


def holds(quantity, paper_text, ours_text, ok: bool, how="", *, kind=REPRODUCED, note="") -> Row:
    """A qualitative statement of the paper (or a check of ours) that our numbers satisfy or
    not (text: no physical units).
    Source: the report conventions of docs/design-notes.md ("The main job")."""
    return Row(quantity, paper_text, ours_text, bool(ok), how, kind, note)


def check(quantity, ours_text, ok: bool, how="", *, paper="(our check)", note="") -> Row:
    """An own check: pass or fail, never counted as agreement with a paper (text only,
    no physical units).
    Source: the report conventions of docs/design-notes.md ("The main job")."""
    return Row(quantity, paper, ours_text, bool(ok), how, OWN_CHECK, note)


def ours_only(quantity, ours, unit="", digits=3, paper="not given", note="") -> Row:
    """A number of ours shown for information (no paper value, no test), in the unit ``unit``.
    No physical units. Source: the report conventions of docs/design-notes.md ("The main job")."""
    u = f" {unit}" if unit else ""
    return Row(quantity, paper, f"{fmt(ours, digits)}{u}", None, kind=REPORTED, note=note)


def tally(rows: Sequence[Row]) -> dict:
    """The headline numbers: reproduced rows that agree of all reproduced rows; the calibrated
    rows (listed, not counted) and the own checks (passed of all); counts, no physical units.
    Source: the report conventions of docs/design-notes.md ("The main job")."""
    reproduced = [r for r in rows if r.counted]
    checks = [r for r in rows if r.kind == OWN_CHECK and r.agrees is not None]
    return {
        "agree": sum(r.agrees for r in reproduced),
        "reproduced": len(reproduced),
        "calibrated": [r for r in rows if r.kind == CALIBRATED],
        "checks_pass": sum(r.agrees for r in checks),
        "checks": len(checks),
        "reported": sum(r.kind == REPORTED for r in rows),
    }


def pearson(x, y) -> float:
    """The correlation coefficient of two equal-length sequences (nan if either is constant);
    dimensionless. Source: Pearson's product-moment definition."""
    n = len(x)
    mx, my = sum(x) / n, sum(y) / n
    sxy = sum((a - mx) * (b - my) for a, b in zip(x, y, strict=True))
    sxx = sum((a - mx) ** 2 for a in x)
    syy = sum((b - my) ** 2 for b in y)
    return sxy / math.sqrt(sxx * syy) if sxx > 0 and syy > 0 else float("nan")


def monotonic(xs, increasing=True) -> bool:
    """Whether ``xs`` rises (or falls) strictly from each value to the next (no physical units).
    Source: the report conventions of docs/design-notes.md ("The main job")."""
    pairs = list(zip(xs[:-1], xs[1:], strict=True))
    return all((b > a) if increasing else (b < a) for a, b in pairs)


# ---------------------------------------------------------------------------------------------
# autodiff against finite differences


def central_difference(f: Callable[[float], Any], x: float, rel_step: float = 1e-6) -> np.ndarray:
    r"""The central difference (f(x + h) − f(x − h)) / 2h with h = ``rel_step``·max(|x|, 1)
    (``f`` scalar → any array; the result in [f]/[x]). Truncation error O(h²); round-off
    O(ε|f|/h), so a relative step near 1e-6 suits float64 functions of unit scale. Source: the
    central-difference formula (Nocedal & Wright, Numerical Optimization, 2nd ed., §8.1)."""
    if not (isinstance(rel_step, (int, float)) and 0 < rel_step < 1):
        raise ValueError(f"rel_step must be in (0, 1); got {rel_step!r}")
    h = rel_step * max(abs(float(x)), 1.0)
    up, down = np.asarray(f(float(x) + h)), np.asarray(f(float(x) - h))
    return (up - down) / (2 * h)


# ---------------------------------------------------------------------------------------------
# benchmarks


def best_time(fn: Callable[..., Any], *args, repeats: int) -> float:
    """The shortest of ``repeats`` wall times [s] of ``fn(*args)``, each until its result is
    ready (``jax.block_until_ready``; numpy results pass through). Warm up (compile) first: the
    first call is timed like the others. Source: the benchmark rules of docs/performance.md."""
    import jax

    if isinstance(repeats, bool) or not isinstance(repeats, int) or repeats < 1:
        raise ValueError(f"repeats must be an integer >= 1; got {repeats!r}")
    best = math.inf
    for _ in range(repeats):
        t0 = time.perf_counter()
        jax.block_until_ready(fn(*args))
        best = min(best, time.perf_counter() - t0)
    return best


# ---------------------------------------------------------------------------------------------
# the runner


@dataclass(frozen=True)
class Study:
    """A study's declaration, read by ``studies/reproduce_all.py``.

    ``paper``: the key of the paper it belongs to (``"ga"``, ``"nagai"``, ``"transrapid"``,
    ``"kimm"``, ``"ems_switch"``, or ``"tools"`` for benchmarks); ``kind``: "reproduction",
    "tuning", "sweep" or "benchmark"; ``order``: its place within its paper's section;
    ``smoke_by_default``: why the main job runs it in smoke mode (``None``: default mode);
    ``args``: extra command-line arguments the main job passes; ``timeout_s``: the main job's
    limit for it [s].
    Source: the report conventions of docs/design-notes.md ("The main job").
    """

    name: str
    paper: str
    kind: str = "reproduction"
    order: int = 0
    smoke_by_default: str | None = None
    args: tuple[str, ...] = ()
    timeout_s: float = 1200.0

    def __post_init__(self):
        kinds = ("reproduction", "tuning", "sweep", "benchmark")
        if self.kind not in kinds:
            raise ValueError(f"Study {self.name!r}: kind must be one of {kinds}; got {self.kind!r}")


def to_json(x: Any) -> Any:
    """``x`` with numpy/JAX arrays and scalars turned into Python lists and numbers and Paths
    into strings, recursively through dicts, lists and tuples (NaN stays NaN, as ``json``
    writes it); values keep their units. Anything else is a ``TypeError`` naming where in the
    summary it sits. The same conversion as ``sweep``'s metadata. No physical units."""
    return _jsonable(x, "summary")


def _parser(study: Study, doc: str | None, add_arguments) -> argparse.ArgumentParser:
    first = (doc or study.name).strip().split("\n\n")[0]
    ap = argparse.ArgumentParser(description=first)
    ap.add_argument(
        "--out",
        type=Path,
        default=Path("results") / study.name,
        help="folder for the figures and summary.json (default: results/NAME)",
    )
    ap.add_argument("--smoke", action="store_true", help="small and quick (for the tests)")
    if add_arguments is not None:
        add_arguments(ap)
    return ap


def print_rows(rows: Sequence[Row]) -> None:
    """The headline rows as a plain table on stdout.
    No physical units. Source: the report conventions of docs/design-notes.md ("The main job")."""
    for r in rows:
        print(f"  [{r.kind}] {r.quantity}: paper {r.paper}; ours {r.ours} → {r.verdict}")


def main(
    study: Study,
    run: Callable[[argparse.Namespace], dict],
    *,
    headline: Callable[[dict], list[Row]] | None = None,
    doc: str | None = None,
    add_arguments: Callable[[argparse.ArgumentParser], None] | None = None,
    argv: Sequence[str] | None = None,
) -> dict:
    """Run a study from its command line: float64 on, ``--out``/``--smoke``/own options parsed
    (``argv``: ``None`` reads ``sys.argv``), ``run(args)`` timed, its summary written to
    ``args.out / "summary.json"`` (with ``smoke`` and ``total_time_s`` [s] unless ``run`` set
    them) and the headline rows printed. Returns the summary (as written). Source: the study
    conventions of docs/ARCHITECTURE.md (``--smoke``, ``--out DIR``, ``summary.json``), with
    argparse and json from the standard library."""
    import jax

    jax.config.update("jax_enable_x64", True)  # before run creates any array
    from . import enable_compilation_cache

    enable_compilation_cache()  # docs/performance.md; MAGLEV_JAX_CACHE=off turns it off
    if not isinstance(study, Study):
        raise TypeError(f"study must be a maglev_jax.study.Study; got {type(study).__name__}")
    args = _parser(study, doc, add_arguments).parse_args(argv)
    args.out.mkdir(parents=True, exist_ok=True)
    t0 = time.perf_counter()
    summary = run(args)
    if not isinstance(summary, dict):
        raise TypeError(f"{study.name}: run(args) must return the summary dict; got "
                        f"{type(summary).__name__}")  # fmt: skip
    summary.setdefault("smoke", bool(args.smoke))
    summary.setdefault("total_time_s", time.perf_counter() - t0)
    summary = to_json(summary)
    (args.out / "summary.json").write_text(json.dumps(summary, indent=2))
    if headline is not None:
        print(f"{study.name}: headline results")
        print_rows(headline(summary))
    return summary
