"""bag2dataset: a robot bag (ROS 1 .bag, ROS 2 folder with .db3 or .mcap) to an rwhe dataset.

  bag2dataset --bag run.bag --out data/run1 --image-topic /camera/image_raw \
      --camera-info-topic /camera/camera_info --base-frame base_link \
      --tool-frame tool0 --setup eye_in_hand --board-file board.yaml

Reads /tf and /tf_static, composes the chain of transforms from the base
frame to the tool frame (static and moving edges, any number of them) and
takes base_from_tool at each image's header stamp: every moving edge is
interpolated between its two tf samples around the stamp (slerp for the
rotation, a straight line for the translation), as tf2 does. An image is
kept when the two samples of every moving edge lie at most --max-tf-gap
apart, and the arm stood still around it: the interpolated tool motion
within +-(--still-window) of the stamp is slower than --max-speed (m/s) and
--max-angular-speed (deg/s). Each image is reported, kept or dropped and why.

Writes into --out: the kept images as PNG (sensor_msgs/Image mono8, rgb8,
bgr8, rgba8, bgra8; a sensor_msgs/CompressedImage's PNG or JPEG bytes as
they are), RobotPosesVec.txt (x y z qx qy qz qw, base_from_tool, metres:
format xyz_quat_xyzw), camera.yaml from the first CameraInfo (the ROS
camera_calibration layout), dataset.yaml (the manifest calibrate reads) and
bag2dataset.txt (the per-image report). Exit 0 on success, 2 on bad input
with one message naming the bag, topic or frame and the fix.
"""

import argparse
import bisect
import json
import math
import os
import re
import struct
import sys
import zlib

SETUP_HINT = "tools/setup_venv.sh BUILD_DIR (tools/setup.sh runs it)"


class InputError(Exception):
    """Bad input: one message for the user, exit 2."""


# ---------------------------------------------------------------- rotations
# A rigid transform is (t, q): translation (x, y, z) and unit quaternion
# (x, y, z, w); (t, q) maps a point p to q p q* + t.


def q_mul(a, b):
    ax, ay, az, aw = a
    bx, by, bz, bw = b
    return (aw * bx + ax * bw + ay * bz - az * by,
            aw * by - ax * bz + ay * bw + az * bx,
            aw * bz + ax * by - ay * bx + az * bw,
            aw * bw - ax * bx - ay * by - az * bz)


def q_conj(q):
    return (-q[0], -q[1], -q[2], q[3])


def q_rotate(q, v):
    x, y, z, _ = q_mul(q_mul(q, (v[0], v[1], v[2], 0.0)), q_conj(q))
    return (x, y, z)


def q_normalized(q):
    n = math.sqrt(sum(c * c for c in q))
    return tuple(c / n for c in q)


def compose(a, b):
    """a * b: the transform b, then a (a_from_b * b_from_c = a_from_c)."""
    ta, qa = a
    tb, qb = b
    r = q_rotate(qa, tb)
    return ((ta[0] + r[0], ta[1] + r[1], ta[2] + r[2]), q_mul(qa, qb))


def inverse(a):
    t, q = a
    qi = q_conj(q)
    r = q_rotate(qi, t)
    return ((-r[0], -r[1], -r[2]), qi)


def slerp(q0, q1, u):
    d = sum(a * b for a, b in zip(q0, q1))
    if d < 0:  # the shorter way round
        q1 = tuple(-c for c in q1)
        d = -d
    if d > 1 - 1e-12:
        q = tuple(a + u * (b - a) for a, b in zip(q0, q1))
    else:
        th = math.acos(min(1.0, d))
        s = math.sin(th)
        w0, w1 = math.sin((1 - u) * th) / s, math.sin(u * th) / s
        q = tuple(w0 * a + w1 * b for a, b in zip(q0, q1))
    return q_normalized(q)


def motion(a, b):
    """Distance (m) and rotation angle (rad) between two poses."""
    dt = math.dist(a[0], b[0])
    d = abs(sum(x * y for x, y in zip(a[1], b[1])))
    return dt, 2 * math.acos(min(1.0, d))


# ---------------------------------------------------------------- tf tree


def frame_name(name):
    return name.lstrip("/")


