"""What every pymoo algorithm of the plugin needs under a budget that ``pop_size`` does not
divide: a last generation cut short (its own module: the algorithms and CMA-ES both use it)."""

from __future__ import annotations


class CutLastGeneration:
    """Accepts the last generation cut short to fit the budget (``budget.evaluations`` that
    ``pop_size`` does not divide): its evaluated individuals become ``pop`` and the update is
    skipped, since nothing is asked after it. PSO's replacement and CMA-ES's update need a whole
    generation and raised here (found by ``gaitbench.testing.check_optimizer``)."""

    def _advance(self, infills=None, **kwargs):
        if infills is not None and self.pop is not None and len(infills) < len(self.pop):
            self.pop = infills
            return None
        return super()._advance(infills=infills, **kwargs)
