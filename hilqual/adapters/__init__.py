"""Rig adapters: the boundary between the runner and a rig (see :mod:`.base`)."""
