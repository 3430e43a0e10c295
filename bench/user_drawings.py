"""User drawings (a star outline, an open wave) at 2, 3 and 20 px on a 512 px canvas: the servo
baseline's remaining ratio at tau 0 and 1, one episode each (`python bench/user_drawings.py`)."""
import time

import cv2
import numpy as np

from rlp_policy_pkg.episodes import run_episodes, episode_seed
from rlp_policy_pkg.policies import load_policy

def star(path, width, size=512):
    img = np.full((size, size), 255, np.uint8)
    t = np.linspace(0, 2 * np.pi, 11)[:-1] + np.pi / 2
    r = np.where(np.arange(10) % 2 == 0, 0.42, 0.2) * size
    pts = np.stack([size / 2 + r * np.cos(t), size / 2 - r * np.sin(t)], 1)
    cv2.polylines(img, [np.round(pts).astype(np.int32)], True, 0, width, cv2.LINE_AA)
    cv2.imwrite(path, img)

def curve(path, width, size=512):   # an open scribble
    img = np.full((size, size), 255, np.uint8)
    s = np.linspace(0, 1, 400)
    x = size * (0.12 + 0.76 * s); y = size * (0.5 + 0.3 * np.sin(2 * np.pi * 1.5 * s))
    cv2.polylines(img, [np.round(np.stack([x, y], 1)).astype(np.int32)], False, 0, width, cv2.LINE_AA)
    cv2.imwrite(path, img)

jobs = []
for name, fn in (('star', star), ('wave', curve)):
    for w in (2, 3, 20):
        p = f'/tmp/rlp_drawing_{name}_{w}px.png'; fn(p, w); jobs.append(p)
policy = load_policy('servo')
for tau in (0.0, 1.0):
    t = time.time()
    eps = run_episodes(policy, [(p, 0, episode_seed(p, 0)) for p in jobs], tau, num_envs=len(jobs))
    for e in eps:
        print(f'tau {tau:g} {e.pattern.split("/")[-1]:14s} remaining gt {e.remaining_gt:.3f} prr {e.remaining_prr:.3f}')
    print(f'  ({time.time() - t:.1f} s)')
