r"""The README's "Benchmarks" section, generated from the benchmarks' own ``summary.json`` files.

The pipeline:

1. every ``studies/bench_*.py`` writes ``results/<benchmark>/summary.json`` through
   ``maglev_jax.study.main``, which records ``"smoke": true`` for a ``--smoke`` run;
2. this script reads the summary of every benchmark, refuses a missing one and one from a smoke
   run (naming the file), and renders one Markdown paragraph per benchmark with :func:`render`
   (one small formatter per benchmark, :data:`FORMATTERS`; every number comes from the summary,
   the words around them are fixed);
3. it writes the paragraphs into ``README.md`` between the markers ``<!-- benchmarks:begin -->``
   and ``<!-- benchmarks:end -->``, and stores in ``docs/benchmarks.json`` the summaries it used,
   cut down to the fields the rendering read plus the machine and version fields;
4. ``tests/test_readme.py`` renders ``docs/benchmarks.json`` again and requires the README's
   block to equal it, so no figure in that block is typed by hand (``docs/performance.md``,
   "Where the README's numbers come from").

Usage::

    python studies/readme_benchmarks.py                # results/ -> README, docs/benchmarks.json
    python studies/readme_benchmarks.py --results DIR  # the summaries under DIR/<benchmark>/
    python studies/readme_benchmarks.py --check        # exit 1 if the README's block differs
                                                       # from what docs/benchmarks.json renders

``--allow-smoke`` (for development only) accepts summaries of smoke runs; each of their
paragraphs then starts with a bold "(smoke run: …)" so that it is never taken for a result.
Exit status: 0 done (or the block is current), 1 ``--check`` found a difference, 2 refused (a
missing or smoke summary, a field the rendering needs, the README's markers).

Not a study: the script declares no ``STUDY``, so ``studies/reproduce_all.py`` does not run it.
Standard library only (no JAX), so it is quick to import and to test.
"""

from __future__ import annotations

import argparse
import difflib
import json
import math
import re
import sys
import textwrap
from collections.abc import Callable, Iterator, Mapping
from pathlib import Path

HERE = Path(__file__).resolve().parent
ROOT = HERE.parent
BEGIN, END = "<!-- benchmarks:begin -->", "<!-- benchmarks:end -->"
STORED = Path("docs") / "benchmarks.json"  # relative to the repository root
#: fields stored with every summary although no paragraph prints them: the mode, the machine,
#: the versions (what the numbers were measured with)
KEEP = (
    "smoke",
    "machine",
    "cpu_count",
    "backend",
    "device_count",
    "jax",
    "jax_version",
    "control_version",
)
SMOKE_MARK = "**(smoke run: small sizes, not the benchmark's results)**"
WIDTH = 100  # the README's line length
_NB = "\x00"  # a space the line wrapping must not break at (a plain space in the README)


# ---------------------------------------------------------------------------------------------
# numbers as text


def _sig(x: float, n: int = 2) -> str:
    """``x`` rounded to ``n`` significant digits in plain notation, thousands grouped by
    spaces ("1 310", "147", "1.6", "0.21")."""
    x = float(x)
    if not math.isfinite(x):
        return str(x)
    if x == 0:
        return "0"
    e = math.floor(math.log10(abs(x)))
    r = round(x, n - 1 - e)
    decimals = max(n - 1 - e, 0)
    if r != 0 and math.floor(math.log10(abs(r))) > e:  # 99.6 -> 100: one decimal fewer
        decimals = max(decimals - 1, 0)
    whole, _, frac = f"{r:,.{decimals}f}".partition(".")
    return whole.replace(",", _NB) + (f".{frac}" if frac else "")


def _int(n: float) -> str:
    """A count with its thousands grouped by spaces ("10 000")."""
    return f"{int(round(n)):,}".replace(",", _NB)


def _big(n: float) -> str:
    """A count, whole millions in words ("1 million", "100 million"; "10 000")."""
    n = int(round(n))
    return f"{_int(n // 10**6)}{_NB}million" if n >= 10**6 and n % 10**6 == 0 else _int(n)


def _g(x: float) -> str:
    """A setting (a duration, a speed, a rate the benchmark was run at): four significant digits
    at most, no trailing zeros ("20", "0.8", "3.87", "10 000")."""
    x = float(f"{float(x):.4g}")
    return _int(x) if x == int(x) else f"{x:g}"


