"""sim_node's parameters: defaults and checks, without ROS (sim.launch.py checks with them too)."""
from rlp_description.image_msgs import IMAGE_SIZE

from . import patterns as P
from .world import RENDERERS

DEFAULTS = dict(pattern='circle', tau=0.0, seed=0, rate=20.0, image_width=IMAGE_SIZE,
                image_height=IMAGE_SIZE, renderer='pybullet')
MAX_IMAGE_SIDE = 1024
MIN_RATE, MAX_RATE = 0.1, 1000.0       # frames per wall-clock second


def load_pattern(value):
    """The Pattern of a `pattern` parameter; ValueError (with the reason) for any bad value."""
    try:
        return P.resolve(value)
    except (ValueError, TypeError, OverflowError, MemoryError) as e:
        raise ValueError(str(e) or type(e).__name__) from None


def check_parameter(name, value):
    """None if `value` is acceptable for parameter `name`, else the reason."""
    if name == 'pattern':
        try:
            load_pattern(value)
        except ValueError as e:
            return str(e)
    elif name == 'tau':
        if not isinstance(value, (int, float)) or not 0.0 <= value <= 1.0:
            return f'tau must be a number in [0, 1], got {value!r}'
    elif name == 'seed':
        if not isinstance(value, int) or value < 0:
            return f'seed must be an integer >= 0, got {value!r}'
    elif name == 'rate':
        if not isinstance(value, (int, float)) or not MIN_RATE <= value <= MAX_RATE:
            return f'rate must be in [{MIN_RATE:g}, {MAX_RATE:g}] frames/s, got {value!r}'
    elif name in ('image_width', 'image_height'):
        if not isinstance(value, int) or not 8 <= value <= MAX_IMAGE_SIDE:
            return f'{name} must be an integer in [8, {MAX_IMAGE_SIDE}], got {value!r}'
    elif name == 'renderer':
        if value not in RENDERERS:
            return f'renderer must be one of {", ".join(RENDERERS)}, got {value!r}'
    return None
