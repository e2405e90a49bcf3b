"""Preloaded first by the local pool's forkserver only: arms it (`arm_forkserver`) before the
next preload (the evaluators, with MuJoCo) takes its time."""

from modbot.lifetime import arm_forkserver

arm_forkserver()
