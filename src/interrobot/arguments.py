"""Argument types of the command line: each refuses a bad value in argparse's one-line usage
error naming the value and what was expected. In the lowest layer, so that the commands and
the studies' own commands parse ``--seeds`` and numbers the same way."""

from __future__ import annotations

import argparse
import re
from collections.abc import Callable

#: Largest seed (numpy's SeedSequence takes any, but a seed goes into run keys and file names).
MAX_SEED = 2**32 - 1
#: Most seeds ``reproduce --seeds`` runs (a grid of this many seeds is still a list in memory).
MAX_SEEDS = 10_000
_INT = re.compile(r"[+-]?\d{1,30}")  # longer digit strings are refused before int() sees them


def _whole(text: str, what: str) -> int:
    text = text.strip()
    if not _INT.fullmatch(text):
        raise argparse.ArgumentTypeError(f"{what} must be a whole number, got {text!r}")
    return int(text)


def float_in(lo: float, hi: float, what: str = "the value") -> Callable[[str], float]:
    """An argparse ``type=`` for a finite number in ``[lo, hi]``; the error names the value and
    the range (inf, nan and 1e-300 are refused like any number outside it)."""

    def parse(text: str) -> float:
        shown = text.strip()
        try:
            v = float(text)
        except ValueError:
            raise argparse.ArgumentTypeError(f"{what} must be a number, got {shown!r}") from None
        if not lo <= v <= hi:  # False for nan too
            raise argparse.ArgumentTypeError(f"{what} must be in [{lo:g}, {hi:g}], got {shown}")
        return v

    parse.__name__ = what
    return parse


def int_in(lo: int, hi: int | None, what: str = "the value") -> Callable[[str], int]:
    """An argparse ``type=`` for a whole number in ``[lo, hi]`` (``hi`` None: no upper bound
    but ``10**30``); the error names the value and the range."""

    def parse(text: str) -> int:
        v = _whole(text, what)
        if v < lo or (hi is not None and v > hi):
            rng = f"[{lo}, {hi}]" if hi is not None else f">= {lo}"
            raise argparse.ArgumentTypeError(f"{what} must be in {rng}, got {text.strip()}")
        return v

    parse.__name__ = what  # argparse names the type in some messages
    return parse


seed_type = int_in(0, MAX_SEED, "a seed")
trials_type = int_in(5, 10_000, "the number of trials")
source_trials_type = int_in(1, 10_000, "the number of source trials")
latent_dim_type = int_in(1, 10_000, "the latent dimension")
#: Most worker processes of ``--workers`` and ``--dask local:N`` (one cap for both).
MAX_LOCAL_WORKERS = 256
workers_type = int_in(1, MAX_LOCAL_WORKERS, "the number of workers")


def seeds_type(text: str) -> tuple[int, ...]:
    """``--seeds``: a count ``N`` (seeds 0..N-1), a range ``A-B`` (inclusive) or a list
    ``A,B,...``; at most :data:`MAX_SEEDS` seeds, each in [0, MAX_SEED], no repeats."""
    text = text.strip()
    what = repr(text)
    expected = "a count N (seeds 0..N-1), a range A-B or a list A,B,..."
    if re.fullmatch(r"\d{1,30}", text):
        n = int(text)
        if not 1 <= n <= MAX_SEEDS:
            raise argparse.ArgumentTypeError(
                f"{what}: a count of seeds must be in [1, {MAX_SEEDS}], got {n}"
            )
        return tuple(range(n))
    m = re.fullmatch(r"(\d{1,30})\s*-\s*(\d{1,30})", text)
    if m:
        a, b = int(m[1]), int(m[2])
        if a > b or b > MAX_SEED:
            raise argparse.ArgumentTypeError(
                f"{what}: a range A-B needs 0 <= A <= B <= {MAX_SEED}, got {a}-{b}"
            )
        if b - a + 1 > MAX_SEEDS:
            raise argparse.ArgumentTypeError(
                f"{what}: at most {MAX_SEEDS} seeds, the range has {b - a + 1}"
            )
        return tuple(range(a, b + 1))
    if "," in text:
        parts = [p.strip() for p in text.split(",")]
        if not all(re.fullmatch(r"\d{1,30}", p) for p in parts):
            raise argparse.ArgumentTypeError(f"{what}: {expected}")
        seeds = [int(p) for p in parts]
        if len(seeds) > MAX_SEEDS or max(seeds) > MAX_SEED or len(set(seeds)) != len(seeds):
            raise argparse.ArgumentTypeError(
                f"{what}: a list needs distinct seeds in [0, {MAX_SEED}], at most {MAX_SEEDS}"
            )
        return tuple(seeds)
    raise argparse.ArgumentTypeError(f"{what}: {expected}")


def format_seeds(seeds: tuple[int, ...]) -> str:
    """``0-4`` for a contiguous run of seeds, else the list ``3, 7``."""
    if len(seeds) > 2 and list(seeds) == list(range(seeds[0], seeds[0] + len(seeds))):
        return f"{seeds[0]}-{seeds[-1]}"
    return ", ".join(str(s) for s in seeds)


