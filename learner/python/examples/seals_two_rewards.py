#!/usr/bin/env python3
"""ME-MTIRL on demonstrations from two reward functions of one seals environment.

A seals RandomTransitionEnv gives the dynamics and the observation features;
two experts with different linear rewards of those features act soft-optimally
(the maximum causal entropy policy, as imitation's MCE IRL assumes). Their
demonstrations, mixed and unlabeled, go through imitation's Trajectory type
(when imitation is installed) and back, and ME-MTIRL must find two behaviours,
assign the demonstrations to them, and give back each learned reward as a
seals reward_matrix.

usage: seals_two_rewards.py [--states 40] [--demos 40] [--seed 1]
needs: seals (pip install seals); imitation optional (pip install imitation)
"""
import argparse

import numpy as np
from seals.diagnostics import random_trans

import memtirl
from memtirl import bridge


def sample(mdp, log_policy, n, rng, label):
    """n trajectories of the time-varying soft policy (rows x T log-probabilities)."""
    T = log_policy.shape[1]
    pi = bridge.policy_like_imitation(mdp, log_policy)        # T x S x A
    P = memtirl.dense_transitions(mdp)
    out = []
    for _ in range(n):
        s = rng.choice(mdp.num_states, p=mdp.start)
        states, acts = [int(s)], []
        for t in range(T):
            a = rng.choice(mdp.num_actions, p=pi[t, s])
            s = rng.choice(mdp.num_states, p=P[s, a])
            acts.append(int(a))
            states.append(int(s))
        out.append((states, acts, label))
    return out


def main():
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("--states", type=int, default=40)
    ap.add_argument("--demos", type=int, default=40)
    ap.add_argument("--seed", type=int, default=1)
    a = ap.parse_args()
    rng = np.random.default_rng(a.seed)

    env = random_trans.RandomTransitionEnv(n_states=a.states, n_actions=3, branch_factor=4, horizon=15,
                                           random_obs=True, obs_dim=4, generator_seed=a.seed)
    env.transition_matrix = bridge.normalized_transitions(env)
    mdp, _ = bridge.from_seals(env, features="observation")
    truths = [np.array([2.0, -1.0, 0.0, 0.5]), np.array([-1.5, 0.0, 2.0, -0.5])]

    demos = []
    for b, theta in enumerate(truths):
        sv = memtirl.soft_value_iteration(mdp, theta)
        demos += sample(mdp, sv.log_policy, a.demos // 2, rng, b)
    order = rng.permutation(len(demos))
    demos = [demos[i] for i in order]
    labels = [d[2] for d in demos]
    trajs = [memtirl.Trajectory(s, act, id=i) for i, (s, act, _) in enumerate(demos)]  # unlabeled
    try:
        trajs = bridge.from_imitation(bridge.to_imitation(trajs))
        print(f"{len(trajs)} demonstrations, through imitation.data.types.Trajectory and back")
    except ImportError:
        print(f"{len(trajs)} demonstrations (imitation not installed: its Trajectory round trip skipped)")

    r = memtirl.learn("memtirl", mdp, trajs, seed=a.seed)
    print(f"ME-MTIRL: {r.num_behaviours} behaviours, mixture {np.round(r.mixture, 3)}, "
          f"{r.iterations} iterations, {r.seconds:.2f} s")
    print(f"ARI {memtirl.adjusted_rand_index(labels, r.assignment.tolist()):.3f}, "
          f"NMI {memtirl.normalized_mutual_information(labels, r.assignment.tolist()):.3f}")
    for d, w in enumerate(r.weights):
        reward = bridge.state_reward(mdp, w)  # seals' reward_matrix of behaviour d
        corr = [np.corrcoef(reward, env.observation_matrix @ t)[0, 1] for t in truths]
        print(f"behaviour {d}: weights {np.round(w, 2)}, reward correlation with expert 0/1: "
              f"{corr[0]:+.2f} / {corr[1]:+.2f}")
    ile = memtirl.matched_inverse_learning_error(mdp, truths, labels, list(r.weights), r.assignment.tolist())
    print(f"matched ILE {ile.mean.ile:.3f} ({ile.mean.ile_pct:.1f} % of |V*|)")


if __name__ == "__main__":
    main()
