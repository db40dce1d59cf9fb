"""bag2dataset on bags written with rosbags from datasets/sim_franka (see
bag_writer.py: the arm dwelling at each pose and moving between, tf at 20 Hz
through a chain with static and moving edges, image stamps between tf
samples): a ROS 1 .bag (sensor_msgs/Image), a ROS 2 .mcap (Image with padded
rows) and a ROS 2 .db3 (CompressedImage). Each gives back the dataset's poses
to 1e-9 and its images, drops the moving images and the ones without tf with
their reasons, and calibrates to sim_franka's X within 1e-6 m. Bad input:
exit 2, one line naming the topic, frame or file and the fix.

Runs with the build's venv (BUILD/venv, tools/setup_venv.sh), which has
rosbags; skipped without it, except under CI (CI=true), where the README's
test command has made it. Environment: RWHE_BAG2DATASET, RWHE_CALIBRATE,
RWHE_DATASETS, RWHE_BINARY_DIR."""
import json
import math
import os
import re
import shutil
import struct
import subprocess
import sys

import numpy as np
import pytest

sys.path.insert(0, os.path.dirname(__file__))
import bag_writer as bw  # noqa: E402

try:
    import rosbags  # noqa: F401
except ImportError:
    where = os.environ.get('RWHE_BINARY_DIR', 'build')
    if os.environ.get('CI') == 'true':
        raise RuntimeError(f'CI=true but rosbags is not importable by {sys.executable}: the '
                           'README\'s test command (tools/setup.sh) makes the venv with '
                           f'tools/setup_venv.sh {where}')
    msg = (f"bag2dataset's venv is missing (rosbags is not importable by {sys.executable}); "
           f'make it with tools/setup_venv.sh {where}')
    pytest.skip(msg, allow_module_level=True)

HERE = os.path.dirname(os.path.abspath(__file__))
ROOT = os.path.dirname(os.path.dirname(HERE))
BIN = os.path.join(os.environ.get('RWHE_BINARY_DIR', os.path.join(ROOT, 'build')), 'bin')
BAG2DATASET = os.environ.get('RWHE_BAG2DATASET', os.path.join(BIN, 'bag2dataset'))
CALIBRATE = os.environ.get('RWHE_CALIBRATE', os.path.join(BIN, 'calibrate'))
DATASETS = os.environ.get('RWHE_DATASETS', os.path.join(ROOT, 'datasets'))
FRANKA = os.path.join(DATASETS, 'sim_franka')
N = 8


def read_poses(path):
    rows = []
    for line in open(path):
        line = line.split('#')[0].strip()
        if line:
            rows.append([float(x) for x in line.split()])
    return np.array(rows)


def read_camera():
    """K, dist, size of sim_franka/camera.yaml (OpenCV FileStorage)."""
    text = open(os.path.join(FRANKA, 'camera.yaml')).read()

    def data(key):
        block = text[text.index(key):]
        return [float(x) for x in block[block.index('[') + 1:block.index(']')].split(',')]

    size = tuple(int(re.search(k + r': (\d+)', text).group(1)) for k in ('image_width',
                                                                         'image_height'))
    return data('camera_matrix'), data('distortion_coefficients'), size


@pytest.fixture(scope='module')
def franka():
    poses = read_poses(os.path.join(FRANKA, 'RobotPosesVec.txt'))
    files = [os.path.join(FRANKA, f'im_{i + 1:02d}.png') for i in range(N)]
    pixels = [bw.read_png(f) for f in files]
    pngs = [open(f, 'rb').read() for f in files]
    return poses, pixels, pngs, read_camera()


@pytest.fixture(scope='module')
def bags(franka, tmp_path_factory):
    poses, pixels, pngs, camera = franka
    rec = bw.Recording(poses, pixels)
    d = tmp_path_factory.mktemp('bags')
    out = {}
    for fmt, kind in (('bag', 'mono8'), ('mcap', 'padded'), ('db3', 'compressed')):
        path = d / ('robot.bag' if fmt == 'bag' else 'robot_' + fmt)
        bw.write_bag(path, fmt, rec, camera, pixels, pngs, image_kind=kind)
        out[fmt] = path
    board = d / 'board.yaml'
    board.write_text('board:\n  type: chessboard\n  inner_corners: [9, 6]\n  square_size: 0.025\n')
    return rec, out, board


