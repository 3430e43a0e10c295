"""From graph messages to what the policy takes, without ROS callbacks (policy_node uses it).

    /prr/image (rgb8, 96 x 96)   -> observation (1, 3, 96, 96) uint8, or the reason it is unfit
    /joint_states                -> (pan, tilt) by name, or None
"""
import numpy as np

from rlp_description.image_msgs import IMAGE_SIZE
from rlp_description.kinematics import JOINT_NAMES


def unfit_image(msg):
    """Why an image cannot be the policy's observation, or None."""
    if msg.encoding != 'rgb8':
        return f"encoding: {msg.encoding!r}, expected 'rgb8'"
    if (msg.width, msg.height) != (IMAGE_SIZE, IMAGE_SIZE):
        return f'size: {msg.width} x {msg.height}, expected {IMAGE_SIZE} x {IMAGE_SIZE}'
    if msg.step != 3 * IMAGE_SIZE or len(msg.data) != 3 * IMAGE_SIZE * IMAGE_SIZE:
        return (f'data: step {msg.step} and {len(msg.data)} bytes do not fit '
                f'{IMAGE_SIZE} x {IMAGE_SIZE} rgb8')
    return None


def observation(msg):
    """The (1, 3, 96, 96) uint8 observation of a fit image (see unfit_image)."""
    return np.frombuffer(bytes(msg.data), np.uint8).reshape(
        IMAGE_SIZE, IMAGE_SIZE, 3).transpose(2, 0, 1)[None]


def joint_positions(msg):
    """(pan, tilt) of a JointState as a float array, or None when it lacks our joints."""
    names = list(msg.name)
    try:
        return np.array([msg.position[names.index(n)] for n in JOINT_NAMES], float)
    except (ValueError, IndexError):
        return None


def step_info(episode_start, tau_step):
    """The info dict a policy's act() takes, for one environment."""
    return {'episode_start': np.array([episode_start]), 'tau_step': np.array([tau_step])}
