"""Signed messages on the memtirl LCM bus, from Python.

Every memtirl message carries a trailer after its LCM encoding
(common/bus/include/memtirl/bus_auth.h, docs/security.md):

    [LCM payload][sender u64][sequence u64][Poly1305 tag 16 bytes]["MTA1"][version u8 = 2]

integers big-endian; the tag is Poly1305 (RFC 8439) over
b"memtirl-bus-auth" || version || len(channel) || channel || sender || sequence || payload
under a one-time key: the first 32 bytes of XChaCha20's keystream under the
256-bit bus key with the nonce sender || sequence || 8 zero bytes. ChaCha20,
HChaCha20 and Poly1305 are written out below from their specifications (the
standard library has none of them; a unit test checks each against its
published vector), so the cross-check against the C library (libsodium) in
both directions compares two implementations. This module keeps the same
replay window as the C library, and Bus wraps the
PyPI `lcm` package so that every received message is verified, then checked by
the generated wire check (memtirl.wire_check) before LCM's decoder sees it.
"""
from __future__ import annotations

import hmac
import os
import secrets
import stat
import struct
import threading
import time
from typing import Callable, Dict, Optional, Tuple

KEY_BYTES = 32
MAC_BYTES = 16
TRAILER_BYTES = 8 + 8 + MAC_BYTES + 4 + 1
VERSION = 2
MAGIC = b"MTA1"
DOMAIN = b"memtirl-bus-auth"
CHANNEL_MAX = 63
REPLAY_SLOTS = 64
REPLAY_WINDOW = 128
DEFAULT_MAX_AGE_US = 30 * 1000000

OK, UNSIGNED, BAD_MAC, REPLAYED, UNKNOWN_VERSION = "ok", "unsigned", "bad_mac", "replayed", "unknown_version"


class KeyError_(ValueError):
    """A key file that is missing, unsafe or malformed (the message names it)."""


def load_key(path: str) -> bytes:
    """Reads a key file as memtirl_bus_key_load does: 64 hex digits, a regular
    file owned by this user and not readable or writable by group or others."""
    try:
        st = os.stat(path)
    except OSError as e:
        raise KeyError_(f"{path}: {e.strerror}") from None
    if not stat.S_ISREG(st.st_mode):
        raise KeyError_(f"{path}: not a regular file")
    if st.st_uid != os.geteuid():
        raise KeyError_(f"{path}: not owned by this user")
    if st.st_mode & 0o077:
        raise KeyError_(f"{path}: mode {st.st_mode & 0o7777:o} lets group or others access it (chmod 600)")
    with open(path, "rb") as f:
        text = f.read(256).strip()
    try:
        key = bytes.fromhex(text.decode("ascii"))
    except (UnicodeDecodeError, ValueError):
        key = b""
    if len(key) != KEY_BYTES or len(text) != 2 * KEY_BYTES:
        raise KeyError_(f"{path}: expected {2 * KEY_BYTES} hexadecimal digits")
    return key


_M32 = 0xFFFFFFFF
_SIGMA = struct.unpack("<4I", b"expand 32-byte k")


def _chacha_rounds(st: list) -> list:
    x = list(st)

    def qr(a: int, b: int, c: int, d: int) -> None:
        x[a] = (x[a] + x[b]) & _M32
        x[d] ^= x[a]
        x[d] = ((x[d] << 16) | (x[d] >> 16)) & _M32
        x[c] = (x[c] + x[d]) & _M32
        x[b] ^= x[c]
        x[b] = ((x[b] << 12) | (x[b] >> 20)) & _M32
        x[a] = (x[a] + x[b]) & _M32
        x[d] ^= x[a]
        x[d] = ((x[d] << 8) | (x[d] >> 24)) & _M32
        x[c] = (x[c] + x[d]) & _M32
        x[b] ^= x[c]
        x[b] = ((x[b] << 7) | (x[b] >> 25)) & _M32

    for _ in range(10):
        qr(0, 4, 8, 12), qr(1, 5, 9, 13), qr(2, 6, 10, 14), qr(3, 7, 11, 15)
        qr(0, 5, 10, 15), qr(1, 6, 11, 12), qr(2, 7, 8, 13), qr(3, 4, 9, 14)
    return x


def _chacha20_block(key: bytes, counter: int, nonce12: bytes) -> bytes:
    """RFC 8439, 2.3: one 64-byte keystream block."""
    st = list(_SIGMA) + list(struct.unpack("<8I", key)) + [counter] + list(struct.unpack("<3I", nonce12))
    x = _chacha_rounds(st)
    return struct.pack("<16I", *((x[i] + st[i]) & _M32 for i in range(16)))