def _e(x: float, n: int = 1) -> str:
    """An error or a tolerance in exponent notation with ``n`` digits ("6e-14", "4.6e-5")."""
    x = float(x)
    if x == 0 or not math.isfinite(x):
        return "0" if x == 0 else str(x)
    mantissa, _, exp = f"{x:.{n - 1}e}".partition("e")
    return f"{mantissa}e{int(exp)}"


def _x(speedup: float) -> str:
    """A speed-up: "≈ 1.4×", "≈ 86×", "≈ 147×" (two significant digits, three from 100)."""
    return f"≈{_NB}{_times(speedup)}"


def _times(ratio: float) -> str:
    """A ratio without the "≈" ("1.4×")."""
    return f"{_sig(ratio, 2 if abs(ratio) < 100 else 3)}×"


def _t(seconds: float) -> str:
    """A duration: ms below 0.1 s, s below 2 min, then min, then h (two significant digits)."""
    s = float(seconds)
    if s < 0.1:
        return f"{_sig(s * 1e3)}{_NB}ms"
    if s < 120:
        return f"{_sig(s)}{_NB}s"
    if s < 7200:
        return f"{_sig(s / 60)}{_NB}min"
    return f"{_sig(s / 3600)}{_NB}h"


def _us(us: float) -> str:
    """A time in microseconds (two significant digits)."""
    return f"{_sig(us)}{_NB}µs"


def _mb(mb: float) -> str:
    """A size in MB (10⁶ bytes; three significant digits)."""
    return f"{_sig(mb, 3)}{_NB}MB"


def _pct(fraction: float) -> str:
    """A fraction as a percentage (two significant digits)."""
    return f"{_sig(100 * fraction)}{_NB}%"


def _hz(f: float) -> str:
    """A rate in Hz or kHz."""
    return f"{_g(f / 1e3)}{_NB}kHz" if f >= 1e3 else f"{_g(f)}{_NB}Hz"


def _machine(s: Mapping) -> str:
    """The machine as the summary records it: "2-core CPU" (``cpu_count``, or "N cores" in
    ``machine``), or the backend's name when it is not the CPU."""
    backend = s.get("backend", "cpu")
    if backend != "cpu":
        return str(backend).upper()
    cores = s.get("cpu_count")
    if cores is None:
        m = re.search(r"(\d+) cores", str(s.get("machine", "")))
        cores = int(m.group(1)) if m else None
    return f"{cores}-core CPU" if cores else "CPU"


# ---------------------------------------------------------------------------------------------
# one formatter per benchmark: a summary (read through _Reading) -> one paragraph


def bench_lti(s: Mapping) -> str:
    """``studies/bench_lti.py``: batched exact ``lti.lsim`` against numpy, scipy, control."""
    n, m, p = s["states_inputs_outputs"]
    if s["hugepages"]:
        malloc = s["ours_s_default_malloc"]
        pages = "Run with malloc on huge pages (`GLIBC_TUNABLES=glibc.malloc.hugetlb=1`" + (
            f"; {_t(malloc)} without them)." if malloc is not None else ")."
        )
    else:
        pages = "Run without huge pages for malloc."
    return (
        f"`python studies/bench_lti.py` ({_machine(s)}, float64): exact batched `lti.lsim` of the "
        f"GA heave model ({n} states, {m} inputs, {p} output{'s' if p > 1 else ''}), "
        f"{_int(s['cases'])} cases × {_int(s['steps'])} samples with first-order hold, stepped "
        f"{s['block']} samples at a time (the lifted recurrence, `docs/performance.md`), in "
        f"{_t(s['ours_s'])} after {_t(s['compile_s'])} of compilation: "
        f"**{_x(s['speedup_vs_numpy_batched'])} the numpy recurrence vectorised over the "
        f"cases**, {_x(s['speedup_vs_scipy_lsim'])} a `scipy.signal.lsim` loop and "
        f"{_x(s['speedup_vs_control'])} a `control.forced_response` loop (timed on "
        f"{_int(s['baseline_cases_timed'])} cases and scaled), "
        f"{_x(s['speedup_vs_sample_by_sample'])} `block=1` (sample by sample); "
        f"maximum relative differences {_e(s['max_rel_diff_vs_numpy_batched'])}, "
        f"{_e(s['max_rel_diff_vs_scipy_lsim'])} and {_e(s['max_rel_diff_vs_control'])}. "
        f"{_sig(s['gflops'])}{_NB}GFLOP/s executed (XLA's count; "
        f"{_sig(s['useful_gflops'])}{_NB}GFLOP/s of the recurrence's own FLOPs) against the "
        f"{_sig(s['machine_gflops'])}{_NB}GFLOP/s of the "
        f"machine's matrix product in the same run: {_pct(s['fraction_of_roofline'])} of that "
        f"roofline ({_pct(s['useful_fraction_of_roofline'])} useful). {pages}"
    )


