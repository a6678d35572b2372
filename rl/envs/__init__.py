"""The environment APIs over :mod:`rl.sim`: the PettingZoo parallel env, the Gymnasium env
(``TruckDrone/DroneStop-v0``) and the stable-baselines3 training VecEnv. Adapters only:
no physics or reward lives here.

May import: :mod:`rl.sim`.
"""
