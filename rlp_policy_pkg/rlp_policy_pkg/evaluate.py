"""Evaluation (DESIGN.md section 7): tables like the paper's Tables 6-9, path figures like
Figs. 9-11, learning-curve and tau plots like Figs. 13-14.

    ros2 run rlp_policy_pkg evaluate --policy servo --patterns all --episodes 50 --out results
    python -m rlp_policy_pkg.evaluate --policy servo runs/sdc/policy.pt --tau 0 1 --out results
    python -m rlp_policy_pkg.evaluate --training-log runs/sdc/train.csv --out results

For every policy, tau and pattern: `--episodes` episodes of 256 frames, deterministic, each
with a scene seed fixed by (pattern, episode) alone, so every policy meets the same scenes.
Episodes run in parallel in one batched env (`--num-envs`). Per episode it measures the
remaining ratio lambda (paper eq. 25) from the PRR image and from ground truth, and the
Hausdorff distance in pixels between the initial pattern's pixels and the laser centroids
of the path (inf for an empty path).

Written to --out: eval_episodes.csv (one row per episode), eval_per_pattern.csv,
eval_tables.md and one CSV per paper-style table (rows: policies, columns: patterns (a),
(b), ... and the mean), eval_summary.json. Results already in --out are kept and merged
(a policy and tau evaluated again replace their old ones), so policies can be evaluated one
at a time and the tables still show them side by side. Figures:
figures/paths_<policy>_tau<tau>_{learned,unlearned}.png (path over the initial pattern and
the reduced pattern at the end), and with --training-log figures/learning_curve.png and
figures/tau.png.
"""
import argparse
import csv
import json
import math
import os
import sys
import zlib
from dataclasses import dataclass

import numpy as np
from tqdm import tqdm

from rlp_perception_pkg.metrics import hausdorff_distance, mask_points
from rlp_sim_pkg.patterns import LEARNED, PATTERNS, UNLEARNED, parse_list

from . import evaluation_figures as figs
from .evaluation_figures import paper_label
from .policies import load_policy
from .vector_env import SPRVectorEnv


@dataclass
class Episode:
    """One evaluated episode."""
    policy: str
    tau: float
    pattern: str
    learned: bool
    episode: int
    seed: int
    remaining_gt: float
    remaining_prr: float
    hausdorff: float
    length: int
    reward: float
    path: np.ndarray = None           # (M, 2) laser centroids, pixels
    first_image: np.ndarray = None    # H x W x 3: the initial I_reduce
    last_image: np.ndarray = None     # H x W x 3: the final I_reduce


def episode_seed(pattern, episode, base_seed=0):
    """The scene seed of (pattern, episode): the same for every policy and tau."""
    return (zlib.crc32(pattern.encode()) + 7919 * int(episode) + 1_000_003 * int(base_seed)) \
        % 2 ** 31


def parse_patterns(spec):
    """The CLIs' pattern list (rlp_sim_pkg.patterns.parse_list): names, groups, superformula
    specs and PNG paths, comma-separated."""
    return parse_list(spec)


def is_learned(pattern):
    return pattern in PATTERNS and PATTERNS[pattern].learned




# ---- running episodes --------------------------------------------------------------------
def run_episodes(policy, jobs, tau, num_envs=50, keep_images=lambda job: False,
                 renderer='fast', progress=None):
    """Run (pattern, episode, seed) jobs at level tau, num_envs at a time -> [Episode]."""
    results = []
    env = None
    tau_mode = 'policy' if policy.uses_tau_step else 'fixed'
    for start in range(0, len(jobs), num_envs):
        chunk = jobs[start:start + num_envs]
        if env is None or env.num_envs != len(chunk):
            if env is not None:
                env.close()
            env = SPRVectorEnv(len(chunk), patterns=[j[0] for j in chunk], tau=tau,
                               tau_mode=tau_mode, renderer=renderer, autoreset=False)
        results += _run_chunk(env, policy, chunk, tau, keep_images, progress)
    if env is not None:
        env.close()
    return results


