"""The public API's consistency (issue 10): every public module lists its surface in ``__all__``;
every public function and class there has a docstring that states units and a source; every
parameter Module field documents its unit; every model follows the same contract
(docs/ARCHITECTURE.md
"Core contracts").

Rules, so that a failure says what to write:

- units: a bracketed unit such as ``[m]``, ``[N·s/m]``, ``[rad/s]`` or ``[-]`` (dimensionless),
  or the words "dimensionless" / "no physical units" for a name that carries no quantity;
- source: a paper reference (``docs/PAPERS.md §3``, ``eq. 12``, ``Table 4``, ``Fig. 6``, a year, "et
  al"), a standard (``ISO 2631``), a named method or library (Riccati, Welch, diffrax, optax, ...)
  or an explicit ``Source:`` line ("Source: assumed — why" counts);
- a parameter Module's fields: each field has a docstring (the string right below it) with a
  bracketed unit, or says it is static structure.
"""

from __future__ import annotations

import ast
import importlib
import inspect
import pkgutil
import re
import textwrap
from pathlib import Path

import equinox as eqx
import pytest

import maglev_jax

ROOT = Path(__file__).resolve().parents[1]

# a bracketed unit not preceded by a name or bracket (so indexing such as grid[-1] does not count)
UNITS = re.compile(r"(?<![\w\])])\[[^\]\n]{1,40}\]|dimensionless|no physical units", re.I)
SOURCE = re.compile(
    r"PAPERS\.md|RIDE\.md|ARCHITECTURE\.md|README|\beqs?\.\s*\(?\d|Table\s*\d|Tables\s*\d|Fig\.|"
    r"ISO\s*\d|§|et al|Source:|\b(?:19|20)\d\d\b|scipy|python-control|diffrax|optax|optimistix|"
    r"equinox|xarray|zarr|matplotlib|tqdm|numpy|Riccati|Welch|Hurwitz|Routh|Faddeev|Hermite|"
    r"Osborne|Padé|Nocedal|Sperling|Lagrang|Newton|Euler|Laplace|Fourier|\bpaper\b",
    re.I,
)


def public_modules():
    mods = []
    for info in pkgutil.walk_packages(maglev_jax.__path__, "maglev_jax."):
        if any(part.startswith("_") for part in info.name.split(".")):
            continue
        mods.append(importlib.import_module(info.name))
    return [maglev_jax, *mods]


MODULES = public_modules()


def own_public_objects():
    """(qualified name, object) of every function/class a module lists in __all__ and defines."""
    out = []
    for mod in MODULES:
        for name in getattr(mod, "__all__", []):
            obj = getattr(mod, name)
            if inspect.ismodule(obj) or not (inspect.isfunction(obj) or inspect.isclass(obj)):
                continue
            if getattr(obj, "__module__", None) != mod.__name__:
                continue  # a re-export: checked where it is defined
            out.append((f"{mod.__name__}.{name}", obj))
    return out


OBJECTS = own_public_objects()


def own_doc(obj) -> str:
    return (obj.__dict__.get("__doc__") if inspect.isclass(obj) else obj.__doc__) or ""


@pytest.mark.parametrize("mod", MODULES, ids=lambda m: m.__name__)
def test_every_public_module_declares_its_surface(mod):
    assert (mod.__doc__ or "").strip(), f"{mod.__name__} has no module docstring"
    names = getattr(mod, "__all__", None)
    assert names is not None, f"{mod.__name__} has no __all__"
    missing = [n for n in names if not hasattr(mod, n)]
    assert not missing, f"{mod.__name__}.__all__ lists names it lacks: {missing}"
    assert len(set(names)) == len(names), f"{mod.__name__}.__all__ repeats a name"


def test_the_check_finds_the_public_surface():
    # the rules below must see the package's real surface, not an empty list
    names = {n for n, _ in OBJECTS}
    assert len(OBJECTS) > 150
    assert {"maglev_jax.lti.freqresp", "maglev_jax.models.heave2dof.Params"} <= names


@pytest.mark.parametrize("qualname,obj", OBJECTS, ids=[n for n, _ in OBJECTS])
def test_public_docstring_states_units_and_source(qualname, obj):
    doc = own_doc(obj)
    assert doc.strip(), f"{qualname} has no docstring"
    fields = module_field_docs(obj) if is_module_class(obj) else None
    if fields is None:
        assert UNITS.search(doc), (
            f"{qualname}: its docstring states no unit (write e.g. [m], [N], [-], or "
            "'dimensionless' / 'no physical units')"
        )
    assert SOURCE.search(doc), (
        f"{qualname}: its docstring names no source (a paper eq./Table/§, a standard, the method "
        "or library, or a 'Source:' line)"
    )