def run(args, expect=0):
    r = subprocess.run([BAG2DATASET] + [str(a) for a in args], capture_output=True, text=True)
    assert r.returncode == expect, r.stdout + r.stderr
    if expect:
        assert 'Traceback' not in r.stderr
        assert len(r.stderr.strip().splitlines()) == 1, r.stderr
    return r


def convert(bag, board, out, *extra):
    return run(['--bag', bag, '--out', out, '--image-topic', '/camera/image_raw',
                '--camera-info-topic', '/camera/camera_info', '--base-frame', 'base_link',
                '--tool-frame', 'tool0', '--setup', 'eye_in_hand', '--board-file', board]
               + list(extra))


def calibrate_x(dataset, tmp_path, name):
    js = tmp_path / (name + '.json')
    r = subprocess.run([CALIBRATE, '--dataset', os.path.join(dataset, 'dataset.yaml'), '--quiet',
                        '--no-holdout', '--methods', 'rwhe.shah,ceres.rp1', '--json', str(js)],
                       capture_output=True, text=True)
    assert r.returncode == 0, r.stderr
    return {m['method']: np.array(m['tool_from_cam']) for m in json.loads(js.read_text())['results']}


@pytest.fixture(scope='module')
def franka_x(tmp_path_factory):
    return calibrate_x(FRANKA, tmp_path_factory.mktemp('franka'), 'franka')


@pytest.mark.parametrize('fmt', ['bag', 'mcap', 'db3'])
def test_bag_gives_back_the_dataset(bags, franka, franka_x, tmp_path, fmt):
    rec, paths, board = bags
    poses, pixels, pngs, (k, dist, size) = franka
    out = tmp_path / 'ds'
    r = convert(paths[fmt], board, out)
    report = r.stdout.splitlines()

    # One line per image, in stamp order: the dwell images kept, the others
    # dropped with their reason.
    lines = [ln for ln in report if ln.startswith('image ')]
    assert len(lines) == len(rec.shots)
    kept = []
    for (t, idx, what), line in zip(rec.shots, lines):
        if what == 'dwell':
            assert ': kept as img_' in line, line
            kept.append(idx)
        elif what == 'moving':
            assert ': dropped, moving: ' in line and 'mm/s' in line, line
            speed = float(re.search(r'moving: ([0-9.]+) mm/s', line).group(1))
            assert speed > 50  # mid-move, well above the 2 mm/s bound
        elif what == 'again':
            n = 1 + rec.shots.index(next(x for x in rec.shots if x[1:] == (idx, 'dwell')))
            assert f': dropped, same standstill as image {n} (one image per pose' in line, line
        elif what == 'no tf':
            assert ": dropped, no tf: before the first sample of 'base_link' -> 'link1'" in line
        else:
            assert ': dropped, no tf within 0.2 s' in line and "'base_link' -> 'link1'" in line
    assert kept == list(range(N))
    assert f'{N} of {len(rec.shots)} images kept' in report
    assert (out / 'bag2dataset.txt').read_text().splitlines() == report[:-1]

    # Poses: the dataset's, to 1e-9 (quaternions up to sign).
    got = read_poses(out / 'RobotPosesVec.txt')
    assert got.shape == (N, 7)
    assert np.abs(got[:, :3] - poses[:, :3]).max() < 1e-9
    sign = np.sign(np.sum(got[:, 3:] * poses[:, 3:], axis=1))[:, None]
    q_err = np.abs(got[:, 3:] - sign * poses[:, 3:]).max()
    assert q_err < 1e-9
    print(f'{fmt}: translation error {np.abs(got[:, :3] - poses[:, :3]).max():.2e} m, '
          f'quaternion error {q_err:.2e}')

    # Images: the same pixels (PNG bytes as they were for CompressedImage).
    manifest = (out / 'dataset.yaml').read_text()
    files = re.search(r'^images: \[(.*)\]$', manifest, re.M).group(1).split(', ')
    assert len(files) == N
    for i, f in enumerate(files):
        if fmt == 'db3':
            assert (out / f).read_bytes() == pngs[i]
        else:
            assert np.array_equal(bw.read_png(out / f), pixels[i])
    assert 'image_size: [640, 480]' in manifest
    assert 'format: xyz_quat_xyzw' in manifest and 'frame: base_from_tool' in manifest
    assert 'setup: eye_in_hand' in manifest
    assert ('tf chain: base_link -[tf]-> link1 -[tf]-> flange -[static]-> tool0' in manifest)

    # camera.yaml: CameraInfo's numbers, as they were.
    cam = (out / 'camera.yaml').read_text()
    assert 'camera_matrix:\n  rows: 3\n  cols: 3\n  data: [' + ', '.join(map(repr, k)) in cam
    assert 'distortion_model: plumb_bob' in cam
    assert 'data: [' + ', '.join(map(repr, dist)) + ']' in cam

    # calibrate: sim_franka's X (same images, same poses to 1e-16).
    mine, theirs = calibrate_x(out, tmp_path, 'bag'), franka_x
    assert set(mine) == set(theirs) == {'rwhe.shah', 'ceres.rp1'}
    for m in mine:
        diff = np.abs(mine[m] - theirs[m])
        print(f'{fmt}: {m} X difference {diff[:3, 3].max():.2e} m, rotation {diff[:3, :3].max():.2e}')
        assert diff[:3, 3].max() < 1e-6
        assert diff[:3, :3].max() < 1e-6


