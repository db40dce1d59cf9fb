"""calibrate --ros / --ros2 files loaded as easy_handeye and easy_handeye2 load
them (easy_handeye_loaders.py, written from their code), X to 1e-12, eye in
hand and eye to hand; the camera_link option checked with check_urdf
(liburdfdom-tools) on a RealSense-style description and by composing the
published lines with the description's link_from_optical.

Environment: RWHE_CALIBRATE (the calibrate binary), RWHE_DATASETS (the
repository's datasets/ folder)."""
import json
import math
import os
import re
import shutil
import subprocess
import sys

import numpy as np
import pytest

import easy_handeye_loaders as loaders

sys.path.insert(0, os.path.join(os.path.dirname(__file__), '..', 'python'))
from pose_math import quaternion_matrix, rigid, rpy_rotation  # noqa: E402

CALIBRATE = os.environ.get('RWHE_CALIBRATE', 'calibrate')
DATASETS = os.environ.get('RWHE_DATASETS',
                          os.path.join(os.path.dirname(__file__), '..', '..', 'datasets'))


def matrix(translation, xyzw):
    assert abs(np.linalg.norm(xyzw) - 1) < 1e-15
    return rigid(quaternion_matrix(np.asarray(xyzw) / np.linalg.norm(xyzw)), translation)


def rpy_matrix(xyz, rpy):
    """URDF's origin: R = Rz(yaw) Ry(pitch) Rx(roll)."""
    return rigid(rpy_rotation(rpy), xyz)


def run(args, expect=0):
    r = subprocess.run([CALIBRATE] + args, capture_output=True, text=True)
    assert r.returncode == expect, r.stderr
    return r


def calibrate(tmp_path, dataset, name, extra=()):
    js = tmp_path / 'out.json'
    r = run(['--dataset', os.path.join(DATASETS, dataset), '--quiet', '--no-holdout',
             '--methods', 'opencv.park', '--json', str(js),
             '--ros', str(tmp_path / (name + '.yaml')), '--ros2', str(tmp_path / (name + '.calib'))]
            + list(extra))
    result = json.loads(js.read_text())['results'][0]
    key = 'tool_from_cam' if 'tool_from_cam' in result else 'base_from_cam'
    return np.array(result[key]), r


@pytest.mark.parametrize('dataset,in_hand', [('sim_chessboard', True), ('sim_eye_to_hand', False)])
def test_easy_handeye_and_easy_handeye2_load_x(tmp_path, dataset, in_hand):
    frames = 'base=world,tool=flange,cam=cam_optical,target=board'
    x, _ = calibrate(tmp_path, dataset, 'my_calib', ['--frames', frames])
    parent = 'flange' if in_hand else 'world'

    one = loaders.load_easy_handeye(tmp_path / 'my_calib.yaml')
    assert (one['parent'], one['child']) == (parent, 'cam_optical')
    assert one['parameters']['eye_on_hand'] is in_hand
    assert one['parameters']['namespace'] == '/my_calib/'
    assert one['parameters']['tracking_marker_frame'] == 'board'
    assert np.abs(matrix(one['translation'], one['rotation']) - x).max() < 1e-12

    two = loaders.load_easy_handeye2(tmp_path / 'my_calib.calib')
    assert (two['parent'], two['child']) == (parent, 'cam_optical')
    assert two['parameters']['name'] == 'my_calib'
    assert two['parameters']['calibration_type'] == ('eye_in_hand' if in_hand else 'eye_on_base')
    assert np.abs(matrix(two['translation'], two['rotation']) - x).max() < 1e-12


def test_loaders_refuse_what_their_tools_refuse(tmp_path):
    """The loaders are as strict as the originals: the old flat layout and a
    key the message lacks fail as they do in easy_handeye(2)."""
    flat = tmp_path / 'flat.yaml'
    flat.write_text('eye_on_hand: true\nrobot_effector_frame: tool0\ntracking_base_frame: c\n'
                    'transformation: {x: 0, y: 0, z: 0, qx: 0, qy: 0, qz: 0, qw: 1}\n')
    with pytest.raises(KeyError, match='parameters'):
        loaders.load_easy_handeye(flat)
    extra = tmp_path / 'extra.calib'
    extra.write_text('parameters: {name: a, calibration_type: eye_in_hand}\nrwhe: {}\n')
    with pytest.raises(AttributeError):
        loaders.load_easy_handeye2(extra)
    typed = tmp_path / 'typed.calib'
    typed.write_text('transform: {translation: {x: one}}\n')
    with pytest.raises(ValueError):
        loaders.load_easy_handeye2(typed)


LINK_FROM_OPTICAL = rpy_matrix([0, 0, 0], [-math.pi / 2, 0, -math.pi / 2])

# A robot and a camera package's description, RealSense-style: the driver's
# optical frame is a child of camera_link; rwhe's joint attaches camera_link.
URDF = """<?xml version="1.0"?>
<robot name="arm_with_camera">
  <link name="base_link"/><link name="tool0"/>
  <joint name="arm" type="fixed"><parent link="base_link"/><child link="tool0"/>
    <origin xyz="0.4 0 0.6" rpy="0 1.5707963267948966 0"/></joint>
  <link name="camera_link"/><link name="camera_color_optical_frame"/>
  <joint name="camera_optical_joint" type="fixed"><parent link="camera_link"/>
    <child link="camera_color_optical_frame"/>
    <origin xyz="0 0 0" rpy="-1.5707963267948966 0 -1.5707963267948966"/></joint>
  {rwhe_joint}
</robot>
"""