def _hchacha20(key: bytes, nonce16: bytes) -> bytes:
    """draft-irtf-cfrg-xchacha, 2.2: the subkey (rounds without the final addition)."""
    x = _chacha_rounds(list(_SIGMA) + list(struct.unpack("<8I", key)) + list(struct.unpack("<4I", nonce16)))
    return struct.pack("<8I", *(x[0:4] + x[12:16]))


def _poly1305(otk: bytes, msg: bytes) -> bytes:
    """RFC 8439, 2.5."""
    r = int.from_bytes(otk[:16], "little") & 0x0FFFFFFC0FFFFFFC0FFFFFFC0FFFFFFF
    s = int.from_bytes(otk[16:32], "little")
    p = (1 << 130) - 5
    acc = 0
    for i in range(0, len(msg), 16):
        block = msg[i:i + 16]
        acc = ((acc + int.from_bytes(block + b"\x01", "little")) * r) % p
    return ((acc + s) & ((1 << 128) - 1)).to_bytes(16, "little")


def _mac(key: bytes, channel: bytes, header16: bytes, payload: bytes) -> bytes:
    # XChaCha20 with nonce header16 || 0^8: subkey from HChaCha20, then block 0
    # with the last 8 nonce bytes (zero) as the nonce.
    otk = _chacha20_block(_hchacha20(key, header16), 0, bytes(12))[:32]
    return _poly1305(otk, DOMAIN + bytes((VERSION, len(channel))) + channel + header16 + payload)


def _channel_bytes(channel: str) -> bytes:
    c = channel.encode("utf-8")
    if len(c) > CHANNEL_MAX:
        raise ValueError(f"channel name longer than {CHANNEL_MAX} bytes: {channel!r}")
    return c