def bench_freqresp(s: Mapping) -> str:
    """``studies/bench_freqresp.py``: batched ``lti.freqresp`` against a python-control loop."""
    return (
        f"`python studies/bench_freqresp.py` ({_machine(s)}, float64): {_int(s['designs'])} "
        f"heave2dof designs × {_int(s['n_freq'])} frequencies with the default Hessenberg path "
        f"in {_t(s['ours_s'])} after {_t(s['compile_s'])} of compilation, "
        f"{_e(s['designs_x_freqs_per_s'], 2)} design·frequencies/s, "
        f"**{_x(s['speedup_vs_control'])} a python-control `frequency_response` loop** (scaled "
        f"from {_int(s['control_designs_timed'])} timed designs) at a maximum relative "
        f"difference of {_e(s['max_rel_diff_vs_control'])}. In the same run the modal path is "
        f"{_x(s['speedup_modal_path_vs_control'])} ({_times(s['auto_over_modal_time'])} the "
        f"default, for well-conditioned A only) and the LAPACK solve path "
        f"{_x(s['speedup_solve_path_vs_control'])}."
    )


def bench_sweep(s: Mapping) -> str:
    """``studies/bench_sweep.py``: the linear and cubic time-domain batches against
    ``solve_ivp`` at matched accuracy, and the cost per solver step."""
    b, acc, lin, nl = s["batch"], s["accuracy"], s["details"]["linear"], s["details"]["nonlinear"]
    n_dev = s["device_count"]
    devices = f"{n_dev} {str(s['backend']).upper()} device{'s' if n_dev != 1 else ''}"
    return (
        f"`python studies/bench_sweep.py` ({_machine(s)}, {devices}): {_int(b['speeds'])} speeds "
        f"× {_int(b['seeds'])} seeds × {_g(b['t_end_s'])}{_NB}s at {_hz(1 / b['dt_s'])} output. "
        f"Linear model (exact first-order hold): {_t(lin['ours_s'])}, "
        f"{_sig(s['trajectories_per_s_linear'], 3)} trajectories/s after "
        f"{_t(s['compile_s']['linear'])} compile, **{_x(s['speedup_linear'])} a `solve_ivp` RK45 "
        f"loop** at matched accuracy (max car-body-acceleration error "
        f"{_e(acc['linear']['ours'], 2)} vs {_e(acc['linear']['baseline'], 2)} at rtol "
        f"{_e(lin['baseline_rtol'])}). Cubic-primary nonlinear model (diffrax Tsit5): "
        f"{_t(nl['ours_s'])}, {_sig(s['trajectories_per_s_nonlinear'], 3)} trajectories/s after "
        f"{_t(s['compile_s']['nonlinear'])} compile, **{_x(s['speedup_nonlinear'])}** (errors "
        f"{_e(acc['nonlinear']['ours'], 2)} vs {_e(acc['nonlinear']['baseline'], 2)} at rtol "
        f"{_e(nl['baseline_rtol'])}); per solver step (accepted or rejected, six right-hand-side "
        f"evaluations each) {_us(s['per_step_us_nonlinear'])} against "
        f"{_us(s['per_step_us_solve_ivp_nonlinear'])}, {_x(s['per_step_speedup_nonlinear'])}. "
        f"The baseline runs on the same profiles, with the loosest tolerance whose error against "
        f"a DOP853 reference does not exceed ours, timed on {_int(lin['baseline_cases_timed'])} "
        f"cases and scaled."
    )