def test_camera_link_keeps_the_description_a_tree(tmp_path):
    x, r = calibrate(tmp_path, 'sim_chessboard', 'linked',
                     ['--frames', 'cam=camera_link', '--camera-link-from-optical', 'rep103'])
    assert 'REP 103' in r.stderr and 'warning' in r.stderr
    ros1 = re.search(r'static_transform_publisher ([-0-9.e ]+) tool0 camera_link\n', r.stdout)
    v = [float(t) for t in ros1.group(1).split()]
    tool_from_link = matrix(v[:3], v[3:])
    # The link where the optical X says: tool_from_link * link_from_optical = X.
    assert np.abs(tool_from_link @ LINK_FROM_OPTICAL - x).max() < 1e-12
    ros2 = re.search(r'--x (\S+) --y (\S+) --z (\S+) --qx (\S+) --qy (\S+) --qz (\S+) --qw (\S+) '
                     r'--frame-id tool0 --child-frame-id camera_link\n', r.stdout)
    v2 = [float(t) for t in ros2.groups()]
    assert np.abs(matrix(v2[:3], v2[3:]) @ LINK_FROM_OPTICAL - x).max() < 1e-12
    joint = re.search(r'<joint name="tool0_to_camera_link".*</joint>', r.stdout).group(0)
    o = re.search(r'xyz="([^"]+)" rpy="([^"]+)"', joint)
    urdf_tool_from_link = rpy_matrix([float(t) for t in o.group(1).split()],
                                     [float(t) for t in o.group(2).split()])
    assert np.abs(urdf_tool_from_link @ LINK_FROM_OPTICAL - x).max() < 1e-12
    two = loaders.load_easy_handeye2(tmp_path / 'linked.calib')
    assert two['child'] == 'camera_link'
    assert np.abs(matrix(two['translation'], two['rotation']) @ LINK_FROM_OPTICAL - x).max() < 1e-12

    if shutil.which('check_urdf') is None:
        pytest.skip('check_urdf not found: install liburdfdom-tools (tools/setup.sh does)')
    urdf = tmp_path / 'robot.urdf'
    urdf.write_text(URDF.replace('{rwhe_joint}', joint))
    c = subprocess.run(['check_urdf', str(urdf)], capture_output=True, text=True)
    assert c.returncode == 0, c.stdout + c.stderr
    assert 'root Link: base_link has 1 child(ren)' in c.stdout
    # The optical joint the same way, as users do without --camera-link-from-optical:
    # two parents for the optical frame, which check_urdf refuses.
    bad = re.sub(r'camera_link', 'camera_color_optical_frame', joint)
    urdf.write_text(URDF.replace('{rwhe_joint}', bad))
    c = subprocess.run(['check_urdf', str(urdf)], capture_output=True, text=True)
    assert c.returncode != 0


def test_link_from_optical_with_an_offset(tmp_path):
    """A driver whose optical frame sits off camera_link (tf2_echo's numbers)."""
    q = [-0.5, 0.5, -0.5, 0.5]  # REP 103's turn as a quaternion (x y z w)
    t = [0.0, 0.015, 0.0]
    spec = ','.join(repr(v) for v in t + q)
    x, r = calibrate(tmp_path, 'sim_chessboard', 'offset',
                     ['--frames', 'cam=camera_link', '--camera-link-from-optical', spec])
    one = loaders.load_easy_handeye(tmp_path / 'offset.yaml')
    link_from_optical = matrix(t, q)
    assert np.abs(link_from_optical[:3, :3] - LINK_FROM_OPTICAL[:3, :3]).max() < 1e-15
    assert np.abs(matrix(one['translation'], one['rotation']) @ link_from_optical - x).max() < 1e-12


@pytest.mark.parametrize('args,part', [
    (['--frames', 'cam=camera_link'], '--camera-link-from-optical'),
    (['--frames', 'cam=camera_link', '--camera-link-from-optical', '1,2,3'], 'x,y,z,qx,qy,qz,qw'),
    (['--frames', 'cam=camera_link', '--camera-link-from-optical', 'rep103',
      '--camera-frame-is-optical'], 'contradict'),
])
def test_camera_frame_mistakes_are_named(tmp_path, args, part):
    r = run(['--dataset', os.path.join(DATASETS, 'sim_chessboard'), '--quiet', '--no-holdout',
             '--methods', 'opencv.park', '--ros', str(tmp_path / 'a.yaml')] + args, expect=2)
    assert part in r.stderr
    assert len(r.stderr.strip().splitlines()) == 1
    assert not (tmp_path / 'a.yaml').exists()


@pytest.mark.parametrize('args,part', [
    (['--ros2', 'cal.yaml'], 'only NAME.calib'),
    (['--ros', 'hand-eye.yaml'], "ROS name"),
    (['--ros2', '3d.calib'], "ROS name"),
    (['--camera-frame-is-optical'], 'give --ros'),
])
def test_ros_file_mistakes_are_named(tmp_path, args, part):
    args = [a if not a.endswith(('.yaml', '.calib')) else str(tmp_path / a) for a in args]
    r = run(['--dataset', os.path.join(DATASETS, 'sim_chessboard'), '--quiet', '--no-holdout',
             '--methods', 'opencv.park'] + args, expect=2)
    assert part in r.stderr
    assert len(r.stderr.strip().splitlines()) == 1
