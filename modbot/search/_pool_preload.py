"""Preloaded by the local pool's forkserver only: arms its death signal (`lifetime`)."""

from modbot.search.lifetime import arm_forkserver

arm_forkserver()