def _run_chunk(env, policy, chunk, tau, keep_images, progress):
    n = len(chunk)
    obs, info = env.reset(options={'patterns': [j[0] for j in chunk],
                                   'seeds': [j[2] for j in chunk], 'tau': float(tau)})
    policy.reset(n)
    paths = [[] for _ in range(n)]
    first = [None] * n
    pattern_mask = [None] * n
    done = np.zeros(n, bool)
    length = np.zeros(n, int)
    reward = np.zeros(n)
    remaining = {'gt': np.ones(n), 'prr': np.ones(n)}

    def record(obs, info, live):
        for i in np.nonzero(live & ~info['tau_step'])[0]:
            if first[i] is None:          # the first real frame of the episode
                first[i] = obs[i].transpose(1, 2, 0).copy()
                pattern_mask[i] = env.initial_pattern[i].copy()
            x, y = info['laser_pixel'][i]
            if math.isfinite(x) and math.isfinite(y):
                paths[i].append((float(x), float(y)))

    record(obs, info, ~done)
    while not done.all():
        actions = policy.act(obs, info)
        frame = ~info['tau_step']             # the tau step is no frame of the episode
        obs, r, terminated, truncated, info = env.step(actions)
        live = ~done
        reward += np.where(live, r, 0.0)
        length += live & frame
        record(obs, info, live)
        ended = live & (terminated | truncated)
        remaining['gt'][ended] = info['remaining_gt'][ended]
        remaining['prr'][ended] = info['remaining_prr'][ended]
        done |= ended
        if progress is not None and ended.any():
            progress.update(int(ended.sum()))

    out = []
    for i, (pattern, ep, seed) in enumerate(chunk):
        path = np.asarray(paths[i], np.float64).reshape(-1, 2)
        keep = keep_images((pattern, ep, seed))
        out.append(Episode(
            policy.name, float(env.episode_tau[i]), pattern, is_learned(pattern), ep, seed,
            float(remaining['gt'][i]), float(remaining['prr'][i]),
            hausdorff_distance(mask_points(pattern_mask[i]), path), int(length[i]),
            float(reward[i]), path if keep else None, first[i] if keep else None,
            obs[i].transpose(1, 2, 0).copy() if keep else None))
    return out


# ---- aggregation ---------------------------------------------------------------------
def _finite_mean(values):
    values = [v for v in values if math.isfinite(v)]
    return float(np.mean(values)) if values else math.inf


def per_pattern(episodes):
    """{(policy, tau, pattern): stats dict} over the episodes."""
    groups = {}
    for e in episodes:
        groups.setdefault((e.policy, e.tau, e.pattern), []).append(e)
    stats = {}
    for key, eps in groups.items():
        gt = [e.remaining_gt for e in eps]
        prr = [e.remaining_prr for e in eps]
        hd = [e.hausdorff for e in eps]
        stats[key] = dict(
            learned=eps[0].learned, episodes=len(eps),
            remaining_gt=float(np.mean(gt)), remaining_gt_std=float(np.std(gt)),
            remaining_prr=float(np.mean(prr)), remaining_prr_std=float(np.std(prr)),
            # Hausdorff: mean over episodes that have a path; inf when none has one
            hausdorff=_finite_mean(hd),
            hausdorff_inf_episodes=sum(not math.isfinite(h) for h in hd),
            length=float(np.mean([e.length for e in eps])),
            reward=float(np.mean([e.reward for e in eps])))
    return stats


def summary(stats):
    """eval_summary.json content: {policy: {tau as '0.0': {...}}}."""
    out = {}
    for (policy, tau, pattern), s in stats.items():
        entry = out.setdefault(policy, {}).setdefault(f'{tau:.1f}', {'per_pattern': {}})
        entry['per_pattern'][pattern] = {k: _json_number(v) for k, v in s.items()}
    for policy, taus in out.items():
        for entry in taus.values():
            pats = entry['per_pattern']
            for group, learned in (('learned', True), ('unlearned', False)):
                rows = [s for s in pats.values() if s['learned'] == learned]
                entry[f'{group}_patterns'] = len(rows)
                for key in ('remaining_gt', 'remaining_prr', 'hausdorff'):
                    vals = [s[key] for s in rows if s[key] is not None]
                    entry[f'{group}_mean_{key}'] = float(np.mean(vals)) if vals else None
            entry['episodes_per_pattern'] = max((s['episodes'] for s in pats.values()),
                                                default=0)
    return out


def _json_number(v):
    if isinstance(v, float) and not math.isfinite(v):
        return None                       # JSON has no inf: null means "no path"
    return v