class Edge:
    """parent_from_child: one value (static) or samples in time (moving)."""

    def __init__(self, parent, child):
        self.parent, self.child = parent, child
        self.static = None
        self.stamps = []  # ns, sorted
        self.poses = []

    def finish(self):
        if self.stamps:
            order = sorted(range(len(self.stamps)), key=lambda i: self.stamps[i])
            stamps, poses = [], []
            for i in order:  # a stamp given twice keeps its last sample
                if stamps and stamps[-1] == self.stamps[i]:
                    poses[-1] = self.poses[i]
                else:
                    stamps.append(self.stamps[i])
                    poses.append(self.poses[i])
            self.stamps, self.poses = stamps, poses

    @property
    def moving(self):
        return bool(self.stamps)

    def name(self):
        return f"'{self.parent}' -> '{self.child}'"

    def at(self, t, max_gap):
        """(pose, None) at stamp t (ns), or (None, reason)."""
        if not self.moving:
            return self.static, None
        s = self.stamps
        i = bisect.bisect_left(s, t)
        if i < len(s) and s[i] == t:
            return self.poses[i], None
        if i == 0 or i == len(s):
            side = "before the first" if i == 0 else "after the last"
            return None, (f"no tf: {side} sample of {self.name()} "
                          f"({seconds(s[0])} .. {seconds(s[-1])} s)")
        t0, t1 = s[i - 1], s[i]
        if t1 - t0 > max_gap:
            return None, (f"no tf within {max_gap / 1e9:g} s: {self.name()} has samples at "
                          f"{seconds(t0)} and {seconds(t1)} s around it (--max-tf-gap)")
        u = (t - t0) / (t1 - t0)
        (a, qa), (b, qb) = self.poses[i - 1], self.poses[i]
        return (tuple(x + u * (y - x) for x, y in zip(a, b)), slerp(qa, qb, u)), None


def seconds(ns):
    return f"{ns / 1e9:.3f}"


class TfTree:
    def __init__(self):
        self.edges = {}  # child -> Edge

    def add(self, tf, static):
        parent, child = frame_name(tf.header.frame_id), frame_name(tf.child_frame_id)
        if not parent or not child or parent == child:
            raise InputError(f"a tf transform has frame '{parent}' and child '{child}': "
                             "each needs two different, non-empty frame names")
        e = self.edges.get(child)
        if e is None:
            e = self.edges[child] = Edge(parent, child)
        elif e.parent != parent:
            raise InputError(
                f"tf gives frame '{child}' two parents, '{e.parent}' and '{parent}': tf must be a "
                "tree; record one robot description's tf (check for two publishers of the frame)")
        tr, ro = tf.transform.translation, tf.transform.rotation
        q = (float(ro.x), float(ro.y), float(ro.z), float(ro.w))
        n = math.sqrt(sum(c * c for c in q))
        if not all(math.isfinite(c) for c in q) or abs(n - 1) > 1e-3:
            raise InputError(f"tf {e.name()}: rotation ({', '.join(map(repr, q))}) is not a unit "
                             "quaternion")
        pose = ((float(tr.x), float(tr.y), float(tr.z)), q_normalized(q))
        if not all(math.isfinite(c) for c in pose[0]):
            raise InputError(f"tf {e.name()}: translation is not finite")
        if static:
            e.static = pose
        else:
            e.stamps.append(tf.header.stamp.sec * 1_000_000_000 + tf.header.stamp.nanosec)
            e.poses.append(pose)

    def frames(self):
        names = set(self.edges)
        names.update(e.parent for e in self.edges.values())
        return sorted(names)

    def up(self, frame):
        """frame, its parent, ... the root."""
        path = [frame]
        while path[-1] in self.edges:
            path.append(self.edges[path[-1]].parent)
            if len(path) > len(self.edges) + 1:
                raise InputError(f"tf has a loop through frame '{frame}'")
        return path

    def chain(self, base, tool):
        """(edges from the common ancestor down to base, down to tool)."""
        known = self.frames()
        for what, f in (("base", base), ("tool", tool)):
            if f not in known:
                raise InputError(
                    f"{what} frame '{f}' is not in the bag's tf; frames there: {', '.join(known)} "
                    f"(set --{what}-frame to one of them)")
        pb, pt = self.up(base), self.up(tool)
        common = [f for f in pt if f in set(pb)]
        if not common:
            raise InputError(
                f"no tf path between base '{base}' and tool '{tool}': they are in separate trees "
                f"(roots '{pb[-1]}' and '{pt[-1]}'); a joint is missing from the recording (was "
                f"/tf_static or the robot's /tf recorded?); frames there: {', '.join(known)}")
        lca = common[0]
        down = lambda path: [self.edges[f] for f in reversed(path[:path.index(lca)])]  # noqa: E731
        return down(pb), down(pt)