class Signer:
    """Appends trailers; the sequence is max(previous + 1, now in microseconds)."""

    def __init__(self, key: bytes, sender: int = 0):
        if len(key) != KEY_BYTES:
            raise ValueError(f"key must be {KEY_BYTES} bytes")
        self._key = bytes(key)
        self.sender = sender or (secrets.randbits(64) or 1)
        self._last = 0
        self._lock = threading.Lock()

    def sign(self, channel: str, payload: bytes) -> bytes:
        c = _channel_bytes(channel)
        with self._lock:
            seq = max(self._last + 1, time.time_ns() // 1000)
            self._last = seq
        hdr = struct.pack(">QQ", self.sender, seq)
        return bytes(payload) + hdr + _mac(self._key, c, hdr, bytes(payload)) + MAGIC + bytes((VERSION,))


class _Slot:
    __slots__ = ("sender", "channel", "top", "bits", "last_use")

    def __init__(self, sender: int, channel: bytes, seq: int, use: int):
        self.sender, self.channel, self.top, self.bits, self.last_use = sender, channel, seq, 1, use


class Verifier:
    """Verifies and strips trailers with the rules of memtirl_bus_auth_verify:
    magic, version, MAC (constant time), then age and a 128-message window per
    (sender, channel) in a table of 64 slots (the least recently accepted is
    evicted and raises a floor below which no new sender is accepted)."""

    def __init__(self, key: bytes, max_age_us: int = DEFAULT_MAX_AGE_US):
        if len(key) != KEY_BYTES:
            raise ValueError(f"key must be {KEY_BYTES} bytes")
        self._key = bytes(key)
        self.max_age_us = max_age_us
        self._slots: Dict[Tuple[int, bytes], _Slot] = {}
        self._floor = 0
        self._uses = 0
        self._lock = threading.Lock()
        self.counters = {OK: 0, UNSIGNED: 0, BAD_MAC: 0, REPLAYED: 0, UNKNOWN_VERSION: 0, "evictions": 0}

    def _authentic(self, channel: str, data: bytes):
        if len(data) < TRAILER_BYTES or data[-5:-1] != MAGIC:
            return UNSIGNED, None, 0, 0
        if data[-1] != VERSION:
            return UNKNOWN_VERSION, None, 0, 0
        n = len(data) - TRAILER_BYTES
        payload, hdr, mac = data[:n], data[n:n + 16], data[n + 16:n + 16 + MAC_BYTES]
        try:
            c = _channel_bytes(channel)
        except ValueError:
            return BAD_MAC, None, 0, 0
        if not hmac.compare_digest(_mac(self._key, c, hdr, payload), mac):
            return BAD_MAC, None, 0, 0
        sender, seq = struct.unpack(">QQ", hdr)
        return OK, payload, sender, seq

    def check_recorded(self, channel: str, data: bytes) -> Tuple[str, Optional[bytes]]:
        """The checks without the window and the age (for logs and saved messages)."""
        r, payload, _, _ = self._authentic(channel, bytes(data))
        with self._lock:
            self.counters[r] += 1
        return r, payload

    def verify(self, channel: str, data: bytes) -> Tuple[str, Optional[bytes]]:
        """Returns (result, payload without trailer); payload is None unless result is "ok"."""
        r, payload, sender, seq = self._authentic(channel, bytes(data))
        with self._lock:
            if r == OK and not self._fresh(sender, channel.encode("utf-8"), seq):
                r, payload = REPLAYED, None
            self.counters[r] += 1
        return r, payload

    def _fresh(self, sender: int, channel: bytes, seq: int) -> bool:
        if self.max_age_us > 0 and seq + self.max_age_us < time.time_ns() // 1000:
            return False
        self._uses += 1
        s = self._slots.get((sender, channel))
        if s is not None:
            if seq > s.top:
                shift = seq - s.top
                s.bits = ((s.bits << shift) | 1) & ((1 << REPLAY_WINDOW) - 1) if shift < REPLAY_WINDOW else 1
                s.top = seq
            else:
                back = s.top - seq
                if back >= REPLAY_WINDOW or (s.bits >> back) & 1:
                    return False
                s.bits |= 1 << back
            s.last_use = self._uses
            return True
        if seq <= self._floor:
            return False
        if len(self._slots) >= REPLAY_SLOTS:
            old = min(self._slots.values(), key=lambda x: x.last_use)
            self._floor = max(self._floor, old.top)
            del self._slots[(old.sender, old.channel)]
            self.counters["evictions"] += 1
            if seq <= self._floor:
                return False
        self._slots[(sender, channel)] = _Slot(sender, channel, seq, self._uses)
        return True


class Bus:
    """An lcm.LCM whose publish signs and whose subscriptions verify.

    Like the C processes it refuses a URL with ttl above 0 unless multi_host,
    and after the first subscription attaches the kernel filter that drops
    datagrams from other hosts (memtirl.bus_local_only).

    subscribe(channel, msg_type, handler) calls handler(channel, message) for
    each message that is authentic, fresh and passes the type's wire check;
    refusals are counted in .refused by reason. With key=None (--no-auth) it
    publishes bare encodings and strips a trailer when one is present.
    """

    def __init__(self, url: str, key: Optional[bytes], *, max_age_us: int = DEFAULT_MAX_AGE_US,
                 multi_host: bool = False):
        import lcm  # PyPI package `lcm`

        from . import _core

        _core.bus_url_check(url, multi_host)
        self.url = url
        self.multi_host = multi_host
        self.local_filter = None
        self.lcm = lcm.LCM(url)
        self.signer = Signer(key) if key else None
        self.verifier = Verifier(key, max_age_us) if key else None
        self.refused: Dict[str, int] = {}

    def publish(self, channel: str, msg) -> None:
        data = msg.encode()
        self.lcm.publish(channel, self.signer.sign(channel, data) if self.signer else data)

    def subscribe(self, channel: str, msg_type, handler: Callable[[str, object], None]):
        from . import _core

        type_name = msg_type.__name__

        def on_raw(ch: str, data: bytes) -> None:
            if self.verifier:
                r, payload = self.verifier.verify(ch, data)
            elif len(data) >= TRAILER_BYTES and data[-5:-1] == MAGIC:
                r, payload = OK, data[:-TRAILER_BYTES]
            else:
                r, payload = OK, data
            if r != OK:
                self.refused[r] = self.refused.get(r, 0) + 1
                return
            reason, _ = _core.wire_check(type_name, payload)
            if reason != "ok":
                self.refused["wire_" + reason] = self.refused.get("wire_" + reason, 0) + 1
                return
            handler(ch, msg_type.decode(payload))

        sub = self.lcm.subscribe(channel, on_raw)
        # LCM creates its receive socket with the first subscription: only
        # then can the local-only filter be attached (docs/security.md).
        if self.local_filter is None and not self.multi_host and self.url.startswith("udpm://"):
            self.local_filter = _core.bus_local_only(self.url)
        return sub

    def handle(self, timeout_s: float) -> bool:
        """Waits up to timeout_s for one message (poll on LCM's fd, no busy wait)."""
        return self.lcm.handle_timeout(max(0, int(timeout_s * 1000))) > 0
