"""rlf — the Python side of the RL Foundations course.

Runs unchanged in CPython and in Pyodide. Sub-packages:

- ``rlf.envs``     environments (GridWorld, bandit testbeds) with the Gymnasium API
- ``rlf.tabular``  dynamic programming and TD control on tabular models
- ``rlf.bandits``  multi-armed bandit agents and testbed runs
- ``rlf.nn``       a small numpy neural-network library (layers, losses, optimisers)
- ``rlf.agents``   deep RL agents (DQN family, REINFORCE, actor-critic, PPO)
- ``rlf.grading``  exercise checks used in lessons and by the headless grader
- ``rlf.viz``      payload builders: the only contract between Python and the JS visualisers

Nothing here does I/O at import time or touches the global NumPy RNG.
"""

__version__ = "0.1.0"
