# gaitbench: one option per plugin group. Override any of them on the command line,
# e.g. `python -m gaitbench optimizer=ga4 sim=drake seed=3`.
defaults:
  - gaitbench_schema
  - sim: drake
  - gait: poly_tfs
  - fitness: salehi2018_forward
  - optimizer: ga4
  - evaluator: process
  - tracker: mlflow
  # What is optimised: initial distribution, box, fitness, budget and targets (conf/problem/).
  - problem: uniform
  # The worlds each evaluation runs in: nominal (one, as built) or perturbed (conf/world/).
  - world: nominal
  # A preset that pins a whole experiment (conf/experiment/*.yaml), or none.
  - optional experiment: null
  # Hydra's basic sweeper, composing each job's config once, not twice (hydra_plugins/).
  - override hydra/sweeper: gaitbench
  - _self_

seed: 0

hydra:
  # --help: Hydra's own template, with the sub-commands (gaitbench/cli.py) and the groups listed
  # by gaitbench (gaitbench/config.py), so that the schema nodes the options extend (*_schema)
  # are not offered as options.
  help:
    app_name: gaitbench
    template: |
      ${hydra.help.header}
      == Commands ==
      python -m gaitbench <command> --help for a command's own options

      ${gaitbench_commands:}

      == Configuration groups ==
      Compose your configuration from those groups (group=option)

      ${gaitbench_options:}

      == Config ==
      Override anything in the config (foo.bar=value)

      $CONFIG

      ${hydra.help.footer}
  # Hydra's folders, plus this launch's token: runs (and sweeps) started in the same second
  # never share a folder. The run's folder is in its summary and its `gaitbench.output_dir` tag.
  run:
    dir: outputs/${now:%Y-%m-%d}/${now:%H-%M-%S}-${oc.env:GAITBENCH_LAUNCH_ID,0}
  sweep:
    dir: multirun/${now:%Y-%m-%d}/${now:%H-%M-%S}-${oc.env:GAITBENCH_LAUNCH_ID,0}
  callbacks:
    # The sweep hooks (gaitbench_sweep_start/end): the MLflow tracker opens one parent run per
    # multirun, and every job becomes its nested child.
    sweep:
      _target_: gaitbench.sweep.SweepCallback
