"""gaitbench: compare optimisers on biped gait optimisation."""

__version__ = "0.1.0"
