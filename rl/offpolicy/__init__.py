"""The paper's off-policy learners, MATD3 and MADDPG, built on TorchRL.

A parameter-shared deterministic actor flies every drone from its local observation; a
centralised critic scores each drone's value from every drone's observation and the joint
action of its env copy (Lowe et al. 2017; Fujimoto et al. 2018 for MATD3's twin critics,
delayed actor updates and target smoothing). TorchRL supplies the losses
(``DDPGLoss``, ``TD3Loss``), the target networks (``SoftUpdate``), the exploration noise
(``AdditiveGaussianModule``), the replay buffer and the tensordict plumbing; what is
written here is the joint-action critic, the padded env-copy collector and the loop
(``docs/learners.md`` says why each is hand-written).

* ``config.py``: :class:`OffPolicyConfig`, the frozen, validated configuration;
* ``joint_env.py``: :class:`JointEnv`, env copies with drones padded to a fixed number of slots
  and a presence mask;
* ``nets.py``: the actor, the joint-action critic and the TorchRL losses;
* ``policy.py``: :class:`DeterministicActor` (``act(obs_batch)``) and the policy file;
* ``checkpoint.py``: atomic checkpoints and resume;
* ``train.py``: :func:`train_offpolicy`, the training loop.

May import ``rl.training`` (the curve file and the progress display only, so both paths
write and show the same), ``rl.evaluation``, ``rl.agents``, ``rl.envs``, ``rl.sim``,
``planner.model``, torch, torchrl and tensordict.
"""
