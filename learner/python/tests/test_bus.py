"""memtirl.bus: the Python trailer against the C library (both directions), replay and
tamper refusals, wire checks, and the generated LCM types."""
import os
import subprocess

import pytest

import memtirl
from memtirl import bus
from memtirl.msg import learn_request_t, learned_model_t, learned_behaviour_t

TOOL = os.environ.get("MEMTIRL_BUS_AUTH_TOOL")


@pytest.fixture()
def key_file(tmp_path):
    path = tmp_path / "bus.key"
    path.write_text(os.urandom(32).hex() + "\n")
    path.chmod(0o600)
    return str(path)


def request():
    r = learn_request_t()
    r.utime, r.seq, r.request_id, r.method, r.seed, r.max_clusters = 1, 2, 42, "memtirl", 7, 4
    return r


def c_tool(mode, key_file, channel, data):
    if not TOOL:
        pytest.skip("MEMTIRL_BUS_AUTH_TOOL not set (run under ctest)")
    return subprocess.run([TOOL, mode, key_file, channel], input=data, capture_output=True)


def test_python_signed_message_is_accepted_by_c(key_file):
    payload = request().encode()
    signed = bus.Signer(bus.load_key(key_file)).sign("LEARN_REQUEST", payload)
    r = c_tool("verify", key_file, "LEARN_REQUEST", signed)
    assert r.returncode == 0 and r.stderr.strip() == b"ok" and r.stdout == payload
    assert c_tool("verify", key_file, "LEARNED_MODEL", signed).stderr.strip() == b"bad_mac"
    tampered = bytearray(signed)
    tampered[10] ^= 1
    assert c_tool("verify", key_file, "LEARN_REQUEST", bytes(tampered)).stderr.strip() == b"bad_mac"


def test_c_signed_message_is_accepted_by_python(key_file):
    payload = request().encode()
    r = c_tool("sign", key_file, "LEARN_REQUEST", payload)
    assert r.returncode == 0
    v = bus.Verifier(bus.load_key(key_file))
    assert v.verify("LEARN_REQUEST", r.stdout) == ("ok", payload)
    assert v.verify("LEARN_REQUEST", r.stdout)[0] == "replayed"
    assert v.verify("OTHER", r.stdout)[0] == "bad_mac"
    assert bus.Verifier(os.urandom(32)).verify("LEARN_REQUEST", r.stdout)[0] == "bad_mac"
    assert v.verify("LEARN_REQUEST", payload)[0] == "unsigned"
    assert v.verify("LEARN_REQUEST", r.stdout[:-1] + b"\x02")[0] == "unknown_version"
    assert learn_request_t.decode(v.check_recorded("LEARN_REQUEST", r.stdout)[1]).request_id == 42


def test_window_and_age(key_file):
    key = bus.load_key(key_file)
    s, v = bus.Signer(key), bus.Verifier(key)
    msgs = [s.sign("X", b"m%d" % i) for i in range(5)]
    assert [v.verify("X", m)[0] for m in reversed(msgs)] == ["ok"] * 5
    assert v.verify("X", msgs[2])[0] == "replayed"
    # A message signed 60 s ago (sequence = signing time): refused by the age bound of 30 s.
    import struct
    import time
    hdr = struct.pack(">QQ", 99, time.time_ns() // 1000 - 60 * 10 ** 6)
    old = b"x" + hdr + bus._mac(key, b"X", hdr, b"x") + bus.MAGIC + bytes((bus.VERSION,))
    assert bus.Verifier(key).verify("X", old)[0] == "replayed"
    assert bus.Verifier(key, max_age_us=0).verify("X", old) == ("ok", b"x")


def test_key_file_checks(tmp_path, key_file):
    os.chmod(key_file, 0o644)
    with pytest.raises(ValueError, match="chmod 600"):
        bus.load_key(key_file)
    bad = tmp_path / "bad.key"
    bad.write_text("zz" * 32)
    bad.chmod(0o600)
    with pytest.raises(ValueError, match="hexadecimal"):
        bus.load_key(str(bad))
    with pytest.raises(ValueError):
        bus.load_key(str(tmp_path / "none"))


def test_wire_checks_and_types():
    payload = request().encode()
    assert memtirl.wire_check("learn_request_t", payload) == ("ok", "")
    reason, msg = memtirl.wire_check("learn_request_t", payload[:-3])
    assert reason == "short" and "learn_request_t" in msg
    assert memtirl.wire_check("learner_status_t", payload)[0] == "fingerprint"
    with pytest.raises(ValueError):
        memtirl.wire_check("no_such_t", payload)
    m = learned_model_t()
    b = learned_behaviour_t()
    b.name, b.num_features, b.weights = "pip", 2, [0.5, -0.5]
    b.num_states, b.policy = 3, [0, 1, -1]
    m.behaviours = [b]
    for f in m.__slots__:
        if f.startswith("num_behaviours"):
            setattr(m, f, 1)
    back = learned_model_t.decode(m.encode())
    assert list(back.behaviours[0].weights) == [0.5, -0.5] and back.behaviours[0].name == "pip"
    assert memtirl.wire_check("learned_model_t", m.encode())[0] == "ok"


def test_bus_url_rules_and_local_filter(key_file):
    with pytest.raises(ValueError, match="ttl"):
        bus.Bus("udpm://239.255.76.67:7683?ttl=1", bus.load_key(key_file))
    b = bus.Bus("udpm://239.255.76.67:7683?ttl=0", bus.load_key(key_file))
    assert b.local_filter is None
    b.subscribe("LEARNER_STATUS", learn_request_t, lambda c, m: None)
    assert b.local_filter is not None and b.local_filter.num_sockets >= 1