MAX_SPEED_SAMPLES = 41


class Chain:
    def __init__(self, tree, base, tool, max_gap):
        self.to_base, self.to_tool = tree.chain(base, tool)
        self.max_gap = max_gap
        self.moving = [e for e in self.to_base + self.to_tool if e.moving]
        if self.moving:
            self.first = max(e.stamps[0] for e in self.moving)
            self.last = min(e.stamps[-1] for e in self.moving)

    def describe(self, base):
        """base_link -[tf]-> link1 -[static]-> tool0: the walk from base to tool."""
        kind = lambda e: "tf" if e.moving else "static"  # noqa: E731
        text = base
        for e in reversed(self.to_base):
            text += f" <-[{kind(e)}]- {e.parent}"
        for e in self.to_tool:
            text += f" -[{kind(e)}]-> {e.child}"
        return text

    def at(self, t):
        def product(edges):
            p = ((0.0, 0.0, 0.0), (0.0, 0.0, 0.0, 1.0))
            for e in edges:
                pe, why = e.at(t, self.max_gap)
                if pe is None:
                    return None, why
                p = compose(p, pe)
            return p, None

        a, why = product(self.to_base)
        if a is None:
            return None, why
        b, why = product(self.to_tool)
        if b is None:
            return None, why
        return compose(inverse(a), b), None

    def speed(self, t, pose, window):
        """Largest linear (m/s) and angular (rad/s) speed of the interpolated
        tool motion within +-window ns of t (inside the tf record)."""
        if not self.moving:
            return 0.0, 0.0
        lo, hi = max(t - window, self.first), min(t + window, self.last)
        times = {lo, t, hi}
        for e in self.moving:
            i, j = bisect.bisect_right(e.stamps, lo), bisect.bisect_left(e.stamps, hi)
            times.update(e.stamps[i:j])
        times = sorted(times)
        if len(times) > MAX_SPEED_SAMPLES:  # tf at 1 kHz: every 1/40 of the window is enough
            k = (len(times) - 1) / (MAX_SPEED_SAMPLES - 1)
            times = sorted({times[round(i * k)] for i in range(MAX_SPEED_SAMPLES)} | {t})
        # (times in a tf gap have no pose: the motion across it is averaged)
        track = [(s, pose if s == t else self.at(s)[0]) for s in times]
        track = [(s, p) for s, p in track if p is not None]
        v = w = 0.0
        for (s0, p0), (s1, p1) in zip(track, track[1:]):
            d, a = motion(p0, p1)
            v, w = max(v, d * 1e9 / (s1 - s0)), max(w, a * 1e9 / (s1 - s0))
        return v, w


# ---------------------------------------------------------------- images


def png_bytes(pixels):
    """An 8-bit grey (h x w) or RGB (h x w x 3) numpy array as PNG."""
    import numpy as np

    h, w = pixels.shape[:2]
    colour = 2 if pixels.ndim == 3 else 0
    rows = np.ascontiguousarray(pixels, dtype=np.uint8).reshape(h, -1)
    raw = np.hstack([np.zeros((h, 1), np.uint8), rows]).tobytes()  # filter 0 per row

    def chunk(kind, data):
        return (struct.pack(">I", len(data)) + kind + data +
                struct.pack(">I", zlib.crc32(kind + data) & 0xFFFFFFFF))

    return (b"\x89PNG\r\n\x1a\n" + chunk(b"IHDR", struct.pack(">IIBBBBB", w, h, 8, colour, 0, 0, 0))
            + chunk(b"IDAT", zlib.compress(raw, 6)) + chunk(b"IEND", b""))