def test_path_up_and_down_and_eye_to_hand(bags, franka, tmp_path):
    """tool0 -> base_link walks the chain the other way: the inverse poses."""
    rec, paths, board = bags
    poses = franka[0]
    out = tmp_path / 'inv'
    run(['--bag', paths['bag'], '--out', out, '--image-topic', '/camera/image_raw',
         '--base-frame', '/tool0', '--tool-frame', 'base_link', '--setup', 'eye_to_hand',
         '--board-file', board])
    got = read_poses(out / 'RobotPosesVec.txt')
    for g, p in zip(got, poses):
        m = bw.pose_matrix(g[:3], g[3:]) @ bw.pose_matrix(p[:3], p[3:])
        assert np.abs(m - np.eye(4)).max() < 1e-9
    manifest = (out / 'dataset.yaml').read_text()
    assert 'setup: eye_to_hand' in manifest
    assert 'camera:' not in manifest and not (out / 'camera.yaml').exists()
    assert 'tool0 <-[static]- flange <-[tf]- link1 <-[tf]- base_link' in manifest


def test_bgr_and_rgb_images_keep_their_colours(tmp_path):
    """image_file on synthetic colour messages: the PNG holds R, G, B."""
    bag2dataset = tool_module()
    rgb = np.random.default_rng(3).integers(0, 256, (5, 7, 3), dtype=np.uint8)

    class Msg:
        height, width, is_bigendian = 5, 7, 0

    for enc, order in (('rgb8', [0, 1, 2]), ('bgr8', [2, 1, 0]), ('bgra8', [2, 1, 0, 3])):
        m = Msg()
        m.encoding = enc
        c = len(order)
        px = np.zeros((5, 7, c), np.uint8)
        px[:, :, :3] = rgb[:, :, order[:3]]
        if c == 4:
            px[:, :, 3] = 255
        m.step = 7 * c + 3
        m.data = np.hstack([px.reshape(5, -1), np.zeros((5, 3), np.uint8)]).ravel()
        ext, data, w, h = bag2dataset.image_file(m, 'sensor_msgs/msg/Image', '/c', 1)
        (tmp_path / 'c.png').write_bytes(data)
        assert (ext, w, h) == ('png', 7, 5)
        assert np.array_equal(bw.read_png(tmp_path / 'c.png'), rgb), enc


def tool_module():
    sys.path.insert(0, os.path.join(ROOT, 'tools', 'bag2dataset'))
    import bag2dataset

    return bag2dataset


