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
    # Version 1 (HMAC-SHA256) and an unknown 3 are both refused as such.
    assert v.verify("LEARN_REQUEST", r.stdout[:-1] + b"\x01")[0] == "unknown_version"
    assert v.verify("LEARN_REQUEST", r.stdout[:-1] + b"\x03")[0] == "unknown_version"
    assert learn_request_t.decode(v.check_recorded("LEARN_REQUEST", r.stdout)[1]).request_id == 42


def test_primitives_match_published_vectors():
    k = bytes(range(32))
    # RFC 8439, 2.3.2 (ChaCha20 block), 2.5.2 (Poly1305); draft-irtf-cfrg-xchacha-03, 2.2.1 (HChaCha20).
    assert bus._chacha20_block(k, 1, bytes.fromhex("000000090000004a00000000")).hex() == (
        "10f1e7e4d13b5915500fdd1fa32071c4c7d1f4c733c068030422aa9ac3d46c4e"
        "d2826446079faa0914c2d705d98b02a2b5129cd1de164eb9cbd083e8a2503c4e")
    assert bus._hchacha20(k, bytes.fromhex("000000090000004a0000000031415927")).hex() == (
        "82413b4227b27bfed30e42508a877d73a0f9e4d58a74a853c12ec41326d3ecdc")
    otk = bytes.fromhex("85d6be7857556d337f4452fe42d506a80103808afb0db2fd4abff6af4149f51b")
    assert bus._poly1305(otk, b"Cryptographic Forum Research Group").hex() == "a8061dc1305136c6c22b8baf0c0127a9"


def test_every_length_agrees_with_c(key_file):
    # Poly1305's final partial block and the 16-byte alignment of the pieces:
    # payload lengths 0..40 and a 3,054-byte demonstration, signed by C.
    v = bus.Verifier(bus.load_key(key_file))
    for n in list(range(41)) + [3054]:
        payload = bytes((i * 37 + 11) & 0xFF for i in range(n))
        r = c_tool("sign", key_file, "DEMONSTRATION", payload)
        assert r.returncode == 0
        assert v.verify("DEMONSTRATION", r.stdout) == ("ok", payload), n


def test_window_and_age(key_file):
    key = bus.load_key(key_file)
    import struct
    import time

    # Chosen sequences: the window is 128 sequence numbers (microseconds of
    # signing time), and a pure-Python signature takes longer than that.
    base = time.time_ns() // 1000
    v = bus.Verifier(key)

    def signed(sender, seq, payload):
        hdr = struct.pack(">QQ", sender, seq)
        return payload + hdr + bus._mac(key, b"X", hdr, payload) + bus.MAGIC + bytes((bus.VERSION,))

    msgs = [signed(7, base + i, b"m%d" % i) for i in range(5)]
    assert [v.verify("X", m)[0] for m in reversed(msgs)] == ["ok"] * 5
    assert v.verify("X", msgs[2])[0] == "replayed"
    assert v.verify("X", signed(7, base + 4 - 128, b"old"))[0] == "replayed"
    s = bus.Signer(key)
    assert [v.verify("X", s.sign("X", b"n%d" % i))[0] for i in range(3)] == ["ok"] * 3
    # A message signed 60 s ago (sequence = signing time): refused by the age bound of 30 s.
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
