#!/usr/bin/env python3
"""memtirl-render on a scripted scene: a log written here (lcm-gen Python
bindings) with one onion moving along the belt, known true quality and a
prediction, and the gripper at a fixed pose. The still's PNG is decoded here
and the belt, the onion (fill and prediction ring) and the palm are checked at
the pixels the documented top camera puts them (--help: image centre (0,-0.25),
1.6 m wide, +x right, +y up), not from the renderer's own numbers.
usage: render_scene.py RENDER_BIN LCMTYPES_DIR"""
import os
import struct
import subprocess
import sys
import tempfile
import zlib


def write_log(path, events):
    with open(path, "wb") as f:
        for i, (t, ch, data) in enumerate(events):
            c = ch.encode()
            f.write(struct.pack(">IqqII", 0xEDA1DA01, i, t, len(c), len(data)) + c + data)


def read_png(path):
    b = open(path, "rb").read()
    assert b[:8] == b"\x89PNG\r\n\x1a\n"
    pos, idat, w, h = 8, b"", 0, 0
    while pos < len(b):
        n, typ = struct.unpack(">I4s", b[pos:pos + 8])
        body = b[pos + 8:pos + 8 + n]
        if typ == b"IHDR":
            w, h, depth, ctype = struct.unpack(">IIBB", body[:10])
            assert depth == 8 and ctype == 2, "want 8-bit RGB"
        elif typ == b"IDAT":
            idat += body
        pos += 12 + n
    raw, stride, rows, prev = zlib.decompress(idat), w * 3, [], bytearray(w * 3)
    for y in range(h):
        ft, line = raw[y * (stride + 1)], bytearray(raw[y * (stride + 1) + 1:(y + 1) * (stride + 1)])
        for i in range(stride):
            a = line[i - 3] if i >= 3 else 0
            up, c = prev[i], (prev[i - 3] if i >= 3 else 0)
            if ft == 1: line[i] = (line[i] + a) & 255
            elif ft == 2: line[i] = (line[i] + up) & 255
            elif ft == 3: line[i] = (line[i] + (a + up) // 2) & 255
            elif ft == 4:
                p = a + up - c
                pa, pb, pc = abs(p - a), abs(p - up), abs(p - c)
                line[i] = (line[i] + (a if pa <= pb and pa <= pc else up if pb <= pc else c)) & 255
        rows.append(line)
        prev = line
    return w, h, lambda x, y: tuple(rows[y][3 * x:3 * x + 3])


def top_pixel(x, y, w=640, h=480):
    s = w / 1.6
    return int(w / 2 + x * s), int(h / 2 - (y + 0.25) * s)


def main():
    render, lcmdir = sys.argv[1:3]
    tmp = tempfile.mkdtemp(prefix="renderscene")
    lcms = [os.path.join(lcmdir, f) for f in os.listdir(lcmdir) if f.endswith(".lcm")]
    subprocess.check_call(["lcm-gen", "-p", "--ppath", tmp] + lcms)
    sys.path.insert(0, tmp)
    from memtirl import world_state_t, onion_t, ground_truth_t
    ev = []
    g = ground_truth_t()
    g.run_id, g.batch_id, g.num_onions = 7, 1, 1
    g.onion_id, g.blemished, g.blemish_fraction = [3], [1], [0.2]
    ev.append((0, "GROUND_TRUTH", g.encode()))
    for k in range(41):  # 0 .. 2 s every 50 ms; the onion moves 0.1 m/s along +x
        t = k * 0.05
        w = world_state_t()
        w.sim_utime, w.run_id, w.batch_id, w.batch_time_left = int(t * 1e6), 7, 1, 40.0
        w.gripper_position, w.gripper_location, w.held_onion = [0.3, -0.1, 1.0], 3, -1
        w.list_status, w.list_length, w.blemished_list = 0, 0, []
        o = onion_t()
        o.id, o.position, o.location, o.prediction = 3, [-0.2 + 0.1 * t, 0.075, 0.835], 0, 1
        w.num_onions, w.onions = 1, [o]
        ev.append((int(t * 1e6) + 10, "WORLD_STATE", w.encode()))
    log = os.path.join(tmp, "scene.lcmlog")
    write_log(log, ev)
    png = os.path.join(tmp, "still.png")
    subprocess.check_call([render, "--no-auth", "--camera", "top", "--at", "1.0", "--output", png, log])
    w, h, px = read_png(png)
    assert (w, h) == (640, 480)

    def near(c, want, tol=45):
        return all(abs(a - b) <= tol for a, b in zip(c, want))

    belt = px(*top_pixel(0.45, 0.17))
    assert near(belt, (65, 67, 73), 25), "belt pixel %s" % (belt,)
    outside = px(*top_pixel(-0.45, 0.30))
    assert not near(outside, (65, 67, 73), 40), "beyond the belt's edge looks like belt: %s" % (outside,)
    cx, cy = top_pixel(-0.1, 0.075)  # where the onion is at 1.0 s
    fill = px(cx, cy)
    assert fill[0] > fill[1] + 40 and fill[0] > fill[2] + 40, "onion fill (blemished) %s" % (fill,)
    ring = px(cx + 15, cy)  # r = 3.5 cm = 14 px, ring 3 px: predicted unblemished = green
    assert ring[1] > ring[0] + 80 and ring[1] > ring[2] + 60, "prediction ring %s" % (ring,)
    old = px(*top_pixel(-0.2, 0.075))  # where it was at 0 s: now bare belt
    assert near(old, (65, 67, 73), 25), "onion drawn at its old place: %s" % (old,)
    palm = px(*top_pixel(0.3, -0.1 + 0.09))
    assert min(palm) > 190, "palm pixel %s" % (palm,)
    off = px(*top_pixel(0.3, -0.1 + 0.16))  # beyond the 0.24 m palm
    assert min(off) < 150 or max(off) - min(off) > 30 or off != palm, "palm too wide %s" % (off,)

    # Frames: 0 .. 2 s at 10/s = 21 frames, written as PNGs.
    out = os.path.join(tmp, "out")
    subprocess.check_call([render, "--no-auth", "--video", "none", "--frames", "--out", out, log])
    frames = sorted(os.listdir(os.path.join(out, "episode-1")))
    assert len(frames) == 21 and frames[0] == "frame-00000.png", "%d frames" % len(frames)
    # Two runs in one log: two episodes, each with its own frames from 0.
    two = os.path.join(tmp, "two.lcmlog")
    second = []
    for t, ch, data in ev[1:12]:  # 0 .. 0.5 s of a second run
        m = world_state_t.decode(data)
        m.run_id = 8
        second.append((t + 3000000, ch, m.encode()))
    write_log(two, ev + second)
    out2 = os.path.join(tmp, "out2")
    r = subprocess.run([render, "--no-auth", "--video", "none", "--frames", "--out", out2, two],
                       capture_output=True, text=True, check=True)
    n2 = sorted(os.listdir(os.path.join(out2, "episode-2")))
    assert len(n2) == 6 and n2[0] == "frame-00000.png", n2
    assert "episode 2 (run 8): 6 frames" in r.stdout, r.stdout
    # A log without WORLD_STATE: nothing to draw, exit 1.
    write_log(log, ev[:1])
    r = subprocess.run([render, "--no-auth", "--video", "none", "--out", out, log], capture_output=True, text=True)
    assert r.returncode == 1 and "holds no WORLD_STATE" in r.stderr, (r.returncode, r.stderr)
    print("render scripted scene: belt, onion (fill, ring, motion), palm at the expected pixels; 21 frames")


if __name__ == "__main__":
    main()
