"""Ray example: a controller × seed sweep of the highway100 scenario as Ray tasks.

Start a local cluster first (or let `ray.init()` start one in this process):

    ray start --head --num-cpus 2
    python python/examples/ray_sweep.py [--address auto] [OUT.csv]
    ray stop

The cases run in chunks (four per CPU of the cluster); every case is seeded from its own
parameters, so the table equals the in-process `sttrack.sweep(...)` and `sttrack sweep`'s
results.csv.
"""

import argparse
import time

import ray

import sttrack

p = argparse.ArgumentParser()
p.add_argument("--address", default=None, help="Ray cluster address (`auto` for a running `ray start`)")
p.add_argument("--num-cpus", type=int, default=2, help="CPUs of an in-process local cluster")
p.add_argument("out", nargs="?", default="sweep_results.csv")
a = p.parse_args()

if a.address:
    ray.init(address=a.address)
else:
    ray.init(num_cpus=a.num_cpus, include_dashboard=False)
start = time.perf_counter()
grid = "controller=paper,stanley,pure-pursuit; seed=1..8"
df = sttrack.sweep("highway100", grid, executor="ray", set={"dt": 0.02})
elapsed = time.perf_counter() - start
ray.shutdown()

df.to_csv(a.out, index=False)
table = df.groupby("controller")[["lead_lag_max_abs", "lateral_max_abs"]].mean()
print(table.to_string())
print(f"{len(df)} cases ({(df.status == 'ok').sum()} ok) on Ray in {elapsed:.2f} s -> {a.out}")
