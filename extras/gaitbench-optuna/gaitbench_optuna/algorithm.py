"""An Optuna study as an ask/tell :class:`gaitbench.ask_tell.AskTellAlgorithm`.

The samplers are seeded with the run's seed. The initial population is added as completed
trials, so TPE models it at once; CMA-ES, which learns only from trials it asked (its warm
start, ``source_trials``, needs at least ten times more trials than it keeps), starts at their
mean with their spread as its step (:func:`gaitbench.ask_tell.initial_distribution`). An
in-memory study pickles whole with the algorithm (storage, sampler and its random state), so
a run resumes bit-identically. A study in an RDB storage lives outside the checkpoint (the
database may hold trials asked after it was written), so unpickling it raises
:class:`gaitbench.api.NotResumable` and ``resume=`` refuses in one line.
"""

from __future__ import annotations

import secrets
from typing import Any

import numpy as np
import optuna
from optuna.distributions import BaseDistribution, FloatDistribution

from gaitbench.api import FloatArray, NotResumable
from gaitbench.ask_tell import AskTellAlgorithm, initial_distribution


class OptunaAlgorithm(AskTellAlgorithm):
    def __init__(
        self,
        initial_population: FloatArray,
        pop_size: int,
        seed: int,
        names: tuple[str, ...],
        sampler: str,
        storage: str | None,
        study_name: str | None,
    ) -> None:
        super().__init__(initial_population, pop_size, seed)
        self.names, self.sampler, self.storage = names, sampler, storage
        self.study_name = study_name or f"gaitbench-{sampler}-seed{seed}-{secrets.token_hex(3)}"
        self.distributions: dict[str, BaseDistribution] = {}
        self.study: Any = None
        self.pending: list[Any] = []

    def __getstate__(self) -> dict[str, Any]:
        state = dict(self.__dict__)
        if self.storage is not None:  # the study is in the database, not in the checkpoint
            state["study"] = None
        return state

    def __setstate__(self, state: dict[str, Any]) -> None:
        if state["storage"] is not None and state["is_initialized"]:
            raise NotResumable(
                f"optimizer.storage={state['storage']!r}: an Optuna study in a database is not "
                "in the checkpoint (the database may hold trials asked after it), so the run "
                "cannot resume bit-identically; start it again, or keep the study in memory "
                "(optimizer.storage=null)"
            )
        self.__dict__.update(state)

    def start(self, lower: FloatArray, upper: FloatArray) -> None:
        optuna.logging.set_verbosity(optuna.logging.WARNING)
        self.distributions = {
            name: FloatDistribution(float(lo), float(hi))
            for name, lo, hi in zip(self.names, lower, upper, strict=True)
        }

    def _make_sampler(self, initial: FloatArray) -> optuna.samplers.BaseSampler:
        if self.sampler == "tpe":
            return optuna.samplers.TPESampler(seed=self.seed)
        mean, sigma = initial_distribution(initial, self.lower, self.upper)
        return optuna.samplers.CmaEsSampler(
            x0=dict(zip(self.names, (float(v) for v in mean), strict=True)),
            sigma0=sigma,
            popsize=self.pop_size,
            seed=self.seed,
        )

    def propose(self, n: int) -> FloatArray | None:
        self.pending = [self.study.ask(self.distributions) for _ in range(n)]
        return np.array(
            [[trial.params[name] for name in self.names] for trial in self.pending],
            dtype=np.float64,
        )

    def observe(self, chromosomes: FloatArray, losses: FloatArray) -> None:
        if self.study is None:  # the initial population, as completed trials
            initial = [
                optuna.trial.create_trial(
                    params=dict(zip(self.names, (float(v) for v in x), strict=True)),
                    distributions=self.distributions,
                    value=float(loss),
                )
                for x, loss in zip(chromosomes, losses, strict=True)
            ]
            self.study = optuna.create_study(
                storage=self.storage,
                sampler=self._make_sampler(chromosomes),
                study_name=self.study_name,
                direction="minimize",
            )
            self.study.add_trials(initial)
            return
        for trial, loss in zip(self.pending, losses, strict=False):
            self.study.tell(trial, float(loss))
        self.pending = []
