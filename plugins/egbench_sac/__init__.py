"""SAC inverse kinematics (TorchRL): a gymnasium reach environment, training, and the ``sac`` IK solver plugin.

Importing the package registers ``egbench/FingertipReach-v0`` with gymnasium (gymnasium 1.x no longer loads
plugin environments from entry points; ``gymnasium.make("egbench_sac:egbench/FingertipReach-v0")`` imports it).
"""

ENV_ID = "egbench/FingertipReach-v0"
MAX_STEPS = 100  # the longest episode

try:  # the solver runs without gymnasium; only the environment needs it
    import gymnasium
except ImportError:
    gymnasium = None

if gymnasium is not None and ENV_ID not in gymnasium.registry:
    gymnasium.register(id=ENV_ID, entry_point="egbench_sac.env:FingertipReachEnv", max_episode_steps=MAX_STEPS)
