"""Controllers with one interface, ``act(ll_observation) -> [Tx, Ty, Tz, Tpsi]``, and the mixing."""

from paper_repro.control.mixing import mix
from paper_repro.control.pd import PDController, PDGains

__all__ = ["mix", "PDController", "PDGains", "resolve_controller"]


def resolve_controller(spec="default"):
    """Turn a controller spec into an object with ``act``.

    ``"pd"``: the PD controller. ``"learned"``: the shipped SAC+HER low-level policy
    (``paper_repro.control.learned``). ``"default"``: the learned policy when its
    checkpoint is shipped, else the PD controller. Anything with ``act`` is returned as is.
    """
    if hasattr(spec, "act"):
        return spec
    if spec == "pd":
        return PDController()
    if spec in ("learned", "default"):
        try:
            from paper_repro.control import learned
        except ImportError:
            learned = None
        if learned is not None and learned.shipped_checkpoint_exists():
            return learned.load_controller()
        if spec == "learned":
            raise FileNotFoundError(
                "no trained low-level policy is shipped yet; train one with `make train-ll` "
                "or use controller='pd'"
            )
        return PDController()
    raise ValueError(f"controller {spec!r} is not allowed: use 'default', 'learned', 'pd' or an object with act()")
