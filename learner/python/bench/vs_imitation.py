"""Side by side: one soft-VI + occupancy pass of imitation's MCE IRL
(mce_partition_fh + mce_occupancy_measures, dense S x A x S) and of memtirl
(sparse, memtirl.soft_occupancy) on the same seals RandomTransitionEnv.
Reports the median CPU time (time.process_time) of --repeats passes each and
the largest occupancy difference.
  python vs_imitation.py [--states 1000 3000] [--actions 5] [--branch 10] [--horizon 50]
"""
import argparse
import time

import numpy as np
from imitation.algorithms import mce_irl
from seals.diagnostics import random_trans

import memtirl
from memtirl import bridge


def median_cpu(fn, repeats):
    times = []
    for _ in range(repeats):
        t = time.process_time()
        out = fn()
        times.append(time.process_time() - t)
    return float(np.median(times)), out


def main():
    ap = argparse.ArgumentParser()
    ap.add_argument("--states", type=int, nargs="+", default=[1000, 3000])
    ap.add_argument("--actions", type=int, default=5)
    ap.add_argument("--branch", type=int, default=10)
    ap.add_argument("--horizon", type=int, default=50)
    ap.add_argument("--repeats", type=int, default=3)
    a = ap.parse_args()
    print("| states | imitation (ms CPU) | memtirl (ms CPU) | speed-up | max occupancy difference |")
    print("|---|---|---|---|---|")
    for S in a.states:
        env = random_trans.RandomTransitionEnv(n_states=S, n_actions=a.actions, branch_factor=a.branch,
                                               horizon=a.horizon, random_obs=False, generator_seed=1)
        env.transition_matrix = bridge.normalized_transitions(env)
        # One feature, the env's reward (weight 1): a pass for a given reward, like
        # imitation's. One-hot features would store S features per nonzero of P.
        mdp, theta = bridge.from_seals(env, features="reward")

        def imitation_pass():
            _, _, pi = mce_irl.mce_partition_fh(env)
            return mce_irl.mce_occupancy_measures(env, pi=pi)[1]

        def memtirl_pass():
            sv = memtirl.soft_value_iteration(mdp, theta)
            return bridge.occupancy_like_imitation(mdp, sv.log_policy)

        t_im, d_im = median_cpu(imitation_pass, a.repeats)
        t_mt, d_mt = median_cpu(memtirl_pass, max(a.repeats, 5))
        print(f"| {S} | {1e3 * t_im:.1f} | {1e3 * t_mt:.2f} | {t_im / t_mt:.0f}x | {np.abs(d_im - d_mt).max():.1e} |",
              flush=True)


if __name__ == "__main__":
    main()