def encoded_size(data):
    """(kind, width, height) of PNG or JPEG bytes, or None."""
    if data[:8] == b"\x89PNG\r\n\x1a\n" and data[12:16] == b"IHDR":
        w, h = struct.unpack(">II", data[16:24])
        return "png", w, h
    if data[:2] == b"\xff\xd8":
        pos = 2
        while pos + 9 <= len(data):
            if data[pos] != 0xFF:
                return None
            marker = data[pos + 1]
            if marker == 0xFF:
                pos += 1
                continue
            if marker in (0xD8, 0x01) or 0xD0 <= marker <= 0xD7:
                pos += 2
                continue
            (length,) = struct.unpack(">H", data[pos + 2:pos + 4])
            if 0xC0 <= marker <= 0xCF and marker not in (0xC4, 0xC8, 0xCC):
                h, w = struct.unpack(">HH", data[pos + 5:pos + 9])
                return "jpg", w, h
            pos += 2 + length
    return None


CHANNELS = {"mono8": 1, "rgb8": 3, "bgr8": 3, "rgba8": 4, "bgra8": 4,
            "8UC1": 1, "8UC3": 3}


def image_file(msg, msgtype, topic, index):
    """(extension, bytes, width, height) of one image message."""
    import numpy as np

    data = bytes(msg.data)
    if msgtype.endswith("CompressedImage"):
        got = encoded_size(data)
        if got is None:
            raise InputError(f"topic {topic}: image {index} (format '{msg.format}') is neither PNG "
                             "nor JPEG; record the raw image topic or a png/jpeg compressed one")
        return got[0], data, got[1], got[2]
    enc = msg.encoding
    if enc not in CHANNELS:
        raise InputError(
            f"topic {topic}: encoding '{enc}' is not read (mono8, rgb8, bgr8, rgba8, bgra8 are); "
            "record the camera driver's 8-bit mono or colour image topic (for example "
            "image_raw of a mono8/bgr8 camera, or image_rect_color)")
    c, h, w, step = CHANNELS[enc], int(msg.height), int(msg.width), int(msg.step)
    if h <= 0 or w <= 0 or step < w * c or len(data) < step * h:
        raise InputError(f"topic {topic}: image {index} is {w}x{h} {enc} with step {step} but "
                         f"holds {len(data)} bytes: the message is cut short or inconsistent")
    px = np.frombuffer(data, np.uint8)[:step * h].reshape(h, step)[:, :w * c]
    if c > 1:
        px = px.reshape(h, w, c)[:, :, :3]
        if enc.startswith("bgr"):
            px = px[:, :, ::-1]
    return "png", png_bytes(px), w, h


# ---------------------------------------------------------------- bag


def open_reader(bag):
    try:
        from rosbags.highlevel import AnyReader
        from rosbags.typesys import Stores, get_typestore
    except ImportError as e:
        raise InputError(f"the Python package rosbags is missing ({e}); create the venv with "
                         f"{SETUP_HINT}") from None
    path = os.path.abspath(bag)
    if not os.path.exists(path):
        raise InputError(f"{bag}: no such file or folder; --bag takes a ROS 1 .bag file or a "
                         "ROS 2 bag folder (with metadata.yaml and a .db3 or .mcap)")
    if os.path.isfile(path) and path.endswith((".db3", ".mcap")):
        path = os.path.dirname(path)  # a ROS 2 bag is its folder
    if os.path.isdir(path) and not os.path.exists(os.path.join(path, "metadata.yaml")):
        raise InputError(f"{bag}: a folder without metadata.yaml: a ROS 2 bag folder, as "
                         "'ros2 bag record' writes it, holds metadata.yaml beside its .db3 or "
                         ".mcap (ROS 1 bags are one .bag file)")
    from pathlib import Path

    return AnyReader([Path(path)], default_typestore=get_typestore(Stores.ROS2_HUMBLE))


def stamp_ns(msg, fallback):
    s = msg.header.stamp
    ns = int(s.sec) * 1_000_000_000 + int(s.nanosec)
    return ns if ns else fallback


