"""The four learning methods of the paper's Table 2, as randomization level tau in [0, 1].

    eie  episodically invariant environment: tau = 0
    ere  episodically randomized environment: tau = 1
    lic  linearly increasing curriculum: tau = frames / total_frames (capped at 1)
    sdc  self-directed curriculum: the policy picks tau = sigmoid(a[3]) on each episode's tau step

For the fixed ones the trainer calls env.set_tau(curriculum.tau(frames)) before every
iteration's rollout; SDC runs the env with tau_mode='policy'.
"""
from .config import CURRICULA


class Curriculum:
    def __init__(self, name, total_frames):
        name = name.lower()
        if name not in CURRICULA:
            raise ValueError(f"curriculum must be one of {', '.join(CURRICULA)}, got {name!r}")
        self.name, self.total_frames = name, int(total_frames)

    @property
    def tau_mode(self):
        return 'policy' if self.name == 'sdc' else 'fixed'

    def tau(self, frames):
        """The fixed level after `frames` training frames; None for SDC (the policy's choice)."""
        if self.name == 'eie':
            return 0.0
        if self.name == 'ere':
            return 1.0
        if self.name == 'lic':
            return min(1.0, max(0.0, frames / max(self.total_frames, 1)))
        return None

    def state_dict(self):
        return {'name': self.name, 'total_frames': self.total_frames}

    def load_state_dict(self, state):
        if state['name'] != self.name:
            raise ValueError(f"checkpoint curriculum is {state['name']}, this run's is {self.name}")
        self.total_frames = int(state['total_frames'])