def merge_summary(path, new):
    """Merge `new` into the JSON file at path (policies and taus in `new` replace old)."""
    old = {}
    if os.path.isfile(path):
        try:
            with open(path) as f:
                old = json.load(f)
        except (OSError, json.JSONDecodeError):
            old = {}
    for policy, taus in new.items():
        old.setdefault(policy, {}).update(taus)
    tmp = path + '.tmp'
    with open(tmp, 'w') as f:
        json.dump(old, f, indent=2, sort_keys=True)
    os.replace(tmp, path)
    return old


# ---- tables -------------------------------------------------------------------------
TABLES = [  # (file stem, metric, learned?, title)
    ('hausdorff_learned', 'hausdorff', True,
     'Hausdorff distance (px) between each learned pattern and the path (cf. paper Table 6)'),
    ('hausdorff_unlearned', 'hausdorff', False,
     'Hausdorff distance (px), unlearned patterns (cf. paper Table 7)'),
    ('remaining_gt_learned', 'remaining_gt', True,
     'Remaining ratio, ground truth, learned patterns (cf. paper Table 8)'),
    ('remaining_gt_unlearned', 'remaining_gt', False,
     'Remaining ratio, ground truth, unlearned patterns (cf. paper Table 9)'),
    ('remaining_prr_learned', 'remaining_prr', True,
     'Remaining ratio from the PRR image, learned patterns (cf. paper Table 8)'),
    ('remaining_prr_unlearned', 'remaining_prr', False,
     'Remaining ratio from the PRR image, unlearned patterns (cf. paper Table 9)'),
]


def _fmt(v, metric):
    if v is None or not math.isfinite(v):
        return 'inf'
    return f'{v:.2f}' if metric == 'hausdorff' else f'{v:.4f}'


def paper_table(stats, tau, metric, learned):
    """Rows (policy, values..., mean) and the header: the paper's Tables 6-9 layout."""
    patterns = [p for p in _ordered_patterns(stats) if is_learned(p) == learned]
    policies = sorted({k[0] for k in stats if k[1] == tau})
    header = ['policy'] + [paper_label(p) for p in patterns] + ['mean']
    rows = []
    for policy in policies:
        values = [stats.get((policy, tau, p), {}).get(metric) for p in patterns]
        have = [v for v in values if v is not None and math.isfinite(v)]
        mean = float(np.mean(have)) if have else math.inf
        rows.append([policy] + values + [mean])
    return header, rows, patterns


def _ordered_patterns(stats):
    seen = []
    for key in stats:
        if key[2] not in seen:
            seen.append(key[2])
    order = {p: i for i, p in enumerate(list(LEARNED) + list(UNLEARNED))}
    return sorted(seen, key=lambda p: order.get(p, len(order)))


def write_tables(stats, out_dir):
    """eval_tables.md, the per-table CSVs and eval_per_pattern.csv; returns the md path."""
    taus = sorted({k[1] for k in stats})
    lines = ['# Evaluation', '',
             'Episodes of 256 frames with fixed seeds, deterministic policies. Remaining ratio: '
             'pattern left / pattern at the start (paper eq. 25), lower is better. Hausdorff: '
             'pixels, mean over episodes with a path (inf: no path).', '']
    for tau in taus:
        lines += [f'## tau = {tau:.1f}', '']
        for stem, metric, learned, title in TABLES:
            header, rows, patterns = paper_table(stats, tau, metric, learned)
            if not patterns:
                continue
            lines += [f'### {title}', '', _md_row(header), _md_row(['---'] * len(header))]
            lines += [_md_row([r[0]] + [_fmt(v, metric) for v in r[1:]]) for r in rows]
            lines.append('')
            with open(os.path.join(out_dir, f'{stem}_tau{tau:.1f}.csv'), 'w', newline='') as f:
                w = csv.writer(f)
                w.writerow(header)
                w.writerows([[r[0]] + [_fmt(v, metric) for v in r[1:]] for r in rows])
        lines += _per_pattern_md(stats, tau)
    path = os.path.join(out_dir, 'eval_tables.md')
    with open(path, 'w') as f:
        f.write('\n'.join(lines))
    with open(os.path.join(out_dir, 'eval_per_pattern.csv'), 'w', newline='') as f:
        keys = list(next(iter(stats.values())).keys())
        w = csv.writer(f)
        w.writerow(['policy', 'tau', 'pattern'] + keys)
        for (policy, tau, pattern), s in sorted(stats.items(), key=lambda kv: kv[0][:2]):
            w.writerow([policy, f'{tau:.1f}', pattern] + [s[k] for k in keys])
    return path