def read_bag(args):
    reader = open_reader(args.bag)
    try:
        reader.open()
    except Exception as e:  # rosbags' reader errors: not a bag, cut short, unknown storage
        raise InputError(f"{args.bag}: cannot be read as a ROS bag ({type(e).__name__}: {e})")
    try:
        conns = reader.connections
        topics = {}
        for c in conns:
            topics.setdefault(c.topic, c.msgtype)
        listing = ", ".join(f"{t} ({m})" for t, m in sorted(topics.items()))

        def topic(name, kinds, what, flag):
            mine = [c for c in conns if c.topic == name]
            fitting = sorted(t for t, m in topics.items() if m.split("/")[-1] in kinds)
            if not mine:
                raise InputError(
                    f"{args.bag}: no topic {name}; {what} topics there: "
                    f"{', '.join(fitting) or 'none'} (set {flag}); all topics: {listing or 'none'}")
            if mine[0].msgtype.split("/")[-1] not in kinds:
                raise InputError(f"{args.bag}: topic {name} is {mine[0].msgtype}, not "
                                 f"{' or '.join('sensor_msgs/' + k for k in kinds)}; {what} topics "
                                 f"there: {', '.join(fitting) or 'none'} (set {flag})")
            return mine

        image_conns = topic(args.image_topic, ("Image", "CompressedImage"), "image",
                            "--image-topic")
        info_conns = (topic(args.camera_info_topic, ("CameraInfo",), "camera_info",
                            "--camera-info-topic") if args.camera_info_topic else [])
        tf_conns = [c for c in conns if c.topic in ("/tf", "/tf_static")]
        if not tf_conns:
            raise InputError(f"{args.bag}: no /tf or /tf_static topic, so no robot poses; record "
                             f"them with the images (rosbag record /tf /tf_static "
                             f"{args.image_topic} ...); topics there: {listing or 'none'}")
        tree = TfTree()
        for c, _, raw in reader.messages(connections=tf_conns):
            msg = reader.deserialize(raw, c.msgtype)
            for tf in msg.transforms:
                tree.add(tf, static=c.topic == "/tf_static")
        for e in tree.edges.values():
            e.finish()
        chain = Chain(tree, frame_name(args.base_frame), frame_name(args.tool_frame),
                      round(args.max_tf_gap * 1e9))

        info = None
        # (messages() with no connections reads every topic)
        for c, _, raw in reader.messages(connections=info_conns) if info_conns else ():
            info = reader.deserialize(raw, c.msgtype)
            break
        if info_conns and info is None:
            raise InputError(f"{args.bag}: topic {args.camera_info_topic} has no messages")

        if not chain.moving:
            raise InputError(
                f"{args.bag}: the tf chain {chain.describe(frame_name(args.base_frame))} has no "
                "moving transform: the tool never moves in tf; record the robot's /tf (its "
                "joint_states through robot_state_publisher) with the images")

        # Pass 1: the stamps (the images are read again, only the kept ones, in pass 2).
        stamps = []
        for pos, (c, t, raw) in enumerate(reader.messages(connections=image_conns)):
            stamps.append((stamp_ns(reader.deserialize(raw, c.msgtype), t), pos))
        if not stamps:
            raise InputError(f"{args.bag}: topic {args.image_topic} has no messages")
        stamps.sort()
        chosen, lines = choose(args, chain, stamps)

        images = {}  # pos -> (n, ext, bytes, width, height)
        size = None
        for pos, (c, t, raw) in enumerate(reader.messages(connections=image_conns)):
            if pos not in chosen:
                continue
            n = chosen[pos]
            ext, data, w, h = image_file(reader.deserialize(raw, c.msgtype), c.msgtype,
                                         args.image_topic, n)
            if size is None:
                size = (w, h)
            elif size != (w, h):
                raise InputError(f"topic {args.image_topic}: image {n} is {w}x{h}, image "
                                 f"{min(v[0] for v in images.values())} {size[0]}x{size[1]}; a "
                                 "dataset has one image size")
            images[pos] = (n, ext, data)
    finally:
        reader.close()
    kept, files = [], {}
    for t, pos in stamps:
        if pos in images:
            n, ext, data = images[pos]
            files[n] = f"img_{n:04d}.{ext}"
            kept.append((files[n], data, chain.at(t)[0], t))
    lines = [text.replace("{file}", files.get(n, "")) for n, text in lines]
    return chain, info, kept, lines, size, len(stamps)


