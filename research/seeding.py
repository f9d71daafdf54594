"""One seed per run, split into named, independent streams (scene, data, init, shuffle, eval, noise, condition, visited).

`stream(seed, "data", 17)` is the generator for item 17 of the data stream: the same arguments always
give the same numbers, and different names or indices never share a sequence.
"""

from __future__ import annotations

import zlib

import numpy as np

STREAMS = ("scene", "data", "init", "shuffle", "eval", "noise", "condition", "visited")


def _stream_key(name: str) -> int:
    if name not in STREAMS:
        raise ValueError(f"unknown seed stream {name!r}; known: {STREAMS}")
    return zlib.crc32(name.encode())


def seed_sequence(seed: int, name: str, *index: int) -> np.random.SeedSequence:
    """The numpy SeedSequence of stream `name` (optionally of item `index`) of run seed `seed`."""
    return np.random.SeedSequence(entropy=seed, spawn_key=(_stream_key(name), *index))


def stream(seed: int, name: str, *index: int) -> np.random.Generator:
    """A numpy Generator for stream `name` (and item `index`) of run seed `seed`."""
    return np.random.default_rng(seed_sequence(seed, name, *index))


def jax_key(seed: int, name: str, *index: int):
    """A jax PRNG key for stream `name` of run seed `seed`."""
    import jax

    words = seed_sequence(seed, name, *index).generate_state(2, dtype=np.uint32)
    return jax.random.fold_in(jax.random.key(int(words[0])), int(words[1]))
