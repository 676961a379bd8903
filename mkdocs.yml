site_name: gaitbench
site_description: Which optimiser really finds the better walking gait? A biped benchmark on Drake, pymoo, Hydra and MLflow.
docs_dir: docs
site_dir: site
strict: true
# docs/_hooks/ holds the build's hooks, not pages
exclude_docs: |
  _hooks/
hooks:
  # reference/config.md: every option of every config group, composed at every build
  - docs/_hooks/config_reference.py
theme:
  name: material
  features:
    - navigation.sections
    - content.code.copy
plugins:
  - search
  # docs/reference/api.md: gaitbench.api and gaitbench.testing from their docstrings
  - mkdocstrings:
      handlers:
        python:
          paths: [.]
          options:
            # reST roles (:class:`X`) as inline code
            extensions:
              - docs/_hooks/griffe_roles.py
            docstring_style: sphinx
            members_order: source
            show_source: false
            show_root_heading: true
            show_signature_annotations: true
            separate_signature: true
            heading_level: 2
            # what `__all__` exports, no private helpers
            filters: public
            show_if_no_docstring: true
extra_css:
  - stylesheets/extra.css
markdown_extensions:
  - admonition
  # reference/config.md's tables sit in a <div class="config-reference" markdown>
  - md_in_html
  - tables
  - toc:
      permalink: true
  - pymdownx.superfences
  - pymdownx.highlight
  # docs/ray.md shows docs/ray-cluster.yaml, the file the tests check, not a copy of it
  - pymdownx.snippets:
      check_paths: true
nav:
  - Getting started: index.md
  - "Tutorial: from install to a cluster": tutorial.md
  - Concepts: architecture.md
  - The paper's model and our readings:
      - Gait model: gait-model.md
      - Fitness: fitness.md
      - Drake simulator: simulator.md
      - MuJoCo and the cross-check: mujoco.md
  - Optimisers: optimizers.md
  - "Optimiser libraries: Nevergrad, Optuna, pycma": optimizer-libraries.md
  - Problems, budgets and targets: problems.md
  - Perturbed worlds and robust gaits: worlds.md
  - Writing a plugin: plugins.md
  - Bad input and failed runs: config-checks.md
  - Watching a gait (replay): replay.md
  - Comparing runs in the MLflow UI: mlflow-ui.md
  - The comparison report: report.md
  - "Results archives: comparing against them": archive.md
  - When things go wrong: failures.md
  - Running on a Ray cluster: ray.md
  - How fast, and how to make it faster: performance.md
  - Reference:
      - Configuration (every option and key): reference/config.md
      - API (gaitbench.api, gaitbench.testing): reference/api.md
  - Results:
      - Overview: results/README.md
      - The benchmark suite, verdict: results/suite/README.md
      - The suite's report (MuJoCo, 4 problems): results/suite/report.md
      - The paper problem with Drake, 7 optimisers: results/suite_paper_drake/report.md
      - Benchmark, paper problem, 15 seeds: results/suite_paper/report.md
      - The optimiser libraries, paper problem: results/suite_paper_libraries/report.md
      - Paper protocol (salehi2018): results/salehi2018/report.md
      - Paper protocol, 10 seeds: results/salehi2018_10seeds/report.md
      - Speed preset: results/speed/report.md
      - Robust gaits, nominal vs perturbed worlds: results/robust/README.md
      - Robust gaits bred in Drake, crosschecked in MuJoCo: results/robust_drake/README.md
      - The true value, step convergence on optimised gaits: results/true_value/README.md
      - Evaluation settings by true value per core-second: results/settings/README.md
      - "Notes: performance measurements (dated)": results/notes/performance.md
      - "Notes: Drake fidelity on reference copies (dated)": results/notes/simulator.md
