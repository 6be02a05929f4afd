"""The Hydra configs shipped with biofilm-ib (the top config, scenes, experiments, launchers).

Installed as the package data of ``framework.configs``; ``framework.api.CONFIG_DIR`` is this folder.
"""
