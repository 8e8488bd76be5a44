"""The shipped reference robots (installed as ``tsmc.urdf``); see ``tsmc/reference.py``."""