def choose(args, chain, stamps):
    """({pos: n} of the images to keep, the report's lines); n numbers the
    images in stamp order from 1."""
    window = round(args.still_window * 1e9)
    max_w = math.radians(args.max_angular_speed)
    lines, still = [], []  # still: (n, pos, pose, line index)
    for n, (t, pos) in enumerate(stamps, 1):
        name = f"image {n} (t = {seconds(t)} s)"
        pose, why = chain.at(t)
        if pose is not None:
            v, w = chain.speed(t, pose, window)
            if v > args.max_speed or w > max_w:
                why = (f"moving: {v * 1e3:.1f} mm/s, {math.degrees(w):.2f} deg/s within "
                       f"+-{args.still_window:g} s (bounds --max-speed {args.max_speed * 1e3:g} "
                       f"mm/s, --max-angular-speed {args.max_angular_speed:g} deg/s)")
        if why:
            lines.append((n, f"{name}: dropped, {why}"))
            continue
        still.append((n, pos, pose, len(lines)))
        lines.append((n, f"{name}: kept as {{file}} ({v * 1e3:.2f} mm/s, "
                         f"{math.degrees(w):.3f} deg/s)"))
    # One image per standstill: consecutive still images at the same pose
    # (within 1 mm and 0.1 deg) are one view; the middle one is kept.
    groups = []
    for s in still:
        if groups and not args.all_still_images:
            d, a = motion(groups[-1][-1][2], s[2])
            if d < SAME_POSE_M and a < SAME_POSE_RAD:
                groups[-1].append(s)
                continue
        groups.append([s])
    chosen = {}
    for g in groups:
        keep = g[(len(g) - 1) // 2]
        chosen[keep[1]] = keep[0]
        for s in g:
            if s is not keep:
                lines[s[3]] = (s[0], lines[s[3]][1].split(": kept", 1)[0] +
                               f": dropped, same standstill as image {keep[0]} (one image per "
                               "pose; --all-still-images keeps them all)")
    return chosen, lines


SAME_POSE_M = 1e-3
SAME_POSE_RAD = math.radians(0.1)


# ---------------------------------------------------------------- output


def camera_yaml(info, topic, size):
    def field(*names):
        for n in names:
            if hasattr(info, n):
                return getattr(info, n)
        return None

    k = [float(x) for x in field("k", "K")]
    d = [float(x) for x in field("d", "D")]
    r = [float(x) for x in field("r", "R")]
    p = [float(x) for x in field("p", "P")]
    w, h = int(info.width), int(info.height)
    model = info.distortion_model or ("plumb_bob" if len(d) in (0, 5) else "")
    if not (k[0] > 0 and k[4] > 0):
        raise InputError(
            f"topic {topic}: the camera is not calibrated (K = {k}); calibrate it (ROS "
            "camera_calibration) or leave out --camera-info-topic to have calibrate fit the "
            "intrinsics from the board images")
    if model in ("equidistant", "fisheye", "kannala_brandt"):
        raise InputError(
            f"topic {topic}: distortion_model '{model}' (fisheye) is not rwhe's camera model "
            "(pinhole with OpenCV's plumb_bob or rational_polynomial distortion); leave out "
            "--camera-info-topic to fit the intrinsics from the board images")
    if model not in ("plumb_bob", "rational_polynomial"):
        raise InputError(f"topic {topic}: distortion_model '{model}' with {len(d)} coefficients "
                         "is not read (plumb_bob: 5, rational_polynomial: 8); leave out "
                         "--camera-info-topic to fit the intrinsics from the board images")
    if (w, h) != (0, 0) and (w, h) != size:
        raise InputError(f"topic {topic}: camera_info is {w}x{h} but the images are "
                         f"{size[0]}x{size[1]}: the camera_info of another resolution or "
                         "camera; give the camera_info topic beside the image topic")

    def mat(rows, cols, vals):
        return (f"\n  rows: {rows}\n  cols: {cols}\n  data: [" + ", ".join(map(repr, vals)) +
                "]")

    text = (f"# From {topic} (sensor_msgs/CameraInfo) by rwhe bag2dataset.\n"
            f"image_width: {size[0]}\nimage_height: {size[1]}\n"
            f"camera_name: {json.dumps(info.header.frame_id or 'camera')}\n"
            f"camera_matrix:{mat(3, 3, k)}\n"
            f"distortion_model: {model}\n"
            f"distortion_coefficients:{mat(1, len(d), d)}\n")
    if len(r) == 9:
        text += f"rectification_matrix:{mat(3, 3, r)}\n"
    if len(p) == 12:
        text += f"projection_matrix:{mat(3, 4, p)}\n"
    return text


def board_block(path):
    import yaml

    try:
        with open(path, encoding="utf-8") as f:
            doc = yaml.safe_load(f)
    except OSError as e:
        raise InputError(f"--board-file {path}: {e.strerror}") from None
    except yaml.YAMLError as e:
        raise InputError(f"--board-file {path}: not YAML ({str(e).splitlines()[0]})") from None
    if isinstance(doc, dict) and "board" in doc:
        doc = doc["board"]
    if not isinstance(doc, dict) or "type" not in doc:
        raise InputError(f"--board-file {path}: expected a 'board:' block with its 'type' "
                         "(chessboard, charuco or apriltag), as make_board writes board.yaml; "
                         "for example: board: {type: chessboard, inner_corners: [9, 6], "
                         "square_size: 0.025}")
    return yaml.safe_dump({"board": doc}, default_flow_style=None, sort_keys=False)


def write_dataset(args, board, chain, info, kept, lines, size, total):
    out = args.out
    summary = f"{len(kept)} of {total} images kept"
    if not kept:
        reasons = sorted({ln.split(", ", 1)[1].split(":")[0] for ln in lines})
        raise InputError(
            f"{args.bag}: no image of {args.image_topic} kept ({total} dropped: "
            f"{'; '.join(reasons)}). First: {lines[0]}. If the arm dwelt at each pose, raise "
            "--max-speed/--max-angular-speed or --max-tf-gap; check --base-frame/--tool-frame")
    camera = camera_yaml(info, args.camera_info_topic, size) if info is not None else None

    os.makedirs(out, exist_ok=True)
    for old in os.listdir(out):  # --force: what an earlier run wrote goes
        if OURS.fullmatch(old):
            os.remove(os.path.join(out, old))
    for file, data, _, _ in kept:
        with open(os.path.join(out, file), "wb") as f:
            f.write(data)
    base, tool = frame_name(args.base_frame), frame_name(args.tool_frame)
    with open(os.path.join(out, "RobotPosesVec.txt"), "w", encoding="utf-8") as f:
        f.write(f"# x y z qx qy qz qw: base_from_tool ('{base}' -> '{tool}' in tf), metres, at "
                "each image's stamp; written by rwhe bag2dataset\n")
        for file, _, (p, q), t in kept:
            f.write(" ".join(map(repr, p + q)) + f"  # {file} t = {seconds(t)}\n")
    if camera is not None:
        with open(os.path.join(out, "camera.yaml"), "w", encoding="utf-8") as f:
            f.write(camera)
    q = json.dumps
    name = os.path.basename(os.path.normpath(os.path.abspath(out)))
    manifest = [
        f"# Written by rwhe bag2dataset from {args.bag}: {summary}",
        f"# (per image: bag2dataset.txt). tf chain: {chain.describe(frame_name(args.base_frame))}",
        f"name: {q(name)}",
        f"source: {q('ROS bag ' + os.path.basename(os.path.normpath(args.bag)))}",
        f"setup: {args.setup}",
        f"images: [{', '.join(k[0] for k in kept)}]",
        f"image_size: [{size[0]}, {size[1]}]",
        "robot_poses:",
        "  file: RobotPosesVec.txt",
        "  format: xyz_quat_xyzw",
        "  frame: base_from_tool",
        "  units: m",
        board.rstrip("\n"),
    ]
    if camera is not None:
        manifest += ["camera:   # known intrinsics, from the camera_info topic",
                     "  file: camera.yaml"]
    manifest += [
        "notes:",
        f"  bag: {q(os.path.abspath(args.bag))}",
        f"  image_topic: {q(args.image_topic)}",
        f"  camera_info_topic: {q(args.camera_info_topic or '')}",
        f"  base_frame: {q(base)}",
        f"  tool_frame: {q(tool)}",
        f"  kept: {q(summary)}",
        f"  still: {q(f'max {args.max_speed} m/s, {args.max_angular_speed} deg/s within +-{args.still_window} s; tf gap {args.max_tf_gap} s')}",
    ]
    with open(os.path.join(out, "dataset.yaml"), "w", encoding="utf-8") as f:
        f.write("\n".join(manifest) + "\n")
    report = lines + [summary]
    with open(os.path.join(out, "bag2dataset.txt"), "w", encoding="utf-8") as f:
        f.write("\n".join(report) + "\n")
    return report, kept


OURS = re.compile(r"img_\d+\.(png|jpg)|RobotPosesVec\.txt|camera\.yaml|dataset\.yaml|"
                  r"bag2dataset\.txt")


def check_out(out, force):
    if os.path.exists(out) and not os.path.isdir(out):
        raise InputError(f"--out {out}: exists and is not a folder")
    if os.path.isdir(out) and os.listdir(out) and not force:
        raise InputError(f"--out {out}: the folder is not empty; give a new or empty folder, "
                         "or --force to replace what bag2dataset wrote there")


def positive(text):
    try:
        v = float(text)
    except ValueError:
        raise argparse.ArgumentTypeError(f"expected a number, got '{text}'") from None
    if not (v > 0 and math.isfinite(v)):
        raise argparse.ArgumentTypeError(f"expected a positive number, got '{text}'")
    return v


class Parser(argparse.ArgumentParser):
    def error(self, message):  # argparse's own errors: exit 2 with one line too
        self.exit(2, f"bag2dataset: {message} (bag2dataset --help lists the options)\n")


def main(argv=None):
    ap = Parser(prog="bag2dataset", description=__doc__.split("\n\n")[0],
                formatter_class=argparse.RawDescriptionHelpFormatter,
                epilog="Record with: rosbag record /tf /tf_static /camera/image_raw "
                       "/camera/camera_info (ROS 2: ros2 bag record ...), moving the arm to each "
                       "pose and holding it still for a second before the next.")
    ap.add_argument("--bag", required=True,
                    help="ROS 1 .bag file, or ROS 2 bag folder (metadata.yaml with .db3 or .mcap)")
    ap.add_argument("--out", required=True, help="dataset folder to write (new or empty)")
    ap.add_argument("--image-topic", required=True,
                    help="sensor_msgs/Image (mono8, rgb8, bgr8) or CompressedImage topic")
    ap.add_argument("--camera-info-topic",
                    help="sensor_msgs/CameraInfo topic: known intrinsics (camera.yaml); "
                         "without it calibrate fits them from the images")
    ap.add_argument("--base-frame", required=True, help="robot base frame in tf (base_link)")
    ap.add_argument("--tool-frame", required=True, help="tool/flange frame in tf (tool0)")
    ap.add_argument("--setup", choices=["eye_in_hand", "eye_to_hand"], default="eye_in_hand",
                    help="camera on the tool (default) or fixed, watching a board on the tool")
    ap.add_argument("--board-file", required=True,
                    help="YAML with the board: block (make_board's board.yaml)")
    ap.add_argument("--max-tf-gap", type=positive, default=0.2, metavar="S",
                    help="seconds: the largest gap between the tf samples around an image's "
                         "stamp, on every moving edge (default 0.2)")
    ap.add_argument("--still-window", type=positive, default=0.25, metavar="S",
                    help="seconds: the arm must stand still within +-S of the stamp "
                         "(default 0.25)")
    ap.add_argument("--max-speed", type=positive, default=0.002, metavar="M_PER_S",
                    help="m/s: the largest tool speed counted as still (default 0.002)")
    ap.add_argument("--max-angular-speed", type=positive, default=0.2, metavar="DEG_PER_S",
                    help="deg/s: the largest tool rotation speed counted as still (default 0.2)")
    ap.add_argument("--all-still-images", action="store_true",
                    help="keep every still image (default: one per standstill, the middle one)")
    ap.add_argument("--force", action="store_true", help="write into a non-empty --out")
    args = ap.parse_args(argv)
    try:
        board = board_block(args.board_file)
        check_out(args.out, args.force)
        chain, info, kept, lines, size, total = read_bag(args)
        report, kept = write_dataset(args, board, chain, info, kept, lines, size, total)
    except InputError as e:
        print(f"bag2dataset: {e}", file=sys.stderr)
        return 2
    except Exception as e:  # never a traceback (BAG2DATASET_DEBUG=1 shows it)
        if os.environ.get("BAG2DATASET_DEBUG"):
            raise
        print(f"bag2dataset: {args.bag}: {type(e).__name__}: {e}", file=sys.stderr)
        return 2
    try:
        print("\n".join(report))
        print(f"wrote {args.out}/dataset.yaml; calibrate it with: calibrate --dataset "
              f"{os.path.join(args.out, 'dataset.yaml')}", flush=True)
    except BrokenPipeError:  # | head: the dataset is written, the rest of the report not shown
        os.dup2(os.open(os.devnull, os.O_WRONLY), sys.stdout.fileno())
    if len(kept) < 3:
        print(f"bag2dataset: warning: only {len(kept)} images kept; calibrate needs at least 3 "
              "views with rotations about two axes", file=sys.stderr)
    return 0


if __name__ == "__main__":
    sys.exit(main())
