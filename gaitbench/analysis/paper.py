"""The paper's numbers (Salehi et al. 2018, Table 3) and the conventions the report compares
them with: one place for every fact about the paper."""

from __future__ import annotations

import re
from collections.abc import Sequence

#: Table 3 of the paper (Webots, 20 chromosomes x 10 generations, 5 repetitions):
#: best fitness averaged over repetitions, and the minimum generation reaching 0.6.
PAPER_TABLE3: dict[str, tuple[float, int | None]] = {
    "ga1": (0.353547, None),
    "ga2": (0.501157, 10),
    "ga3": (0.487875, None),
    "ga4": (0.832135, 8),
}
PAPER_POP_SIZE, PAPER_GENERATIONS = 20, 10
#: Its episode length (terminating condition 2, 15 s) and repetitions per optimiser.
PAPER_EPISODE_SECONDS, PAPER_REPETITIONS = 15.0, 5


#: Table 3's last column: the first generation whose mean best-so-far fitness reaches this.
THRESHOLD = 0.6

#: The fitness plugins of the paper's Eq. 3 (``fitness=salehi2018_*``): only runs that use it
#: are comparable with the paper's numbers.
EQ3_FITNESS_PREFIX = "salehi2018"
#: The fitness of the speed preset, whose runs get the best-speed table.
SPEED_FITNESS = "speed"


def paper_key(label: str) -> str | None:
    """``ga4``, ``GA-4`` and ``ga_4`` all name the paper's GA-4."""
    key = re.sub(r"[-_ ]", "", label.lower())
    return key if key in PAPER_TABLE3 else None


def uses_eq3(fitnesses: Sequence[str]) -> bool:
    """Whether every run used the paper's Eq. 3 fitness."""
    return all(name.startswith(EQ3_FITNESS_PREFIX) for name in fitnesses)