def bench_transrapid(s: Mapping) -> str:
    """``studies/bench_transrapid.py``: one Transrapid pass against ``solve_ivp`` RK45."""
    batch = s["batch3"]
    three = ""
    if batch is not None:
        speeds = "/".join(_g(v) for v in batch["speeds_kmh"])
        three = (
            f" {len(batch['speeds_kmh'])} speeds ({speeds}{_NB}km/h) in one vmap call: "
            f"{_t(batch['batch_s'])}."
        )
    return (
        f"`python studies/bench_transrapid.py` ({_machine(s)}): one {_g(s['speed_kmh'])}{_NB}km/h "
        f"Transrapid pass ({_sig(s['pass_duration_s'], 3)}{_NB}s simulated, "
        f"{_int(s['solver_steps'])} steps of {s['solver']}) in {_t(s['pass_s'])} after "
        f"{_t(s['compile_s'])} compilation, **{_x(s['speedup_vs_solve_ivp'])} `solve_ivp` RK45** "
        f"on the same model in numpy at matched accuracy (girder error "
        f"{_e(s['accuracy_ours'], 2)} vs {_e(s['accuracy_baseline'], 2)} at rtol "
        f"{_e(s['baseline_rtol'])}; timed over {_g(s['t_sub_s'])}{_NB}s and scaled). Per solver "
        f"step (accepted or rejected, six right-hand-side evaluations each): "
        f"{_us(s['per_step_us'])} against {_us(s['per_step_us_solve_ivp'])}, "
        f"{_x(s['per_step_speedup_vs_solve_ivp'])}.{three} The paper's MATLAB/SIMULINK took "
        f'"a few minutes" per pass.'
    )


_BOUND = {  # what an estimate is bound by, in words
    "host_s": "the host's transfer, compression and writing",
    "write_s": "the file system's writing",
    "device_to_host_s": "the transfer from the GPU to the host",
    "compute_flops_s": "the GPU's arithmetic",
    "compute_memory_s": "the GPU's memory bandwidth",
}


def _bounds(gpus: list[tuple[int, float, str]]) -> str:
    """What bounds the estimates: "all bound by X, not by the GPU", or "bound by X on 1/8, by Y
    on 64" (``gpus``: (GPU count, estimate [s], bounding term), by count)."""
    groups: dict[str, list[int]] = {}
    for n, _, b in gpus:
        groups.setdefault(b, []).append(n)
    not_gpu = ", not by the GPU" if set(groups) <= {"host_s", "write_s"} else ""
    if len(groups) == 1:
        (b,) = groups
        return f"all bound by {_BOUND.get(b, b)}{not_gpu}"
    parts = [f"{_BOUND.get(b, b)} on {'/'.join(map(str, ns))}" for b, ns in groups.items()]
    return "bound by " + ", by ".join(parts) + not_gpu


def bench_scale(s: Mapping) -> str:
    """``studies/bench_scale.py``: the million-case store sweep, 1 against 2 processes and the
    100-million-case estimate (all in its ``summary.json``)."""
    m, p, est = s["million"], s["speed_roughness"], s["estimate_100M"]
    diff = s["max_rel_diff_vs_single"]
    same = "bit for bit" if diff == 0 else f"to {_e(diff)}"
    # by GPU count (docs/benchmarks.json sorts its keys as text: "1", "64", "8")
    gpus = sorted((int(n), r["estimate_s"], r["bound_by"]) for n, r in est["by_gpus"].items())
    times = [f"{_t(t)} on {n} GPU{'s' if n > 1 else ''}" for n, t, _ in gpus[:1]]
    times += [f"{_t(t)} on {n}" for n, t, _ in gpus[1:]]
    n_proc = p["processes"]
    return (
        f"`python studies/bench_scale.py` ({_machine(s)}, {m['dtype']}): a design sweep of "
        f"{_big(m['cases'])} cases of the GA heave model (|z2/r| on {m['grid']}; "
        f"{_mb(m['data_bytes'] / 1e6)}) streamed into a zarr store in {_t(s['million_cases_s'])} "
        f"at a peak RSS of {_mb(s['million_cases_peak_rss_mb'])}; `open_store` returns in "
        f"{_t(m['open_store_s'])} without reading the data. The speed–roughness sweep "
        f"({p['grid']}) on {n_proc} launched processes equals 1 process {same}, at "
        f"{_sig(s['cases_per_s_2proc'], 3)} against {_sig(s['cases_per_s_1proc'], 3)} cases/s: "
        f"the {n_proc} processes share this machine's {s['cpu_count']} cores, so this shows the "
        f"multi-process path works, not that it scales. Its estimate for a study of "
        f"{_big(est['cases'])} cases of the same kind (XLA's FLOP count, the measured host "
        f"cost per case, {est['assumptions']['gpu']} and file-system figures assumed): "
        f"{', '.join(times)}, {_bounds(gpus)}."
    )


#: benchmark name -> its formatter, in the README's order (one for every studies/bench_*.py)
FORMATTERS: dict[str, Callable[[Mapping], str]] = {
    "bench_lti": bench_lti,
    "bench_freqresp": bench_freqresp,
    "bench_sweep": bench_sweep,
    "bench_transrapid": bench_transrapid,
    "bench_scale": bench_scale,
}


