"""One unbounded world per seed: with an explicit world_scale a bigger map extends the same
landscape, and windows can be cut anywhere, negative offsets included.

Run: python examples/unbounded_world.py
"""

import numpy as np

import anisoterrain as at

model = at.FBS(0.6, sigma=150.0)
small = at.generate(model, 512, seed=42, world_scale=1024)
large = at.generate(model, 2048, seed=42, world_scale=1024)
assert np.array_equal(small.values, large.values[:512, :512])

# Far away, west and north of the origin: computed without computing anything in between.
far = at.generate(model, 512, seed=42, world_scale=1024, window=(-(10**7), -3 * 10**7, 256, 256))
print(
    f"far window at x = {float(far.x[0]) / 1000:.0f} km, y = {float(far.y[0]) / 1000:.0f} km; "
    f"relief {float(far.max() - far.min()):.0f} m"
)
