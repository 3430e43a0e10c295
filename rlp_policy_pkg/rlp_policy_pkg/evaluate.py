"""Evaluation (docs/design.md section 7): tables like the paper's Tables 6-9, path figures like
Figs. 9-11, learning-curve and tau plots like Figs. 13-14.

    ros2 run rlp_policy_pkg evaluate --policy servo --patterns all --episodes 50 --out results
    python -m rlp_policy_pkg.evaluate --policy servo runs/sdc/policy.pt --tau 0 1 --out results
    python -m rlp_policy_pkg.evaluate --training-log runs/sdc/train.csv --out results

For every policy, tau and pattern: `--episodes` episodes of 256 frames, deterministic, each
with a scene seed fixed by (pattern, episode) alone, so every policy meets the same scenes.
Episodes run in parallel in one batched env (`--num-envs`); episodes.py runs and measures
them, evaluation_stats.py aggregates, evaluation_tables.py and evaluation_figures.py write.

Written to --out: eval_episodes.csv (one row per episode), eval_per_pattern.csv,
eval_tables.md and one CSV per paper-style table (rows: policies, columns: patterns (a),
(b), ... and the mean), eval_summary.json, and eval_sources.json (what each policy name was:
the checkpoint's path and SHA-256, the seed, episodes and patterns). Results already in
--out are kept and merged (a policy and tau evaluated again replace their old ones), so
policies can be evaluated one at a time and the tables still show them side by side. Figures:
figures/paths_<policy>_tau<tau>_{learned,unlearned}.png (path over the initial pattern and
the reduced pattern at the end), and with --training-log figures/learning_curve.png and
figures/tau.png.
"""
import argparse
import hashlib
import json
import os
import sys

from tqdm import tqdm

from rlp_sim_pkg.patterns import parse_list

from . import evaluation_figures as figs
from .cli_common import fail
from .episodes import episode_seed, run_episodes
from .evaluation_stats import merge_summary, per_pattern, stats_from_summary, summary
from .evaluation_tables import fmt_value, write_episodes_csv, write_tables
from .policies import load_policy


def build_parser():
    p = argparse.ArgumentParser(
        prog='evaluate', description='Evaluate tracing policies (docs/design.md section 7).')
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
        return fail('evaluate', 'give --policy and/or --training-log')
    if args.name is not None and len(args.name) != len(args.policy):
        return fail('evaluate', '--name needs one name per --policy')
    try:
        patterns = parse_list(args.patterns)
        if not all(0.0 <= t <= 1.0 for t in args.tau):
            raise ValueError(f'--tau values must lie in [0, 1], got {args.tau}')
        if args.episodes < 1 or args.num_envs < 1:
            raise ValueError('--episodes and --num-envs must be at least 1')
        for path in args.training_log:
            if not os.path.isfile(path):
                raise ValueError(f'no training log {path}')
        policies = [load_policy(p, args.device, not args.stochastic) for p in args.policy]
    except ValueError as e:
        return fail('evaluate', str(e))
    names = args.name or [p.name for p in policies]
    if len(set(names)) != len(names):
        return fail('evaluate', f'two policies named alike ({names}); use --name')
    for policy, name in zip(policies, names):
        policy.name = name
    os.makedirs(os.path.join(args.out, 'figures'), exist_ok=True)

    if policies:
        evaluate_policies(policies, patterns, args)
        record_sources(args, names)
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
                    parts.append(f'{group} remaining GT {fmt_value(s[f"{group}_mean_remaining_gt"], "")} '
                                 f'PRR {fmt_value(s[f"{group}_mean_remaining_prr"], "")}, Hausdorff '
                                 f'{fmt_value(s[f"{group}_mean_hausdorff"], "hausdorff")}')
            print(f'{policy.name} tau={tau:.1f}: ' + '; '.join(parts))
    print(f'tables: {tables}')


def record_sources(args, names):
    """eval_sources.json: which actor each name in the tables is, so that a figure can be
    traced to the file that made it (names evaluated again replace their entries)."""
    path = os.path.join(args.out, 'eval_sources.json')
    sources = {}
    if os.path.isfile(path):
        with open(path) as f:
            sources = json.load(f)
    for spec, name in zip(args.policy, names):
        entry = {'policy': spec, 'seed': args.seed, 'episodes': args.episodes,
                 'patterns': args.patterns, 'tau': list(args.tau), 'stochastic': args.stochastic}
        if os.path.isfile(spec):
            with open(spec, 'rb') as f:
                entry['sha256'] = hashlib.sha256(f.read()).hexdigest()
        sources[name] = entry
    with open(path + '.tmp', 'w') as f:
        json.dump(sources, f, indent=2, sort_keys=True)
    os.replace(path + '.tmp', path)


if __name__ == '__main__':
    sys.exit(main())