def test_interpolation_between_tf_samples_is_slerp_and_lerp():
    """Two moving edges turning about z (and a static one): at a stamp 30%
    of the way between samples the tool has turned 30% of each edge's step,
    and slid 30% of the way; a gap over --max-tf-gap refuses the stamp."""
    b2d = tool_module()

    class Tf:
        def __init__(self, parent, child, t, xyz, angle):
            self.header = type('H', (), {})()
            self.header.frame_id, self.child_frame_id = parent, child
            self.header.stamp = type('S', (), {'sec': t // 10**9, 'nanosec': t % 10**9})()
            v = type('V', (), {})()
            v.x, v.y, v.z = xyz
            q = type('Q', (), {})()
            q.x, q.y, q.z, q.w = 0.0, 0.0, math.sin(angle / 2), math.cos(angle / 2)
            self.transform = type('T', (), {'translation': v, 'rotation': q})()

    tree = b2d.TfTree()
    s = 10**9
    tree.add(Tf('base', 'a', 5 * s, (0, 0, 0), 0.0), static=False)
    tree.add(Tf('base', 'a', 6 * s, (1, 0, 0), 1.0), static=False)
    tree.add(Tf('base', 'a', 9 * s, (1, 0, 0), 1.0), static=False)  # 3 s later: a gap
    tree.add(Tf('a', 'b', 5 * s, (0, 0, 0), 0.5), static=False)
    tree.add(Tf('a', 'b', 6 * s, (0, 0, 2), -1.5), static=False)
    tree.add(Tf('b', 'tool', 0, (0, 0, 0), 0.25), static=True)
    for e in tree.edges.values():
        e.finish()
    chain = b2d.Chain(tree, 'base', 'tool', 3 * s // 2)
    (t, q), why = chain.at(5 * s + 3 * s // 10)
    assert why is None
    angle = 0.3 * 1.0 + (0.5 + 0.3 * (-1.5 - 0.5)) + 0.25
    want_q = (0, 0, math.sin(angle / 2), math.cos(angle / 2))
    assert max(abs(a - b) for a, b in zip(q, want_q)) < 1e-15
    # a's origin at (0.3, 0, 0); b's 0.6 m above it (a turned about z: z stays)
    assert max(abs(a - b) for a, b in zip(t, (0.3, 0, 0.6))) < 1e-15
    pose, why = chain.at(7 * s)
    assert pose is None and 'no tf within 1.5 s' in why and "'base' -> 'a'" in why
    # The speed is the interpolated motion's: the tool slides 1 m/s along x
    # (a) and rises 2 m/s (b), and turns 1 - 2 = -1 rad/s about z.
    v, w = chain.speed(5 * s + s // 2, chain.at(5 * s + s // 2)[0], s // 4)
    assert abs(v - math.sqrt(5)) < 1e-9 and abs(w - 1) < 1e-9


def test_jpeg_and_png_sizes_and_camera_info_refusals():
    b2d = tool_module()
    sof = struct.pack('>BHHB', 8, 480, 640, 3) + bytes(9)
    jpeg = (b'\xff\xd8' + b'\xff\xe0' + struct.pack('>H', 16) + b'JFIF\x00' + bytes(9) +
            b'\xff\xc0' + struct.pack('>H', 2 + len(sof)) + sof + b'\xff\xd9')
    assert b2d.encoded_size(jpeg) == ('jpg', 640, 480)
    png = b2d.png_bytes(np.zeros((3, 5), np.uint8))
    assert b2d.encoded_size(png) == ('png', 5, 3)
    assert b2d.encoded_size(b'GIF89a') is None

    class Info:  # ROS 2 spelling; ROS 1's K, D, R, P are read too
        width, height, distortion_model = 640, 480, 'plumb_bob'
        k = [600, 0, 320, 0, 600, 240, 0, 0, 1]
        d = [0.1, 0, 0, 0, 0]
        r, p = [1, 0, 0, 0, 1, 0, 0, 0, 1], [600, 0, 320, 0, 0, 600, 240, 0, 0, 0, 1, 0]
        header = type('H', (), {'frame_id': 'cam'})()

    assert 'distortion_coefficients:\n  rows: 1\n  cols: 5\n  data: [0.1, 0.0' in b2d.camera_yaml(
        Info(), '/ci', (640, 480))
    for change, words in ((dict(k=[0.0] * 9), 'the camera is not calibrated'),
                          (dict(distortion_model='equidistant', d=[0.1] * 4), 'fisheye'),
                          (dict(width=1280, height=720), 'camera_info is 1280x720 but the images '
                                                         'are 640x480')):
        info = Info()
        for key, value in change.items():
            setattr(info, key, value)
        with pytest.raises(b2d.InputError, match=words):
            b2d.camera_yaml(info, '/ci', (640, 480))


def test_the_venv_missing_says_how_to_make_it(tmp_path):
    text = open(BAG2DATASET).read()
    venv = re.search(r'^venv="(.*)"$', text, re.M).group(1)
    fake = tmp_path / 'bag2dataset'
    fake.write_text(text.replace(f'venv="{venv}"', f'venv="{tmp_path}/no_venv"'))
    fake.chmod(0o755)
    r = subprocess.run([str(fake), '--help'], capture_output=True, text=True)
    assert r.returncode == 2
    assert 'tools/setup_venv.sh' in r.stderr and 'no_venv' in r.stderr


def error(bags, tmp_path, *changes, drop=()):
    rec, paths, board = bags
    opts = {'--bag': paths['mcap'], '--out': tmp_path / 'o', '--image-topic': '/camera/image_raw',
            '--camera-info-topic': '/camera/camera_info', '--base-frame': 'base_link',
            '--tool-frame': 'tool0', '--board-file': board}
    opts.update(dict(zip(changes[::2], changes[1::2])))
    args = [x for k, v in opts.items() if k not in drop for x in (k, v)]
    r = run(args, expect=2)
    assert not (tmp_path / 'o' / 'dataset.yaml').exists()
    return r.stderr


def test_errors_name_the_topic_frame_or_file_and_the_fix(bags, tmp_path):
    e = error(bags, tmp_path, '--image-topic', '/camera/color/image_raw')
    assert 'no topic /camera/color/image_raw' in e and 'image topics there: /camera/image_raw' in e
    assert '--image-topic' in e

    e = error(bags, tmp_path, '--image-topic', '/tf')
    assert 'topic /tf is tf2_msgs/msg/TFMessage, not sensor_msgs/Image' in e

    e = error(bags, tmp_path, '--camera-info-topic', '/camera/info')
    assert 'no topic /camera/info' in e and 'camera_info topics there: /camera/camera_info' in e

    e = error(bags, tmp_path, '--tool-frame', 'tool1')
    assert "tool frame 'tool1' is not in the bag's tf" in e
    assert 'base_link, camera_link, flange, link1, map, odom, tool0, world' in e
    assert '--tool-frame' in e

    e = error(bags, tmp_path, '--base-frame', 'map')
    assert "no tf path between base 'map' and tool 'tool0'" in e
    assert "roots 'map' and 'world'" in e

    e = error(bags, tmp_path, '--base-frame', 'flange')
    assert 'the tf chain flange -[static]-> tool0 has no moving transform' in e
    assert "record the robot's /tf" in e

    e = error(bags, tmp_path, '--max-tf-gap', '0.01')
    assert f'no image of /camera/image_raw kept ({len(bags[0].shots)} dropped' in e and 'no tf within 0.01 s' in e
    assert '--max-tf-gap' in e

    e = error(bags, tmp_path, '--max-tf-gap', 'soon')
    assert "--max-tf-gap: expected a number, got 'soon'" in e

    not_a_bag = tmp_path / 'notes.bag'
    not_a_bag.write_text('hello\n')
    e = error(bags, tmp_path, '--bag', not_a_bag)
    assert f'{not_a_bag}: cannot be read as a ROS bag' in e

    e = error(bags, tmp_path, '--bag', tmp_path / 'nothing.bag')
    assert 'no such file or folder' in e

    folder = tmp_path / 'empty_folder'
    folder.mkdir()
    e = error(bags, tmp_path, '--bag', folder)
    assert 'without metadata.yaml' in e

    bad_board = tmp_path / 'board.yaml'
    bad_board.write_text('inner_corners: [9, 6]\n')
    e = error(bags, tmp_path, '--board-file', bad_board)
    assert "expected a 'board:' block with its 'type'" in e and 'make_board' in e

    e = error(bags, tmp_path, drop=('--tool-frame',))
    assert 'the following arguments are required: --tool-frame' in e

    full = tmp_path / 'full'
    full.mkdir()
    (full / 'x.txt').write_text('mine\n')
    e = error(bags, tmp_path, '--out', full)
    assert 'the folder is not empty' in e and '--force' in e


def test_the_mcap_file_itself_names_its_bag(bags, tmp_path):
    """--bag FOLDER/x.mcap reads the folder, as ros2 bag does."""
    rec, paths, board = bags
    mcap = next(p for p in os.listdir(paths['mcap']) if p.endswith('.mcap'))
    out = tmp_path / 'ds'
    convert(paths['mcap'] / mcap, board, out)
    assert len(read_poses(out / 'RobotPosesVec.txt')) == N
    # Again with --force: replaced, not added to.
    (out / 'img_9999.png').write_bytes(b'old')
    convert(paths['mcap'] / mcap, board, out, '--force')
    assert not (out / 'img_9999.png').exists()
    shutil.rmtree(out)
