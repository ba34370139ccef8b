#!/usr/bin/env python3
"""Asks a running memtirl-learner to learn, from Python, over the signed bus.

Subscribes to LEARNER_STATUS and LEARNED_MODEL, sends one LEARN_REQUEST when
the daemon's first status arrives, prints the daemon's progress, and prints the
model answering this request. Every message is signed and every received one
verified (XChaCha20-Poly1305 trailer, replay window, wire check) by memtirl.bus, like the C
processes do.

usage: lcm_learn_request.py [--lcm-url URL] [--key-file FILE | --no-auth]
                            [--method memtirl] [--seed N] [--max-clusters N] [--timeout S]
  --lcm-url URL      LCM URL, ttl=0 (default $LCM_DEFAULT_URL or udpm://239.255.76.67:7667?ttl=0)
  --key-file FILE    bus key (default $MEMTIRL_KEY_FILE); created by build/bin/memtirl-bus-key
  --no-auth          send unsigned messages and accept unsigned ones (debugging only)
  --method NAME      memtirl, emmlirl, dpmbirl or maxent (default memtirl)
  --seed N, --max-clusters N (0 = method default)
  --timeout S        give up after S seconds (default 120)
channels: LEARNER_STATUS, LEARNED_MODEL (in), LEARN_REQUEST (out)
exit codes (README "Exit codes"): 0 model OK, 1 model failed or cancelled,
64 usage, 66 key file unreadable, 69 LCM unavailable, 75 timeout, 130 SIGINT
"""
import argparse
import os
import secrets
import sys
import time

from memtirl import bus
from memtirl.msg import learn_request_t, learned_model_t, learner_status_t


def main() -> int:
    ap = argparse.ArgumentParser(
        description=__doc__.split("\n\n")[0] + "\n\n" + __doc__.split("\n\n")[1],
        epilog="channels: LEARNER_STATUS, LEARNED_MODEL (in), LEARN_REQUEST (out)\n"
               "exit codes (README \"Exit codes\"): 0 model OK, 1 model failed or cancelled, 64 usage,\n"
               "66 key file unreadable, 69 LCM unavailable, 75 timeout, 130 SIGINT",
        formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--lcm-url", default=os.environ.get("LCM_DEFAULT_URL", "udpm://239.255.76.67:7667?ttl=0"),
                    help="LCM URL with ttl=0 (default $LCM_DEFAULT_URL or udpm://239.255.76.67:7667?ttl=0)")
    ap.add_argument("--key-file", default=os.environ.get("MEMTIRL_KEY_FILE"),
                    help="bus key (default $MEMTIRL_KEY_FILE); created by build/bin/memtirl-bus-key FILE")
    ap.add_argument("--no-auth", action="store_true", help="unsigned messages both ways (debugging only)")
    ap.add_argument("--method", default="memtirl", help="memtirl, emmlirl, dpmbirl or maxent (default memtirl)")
    ap.add_argument("--seed", type=int, default=1, help="seed of the run (default 1)")
    ap.add_argument("--max-clusters", type=int, default=0, help="0 = the method's default")
    ap.add_argument("--timeout", type=float, default=120.0, help="seconds to wait for the model (default 120)")
    try:
        a = ap.parse_args()
    except SystemExit as e:
        return 0 if e.code == 0 else 64
    if not a.no_auth and not a.key_file:
        print("give --key-file FILE (or MEMTIRL_KEY_FILE), or --no-auth", file=sys.stderr)
        return 64
    try:
        key = None if a.no_auth else bus.load_key(a.key_file)
    except ValueError as e:
        print(e, file=sys.stderr)
        return 66
    try:
        b = bus.Bus(a.lcm_url, key)
    except (OSError, ValueError, RuntimeError) as e:
        print(f"cannot create LCM for {a.lcm_url}: {e}", file=sys.stderr)
        return 69

    request_id = secrets.randbits(62)
    state = {"sent": False, "model": None}

    def on_status(channel, s):
        if not state["sent"]:
            req = learn_request_t()
            req.utime = time.time_ns() // 1000
            req.seq, req.request_id, req.method = 1, request_id, a.method
            req.if_busy, req.seed, req.max_clusters = learn_request_t.IF_BUSY_QUEUE, a.seed, a.max_clusters
            b.publish("LEARN_REQUEST", req)
            state["sent"] = True
            print(f"sent LEARN_REQUEST {request_id} ({a.method}); daemon holds {s.demonstrations_held} demonstrations")
        elif s.request_id == request_id and s.state == learner_status_t.STATE_LEARNING:
            print(f"  iteration {s.iteration} objective {s.objective:.6g} clusters {s.clusters} "
                  f"progress {100 * s.progress:.0f} %")

    def on_model(channel, m):
        if m.request_id == request_id:
            state["model"] = m

    b.subscribe("LEARNER_STATUS", learner_status_t, on_status)
    b.subscribe("LEARNED_MODEL", learned_model_t, on_model)
    deadline = time.monotonic() + a.timeout
    try:
        while state["model"] is None:
            left = deadline - time.monotonic()
            if left <= 0:
                print(f"no model within {a.timeout} s (refused: {b.refused})", file=sys.stderr)
                return 75
            b.handle(min(left, 0.5))
    except KeyboardInterrupt:
        return 130
    m = state["model"]
    if m.status != learned_model_t.STATUS_OK:
        print(f"model {m.model_id}: FAILED: {m.error}")
        return 1
    print(f"model {m.model_id}: OK, {m.num_behaviours} behaviours, {m.num_demos} demonstrations, "
          f"{m.iterations} iterations, {m.seconds:.2f} s")
    for i, beh in enumerate(m.behaviours):
        w = " ".join(f"{x:+.3f}" for x in beh.weights)
        print(f"behaviour-{i}: mixture {beh.mixture_weight:.3f}, {beh.num_assigned} demonstrations, weights {w}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
