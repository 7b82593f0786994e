"""Single source of truth for the robot's names: joints, soles, links and compensation joints.

Everything that needs a joint list, a sole frame or the URDF path imports it from here.
"""

from functools import lru_cache
from importlib import resources
from pathlib import Path
from typing import Dict, Tuple

import numpy as np

LEG_JOINTS: Tuple[str, ...] = (
    'hip_yaw', 'hip_roll', 'hip_pitch', 'knee', 'ankle_pitch', 'ankle_roll')

#: The 18 actuated joints, in the order used by every array, message and file of the project.
JOINT_NAMES: Tuple[str, ...] = (
    tuple(f'l_{j}' for j in LEG_JOINTS)
    + tuple(f'r_{j}' for j in LEG_JOINTS)
    + ('waist_pitch', 'waist_roll',
       'l_shoulder_pitch', 'l_elbow', 'r_shoulder_pitch', 'r_elbow'))

NUM_JOINTS: int = len(JOINT_NAMES)

#: Sole frames (at the sole centre, z normal to the sole, pointing up).
SOLE_FRAMES: Dict[str, str] = {'left': 'l_sole', 'right': 'r_sole'}
#: Foot links whose ground contacts make up a sole's wrench.
FOOT_LINKS: Dict[str, str] = {'left': 'l_foot', 'right': 'r_foot'}
BASE_LINK: str = 'pelvis'
TRUNK_LINK: str = 'trunk'

#: Joints that share the GARIC compensation moment (paper: ankle, hip and waist), by stance foot.
#: Roll joints take the moment about x, pitch joints the moment about y.
COMPENSATION_JOINTS: Dict[str, Dict[str, Tuple[str, str, str]]] = {
    side: {
        'x': (f'{p}_ankle_roll', f'{p}_hip_roll', 'waist_roll'),
        'y': (f'{p}_ankle_pitch', f'{p}_hip_pitch', 'waist_pitch'),
    }
    for side, p in (('left', 'l'), ('right', 'r'))
}


def compensation_joints(stance: str) -> Tuple[str, ...]:
    """Return the six compensation joints of a stance foot: the x (roll) three, then the y."""
    return COMPENSATION_JOINTS[stance]['x'] + COMPENSATION_JOINTS[stance]['y']


def urdf_path() -> Path:
    """Return the path of the robot's URDF shipped inside the package."""
    return Path(str(resources.files('biped_sim') / 'model' / 'biped.urdf'))


def config_path(name: str) -> Path:
    """Return config/`name` of the source tree, or of share/biped_garic on a colcon install."""
    here = Path(__file__).resolve().parents[2] / 'config' / name
    if here.is_file():
        return here
    try:
        from ament_index_python.packages import get_package_share_directory
        return Path(get_package_share_directory('biped_garic')) / 'config' / name
    except (ImportError, LookupError):
        return here


def segments_path() -> Path:
    """Return the path of the parameter table the URDF is generated from."""
    return Path(str(resources.files('biped_sim') / 'model' / 'segments.yaml'))


@lru_cache(maxsize=1)
def sole_size_m() -> Tuple[float, float]:
    """Return the sole rectangle's (length along x, width along y) [m] from the parameter table."""
    import yaml
    with open(segments_path(), encoding='utf-8') as f:
        sole = yaml.safe_load(f)['sole']
    return float(sole['length_m']), float(sole['width_m'])


@lru_cache(maxsize=1)
def leg_radii_m() -> Tuple[float, float]:
    """Return the (thigh, shank) collision cylinders' radii [m] from the parameter table."""
    import yaml
    with open(segments_path(), encoding='utf-8') as f:
        shape = yaml.safe_load(f)['shape']
    return float(shape['thigh_radius']), float(shape['shank_radius'])


@lru_cache(maxsize=1)
def foot_box_m() -> Tuple[float, float, float]:
    """Return the foot's collision box (length, width, height) [m] from the URDF."""
    import xml.etree.ElementTree as ET
    root = ET.parse(urdf_path()).getroot()
    link = next(k for k in root.iter('link') if k.get('name') == 'l_foot')
    size = link.find('collision').find('geometry').find('box').get('size')
    return tuple(float(v) for v in size.split())


@lru_cache(maxsize=1)
def effort_limits_nm() -> Tuple[float, ...]:
    """Return the URDF effort limit [N m] of each joint, in `JOINT_NAMES` order."""
    import xml.etree.ElementTree as ET
    root = ET.parse(urdf_path()).getroot()
    limits = {j.get('name'): float(j.find('limit').get('effort'))
              for j in root.iter('joint') if j.get('type') == 'revolute'}
    return tuple(limits[n] for n in JOINT_NAMES)


@lru_cache(maxsize=1)
def position_limits_rad() -> Tuple[Tuple[float, ...], Tuple[float, ...]]:
    """Return the URDF (lower, upper) position limits [rad] of each joint, `JOINT_NAMES` order."""
    import xml.etree.ElementTree as ET
    root = ET.parse(urdf_path()).getroot()
    limits = {j.get('name'): (float(j.find('limit').get('lower')),
                              float(j.find('limit').get('upper')))
              for j in root.iter('joint') if j.get('type') == 'revolute'}
    return (tuple(limits[n][0] for n in JOINT_NAMES), tuple(limits[n][1] for n in JOINT_NAMES))


#: A quiet standing pose [rad]: knees slightly bent, soles flat and parallel to the pelvis.
STANDING_POSE_RAD: Dict[str, float] = {
    'l_hip_pitch': -0.15, 'l_knee': 0.30, 'l_ankle_pitch': -0.15,
    'r_hip_pitch': -0.15, 'r_knee': 0.30, 'r_ankle_pitch': -0.15,
    'l_elbow': -0.30, 'r_elbow': -0.30,
}


def standing_pose() -> np.ndarray:
    """Return the standing pose as an (18,) array in `JOINT_NAMES` order [rad]."""
    return np.array([STANDING_POSE_RAD.get(n, 0.0) for n in JOINT_NAMES])
