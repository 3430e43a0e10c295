"""What the demo writes: per episode a path figure, an animation and a trajectory CSV; for
the run summary.csv and summary.md (the table of remaining ratio and Hausdorff distance)."""
import csv
import math
import os

import numpy as np

from . import animation
from . import evaluation_figures as figs
from .demo_run import FRAMES


def slug(pattern):
    """A file-name-safe short form of a pattern name, spec or PNG path."""
    return ''.join(c if c.isalnum() else '_' for c in os.path.basename(pattern))[:40]


def write_episode(base, ep, rec):
    """BASE.png (the path over the initial pattern), BASE.gif (camera beside I_reduce) and
    BASE.csv (per frame: joints and laser pixel) of an episodes.Episode and its
    demo_run.Recording. -> {'png', 'gif', 'csv': path}."""
    png = figs.path_figure([ep], base + '.png', title=(
        f'episode {ep.episode}, tau {ep.tau:g}, seed {ep.seed}, {ep.policy}\n'
        f'Hausdorff {ep.hausdorff:.1f} px'), remaining_label='λ', remaining='remaining_prr')
    gif = animation.write_gif(base + '.gif', rec.camera, rec.frames, rec.pixels)
    with open(base + '.csv', 'w', newline='') as f:
        w = csv.writer(f)
        w.writerow(['t_s', 'pan_rad', 'tilt_rad', 'pan_vel_rad_s', 'tilt_vel_rad_s',
                    'laser_x_px', 'laser_y_px', 'laser_area_px'])
        for t, pan, tilt, vpan, vtilt in rec.joints:
            x, y, area = rec.pixels.get(t, (math.nan, math.nan, 0.0))
            w.writerow([f'{(t - rec.start) / 1e9:.4f}', f'{pan:.6f}', f'{tilt:.6f}',
                        f'{vpan:.6f}', f'{vtilt:.6f}', f'{x:.3f}', f'{y:.3f}', f'{area:g}'])
    return {'png': png, 'gif': gif, 'csv': base + '.csv'}


def write_summary(runs, args, policy_name, wall_s, late=(0, 0), bag=None):
    """summary.csv and summary.md under args.out from [(Episode, files)]; -> the md text."""
    with open(os.path.join(args.out, 'summary.csv'), 'w', newline='') as f:
        w = csv.writer(f)
        w.writerow(['episode', 'pattern', 'tau', 'seed', 'policy', 'frames', 'remaining',
                    'hausdorff_px', 'path_points', 'figure', 'trajectory', 'animation'])
        for e, files in runs:
            w.writerow([e.episode, e.pattern, e.tau, e.seed, policy_name, e.length,
                        f'{e.remaining_prr:.4f}', f'{e.hausdorff:.2f}', len(e.path),
                        os.path.basename(files['png']), os.path.basename(files['csv']),
                        os.path.basename(files['gif'])])
    n = len(runs)
    lines = [f'# Demo: {n} episode{"s" * (n != 1)}, {policy_name} policy, tau {args.tau:g}', '',
             f'{FRAMES} frames an episode at {args.rate:g} frames/s, '
             f'{args.renderer} renderer; wall time {wall_s:.0f} s; {late[0]} of {late[1]} '
             'joint commands arrived later than one frame.', '',
             '| episode | pattern | seed | remaining λ | Hausdorff (px) | animation |',
             '|---|---|---|---|---|---|']
    for e, files in runs:
        gif = os.path.basename(files['gif'])
        lines.append(f'| {e.episode} | {figs.paper_label(e.pattern)} | {e.seed} | '
                     f'{e.remaining_prr:.3f} | {e.hausdorff:.1f} | [{gif}]({gif}) |')
    if runs:
        finite = [e.hausdorff for e, _ in runs if math.isfinite(e.hausdorff)]
        lines.append(f'| mean | | | {np.mean([e.remaining_prr for e, _ in runs]):.3f} | '
                     f'{np.mean(finite) if finite else math.inf:.1f} | |')
    if bag is not None:
        lines += ['', f'The run\'s topics, as a rosbag2 in MCAP (`ros2 bag info {bag.path}`, '
                  f'`ros2 bag play {bag.path}`, or Foxglove): {sum(bag.counts.values())} '
                  f'messages, {_size_mb(bag.path):.1f} MB.', '',
                  '| topic | type | messages |', '|---|---|---|']
        lines += [f'| `{topic}` | {msgtype} | {bag.counts[topic]} |'
                  for topic, (msgtype, _) in bag.topics.items()]
    with open(os.path.join(args.out, 'summary.md'), 'w') as f:
        f.write('\n'.join(lines) + '\n')
    return '\n'.join(lines)


def _size_mb(path):
    return sum(f.stat().st_size for f in os.scandir(path) if f.is_file()) / 1e6
