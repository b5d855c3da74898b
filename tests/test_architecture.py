"""Architecture II: studies register through one loader, the engine and the analysis import no
study, learners declare their abilities, and the store's staleness check builds nothing."""

from __future__ import annotations

import argparse
import importlib
import os
import subprocess
import sys
import textwrap

import pytest

from interrobot import studies
from interrobot.analysis.experiment import EXPERIMENTS
from interrobot.cli import build_parser, main
from interrobot.engine.inits import (
    INITS,
    TRANSFER_NEEDS,
    Initialisation,
    TransferSettings,
    transfer_prepare,
)
from interrobot.engine.runs import run
from interrobot.engine.spec import RunSpec
from interrobot.engine.store import Store
from interrobot.exceptions import MissingAbilityError
from interrobot.learners import ISSGPR, LWPR
from interrobot.learners.base import Ability, abilities_of, require
from interrobot.registry import plugin_modules, remove_plugin_module

from .small_transfer import SMALL

TOY_STUDY = '''
"""A toy study: one initialisation, one experiment, one command."""
import argparse

from interrobot.analysis.experiment import EXPERIMENTS, Experiment
from interrobot.engine.inits import INITS, Initialisation, Prepared

INITS.add("toy-study-init", Initialisation(lambda store, spec, l: Prepared(l), "toy init"))
EXPERIMENTS.add("T-study", Experiment(name="T-study", title="toy", pairs=(("youbot", "planar2"),),
                                      stars=("1",), inits=("scratch", "toy-study-init"),
                                      latent_dims=(2,), in_default=False))


def _run(args):
    print("toy study command ran")
    return 0


class _Command:
    @staticmethod
    def add_parser(sub):
        p = sub.add_parser("toy-study", help="a toy study's command")
        p.set_defaults(func=_run)
        return p


COMMANDS = (_Command,)
'''


@pytest.fixture
def toy_study(tmp_path, monkeypatch):
    """A study folder outside the package, put on ``interrobot.studies``' search path."""
    folder = tmp_path / "toy_study"
    folder.mkdir()
    (folder / "__init__.py").write_text(textwrap.dedent(TOY_STUDY))
    monkeypatch.setattr(studies, "__path__", [*studies.__path__, str(tmp_path)])
    yield "interrobot.studies.toy_study"
    for name, registry in (("toy-study-init", INITS), ("T-study", EXPERIMENTS)):
        registry.remove(name)
    sys.modules.pop("interrobot.studies.toy_study", None)
    remove_plugin_module("interrobot.studies.toy_study")  # later grids' workers need it not


def test_a_study_registers_its_entries_and_commands_through_the_loader(toy_study, capsys):
    assert toy_study in studies.load()
    assert toy_study in plugin_modules()  # worker processes import it too
    assert "toy-study-init" in INITS and "T-study" in EXPERIMENTS
    assert main(["toy-study"]) == 0
    assert "toy study command ran" in capsys.readouterr().out
    specs = EXPERIMENTS.get("T-study").runs((0,), n_trials=5)
    assert {s.init for s in specs} == {"scratch", "toy-study-init"}


def test_the_engine_the_analysis_and_the_commands_import_no_study():
    """Only the loader brings studies in: importing the core registers none of their names."""
    code = (
        "import sys\n"
        "import interrobot.engine.runner, interrobot.analysis.report, interrobot.commands._common\n"
        "print(sorted(m for m in sys.modules if m.startswith('interrobot.studies')))\n"
        "from interrobot.analysis.experiment import EXPERIMENTS\n"
        "print(EXPERIMENTS.names())\n"
    )
    out = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, check=True)
    assert out.stdout.split("\n")[:2] == ["[]", "[]"]


def test_every_study_folder_is_loaded_and_offers_its_commands():
    folder = os.path.dirname(studies.__file__)
    present = {n for n in os.listdir(folder)
               if os.path.isfile(os.path.join(folder, n, "__init__.py"))}  # fmt: skip
    names = studies.load()
    assert {n.rsplit(".", 1)[1] for n in names} == present
    parser_help = build_parser().format_help()
    for name in names:
        for command in getattr(importlib.import_module(name), "COMMANDS", ()):
            sub = argparse.ArgumentParser().add_subparsers()
            assert command.add_parser(sub).prog.split()[-1] in parser_help


def test_learners_declare_their_abilities_and_nothing_is_guessed():
    assert Ability.DISCOUNT in abilities_of(LWPR()) and Ability.CONFIDENCE in abilities_of(LWPR())
    assert Ability.DISCOUNT not in abilities_of(ISSGPR())

    class Duck:  # has a discount method but declares nothing: it is not used
        def discount(self, f):
            raise AssertionError("called")

    assert abilities_of(Duck()) == frozenset()
    with pytest.raises(MissingAbilityError, match=r"the test needs a learner with 'discount'; "
                       r"Duck has none"):  # fmt: skip
        require(Duck(), Ability.DISCOUNT, "the test")


@pytest.fixture
def weak_priors():
    """Two presets of the paper's transfer with a prior of strength 0.3: without a fallback,
    and with the declared subsampling fallback."""
    for name, fallback in (("toy-weak", None), ("toy-weak-sub", "subsample")):
        settings = TransferSettings(map="pa", strength=0.3, strength_fallback=fallback)
        INITS.add(name, Initialisation(transfer_prepare, name, needs_source=True,
                                       needs=TRANSFER_NEEDS, transfer=settings))  # fmt: skip
    yield
    INITS.remove("toy-weak")
    INITS.remove("toy-weak-sub")


def test_an_initialisation_needing_an_ability_refuses_the_learner_before_any_work(
    tmp_path, weak_priors
):
    """A prior weaker than 1 needs ``discount``; I-SSGPR lacks it, and the preset declares no
    fallback: one line naming both, and nothing computed (no babbling, no source run)."""
    store = Store(tmp_path / "store")
    spec = RunSpec(init="toy-weak", learner="issgpr", **SMALL)
    with pytest.raises(MissingAbilityError, match=r"initialisation 'toy-weak' needs a "
                       r"learner with 'discount'; ISSGPR has"):  # fmt: skip
        run(store, spec)
    assert not (tmp_path / "store").exists() or not any((tmp_path / "store").rglob("*.*"))


def test_the_declared_fallback_subsamples_for_a_learner_without_discount(weak_priors):
    assert INITS.get("toy-weak").settings().required_abilities() == (Ability.DISCOUNT,)
    assert INITS.get("toy-weak-sub").settings().required_abilities() == ()


def test_the_staleness_check_builds_no_robot_and_no_trajectory(tmp_path, monkeypatch):
    from interrobot.engine import store as store_module

    store = Store(tmp_path / "store")
    spec = RunSpec(target="planar2", star="1", init="scratch", n_trials=5, planar=True)
    run(store, spec)

    def forbidden(*a, **kw):
        raise AssertionError("the staleness check built a robot or a trajectory")

    monkeypatch.setattr(store_module, "load_robot", forbidden)
    monkeypatch.setattr(store_module, "star_trajectory", forbidden)
    assert Store(tmp_path / "store").has(spec)
