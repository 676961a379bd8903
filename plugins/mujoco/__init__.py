"""Built-in plugin: the MuJoCo simulator (``sim=mujoco``)."""
