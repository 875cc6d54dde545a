"""Controllers with one interface, ``act(ll_observation) -> [Tx, Ty, Tz, Tpsi]``, and the mixing."""

from paper_repro.control.mixing import mix
from paper_repro.control.pd import PDController, PDGains

__all__ = ["mix", "PDController", "PDGains", "resolve_controller"]


def resolve_controller(spec="default", dynamics=None):
    """Turn a controller spec into an object with ``act``.

    ``"pd"``: the PD controller. ``"learned"``: the shipped SAC+HER low-level policy
    (``paper_repro.control.learned``), mirror-symmetrised; ``"learned_as_trained"``: the same actor
    without the symmetrisation (for comparison). ``"default"``: the learned policy when its
    checkpoint is shipped, else the PD controller. Anything with ``act`` is returned as is. A learned
    policy is the one trained on the vehicle preset ``dynamics`` (None: the kit's default).
    """
    if hasattr(spec, "act"):
        return spec
    if spec == "pd":
        return PDController()
    if spec in ("learned", "default", "learned_as_trained"):
        try:
            from paper_repro.control import learned
        except ImportError:
            learned = None
        if learned is not None and learned.shipped_checkpoint_exists(dynamics):
            return learned.load_controller(dynamics=dynamics, mirror=spec != "learned_as_trained")
        if spec != "default":
            raise FileNotFoundError(
                f"no trained low-level policy is shipped for dynamics={dynamics or 'fossen'!r}; train one with "
                f"`make train-ll` (ARGS='--dynamics {dynamics or 'fossen'}') or use controller='pd'"
            )
        return PDController()
    raise ValueError(f"controller {spec!r} is not allowed: use 'default', 'learned', 'learned_as_trained', 'pd' "
                     "or an object with act()")
