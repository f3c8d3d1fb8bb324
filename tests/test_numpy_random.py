"""The port of numpy's SeedSequence (vectorised over paths), PCG64 and standard_normal
(compiled) in srkmk._numpy_random against numpy itself, bit for bit: the Brownian increments
of every published number come from these streams."""
import numpy as np
import pytest

from srkmk import _jit, _numpy_random as R

compiled = pytest.mark.skipif(not _jit.AVAILABLE, reason="PCG64 and the normals are compiled only with numba")

ROOTS = {
    "int": np.random.SeedSequence(0),
    "int 12345": np.random.SeedSequence(12345),
    "128-bit entropy": np.random.SeedSequence(2**100 + 7),
    "sequence entropy": np.random.SeedSequence([1, 2**40, 3]),
    "longer than the pool": np.random.SeedSequence(list(range(9))),
    "spawned child": np.random.SeedSequence(5).spawn(3)[2],
    "fresh OS entropy": np.random.SeedSequence(),
}


def numpy_words(root, paths, suffix=(), pool_size=R.POOL_SIZE):
    return np.stack([np.random.SeedSequence(root.entropy, spawn_key=root.spawn_key + (p,) + suffix,
                                            pool_size=pool_size).generate_state(4, np.uint64) for p in paths])


def ported_words(root, paths, suffix=(), pool_size=R.POOL_SIZE):
    return R.child_words(root, paths, suffix, pool_size=pool_size)


@pytest.mark.parametrize("name", ROOTS)
@pytest.mark.parametrize("suffix", [(), (1,), (1, 4), (2**33,)])
@pytest.mark.parametrize("paths", [range(0, 5), range(2**32 - 2, 2**32 + 2)])  # indices of one word; of one and two
def test_seed_sequence_children_equal_numpy(name, suffix, paths):
    root = ROOTS[name]
    assert np.array_equal(ported_words(root, paths, suffix), numpy_words(root, paths, suffix))


def test_seed_sequence_pool_size_is_honoured():
    root = np.random.SeedSequence(77)
    paths = range(3)
    eight = ported_words(root, paths, pool_size=8)
    assert np.array_equal(eight, numpy_words(root, paths, pool_size=8))
    assert not np.array_equal(eight, ported_words(root, paths))  # the check can fail


def compiled_states(root, paths):
    return R.pcg64_states(ported_words(root, paths), np.empty((4, len(paths)), np.uint64))


def numpy_generators(root, paths):
    return [np.random.Generator(np.random.PCG64(np.random.SeedSequence(root.entropy, spawn_key=root.spawn_key + (p,))))
            for p in paths]


def state_ints(states, k):
    return int(states[0, k]) << 64 | int(states[1, k]), int(states[2, k]) << 64 | int(states[3, k])


@compiled
@pytest.mark.parametrize("name", ROOTS)
def test_pcg64_seeding_equals_numpy(name):
    paths = range(10, 20)
    states = compiled_states(ROOTS[name], paths)
    for k, g in enumerate(numpy_generators(ROOTS[name], paths)):
        s = g.bit_generator.state["state"]
        assert state_ints(states, k) == (s["state"], s["inc"])


@compiled
@pytest.mark.parametrize("n_paths, shape", [(1, (45,)), (7, (33, 2, 1)), (65, (16, 2, 3)), (130, (20000, 2, 1))])
def test_standard_normals_equal_numpy_over_blocks(n_paths, shape):
    """Two blocks in a row, for partial lanes, a tile width that does not divide the row, and
    2.6 million normals (130 paths), enough to take the ziggurat's wedge and tail branches."""
    root = np.random.SeedSequence(2026)
    paths = range(3, 3 + n_paths)
    states = compiled_states(root, paths)
    generators = numpy_generators(root, paths)
    out = np.empty((n_paths,) + shape)
    for _ in range(2):
        R.standard_normals(states, out.reshape(n_paths, -1))
        expected = np.stack([g.standard_normal(shape) for g in generators])
        assert np.array_equal(out, expected)
    for k, g in enumerate(generators):  # the same number of draws consumed
        assert state_ints(states, k)[0] == g.bit_generator.state["state"]["state"]
    if out.size > 10**6:
        tail = np.abs(out) > R._NOR_R  # only the tail branch makes these
        assert tail.sum() > 100, tail.sum()


@compiled
def test_standard_normals_check_can_fail():
    """A stream one draw ahead gives other numbers (the comparisons above are not vacuous)."""
    root = np.random.SeedSequence(1)
    states = compiled_states(root, range(2))
    g = numpy_generators(root, range(2))[0]
    g.bit_generator.advance(1)
    out = R.standard_normals(states, np.empty((2, 8)))
    assert not np.array_equal(out[0], g.standard_normal(8))