def is_module_class(obj) -> bool:
    return inspect.isclass(obj) and issubclass(obj, eqx.Module) and obj is not eqx.Module


def module_field_docs(cls) -> dict[str, str]:
    """Each annotated field of an equinox Module class body -> the docstring right below it."""
    src = textwrap.dedent(inspect.getsource(cls))
    body = ast.parse(src).body[0].body
    docs = {}
    for i, node in enumerate(body):
        if isinstance(node, ast.AnnAssign) and isinstance(node.target, ast.Name):
            nxt = body[i + 1] if i + 1 < len(body) else None
            is_doc = (
                isinstance(nxt, ast.Expr)
                and isinstance(nxt.value, ast.Constant)
                and isinstance(nxt.value.value, str)
            )
            docs[node.target.id] = nxt.value.value if is_doc else ""
    return docs


MODULE_CLASSES = [(n, o) for n, o in OBJECTS if is_module_class(o)]


@pytest.mark.parametrize("qualname,cls", MODULE_CLASSES, ids=[n for n, _ in MODULE_CLASSES])
def test_parameter_module_fields_document_their_units(qualname, cls):
    docs = module_field_docs(cls)
    bad = [
        name
        for name, doc in docs.items()
        if not (UNITS.search(doc) or re.search(r"static|structure", doc, re.I))
    ]
    assert not bad, f"{qualname}: fields without a docstring stating a unit: {bad}"


MODEL_FILES = sorted(
    p.stem if p.suffix == ".py" else p.name
    for p in (ROOT / "maglev_jax" / "models").iterdir()
    if not p.name.startswith("_") and (p.suffix == ".py" or (p / "__init__.py").exists())
)


def test_every_model_file_is_exported():
    assert sorted(set(maglev_jax.models.__all__) - {"Args"}) == MODEL_FILES


@pytest.mark.parametrize("name", MODEL_FILES)
def test_every_model_follows_the_contract(name):
    """Params (an equinox Module with at least one paper preset classmethod), and either
    ``state_space(params, ...) -> StateSpace`` (linear) or ``vector_field(t, y, args)`` +
    ``outputs(t, y, args)`` (nonlinear)."""
    mod = importlib.import_module(f"maglev_jax.models.{name}")
    assert is_module_class(getattr(mod, "Params", None)), f"{name} has no Params Module"
    presets = [
        k
        for k, v in vars(mod.Params).items()
        if isinstance(v, classmethod) and not k.startswith("_")
    ]
    assert presets, f"{name}.Params has no paper preset classmethod"
    if hasattr(mod, "vector_field"):
        for fn in ("vector_field", "outputs"):
            params = list(inspect.signature(getattr(mod, fn)).parameters)
            assert params[:3] == ["t", "y", "args"], f"{name}.{fn}{params}: want (t, y, args)"
    else:
        assert hasattr(mod, "state_space"), f"{name}: neither state_space nor vector_field"
        first = next(iter(inspect.signature(mod.state_space).parameters))
        assert first in ("p", "params"), f"{name}.state_space must take the Params first"


STUDY_FILES = sorted(p.stem for p in (ROOT / "studies").glob("*.py"))


#: scripts under studies/ that are tools, not studies (tests/test_reproduce_all.py: NOT_STUDIES)
TOOLS = ("readme_benchmarks",)


@pytest.mark.parametrize("name", STUDY_FILES)
def test_every_study_has_main_smoke_and_out(name):
    text = (ROOT / "studies" / f"{name}.py").read_text()
    if name in TOOLS:  # a main(argv=None, ...) and a docstring, no STUDY (never run as one)
        assert re.search(r"^def main\(argv=None\b", text, re.M), f"{name}: no main(argv=None)"
        assert not re.search(r"^STUDY = ", text, re.M), f"{name}: a tool declares no STUDY"
        assert text.lstrip().startswith(('"""', 'r"""')), f"{name}: no module docstring"
        return
    assert re.search(r"^def main\(argv=None\)", text, re.M), f"{name}: no main(argv=None)"
    if name != "reproduce_all":  # the studies get --smoke and --out from the shared runner
        assert re.search(r"^STUDY = study\.Study\(", text, re.M), f"{name}: no STUDY declaration"
        assert re.search(r"study\.main\(\s*STUDY", text), f"{name}: not run by study.main"
    else:
        assert '"--smoke"' in text, f"{name}: needs --smoke"
    assert text.lstrip().startswith(('"""', 'r"""')), f"{name}: no module docstring"
