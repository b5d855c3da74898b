"""Named experiments: each declares its grid, its claims and its report sections.

An experiment is one :class:`Experiment` registered in :data:`EXPERIMENTS` beside its analysis,
in its study (:mod:`interrobot.studies`: the paper's are in ``studies/paper``); the runner and
the report loop over what it declares and never branch on its name. This registry imports no
study: :func:`interrobot.studies.load` registers them.
"""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import dataclass, field
from typing import Any

from interrobot.engine.inits import INITS
from interrobot.engine.spec import BASELINE, PAPER_LEARNER, SEEDED_OPTIONS, RunSpec
from interrobot.exceptions import InvalidParameterError
from interrobot.realism import IDEAL
from interrobot.registry import Registry

#: ``claims(groups, experiment) -> list of {"claim", "paper", "measured", "verdict"}``.
ClaimsFn = Callable[[dict, "Experiment"], list[dict]]
#: ``report(context, experiment) -> (Markdown lines, summary value)``; see
#: :class:`interrobot.analysis.report.ReportContext`.
ReportFn = Callable[[Any, "Experiment"], tuple[list[str], Any]]


def _no_claims(groups: dict, experiment: Experiment) -> list[dict]:
    return []


@dataclass(frozen=True)
class Experiment:
    """A grid of learning runs, the claims it checks and how it is reported.

    name: Registry name (E1 ...).
    title: One line.
    pairs: (source, target) robot pairs; every target also gets a scratch run.
    stars: Star numbers.
    inits: Registered initialisations of the target.
    latent_dims: Latent dimensions d of the transfer maps (one, or a sweep).
    planar: 2-D stars and planar babbling (E3).
    claim: What the paper reports, to compare with (one line).
    quick_pairs: Pairs of the ``--quick`` variant (one seed); empty: no quick variant.
    paper_table: The paper's Table II cells by target and init kind ("scratch", "random",
        "transfer"): ((trials Star 1, trials Star 2), time [s], saving [%] or None).
    claims: Judges the experiment's claims on the grouped records.
    report: Writes its tables and figures and returns its report section; None: the standard
        sections (:func:`interrobot.analysis.report.standard_sections`).
    in_sensitivity: Its cells take part in the threshold-sensitivity table (a sweep does not).
    options: Settings its analysis reads (which target and star Fig. 6 shows, ...).
    in_default: Run by ``reproduce`` without names (the paper's experiments); others by name.
    learners: Registered learners the experiment compares (E7): ``runs`` yields the grid once
        for each and ignores its ``learner`` argument. Empty (the paper's experiments): the one
        learner of the ``reproduce`` call.
    realisms: Realism presets the experiment compares (E8), as ``learners``: the grid is run
        under each. Empty: the one preset of the ``reproduce`` call (``--realism``).
    run_options: ``RunSpec.options`` of every run of the grid (empty for the paper's); one of
        ``spec.SEEDED_OPTIONS`` (the start jitter) gives every seed its own scratch run.
    """

    name: str
    title: str
    pairs: tuple[tuple[str, str], ...]
    stars: tuple[str, ...]
    inits: tuple[str, ...]
    latent_dims: tuple[int, ...]
    planar: bool = False
    claim: str = ""
    quick_pairs: tuple[tuple[str, str], ...] = ()
    paper_table: dict = field(default_factory=dict)
    claims: ClaimsFn = _no_claims
    report: ReportFn | None = None
    in_sensitivity: bool = True
    options: dict = field(default_factory=dict)
    in_default: bool = True
    learners: tuple[str, ...] = ()
    realisms: tuple[str, ...] = ()
    run_options: tuple[tuple[str, Any], ...] = ()

    def runs(
        self,
        seeds: tuple[int, ...],
        *,
        quick: bool = False,
        n_trials: int = 30,
        n_source_trials: int = 15,
        learner: str = PAPER_LEARNER,
        realism: str = IDEAL,
    ) -> list[RunSpec]:
        """Every run of the grid (a deterministic initialisation runs once, with seed 0), for
        each of the experiment's own ``learners`` if it declares them, else for ``learner``,
        and under each of its ``realisms``, else ``realism``. A realism that draws from the seed
        gives every seed its own scratch run."""
        pairs = self.quick_pairs if quick and self.quick_pairs else self.pairs
        specs: list[RunSpec] = []
        for preset in self.realisms or (realism,):
            for name in self.learners or (learner,):
                for source, target in pairs:
                    for star in self.stars:
                        common = dict(
                            target=target,
                            star=star,
                            n_trials=n_trials,
                            planar=self.planar,
                            learner=name,
                            n_source_trials=n_source_trials,
                            realism=preset,
                            options=self.run_options,
                        )
                        # One scratch run, or one per seed if the realism or the options make
                        # it seeded.
                        specs += list(dict.fromkeys(RunSpec(init=BASELINE, seed=s, **common)
                                                    .scratch() for s in seeds or (0,)))  # fmt: skip
                        for init in self.inits:
                            specs += self._init_runs(init, seeds, source, common)
        return list(dict.fromkeys(specs))  # the same scratch run may come from two pairs

    def targets(self) -> list[str]:
        """The targets of its pairs, in order, each once."""
        return list(dict.fromkeys(t for _, t in self.pairs))

    def source_of(self, target: str) -> str:
        """The source robot that transfers to ``target`` in this experiment (its first pair)."""
        return next(s for s, t in self.pairs if t == target)

    def own_groups(self, groups: dict, learner: str | None = None,
                   realism: str | None = None) -> dict:  # fmt: skip
        """The cells of ``groups`` whose learner and realism the experiment reads: its own
        ``learners`` (``realisms``), else the call's ``learner`` (``realism``); None: every
        cell, as before learners (realisms) were declared."""
        names = self.learners or ((learner,) if learner is not None else ())
        presets = self.realisms or ((realism,) if realism is not None else ())
        return {k: g for k, g in groups.items()
                if (not names or g.learner in names) and (not presets or g.realism in presets)}

    def _init_runs(self, init: str, seeds, source: str, common: dict) -> list[RunSpec]:
        entry = INITS.get(init)
        if init == BASELINE:
            return []  # made with the grid's scratch runs
        if not entry.seeded:  # one run, or one per seed as scratch's (scratch_spec)
            one = RunSpec(init=init, **common)
            if not (one.seeded_realism or any(k in SEEDED_OPTIONS for k, _ in one.options)):
                return [one]
        if not entry.needs_source:
            return [RunSpec(init=init, seed=seed, **common) for seed in seeds]
        return [
            RunSpec(init=init, seed=seed, source=source, latent_dim=d, **common)
            for seed in seeds
            for d in self.latent_dims
        ]


#: Experiments by name. ``FIGURE_ONLY`` names are drawn from another experiment's runs.
EXPERIMENTS: Registry[Experiment] = Registry("experiment")
FIGURE_ONLY: dict[str, str] = {}


def get_experiments(names: list[str] | None) -> list[Experiment]:
    """Experiments by name (a figure-only name brings in the experiment whose runs it draws);
    the default ones (the paper's) when names is empty."""
    valid = sorted([*EXPERIMENTS.names(), *FIGURE_ONLY])
    by_upper = {n.upper(): n for n in valid}  # names are case-insensitive
    out: list[Experiment] = []
    default = [n for n in EXPERIMENTS.names() if EXPERIMENTS.get(n).in_default]
    for name in names or default:
        key = by_upper.get(name.upper()) if isinstance(name, str) else None
        if key is None:
            raise InvalidParameterError(
                f"unknown experiment {name!r}; valid experiments are {', '.join(valid)}"
            )
        exp = EXPERIMENTS.get(FIGURE_ONLY.get(key, key))
        if exp not in out:
            out.append(exp)
    return out


def experiment_names() -> list[str]:
    """Every name ``reproduce`` accepts."""
    return sorted([*EXPERIMENTS.names(), *FIGURE_ONLY])
