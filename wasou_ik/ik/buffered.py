"""Low-overhead numeric calls of a CasADi ``Function`` through pre-allocated numpy buffers.

Calling a ``ca.Function`` from Python with numpy arguments converts every argument to a ``DM``
and every result back (about 35 µs per call here, whatever the size of the function: as much as
evaluating the 11 000-instruction residual Jacobian itself). ``Function.buffer()`` binds the
inputs and outputs once to fixed memory: a call is then ``copy inputs → eval() → read outputs``
with no conversion. Per IK frame that removes the conversions of the three predictor calls, the
IPOPT call (8 inputs, 6 outputs) and the distance check (``scripts/bench_ik.py``).

Results are the function's *nonzeros* (column-major), i.e. the same numbers as
``np.array(f(...).nonzeros())``; dense column vectors come out as flat arrays.
"""

from __future__ import annotations

import casadi as ca
import numpy as np

from .. import interrupts


class BufferedFunction:
    """A ``ca.Function`` bound to its own input and output arrays (one instance per owner, not shared).

    ``call(*args)`` copies each argument into its input array (scalars are broadcast), evaluates,
    and returns the output arrays themselves: copy them before the next call if they must survive.
    """

    def __init__(self, fn: ca.Function) -> None:
        self.fn = fn
        self._buf, self._eval = fn.buffer()
        self.inputs = [np.zeros(fn.nnz_in(i)) for i in range(fn.n_in())]
        self.outputs = [np.zeros(fn.nnz_out(i)) for i in range(fn.n_out())]
        for i, a in enumerate(self.inputs):
            self._buf.set_arg(i, memoryview(a))
        for i, a in enumerate(self.outputs):
            self._buf.set_res(i, memoryview(a))

    def call(self, *args: np.ndarray | float) -> list[np.ndarray]:
        """Evaluate with the first ``len(args)`` inputs set to ``args`` (the others keep their last values)."""
        for dst, src in zip(self.inputs, args):
            dst[...] = src
        try:
            self._eval()
        except (SystemError, RuntimeError) as exc:  # Ctrl-C seen by CasADi's interrupt check comes back
            if _wraps_interrupt(exc):                # wrapped: a SystemError caused by KeyboardInterrupt, or
                interrupts.check()                   # (inside its evaluation) RuntimeError("KeyboardInterrupt")
                raise KeyboardInterrupt() from None  # SIGTERM stays SIGTERM
            raise
        return self.outputs

    def stats(self) -> dict:
        """``Function.stats()`` of the last buffered call (e.g. IPOPT's ``return_status``, ``iter_count``).

        Raises :class:`KeyboardInterrupt` when the call was stopped by Ctrl-C (:func:`raise_if_interrupted`).
        """
        return raise_if_interrupted(self._buf.stats())


def _wraps_interrupt(exc: BaseException) -> bool:
    """Whether ``exc`` was caused by a :class:`KeyboardInterrupt` (CasADi's ``_function_buffer_eval``),
    or is CasADi's ``RuntimeError("KeyboardInterrupt")`` (a Ctrl-C during an evaluation)."""
    e: BaseException | None = exc
    for _ in range(8):
        if e is None:
            return False
        if isinstance(e, KeyboardInterrupt) or (isinstance(e, RuntimeError) and str(e).strip() == "KeyboardInterrupt"):
            return True
        e = e.__cause__ or e.__context__
    return False


def raise_if_interrupted(stats: dict) -> dict:
    """``stats`` of an IPOPT call, or :class:`KeyboardInterrupt` if Ctrl-C stopped it.

    CasADi checks for Ctrl-C between IPOPT iterations and inside its callbacks; it then stops
    IPOPT with ``User_Requested_Stop`` (between iterations) or ``NonIpopt_Exception_Thrown``
    (its ``KeyboardInterruptException`` in a callback) and returns as if the solve had merely
    failed. Nothing here asks IPOPT to stop and the NLPs have no Python callbacks, so either
    status means an interrupt. Without this check the run would go on and mark the frame
    infeasible (measured: Ctrl-C during ``evaluate --mode trajectory`` gave exit 0 with 7
    infeasible frames).
    """
    if stats.get("return_status") in ("User_Requested_Stop", "NonIpopt_Exception_Thrown"):
        interrupts.check()  # SIGTERM stays SIGTERM
        raise KeyboardInterrupt()
    interrupts.check()  # a Ctrl-C swallowed on a path that left another status
    return stats