def _per_pattern_md(stats, tau):
    """One row per pattern: remaining GT / PRR and Hausdorff of every policy."""
    policies = sorted({k[0] for k in stats if k[1] == tau})
    header = ['pattern'] + [f'{p} {m}' for p in policies for m in ('λ GT', 'λ PRR', 'Hausdorff')]
    lines = [f'### Per pattern (mean ± std over episodes), tau = {tau:.1f}', '', _md_row(header),
             _md_row(['---'] * len(header))]
    for pattern in _ordered_patterns(stats):
        cells = [pattern + ('' if is_learned(pattern) else ' (unlearned)')]
        for policy in policies:
            s = stats.get((policy, tau, pattern))
            if s is None:
                cells += ['', '', '']
                continue
            cells += [f"{s['remaining_gt']:.3f} ± {s['remaining_gt_std']:.3f}",
                      f"{s['remaining_prr']:.3f} ± {s['remaining_prr_std']:.3f}",
                      _fmt(s['hausdorff'], 'hausdorff')]
        lines.append(_md_row(cells))
    return lines + ['']


def _md_row(cells):
    return '| ' + ' | '.join(str(c) for c in cells) + ' |'


def stats_from_summary(merged):
    """The merged eval_summary.json back into {(policy, tau, pattern): stats}."""
    stats = {}
    for policy, taus in merged.items():
        for tau, entry in taus.items():
            for pattern, st in entry.get('per_pattern', {}).items():
                st = dict(st)
                if st.get('hausdorff') is None:
                    st['hausdorff'] = math.inf
                stats[(policy, float(tau), pattern)] = st
    return stats


EPISODE_FIELDS = ['policy', 'tau', 'pattern', 'learned', 'episode', 'seed', 'remaining_gt',
                  'remaining_prr', 'hausdorff', 'length', 'reward']


def write_episodes_csv(episodes, path):
    """Rows of earlier runs stay unless this run re-evaluated their (policy, tau)."""
    redone = {(e.policy, f'{e.tau:.1f}') for e in episodes}
    kept = []
    if os.path.isfile(path):
        with open(path, newline='') as f:
            kept = [r for r in csv.DictReader(f)
                    if (r.get('policy'), f"{float(r.get('tau', 'nan')):.1f}") not in redone]
    with open(path, 'w', newline='') as f:
        w = csv.writer(f)
        w.writerow(EPISODE_FIELDS)
        w.writerows([[r.get(k, '') for k in EPISODE_FIELDS] for r in kept])
        w.writerows([[getattr(e, k) for k in EPISODE_FIELDS] for e in episodes])


# ---- command line --------------------------------------------------------------------
def build_parser():
    p = argparse.ArgumentParser(
        prog='evaluate', description='Evaluate tracing policies (DESIGN.md section 7).')
    p.add_argument('--policy', nargs='+', default=[],
                   help="'servo', 'rl' (the shipped model) or checkpoint paths")
    p.add_argument('--name', nargs='+', default=None,
                   help='names for the policies in tables and eval_summary.json '
                        '(default: servo, or the checkpoint file name)')
    p.add_argument('--patterns', default='all',
                   help='comma-separated names, groups (learned, unlearned, all), superformula '
                        'specs or PNG paths (default all)')
    p.add_argument('--episodes', type=int, default=50, help='episodes per pattern (default 50)')
    p.add_argument('--tau', type=float, nargs='+', default=[0.0, 1.0],
                   help='randomization levels (default 0 1)')
    p.add_argument('--seed', type=int, default=0, help='base of the per-episode scene seeds')
    p.add_argument('--num-envs', type=int, default=50, help='episodes run in parallel')
    p.add_argument('--figure-episodes', type=int, default=1,
                   help='episodes per pattern whose paths are drawn (default 1: episode 0)')
    p.add_argument('--device', default='cpu', help='torch device for RL policies')
    p.add_argument('--stochastic', action='store_true', help='sample actions (default: mean)')
    p.add_argument('--renderer', default='fast', choices=('fast', 'pybullet'))
    p.add_argument('--training-log', nargs='+', default=[],
                   help='training CSV logs (columns frames, episode_reward, remaining, tau) '
                        'to plot like the paper Figs. 13-14')
    p.add_argument('--out', default='results', help='output directory (default results)')
    p.add_argument('--no-progress', action='store_true', help='no progress bar')
    return p


