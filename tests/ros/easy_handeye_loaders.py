"""How easy_handeye and easy_handeye2 load a calibration file, rewritten from
their own loading code so that rwhe's files are tested by what reads them,
not by rwhe's idea of the format.

easy_handeye (ROS 1; IFL-CAMP/easy_handeye,
easy_handeye/src/easy_handeye/handeye_calibration.py, v0.3.0 to v0.4.3 and
HEAD): HandeyeCalibration.from_filename reads the file with yaml.safe_load and
from_dict builds HandeyeCalibrationParameters(**in_dict['parameters']) (a
keyword the constructor lacks is a TypeError) and the transform from
in_dict['transformation'] {x, y, z, qx, qy, qz, qw}; its header frame is
robot_effector_frame when eye_on_hand, else robot_base_frame, its child
tracking_base_frame. The constructor's keywords differ by version: v0.4.3
added freehand_robot_movement; both signatures are checked.

easy_handeye2 (ROS 2; marcoesposito1988/easy_handeye2,
easy_handeye2/easy_handeye2/handeye_calibration.py): load_calibration reads
NAME.calib with yaml.full_load and fills an easy_handeye2_msgs/HandeyeCalibration
with rosidl_runtime_py's set_message_fields (ros2/rosidl_runtime_py,
set_message.py): getattr(msg, key) for every key (AttributeError on one the
message lacks), the value kept when its type is the field's, else converted
by the field's type, else a nested message filled recursively; the generated
message setters then assert the field type (str, bool, float). The
publisher (handeye_publisher.py) sends `transform` from robot_effector_frame
(calibration_type eye_in_hand) or robot_base_frame to tracking_base_frame.
"""
import yaml


# --- easy_handeye --------------------------------------------------------

class _ParametersV040:
    """HandeyeCalibrationParameters.__init__ of v0.4.0-v0.4.2."""

    def __init__(self, namespace, move_group_namespace='/', move_group='manipulator',
                 eye_on_hand=None, robot_base_frame=None, robot_effector_frame=None,
                 tracking_base_frame=None, tracking_marker_frame=None):
        self.namespace = namespace
        self.move_group_namespace = move_group_namespace
        self.move_group = move_group
        self.eye_on_hand = eye_on_hand
        self.robot_base_frame = robot_base_frame
        self.robot_effector_frame = robot_effector_frame
        self.tracking_base_frame = tracking_base_frame
        self.tracking_marker_frame = tracking_marker_frame


class _ParametersV043(_ParametersV040):
    """v0.4.3 and HEAD: freehand_robot_movement added."""

    def __init__(self, namespace, move_group_namespace='/', move_group='manipulator',
                 eye_on_hand=None, robot_base_frame=None, robot_effector_frame=None,
                 tracking_base_frame=None, tracking_marker_frame=None,
                 freehand_robot_movement=None):
        super().__init__(namespace, move_group_namespace, move_group, eye_on_hand,
                         robot_base_frame, robot_effector_frame, tracking_base_frame,
                         tracking_marker_frame)
        self.freehand_robot_movement = freehand_robot_movement


def load_easy_handeye(path):
    """{parent, child, translation [x, y, z], rotation [x, y, z, w], parameters}."""
    with open(path) as f:
        in_dict = yaml.safe_load(f.read())
    for constructor in (_ParametersV040, _ParametersV043):
        parameters = constructor(**in_dict['parameters'])
    tr = in_dict['transformation']
    translation = [tr['x'], tr['y'], tr['z']]
    rotation = [tr['qx'], tr['qy'], tr['qz'], tr['qw']]
    for v in translation + rotation:
        float(v)  # geometry_msgs' Vector3/Quaternion take numbers
    parent = (parameters.robot_effector_frame if parameters.eye_on_hand
              else parameters.robot_base_frame)
    return {'parent': parent, 'child': parameters.tracking_base_frame,
            'translation': translation, 'rotation': rotation, 'parameters': vars(parameters)}


# --- easy_handeye2 -------------------------------------------------------

class _Message:
    """A generated rosidl message: fixed fields, setters that assert types."""
    _fields = {}

    def __init__(self):
        for name, kind in self._fields.items():
            object.__setattr__(self, name, kind() if isinstance(kind, type) else kind[1])

    def __getattr__(self, name):
        raise AttributeError("'%s' object has no attribute '%s'" % (type(self).__name__, name))

    def __setattr__(self, name, value):
        if name not in self._fields:
            raise AttributeError(name)
        kind = self._fields[name]
        kind = kind if isinstance(kind, type) else kind[0]
        assert isinstance(value, kind), \
            "The '%s' field must be of type '%s'" % (name, kind.__name__)
        object.__setattr__(self, name, value)


class Vector3(_Message):
    _fields = {'x': float, 'y': float, 'z': float}


class Quaternion(_Message):
    _fields = {'x': float, 'y': float, 'z': float, 'w': (float, 1.0)}


class Transform(_Message):
    _fields = {'translation': Vector3, 'rotation': Quaternion}


class HandeyeCalibrationParameters(_Message):
    # easy_handeye2_msgs/msg/HandeyeCalibrationParameters.msg
    _fields = {'name': str, 'calibration_type': str, 'robot_base_frame': str,
               'robot_effector_frame': str, 'tracking_base_frame': str,
               'tracking_marker_frame': str, 'freehand_robot_movement': bool,
               'move_group_namespace': (str, '/'), 'move_group': (str, 'manipulator')}


class HandeyeCalibration(_Message):
    # easy_handeye2_msgs/msg/HandeyeCalibration.msg
    _fields = {'parameters': HandeyeCalibrationParameters, 'transform': Transform}


def set_message_fields(msg, values):
    """rosidl_runtime_py.set_message_fields for scalar and nested fields."""
    try:
        items = values.items()
    except AttributeError:
        raise TypeError("Value '%s' is expected to be a dictionary but is a %s"
                        % (values, type(values).__name__))
    for field_name, field_value in items:
        field = getattr(msg, field_name)
        field_type = type(field)
        if type(field_value) is field_type:
            value = field_value
        else:
            try:
                if issubclass(field_type, _Message):
                    raise TypeError('a message takes keywords, not a %s'
                                    % type(field_value).__name__)
                value = field_type(field_value)
            except TypeError:
                value = field_type()
                set_message_fields(value, field_value)
        setattr(msg, field_name, value)


def load_easy_handeye2(path):
    """{parent, child, translation, rotation, parameters} as the publisher sends it."""
    with open(path) as f:
        m = yaml.full_load(f.read())
    calibration = HandeyeCalibration()
    set_message_fields(calibration, m)
    p = calibration.parameters
    if p.calibration_type not in ('eye_in_hand', 'eye_on_base'):
        raise ValueError('calibration_type %r: easy_handeye2 knows eye_in_hand and eye_on_base'
                         % p.calibration_type)
    parent = p.robot_effector_frame if p.calibration_type == 'eye_in_hand' else p.robot_base_frame
    t = calibration.transform
    return {'parent': parent, 'child': p.tracking_base_frame,
            'translation': [t.translation.x, t.translation.y, t.translation.z],
            'rotation': [t.rotation.x, t.rotation.y, t.rotation.z, t.rotation.w],
            'parameters': {k: getattr(p, k) for k in p._fields}}
