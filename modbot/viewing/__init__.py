"""Watching a robot move: MuJoCo's interactive viewer, off-screen video, a run's live view.

Nothing is imported here: MuJoCo, its viewer, the encoders and Rerun load in the module
that needs them, so `modbot --help` stays fast.
"""
