"""Threefry on the CPU without XLA while-loops: the same random bits, fewer, larger kernels.

JAX lowers its threefry2x32 hash on the CPU as a rolled loop (5 iterations of 4 rounds, to keep
compile times short) and everywhere else unrolled. In an RLPD update of the cpu preset the
rolled loops (the dropout masks of every encoder pass, the critic subset, the actions' noise)
made most of what XLA's CPU runtime runs per call: 12,300 traced kernel events, 4,700 unrolled.
Each loop iteration is a few tiny kernels, a loop-carried copy and a hand-off between threads,
which costs little CPU time but much wall clock when the two cores are shared (``make bench
ARGS=hl-rlpd-updates``). The unrolled lowering is JAX's own, for other platforms: the bits are
identical (tested), so the agent's numbers do not change.

It uses a private JAX hook (``jax._src``); where that is missing (another JAX version) nothing
changes and :func:`use_unrolled_threefry` returns False.
"""

from __future__ import annotations

_applied = False


def use_unrolled_threefry() -> bool:
    """Lower threefry2x32 unrolled on the CPU from now on (idempotent); whether it applies.

    Only programs compiled after the call are affected, so call it before the first jit of an agent.
    """
    global _applied
    if _applied:
        return True
    try:
        from jax._src.interpreters import mlir
        from jax._src.random import threefry2x32
        rule = threefry2x32._threefry2x32_lowering_rule  # JAX's unrolled lowering (GPU without its kernel, TPU)
        primitive = threefry2x32.threefry2x32_p
    except (ImportError, AttributeError):
        return False
    mlir.register_lowering(primitive, rule, platform="cpu")
    _applied = True
    return True
