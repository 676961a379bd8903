"""gaitbench's Hydra config groups (shipped in the wheel as ``gaitbench_conf``)."""
