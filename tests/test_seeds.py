"""The one seeding scheme: a stream per run seed and parts, independent of everything else."""

import numpy as np

from pdmission.seeds import COMPARISON_POINTS, rng_for, seed_for, seed_sequence


def test_the_same_parts_give_the_same_stream_and_other_parts_another():
    assert seed_for(2025, "lm", 0) == seed_for(2025, "lm", 0)
    others = {seed_for(2025, "lm", 1), seed_for(2025, "cm-sa", 0), seed_for(2026, "lm", 0), seed_for(2025, "lm", 0)}
    assert len(others) == 4
    a, b = rng_for(7, "ae", "front", 0, 1).random(4), rng_for(7, "ae", "front", 0, 2).random(4)
    assert not np.array_equal(a, b)
    np.testing.assert_array_equal(rng_for(7, "ae", "front", 0, 1).random(4), a)


def test_a_seed_is_a_nonnegative_integer_a_solver_can_take():
    seed = seed_for(0, "stpso-bp", 3)
    assert isinstance(seed, int) and 0 <= seed < 2**32
    np.random.default_rng(seed)


def test_a_name_enters_as_its_crc32_and_a_number_as_itself():
    import zlib

    assert seed_sequence(5, "lm", 2).entropy == [5, zlib.crc32(b"lm"), 2]
    assert seed_sequence(5, COMPARISON_POINTS).entropy == [5, COMPARISON_POINTS]


def test_no_parts_is_the_plain_seed():
    np.testing.assert_array_equal(rng_for(11).random(3), np.random.default_rng(11).random(3))
