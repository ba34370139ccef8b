"""Python-over-C++ overhead of one solver call: memtirl.soft_occupancy (soft VI +
forward pass over the horizon, weights 0.1) from Python against the same calls
in C++ (memtirl_python_overhead_bench), median CPU time of REPEATS each.
  python solve_overhead.py BUILD_DIR (onion | MDP_FILE) [REPEATS]
"""
import subprocess
import sys
import time

import numpy as np

import memtirl


def main():
    build, src = sys.argv[1], sys.argv[2]
    repeats = int(sys.argv[3]) if len(sys.argv) > 3 else 51
    mdp = memtirl.onion_mdp() if src == "onion" else memtirl.load_mdp(src)
    theta = np.full(mdp.num_features, 0.1)
    times = []
    for _ in range(repeats):
        t = time.process_time()
        _, vis = memtirl.soft_occupancy(mdp, theta)
        times.append(time.process_time() - t)
    py = float(np.median(times))
    out = subprocess.run([f"{build}/bin/memtirl_python_overhead_bench", src, str(repeats)],
                         capture_output=True, text=True, check=True).stdout.split()
    cpp, check = float(out[0]), float(out[1])
    assert abs(check - vis.features.sum()) <= 1e-9 * max(1.0, abs(check)), (check, vis.features.sum())
    print(f"{src}: S={mdp.num_states} rows={mdp.num_rows} nnz={mdp.num_nonzeros} T={mdp.horizon}: "
          f"Python {1e3 * py:.3f} ms, C++ {1e3 * cpp:.3f} ms CPU (median of {repeats}), "
          f"overhead {100 * (py / cpp - 1):+.1f} %")


if __name__ == "__main__":
    main()