def main(argv=None):
    args = build_parser().parse_args(argv)
    if not args.policy and not args.training_log:
        print('evaluate: error: give --policy and/or --training-log', file=sys.stderr)
        return 2
    if args.name is not None and len(args.name) != len(args.policy):
        print('evaluate: error: --name needs one name per --policy', file=sys.stderr)
        return 2
    try:
        patterns = parse_patterns(args.patterns)
        if not all(0.0 <= t <= 1.0 for t in args.tau):
            raise ValueError(f'--tau values must lie in [0, 1], got {args.tau}')
        if args.episodes < 1 or args.num_envs < 1:
            raise ValueError('--episodes and --num-envs must be at least 1')
        for path in args.training_log:
            if not os.path.isfile(path):
                raise ValueError(f'no training log {path}')
        policies = [load_policy(p, args.device, not args.stochastic) for p in args.policy]
    except ValueError as e:
        print(f'evaluate: error: {e}', file=sys.stderr)
        return 2
    names = args.name or [p.name for p in policies]
    if len(set(names)) != len(names):
        print(f'evaluate: error: two policies named alike ({names}); use --name',
              file=sys.stderr)
        return 2
    for policy, name in zip(policies, names):
        policy.name = name
    os.makedirs(os.path.join(args.out, 'figures'), exist_ok=True)

    if policies:
        evaluate_policies(policies, patterns, args)
    if args.training_log:
        written = figs.training_figures(args.training_log, os.path.join(args.out, 'figures'))
        print('training plots: ' + ', '.join(written))
    return 0


def evaluate_policies(policies, patterns, args):
    """Run every policy at every tau on every pattern; write tables, summary and figures."""
    jobs = [(p, ep, episode_seed(p, ep, args.seed)) for p in patterns
            for ep in range(args.episodes)]
    keep = lambda job: job[1] < args.figure_episodes  # noqa: E731
    episodes = []
    total = len(jobs) * len(args.tau) * len(policies)
    with tqdm(total=total, unit='ep', disable=args.no_progress, desc='evaluate') as bar:
        for policy in policies:
            for tau in args.tau:
                bar.set_postfix_str(f'{policy.name} tau={tau:g}')
                run = run_episodes(policy, jobs, tau, args.num_envs, keep, args.renderer, bar)
                for e in run:
                    e.tau = float(tau)
                episodes += run
                for group, learned in (('learned', True), ('unlearned', False)):
                    shown = [e for e in run if e.path is not None and e.learned == learned]
                    if shown:
                        figs.path_figure(shown, os.path.join(
                            args.out, 'figures', f'paths_{policy.name}_tau{tau:.1f}_{group}.png'),
                            f'{policy.name}, tau = {tau:.1f}, {group} patterns')
    new = summary(per_pattern(episodes))
    write_episodes_csv(episodes, os.path.join(args.out, 'eval_episodes.csv'))
    # tables hold every policy evaluated into this directory, so RL sits next to servo
    merged = merge_summary(os.path.join(args.out, 'eval_summary.json'), new)
    tables = write_tables(stats_from_summary(merged), args.out)
    for policy in policies:
        for tau in args.tau:
            s = new[policy.name][f'{tau:.1f}']
            parts = []                      # only the groups that were run
            for group in ('learned', 'unlearned'):
                if s.get(f'{group}_patterns'):
                    parts.append(f'{group} remaining GT {_fmt(s[f"{group}_mean_remaining_gt"], "")} '
                                 f'PRR {_fmt(s[f"{group}_mean_remaining_prr"], "")}, Hausdorff '
                                 f'{_fmt(s[f"{group}_mean_hausdorff"], "hausdorff")}')
            print(f'{policy.name} tau={tau:.1f}: ' + '; '.join(parts))
    print(f'tables: {tables}')


if __name__ == '__main__':
    sys.exit(main())