# ---------------------------------------------------------------------------------------------
# rendering, and what the rendering read


class _Reading(Mapping):
    """A read-only view of a summary that records, in ``used``, the fields read through it:
    ``used[key]`` is ``True`` for a value kept whole, or the same kind of record for a nested
    dict read field by field."""

    def __init__(self, data: dict, used: dict):
        self._data, self._used = data, used

    def __getitem__(self, key):
        value = self._data[key]
        if isinstance(value, dict):
            record = self._used.get(key)
            if record is True:  # already kept whole
                return _Reading(value, {})
            if record is None:
                record = self._used[key] = {}
            return _Reading(value, record)
        self._used[key] = True
        return value

    def __iter__(self) -> Iterator:
        for key in self._data:  # keys seen: keep them (a formatter may print them)
            self._used.setdefault(key, True)
            yield key

    def __len__(self) -> int:
        return len(self._data)


def _trim(data: dict, used: dict) -> dict:
    """``data`` cut down to the fields recorded in ``used``."""
    return {k: data[k] if r is True else _trim(data[k], r) for k, r in used.items()}


def check_summary(name: str, summary, where: str, allow_smoke: bool = False) -> None:
    """Refuse (``ValueError`` naming ``where``) a summary that is not a dict, that does not say
    whether it comes from a smoke run, or that does (unless ``allow_smoke``). Every benchmark
    writes ``smoke`` through ``maglev_jax.study.main``."""
    if not isinstance(summary, dict):
        raise ValueError(f"{where}: a summary must be a JSON object; got {type(summary).__name__}")
    if "smoke" not in summary:
        raise ValueError(
            f"{where}: no 'smoke' field, so it cannot tell a smoke run from a full "
            f"one (maglev_jax.study.main writes it); rerun studies/{name}.py"
        )
    if summary["smoke"] and not allow_smoke:
        raise ValueError(
            f"{where}: from a --smoke run; run `python studies/{name}.py` without "
            "--smoke (--allow-smoke takes it anyway, for development only)"
        )


def render_and_store(summaries: dict[str, dict], *, allow_smoke: bool = False):
    """The Benchmarks block (as :func:`render`) and, per benchmark, the summary cut down to the
    fields the rendering read plus :data:`KEEP` (what ``docs/benchmarks.json`` holds)."""
    missing = [n for n in FORMATTERS if n not in summaries]
    if missing:
        raise ValueError(f"no summary of {', '.join(missing)} (results/<benchmark>/summary.json)")
    unknown = sorted(set(summaries) - set(FORMATTERS))
    if unknown:
        raise ValueError(f"no formatter for {', '.join(unknown)} in studies/readme_benchmarks.py")
    paragraphs, stored = [], {}
    for name, fmt in FORMATTERS.items():
        s = summaries[name]
        check_summary(name, s, f"the summary of {name}", allow_smoke)
        used: dict = {}
        try:
            text = fmt(_Reading(s, used))
        except KeyError as e:
            raise ValueError(
                f"the summary of {name} has no field {e}, which the README prints "
                f"(an older summary? rerun studies/{name}.py)"
            ) from None
        if s["smoke"]:
            text = f"{SMOKE_MARK} {text}"
        paragraphs.append(_wrap(text))
        stored[name] = {**_trim(s, used), **{k: s[k] for k in KEEP if k in s}}
    return "\n\n".join(paragraphs) + "\n", stored


def render(summaries: dict[str, dict], *, allow_smoke: bool = False) -> str:
    """The Markdown of the README's Benchmarks block (without the markers): one paragraph per
    benchmark of :data:`FORMATTERS`, in that order, wrapped at :data:`WIDTH` characters.
    ``summaries``: benchmark name -> its ``summary.json`` as a dict; every benchmark must be
    there, and none from a smoke run unless ``allow_smoke`` (its paragraph is then marked).
    Pure: reads nothing but ``summaries``."""
    return render_and_store(summaries, allow_smoke=allow_smoke)[0]


def _wrap(text: str) -> str:
    """One paragraph wrapped at :data:`WIDTH`, never inside a code span or a number."""
    text = re.sub(r"`[^`]*`", lambda m: m.group(0).replace(" ", _NB), text)
    lines = textwrap.wrap(text, WIDTH, break_long_words=False, break_on_hyphens=False)
    return "\n".join(lines).replace(_NB, " ")


