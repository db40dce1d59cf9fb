"""A robot recording made from a dataset, written as ROS bags with rosbags.

The arm dwells 1.2 s at each of the dataset's poses and moves 0.8 s to the
next. tf runs at 20 Hz (samples every 50 ms); the tool's pose in tf is a chain

    world -[static]-> base_link -[tf]-> link1 -[tf]-> flange -[static]-> tool0

(plus a static flange -> camera_link and a separate static map -> odom tree),
where base_link -> link1 turns with the arm and link1 -> flange makes up the
rest, so that base_from_tool is the dataset's pose during each dwell. Images:
each dwell's (the dataset's image, stamped 625 ms into the dwell, between two
tf samples), one in the middle of each move, one 0.3 s before the first tf
sample, one in a 0.4 s hole left in the tf of the sixth dwell and two more
in the third dwell, before and after its image.
"""
import math
import struct
import zlib

import numpy as np

T0 = 1_700_000_000 * 10**9  # ns
TF_STEP = 50_000_000
DWELL = 1_200_000_000
MOVE = 800_000_000
START = T0 + 500_000_000  # the first dwell
GAP_DWELL = 5  # tf has a hole early in this dwell


# ------------------------------------------------------------------ geometry
def quat_matrix(q):
    x, y, z, w = np.asarray(q, float) / np.linalg.norm(q)
    return np.array([[1 - 2 * (y * y + z * z), 2 * (x * y - z * w), 2 * (x * z + y * w)],
                     [2 * (x * y + z * w), 1 - 2 * (x * x + z * z), 2 * (y * z - x * w)],
                     [2 * (x * z - y * w), 2 * (y * z + x * w), 1 - 2 * (x * x + y * y)]])


def matrix_quat(r):
    """x y z w of a rotation matrix (Shepperd's method)."""
    t = np.trace(r)
    if t > 0:
        s = 2 * math.sqrt(1 + t)
        q = [(r[2, 1] - r[1, 2]) / s, (r[0, 2] - r[2, 0]) / s, (r[1, 0] - r[0, 1]) / s, s / 4]
    else:
        i = int(np.argmax(np.diag(r)))
        j, k = (i + 1) % 3, (i + 2) % 3
        s = 2 * math.sqrt(1 + r[i, i] - r[j, j] - r[k, k])
        q = [0.0] * 4
        q[i] = s / 4
        q[j] = (r[j, i] + r[i, j]) / s
        q[k] = (r[k, i] + r[i, k]) / s
        q[3] = (r[k, j] - r[j, k]) / s
    return np.array(q)


def pose_matrix(xyz, q):
    m = np.eye(4)
    m[:3, :3] = quat_matrix(q)
    m[:3, 3] = xyz
    return m


def rot(axis, angle):
    a = np.asarray(axis, float) / np.linalg.norm(axis)
    k = np.array([[0, -a[2], a[1]], [a[2], 0, -a[0]], [-a[1], a[0], 0]])
    return np.eye(3) + math.sin(angle) * k + (1 - math.cos(angle)) * k @ k


def blend(m0, m1, u):
    """Straight line and shortest rotation from m0 to m1 (u in 0..1)."""
    q0, q1 = matrix_quat(m0[:3, :3]), matrix_quat(m1[:3, :3])
    if q0 @ q1 < 0:
        q1 = -q1
    th = math.acos(min(1.0, q0 @ q1))
    q = q0 if th < 1e-12 else (math.sin((1 - u) * th) * q0 + math.sin(u * th) * q1) / math.sin(th)
    m = pose_matrix((1 - u) * m0[:3, 3] + u * m1[:3, 3], q)
    return m


FLANGE_FROM_TOOL = np.eye(4)
FLANGE_FROM_TOOL[:3, :3] = rot([1, 0.2, 0], 0.3)
FLANGE_FROM_TOOL[:3, 3] = [0.01, -0.02, 0.107]
WORLD_FROM_BASE = pose_matrix([1.0, 2.0, 0.0], [0, 0, math.sin(0.35), math.cos(0.35)])
FLANGE_FROM_CAMERA_LINK = pose_matrix([0.05, 0, 0.02], [0, 0, 0, 1])
MAP_FROM_ODOM = pose_matrix([3.0, 0, 0], [0, 0, 0, 1])


def link1(k):
    """base_from_link1 while dwelling at pose k: the arm's first joint."""
    m = np.eye(4)
    m[:3, :3] = rot([0, 0, 1], 0.4 * k - 1.3)
    m[:3, 3] = [0, 0, 0.333]
    return m


