"""The high-level policy: RLPD as in SERL, in JAX/Flax/Optax, on camera + sonar + proprioception.

Modules, one job each:
  networks    SERL's ResNet-10 trunk and trainable heads, the critic ensemble, the actor
  rlpd        the agent: an immutable pytree with ``create`` and one jitted ``update``
  augment     DrQ's random shift (images) and the cached-view equivalent
  encoder     the frozen trunk outside the updates: features, weight files, SERL's ImageNet file
  pretrain    ``make pretrain-encoder``: the trunks' pretext task on simulator imagery
  buffers     replay buffers of cached features; symmetric, interleaved demo/online batches
  checkpoint  agent (resume) and policy (shipped) files with configuration checks
  policy      the trained policy as ``act(observation) -> subgoal``
  train       ``make train-hl``: the training loop (progress CSV, evaluation, checkpoints, resume)
  evaluate    episodes to goal areas under given fog / noise -> per-episode records
  benchmarks  ``make bench``: updates/s and env steps/s

Importing the package turns on JAX's persistent compilation cache (``paper_repro.compile_cache``),
before any of these modules compiles: a second process loads RLPD's update and the policy instead
of compiling them again.
"""

from paper_repro import compile_cache

compile_cache.enable()
