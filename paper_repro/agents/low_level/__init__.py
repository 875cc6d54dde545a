"""The low-level policy: SAC + HER (Stable-Baselines3) on ``paper_repro/LowLevel-v0``.

Modules, each with one job (import them directly; this package imports nothing heavy):
  ``train``       the CleanRL-style training function ``train(config)`` and the ``train-ll`` command
  ``evaluation``  the paper's 20-goal protocol: goals from a fixed seed, final-pose success
  ``export``      SB3 model -> the NumPy policy file that ``paper_repro.control.learned`` loads
"""
