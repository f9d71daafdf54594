"""Code written once for numpy and jax.numpy: the array module of the arrays it is given."""

from __future__ import annotations

from types import ModuleType

import numpy as np


def namespace(*arrays) -> ModuleType:
    """`jax.numpy` if any of `arrays` is a jax array (or a tracer of one), else `numpy`; Python numbers and
    lists count as numpy."""
    for a in arrays:
        if not isinstance(a, np.ndarray) and hasattr(a, "__array_namespace__"):
            return a.__array_namespace__()
    return np
