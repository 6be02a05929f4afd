"""The Hydra configs shipped with biofilm-ib (the top config, scenes, experiments, launchers).

Installed as the package data of ``biofilm_ib.configs``; ``biofilm_ib.api.CONFIG_DIR`` is
this folder.
"""