class Recording:
    """The timeline: dynamic tf samples and image stamps (ns)."""

    def __init__(self, poses, images):
        self.poses = [pose_matrix(p[:3], p[3:]) for p in poses]
        self.images = images
        n = len(poses)
        self.dwell = [START + k * (DWELL + MOVE) for k in range(n)]
        self.end = self.dwell[-1] + DWELL + 500_000_000
        gap = (self.dwell[GAP_DWELL], self.dwell[GAP_DWELL] + 400_000_000)
        self.gap = gap
        self.tf_stamps = [t for t in range(T0, self.end + 1, TF_STEP) if not gap[0] < t < gap[1]]
        # (stamp, image index in the dataset, what): 'dwell', 'moving', 'no tf', 'gap', 'again'
        self.shots = [(T0 - 300_000_000, 0, 'no tf')]
        for k in range(n):
            self.shots.append((self.dwell[k] + 625_000_000, k, 'dwell'))
            if k + 1 < n:
                self.shots.append((self.dwell[k] + DWELL + MOVE // 2 + 13_000_000, k, 'moving'))
        self.shots.append((gap[0] + 100_000_000, GAP_DWELL, 'gap'))
        for dt in (362_000_000, 913_000_000):  # more still images in dwell 2: one is kept
            self.shots.append((self.dwell[2] + dt, 2, 'again'))
        self.shots.sort()

    def state(self, t):
        """(base_from_link1, base_from_tool) at t."""
        for k, s in enumerate(self.dwell):
            if t <= s + DWELL:
                if t >= s or k == 0:
                    return link1(k), self.poses[k]
                u = (t - (s - MOVE)) / MOVE
                u = u * u * (3 - 2 * u)  # smooth start and stop
                return (blend(link1(k - 1), link1(k), u),
                        blend(self.poses[k - 1], self.poses[k], u))
        return link1(len(self.poses) - 1), self.poses[-1]

    def edges(self, t):
        """The moving edges at t: (parent, child, parent_from_child)."""
        a, p = self.state(t)
        b = np.linalg.inv(a) @ p @ np.linalg.inv(FLANGE_FROM_TOOL)
        return [('base_link', 'link1', a), ('link1', 'flange', b)]


STATIC = [('world', 'base_link', WORLD_FROM_BASE), ('flange', 'tool0', FLANGE_FROM_TOOL),
          ('flange', 'camera_link', FLANGE_FROM_CAMERA_LINK), ('map', 'odom', MAP_FROM_ODOM)]


# ------------------------------------------------------------------ PNG
def read_png(path):
    """An 8-bit grey or RGB non-interlaced PNG as a numpy array."""
    data = open(path, 'rb').read()
    assert data[:8] == b'\x89PNG\r\n\x1a\n'
    pos, idat = 8, b''
    while pos < len(data):
        (n,) = struct.unpack('>I', data[pos:pos + 4])
        kind = data[pos + 4:pos + 8]
        if kind == b'IHDR':
            w, h, depth, colour, _, _, interlace = struct.unpack('>IIBBBBB', data[pos + 8:pos + 21])
            assert depth == 8 and colour in (0, 2) and interlace == 0
        elif kind == b'IDAT':
            idat += data[pos + 8:pos + 8 + n]
        pos += 12 + n
    c = 3 if colour == 2 else 1
    raw = zlib.decompress(idat)
    stride = w * c
    out = bytearray(h * stride)
    prev = bytearray(stride)
    for r in range(h):
        f = raw[r * (stride + 1)]
        line = bytearray(raw[r * (stride + 1) + 1:(r + 1) * (stride + 1)])
        if f == 1:
            for x in range(c, stride):
                line[x] = (line[x] + line[x - c]) & 255
        elif f == 2:
            line = bytearray((a + b) & 255 for a, b in zip(line, prev))
        elif f == 3:
            for x in range(stride):
                left = line[x - c] if x >= c else 0
                line[x] = (line[x] + ((left + prev[x]) >> 1)) & 255
        elif f == 4:
            for x in range(stride):
                a = line[x - c] if x >= c else 0
                b = prev[x]
                cc = prev[x - c] if x >= c else 0
                p = a + b - cc
                pa, pb, pc = abs(p - a), abs(p - b), abs(p - cc)
                pr = a if pa <= pb and pa <= pc else (b if pb <= pc else cc)
                line[x] = (line[x] + pr) & 255
        out[r * stride:(r + 1) * stride] = line
        prev = line
    arr = np.frombuffer(bytes(out), np.uint8).reshape(h, w, c)
    return arr[:, :, 0] if c == 1 else arr


# ------------------------------------------------------------------ bags
def _time(ts, t):
    return ts.types['builtin_interfaces/msg/Time'](sec=t // 10**9, nanosec=t % 10**9)


def _header(ts, ros1, t, frame):
    h = ts.types['std_msgs/msg/Header']
    return h(seq=0, stamp=_time(ts, t), frame_id=frame) if ros1 else h(stamp=_time(ts, t),
                                                                        frame_id=frame)


def _tf(ts, ros1, t, edges):
    T = ts.types
    out = []
    for parent, child, m in edges:
        q = matrix_quat(m[:3, :3])
        out.append(T['geometry_msgs/msg/TransformStamped'](
            header=_header(ts, ros1, t, parent), child_frame_id=child,
            transform=T['geometry_msgs/msg/Transform'](
                translation=T['geometry_msgs/msg/Vector3'](x=m[0, 3], y=m[1, 3], z=m[2, 3]),
                rotation=T['geometry_msgs/msg/Quaternion'](x=q[0], y=q[1], z=q[2], w=q[3]))))
    return T['tf2_msgs/msg/TFMessage'](transforms=out)


def _camera_info(ts, ros1, t, camera):
    k, d, (w, h) = camera
    f = dict(header=_header(ts, ros1, t, 'camera_optical_frame'), height=h, width=w,
             distortion_model='plumb_bob', binning_x=0, binning_y=0,
             roi=ts.types['sensor_msgs/msg/RegionOfInterest'](x_offset=0, y_offset=0, height=0,
                                                              width=0, do_rectify=False))
    p = np.zeros(12)
    p[[0, 1, 2, 5, 6, 10]] = [k[0], k[1], k[2], k[4], k[5], 1]
    arrays = {'d': np.array(d, float), 'k': np.array(k, float), 'r': np.eye(3).ravel(), 'p': p}
    f.update({(n.upper() if ros1 else n): v for n, v in arrays.items()})
    return ts.types['sensor_msgs/msg/CameraInfo'](**f)


def _image(ts, ros1, t, kind, pixels, png):
    if kind == 'compressed':
        return ts.types['sensor_msgs/msg/CompressedImage'](
            header=_header(ts, ros1, t, 'camera_optical_frame'), format='mono8; png compressed',
            data=np.frombuffer(png, np.uint8))
    h, w = pixels.shape
    pad = 8 if kind == 'padded' else 0  # rows longer than the pixels, as some drivers send
    rows = np.zeros((h, w + pad), np.uint8)
    rows[:, :w] = pixels
    rows[:, w:] = 77
    return ts.types['sensor_msgs/msg/Image'](
        header=_header(ts, ros1, t, 'camera_optical_frame'), height=h, width=w, encoding='mono8',
        is_bigendian=0, step=w + pad, data=rows.ravel())


def write_bag(path, fmt, rec, camera, pixels, pngs, image_kind='mono8'):
    """fmt: 'bag' (ROS 1), 'mcap' or 'db3' (ROS 2 folder)."""
    from rosbags.typesys import Stores, get_typestore

    ros1 = fmt == 'bag'
    ts = get_typestore(Stores.ROS1_NOETIC if ros1 else Stores.ROS2_HUMBLE)
    if ros1:  # rosbags' noetic store has no tf2_msgs: tf's own definition
        from rosbags.typesys import get_types_from_msg

        ts.register(get_types_from_msg('geometry_msgs/TransformStamped[] transforms',
                                       'tf2_msgs/msg/TFMessage'))
    ser = ts.serialize_ros1 if ros1 else ts.serialize_cdr
    img_type = ('sensor_msgs/msg/CompressedImage' if image_kind == 'compressed' else
                'sensor_msgs/msg/Image')
    msgs = []  # (t, topic, type, message)
    tft = 'tf2_msgs/msg/TFMessage'
    msgs.append((T0, '/tf_static', tft, _tf(ts, ros1, T0, STATIC)))
    for t in rec.tf_stamps:
        msgs.append((t, '/tf', tft, _tf(ts, ros1, t, rec.edges(t))))
    for t in (T0, (T0 + rec.end) // 2, rec.end):
        msgs.append((t, '/camera/camera_info', 'sensor_msgs/msg/CameraInfo',
                     _camera_info(ts, ros1, t, camera)))
    for t, k, _ in rec.shots:
        msgs.append((t + 20_000_000, '/camera/image_raw', img_type,
                     _image(ts, ros1, t, image_kind, pixels[k], pngs[k])))
    msgs.sort(key=lambda m: m[0])
    if ros1:
        from rosbags.rosbag1 import Writer

        writer = Writer(path)
        add = lambda topic, typ: writer.add_connection(topic, typ, typestore=ts)  # noqa: E731
    else:
        from rosbags.rosbag2 import StoragePlugin, Writer

        plugin = StoragePlugin.MCAP if fmt == 'mcap' else StoragePlugin.SQLITE3
        writer = Writer(path, version=9, storage_plugin=plugin)
        add = lambda topic, typ: writer.add_connection(topic, typ, typestore=ts)  # noqa: E731
    with writer:
        conns = {}
        for t, topic, typ, msg in msgs:
            if topic not in conns:
                conns[topic] = add(topic, typ)
            writer.write(conns[topic], t, ser(msg, typ))
