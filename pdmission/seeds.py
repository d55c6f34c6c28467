"""The one seeding scheme: every random choice draws from a stream named by the run's seed and by what draws.

A stream is ``numpy.random.SeedSequence([seed, *parts])``, with ``seed`` the mission's ``seed`` (or the
command line's ``--seed``) and each part either a name, which enters as its CRC-32, or a number (a repeat,
a tour's or a move's index), which enters as itself. ``SeedSequence`` hashes its whole entropy, so streams
of different parts are independent, and a stream depends on nothing but its parts: adding a solver to a
pipeline does not change another solver's draws, and ``run``, ``train`` and ``compare`` give a solver the
same seed wherever it stands, so they share trained models through the cache.

The streams in use:

=============================================  =====================================================
what draws                                     its parts
=============================================  =====================================================
solver ``NAME`` (restarts, training, search)   ``NAME``, the repeat (0 in a run, a comparison's repeat)
the motion planner on move ``k`` of a tour     the method, the surface, the tour's index, ``k``
a ``stations`` move home → target ``t``        the candidate station ``c``, then ``t``
a comparison's random points                   :data:`COMPARISON_POINTS`
the ``workspace`` study's samples              none
=============================================  =====================================================

Bottom floor: imports nothing of pdmission's.
"""

from __future__ import annotations

import zlib

import numpy as np

COMPARISON_POINTS = 0xC0DE
"""The part naming a comparison's random points: a number rather than a name, so that the points drawn
for a seed are those drawn before the scheme was one."""


def seed_sequence(seed: int, *parts: str | int) -> np.random.SeedSequence:
    """The stream of ``parts`` under ``seed``: a name enters as its CRC-32, a number as itself."""
    words = [zlib.crc32(part.encode()) if isinstance(part, str) else int(part) for part in parts]
    return np.random.SeedSequence([int(seed), *words])


def seed_for(seed: int, *parts: str | int) -> int:
    """The stream of ``parts`` as one integer seed, for what takes an integer (a solver, a planner)."""
    return int(seed_sequence(seed, *parts).generate_state(1)[0])


def rng_for(seed: int, *parts: str | int) -> np.random.Generator:
    """The stream of ``parts`` as a generator, for a draw made here."""
    return np.random.default_rng(seed_sequence(seed, *parts))
