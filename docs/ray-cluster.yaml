# A fixed set of machines as one Ray cluster for gaitbench: `ray up docs/ray-cluster.yaml`
# from a machine that reaches them all by SSH (docs/ray.md, "On a cluster").
cluster_name: gaitbench
provider:
  type: local
  head_ip: 10.0.0.1
  worker_ips: [10.0.0.2, 10.0.0.3, 10.0.0.4]
auth:
  ssh_user: ubuntu
  ssh_private_key: ~/.ssh/id_ed25519
# The local provider's machines are all of one type: every worker in worker_ips joins.
min_workers: 3
max_workers: 3
# This checkout, copied to the same path on every node, so every node runs the same commit.
file_mounts:
  /home/ubuntu/gaitbench: .
# Every node: Python >= 3.11 with venv, then gaitbench, its plugins and conf/ (Drake and MuJoCo
# wheels included) and the same Ray as the driver's; nothing else, no shared disk.
setup_commands:
  - python3 -m venv ~/gaitbench-venv
  - ~/gaitbench-venv/bin/pip install -q -e "/home/ubuntu/gaitbench[ray]"
head_start_ray_commands:
  - ~/gaitbench-venv/bin/ray stop
  - >-
    OPENBLAS_NUM_THREADS=1 ~/gaitbench-venv/bin/ray start --head --port=6379
    --autoscaling-config=~/ray_bootstrap_config.yaml
worker_start_ray_commands:
  - ~/gaitbench-venv/bin/ray stop
  - OPENBLAS_NUM_THREADS=1 ~/gaitbench-venv/bin/ray start --address=$RAY_HEAD_IP:6379
