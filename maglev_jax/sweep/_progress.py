r"""Progress: a ``tqdm`` bar over cases (unit ``"case"``, updated per chunk, postfix
``"chunk i/n"``); chunks loaded from the store count as done from the start (``maglev_jax.sweep``
module docstring, "Progress")."""

from __future__ import annotations


def _progress_bar(n_cases: int, loaded_cases: int, *, enabled: bool, desc: str = "sweep"):
    """The bar (a context manager); a disabled bar accepts the same calls and shows nothing."""
    from tqdm.auto import tqdm

    return tqdm(
        total=n_cases,
        initial=loaded_cases,
        unit="case",
        desc=desc,
        disable=not enabled,
        dynamic_ncols=True,
    )


def _advance(bar, i: int, n_chunks: int, n: int) -> None:
    """Chunk ``i`` (of ``n_chunks``, ``n`` cases) is done."""
    bar.set_postfix_str(f"chunk {i + 1}/{n_chunks}", refresh=False)
    bar.update(n)