# ---------------------------------------------------------------------------------------------
# files


def benchmark_names(studies: Path = HERE) -> list[str]:
    """The benchmarks, in the README's order: every ``studies/bench_*.py``, each of which must
    have a formatter (and every formatter a script), so none is silently left out."""
    scripts = {p.stem for p in studies.glob("bench_*.py")}
    if scripts != set(FORMATTERS):
        extra, gone = sorted(scripts - set(FORMATTERS)), sorted(set(FORMATTERS) - scripts)
        raise ValueError(
            f"studies/readme_benchmarks.py: benchmarks without a formatter {extra}, "
            f"formatters without a benchmark {gone}"
        )
    return list(FORMATTERS)


def load_summaries(results: Path, allow_smoke: bool = False) -> dict[str, dict]:
    """``results/<benchmark>/summary.json`` of every benchmark, each checked by
    :func:`check_summary`; a missing or unreadable file is a ``ValueError`` naming it."""
    out = {}
    for name in benchmark_names():
        path = Path(results) / name / "summary.json"
        if not path.is_file():
            raise ValueError(f"{path}: missing; run `python studies/{name}.py` first")
        try:
            summary = json.loads(path.read_text())
        except (OSError, ValueError) as e:
            raise ValueError(f"{path}: unreadable ({e})") from None
        check_summary(name, summary, str(path), allow_smoke)
        out[name] = summary
    return out


def readme_block(readme: str) -> str:
    """The text between the README's benchmark markers (``ValueError`` unless each marker is
    there once, in order, on lines of their own)."""
    if readme.count(BEGIN) != 1 or readme.count(END) != 1:
        raise ValueError(f"README.md must hold {BEGIN} and {END} once each")
    head, _, rest = readme.partition(BEGIN + "\n")
    block, sep, _ = rest.partition(END)
    if not head or not sep or (block and not block.endswith("\n")):
        raise ValueError(f"README.md: {BEGIN} and {END} must stand on lines of their own, in order")
    return block


def splice(readme: str, block: str) -> str:
    """``readme`` with the text between its benchmark markers replaced by ``block``."""
    old = readme_block(readme)
    return readme.replace(f"{BEGIN}\n{old}{END}", f"{BEGIN}\n{block}{END}")


def dump(stored: dict) -> str:
    """``docs/benchmarks.json``'s text: keys sorted, indent 1."""
    return json.dumps(stored, indent=1, sort_keys=True, ensure_ascii=False) + "\n"


def main(argv=None, root: Path = ROOT) -> int:
    """The command line (module docstring); ``root``: the repository (README.md, docs/).
    Returns the exit status."""
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument(
        "--results",
        type=Path,
        default=None,
        help="folder with <benchmark>/summary.json (default: results/)",
    )
    ap.add_argument(
        "--check",
        action="store_true",
        help="exit 1 if README.md's block differs "
        "from what docs/benchmarks.json renders; writes nothing",
    )
    ap.add_argument(
        "--allow-smoke",
        action="store_true",
        help="accept smoke-run summaries, marked in the README (development only)",
    )
    args = ap.parse_args(argv)
    readme_path, stored_path = root / "README.md", root / STORED
    try:
        readme = readme_path.read_text()
        if args.check:
            if not stored_path.is_file():
                raise ValueError(f"{stored_path}: missing; run studies/readme_benchmarks.py")
            want = render(json.loads(stored_path.read_text()), allow_smoke=args.allow_smoke)
            have = readme_block(readme)
            if have != want:
                diff = difflib.unified_diff(
                    have.splitlines(True), want.splitlines(True), "README.md", str(STORED)
                )
                sys.stderr.write("".join(diff))
                print(
                    f"README.md's Benchmarks block is not what {STORED} renders: run "
                    "python studies/readme_benchmarks.py",
                    file=sys.stderr,
                )
                return 1
            print(f"README.md's Benchmarks block is what {STORED} renders")
            return 0
        results = args.results if args.results is not None else root / "results"
        block, stored = render_and_store(
            load_summaries(results, args.allow_smoke), allow_smoke=args.allow_smoke
        )
        readme_path.write_text(splice(readme, block))
        stored_path.write_text(dump(stored))
    except ValueError as e:
        print(f"readme_benchmarks: {e}", file=sys.stderr)
        return 2
    print(f"wrote README.md's Benchmarks block and {STORED} from {results}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
