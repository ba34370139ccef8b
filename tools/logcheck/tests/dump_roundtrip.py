#!/usr/bin/env python3
"""memtirl-log-decode --dump round trip: every JSON line must equal, field by
field, the message the lcm-gen Python bindings decode from the same log event
(bindings generated into a temporary directory from lcmtypes/*.lcm); refused
events (no type, failed wire check) must be named on stderr and not printed.
usage: dump_roundtrip.py DUMP_BIN SAMPLE_LOG_BIN LCMTYPES_DIR"""
import importlib
import json
import math
import os
import struct
import subprocess
import sys
import tempfile


def read_log(path):
    with open(path, "rb") as f:
        data = f.read()
    pos, out = 0, []
    while pos < len(data):
        sync, num, t, clen, dlen = struct.unpack_from(">IqqII", data, pos)
        assert sync == 0xEDA1DA01, "bad sync at %d" % pos
        pos += 28
        ch = data[pos:pos + clen].decode()
        pos += clen
        out.append((num, t, ch, data[pos:pos + dlen]))
        pos += dlen
    return out


def same(js, py, where):
    if isinstance(py, (list, tuple)):
        assert isinstance(js, list) and len(js) == len(py), where
        for i, (a, b) in enumerate(zip(js, py)):
            same(a, b, "%s[%d]" % (where, i))
    elif isinstance(py, float):
        if math.isnan(py) or math.isinf(py):
            assert js is None, where
        else:
            assert js == py, "%s: %r != %r" % (where, js, py)
    elif isinstance(py, bool):
        assert js is py, where
    elif isinstance(py, bytes):
        same(js, list(py), where)
    elif isinstance(py, (int, str)):
        assert js == py, "%s: %r != %r" % (where, js, py)
    else:  # nested struct
        assert isinstance(js, dict), where
        for name in py.__slots__:
            assert name in js, "%s.%s missing" % (where, name)
            same(js[name], getattr(py, name), where + "." + name)
        assert set(js) == set(py.__slots__), where


def main():
    dump, sample, lcmdir = sys.argv[1:4]
    tmp = tempfile.mkdtemp(prefix="dumprt")
    lcms = sorted(os.path.join(lcmdir, f) for f in os.listdir(lcmdir) if f.endswith(".lcm"))
    subprocess.check_call(["lcm-gen", "-p", "--ppath", tmp] + lcms)
    sys.path.insert(0, tmp)
    log = os.path.join(tmp, "s.lcmlog")
    subprocess.check_call([sample, log, "6"])
    r = subprocess.run([dump, "--dump-all", "--no-auth", log], capture_output=True, text=True)
    assert r.returncode == 1, "refused events must give exit 1, got %d" % r.returncode
    assert "(JUNK): no memtirl type" in r.stderr and "(BAD):" in r.stderr, r.stderr
    lines = [json.loads(l) for l in r.stdout.splitlines()]
    events = {e[0]: e for e in read_log(log)}
    checked = 0
    for j in lines:
        num, t, ch, data = events[j["event"]]
        assert j["log_utime"] == t and j["channel"] == ch
        assert ch.startswith("T_"), ch
        cls = getattr(importlib.import_module("memtirl." + ch[2:]), ch[2:])
        assert j["type"] == "memtirl." + ch[2:]
        same(j["msg"], cls.decode(data), ch)
        checked += 1
    ntypes = len(lcms)
    assert checked == 6 * ntypes, "%d of %d events dumped" % (checked, 6 * ntypes)
    # One channel only: exit 0 and nothing else printed.
    r = subprocess.run([dump, "--dump", "T_world_state_t", "--no-auth", log], capture_output=True, text=True)
    assert r.returncode == 0 and len(r.stdout.splitlines()) == 6, (r.returncode, r.stderr)
    print("dump round trip: %d events of %d types equal the Python bindings' decode" % (checked, ntypes))


if __name__ == "__main__":
    main()
