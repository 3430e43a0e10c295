"""The training log: progress.csv (+ TensorBoard under tb/), one row per iteration."""
import csv
import math
import os

COLUMNS = ('iteration', 'frames', 'wall_time', 'fps', 'episodes', 'episode_reward',
           'episode_length', 'remaining', 'remaining_prr', 'remaining_gt', 'tau', 'tau_chosen',
           'episode_tau',
           'policy_loss', 'q_loss', 'entropy', 'approx_kl', 'clip_frac', 'explained_variance',
           'action_std', 'env_time', 'inference_time', 'update_time', 'comm_time', 'aux_loss',
           'dpg_loss', 'restarted', 'actor_steps')


class RunLog:
    """progress.csv (+ TensorBoard under tb/) with COLUMNS, one row per iteration. A resumed
    run keeps the rows up to the checkpoint's iteration and drops the ones after it."""

    def __init__(self, out, resume_iteration=None, tensorboard=True):
        self.path = os.path.join(out, 'progress.csv')
        rows = []
        if resume_iteration is not None and os.path.exists(self.path):
            with open(self.path, newline='') as f:
                rows = [r for r in csv.DictReader(f) if int(r['iteration']) <= resume_iteration]
        self.file = open(self.path, 'w', newline='')
        self.writer = csv.DictWriter(self.file, COLUMNS, extrasaction='ignore')
        self.writer.writeheader()
        self.writer.writerows(rows)
        self.file.flush()
        self.tb = None
        if tensorboard:
            from torch.utils.tensorboard import SummaryWriter
            frames = int(rows[-1]['frames']) if rows else 0
            self.tb = SummaryWriter(os.path.join(out, 'tb'), purge_step=frames + 1 if rows else None)

    def write(self, metrics):
        self.writer.writerow({k: metrics.get(k, float('nan')) for k in COLUMNS})
        self.file.flush()
        if self.tb is not None:
            for k in COLUMNS[2:]:
                v = metrics.get(k)
                if v is not None and not (isinstance(v, float) and math.isnan(v)):
                    self.tb.add_scalar(f'train/{k}', v, metrics['frames'])
            self.tb.flush()

    def close(self):
        self.file.close()
        if self.tb is not None:
            self.tb.close()


def summary_line(m):
    """The per-iteration line printed without a progress bar."""
    return (f"it {m['iteration']} frames {m['frames']} fps {m['fps']:.0f} "
            f"reward {m['episode_reward']:.2f} remaining {m['remaining']:.3f} tau {m['tau']:.2f} "
            f"kl {m['approx_kl']:.4f} q_loss {m['q_loss']:.3g}")
