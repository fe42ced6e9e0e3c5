"""Observation and action spaces: Gymnasium's when it is installed, else small ones of our own
with the same attributes and methods (shape, dtype, n, seed, sample(mask), contains)."""

import numpy as np

try:  # pragma: no cover - depends on the machine
    from gymnasium.spaces import Box, Discrete  # noqa: F401
    GYMNASIUM = True
except ImportError:
    GYMNASIUM = False

    class _Space:
        def __init__(self, shape, dtype, seed=None):
            self.shape = tuple(shape)
            self.dtype = np.dtype(dtype)
            self._np_random = np.random.default_rng(seed)

        def seed(self, seed=None):
            self._np_random = np.random.default_rng(seed)
            return [seed]

        @property
        def np_random(self):
            return self._np_random

    class Discrete(_Space):
        """Integers start .. start + n - 1 (here: node ids)."""

        def __init__(self, n, seed=None, start=0):
            super().__init__((), np.int64, seed)
            self.n = int(n)
            self.start = int(start)

        def sample(self, mask=None):
            """A uniform value; with mask (n int8 entries, 1 = allowed) among the allowed ones,
            or `start` when none is allowed (Gymnasium's convention)."""
            if mask is None:
                return int(self.start + self._np_random.integers(self.n))
            allowed = np.flatnonzero(np.asarray(mask))
            if allowed.size == 0:
                return self.start
            return int(self.start + allowed[self._np_random.integers(allowed.size)])

        def contains(self, x):
            try:
                v = int(x)
            except (TypeError, ValueError):
                return False
            if isinstance(x, (float, np.floating)) and v != x:
                return False
            return self.start <= v < self.start + self.n

        __contains__ = contains

        def __eq__(self, other):
            return isinstance(other, Discrete) and (self.n, self.start) == (other.n, other.start)

        def __repr__(self):
            return "Discrete(%d)" % self.n

    class Box(_Space):
        """Arrays of `shape` with low <= x <= high."""

        def __init__(self, low, high, shape, dtype=np.float32, seed=None):
            super().__init__(shape, dtype, seed)
            self.low = np.full(self.shape, low, dtype=self.dtype)
            self.high = np.full(self.shape, high, dtype=self.dtype)

        def sample(self, mask=None):
            return self._np_random.uniform(self.low, self.high, self.shape).astype(self.dtype)

        def contains(self, x):
            x = np.asarray(x)
            return (x.shape == self.shape and np.can_cast(x.dtype, self.dtype) and
                    bool(np.all(x >= self.low)) and bool(np.all(x <= self.high)))

        __contains__ = contains

        def __eq__(self, other):
            return (isinstance(other, Box) and self.shape == other.shape and
                    np.array_equal(self.low, other.low) and np.array_equal(self.high, other.high))

        def __repr__(self):
            return "Box(%s, %s, %s, %s)" % (self.low.min(), self.high.max(), self.shape,
                                            self.dtype)
