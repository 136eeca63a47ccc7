# %%
# Parameters (full profile; papermill overrides them for the smoke profile).
profile = "full"
output_dir = ""   # where CSV results go; "" = build/results
n_bench = 30      # repetitions per benchmark

# %% [markdown]
# # Performance
#
# Every speed target of the project is checked here, by measurement on the machine that
# builds the book (never by a timed unit test). Each row gives the figure and its target.

# %%
from pathlib import Path

import pandas as pd
from IPython.display import display

from repro import benchmarks, paths

out = Path(output_dir) if output_dir else paths.build_dir() / "results"
out.mkdir(parents=True, exist_ok=True)
print("machine:", benchmarks.machine())

# %% [markdown]
# ## Scan generation (chapter 1)
#
# Sampling a 10-object scene, rendering it, exact ground truth and noise.
# Target: at least 10 scans per second on 2 cores.

# %%
scans = benchmarks.bench_scans(n=n_bench)
display(scans)

# %%
table = pd.concat([scans], ignore_index=True)
table.to_csv(out / "benchmarks.csv", index=False)
