"""Observation and action spaces with the attributes Gymnasium and PettingZoo use (shape, dtype,
n, sample(), contains()). When gymnasium is importable, its own classes are used instead."""
import numpy as np

try:  # pragma: no cover - not a Debian package here
    from gymnasium.spaces import Box, Dict, Discrete  # noqa: F401
    REAL_GYMNASIUM = True
except ImportError:
    REAL_GYMNASIUM = False

    class Space:
        def __init__(self, shape, dtype, seed=None):
            self.shape = shape
            self.dtype = np.dtype(dtype) if dtype is not None else None
            self.np_random = np.random.default_rng(seed)

        def seed(self, seed=None):
            self.np_random = np.random.default_rng(seed)
            return [seed]

        def __contains__(self, x):
            return self.contains(x)

    class Discrete(Space):
        """{0, ..., n - 1}; sample(mask) draws among the entries with mask 1."""

        def __init__(self, n, seed=None):
            super().__init__((), np.int64, seed)
            self.n = int(n)
            self.start = 0

        def sample(self, mask=None):
            if mask is None:
                return int(self.np_random.integers(self.n))
            return int(self.np_random.choice(self._allowed(mask)))

        def _allowed(self, mask):
            """The actions a mask allows: int8/bool/integer 0 or 1, shape (n,), at least one 1
            (an all-zero mask is an agent that does not decide: step it with None)."""
            if isinstance(mask, (str, bytes)) or not hasattr(mask, "__len__"):
                raise TypeError(f"sample: mask = {mask!r}: an int8 array of shape ({self.n},)")
            m = np.asarray(mask)
            if m.dtype != np.bool_ and not np.issubdtype(m.dtype, np.integer):
                raise TypeError(f"sample: mask of dtype {m.dtype}: an int8 array of 0 and 1")
            if m.shape != (self.n,):
                raise ValueError(f"sample: mask of shape {m.shape}: must be ({self.n},), one entry "
                                 "per action")
            if not np.isin(m, (0, 1)).all():
                raise ValueError("sample: mask: every entry must be 0 or 1")
            allowed = np.flatnonzero(m == 1)
            if not allowed.size:
                raise ValueError("sample: mask allows no action (all zero): an agent that does "
                                 "not decide is stepped with None")
            return allowed

        def contains(self, x):
            if isinstance(x, (bool, np.bool_)):
                return False
            if isinstance(x, (int, np.integer)):
                return 0 <= int(x) < self.n
            return False

        def __repr__(self):
            return f"Discrete({self.n})"

    class Box(Space):
        def __init__(self, low, high, shape, dtype=np.float32, seed=None):
            super().__init__(tuple(shape), dtype, seed)
            self.low = np.full(self.shape, low, dtype=self.dtype)
            self.high = np.full(self.shape, high, dtype=self.dtype)

        def sample(self):
            if np.issubdtype(self.dtype, np.integer):
                return self.np_random.integers(self.low, self.high, endpoint=True).astype(self.dtype)
            lo = np.where(np.isfinite(self.low), self.low, -1e3)
            hi = np.where(np.isfinite(self.high), self.high, 1e3)
            return self.np_random.uniform(lo, hi).astype(self.dtype)

        def contains(self, x):
            x = np.asarray(x)
            return (x.shape == self.shape and x.dtype == self.dtype
                    and bool(np.all(x >= self.low)) and bool(np.all(x <= self.high)))

        def __repr__(self):
            return f"Box({self.low.min()}, {self.high.max()}, {self.shape}, {self.dtype})"

    class Dict(Space):
        def __init__(self, spaces, seed=None):
            super().__init__(None, None, seed)
            self.spaces = dict(spaces)

        def __getitem__(self, key):
            return self.spaces[key]

        def sample(self):
            return {k: s.sample() for k, s in self.spaces.items()}

        def contains(self, x):
            return (isinstance(x, dict) and x.keys() == self.spaces.keys()
                    and all(s.contains(x[k]) for k, s in self.spaces.items()))

        def __repr__(self):
            return "Dict(" + ", ".join(f"{k}: {s!r}" for k, s in self.spaces.items()) + ")"
