"""One network of a batch, stepped an input vector at a time: what DenseNet and GraphNet share."""

from __future__ import annotations

from typing import Any

import numpy as np

from conevo.validation import InputError


class StatefulNet:
    """One network that keeps ``state`` (a float array, zeros after :meth:`reset`) between
    ``activate`` calls; ``nets`` is a batch of exactly one network of its format."""

    def __init__(self, nets: Any, state: np.ndarray) -> None:
        if nets.size != 1:
            raise InputError(f"{type(self).__name__} wraps a batch of exactly one network")
        self.nets = nets
        self.state = state

    def reset(self) -> None:
        """Set the state back to zeros (no memory of earlier steps)."""
        self.state[:] = 0.0

    def inputs(self, x: np.ndarray) -> np.ndarray:
        """``x`` as a contiguous float64 vector of the network's inputs; ``InputError`` for
        another shape."""
        x = np.ascontiguousarray(x, dtype=np.float64)
        if x.shape != (self.nets.n_inputs,):
            raise InputError(f"expected {self.nets.n_inputs} inputs, got shape {x.shape}")
        return x
