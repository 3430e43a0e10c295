"""Evaluation's tables and CSVs: eval_tables.md and one CSV per paper-style table (Tables
6-9: rows policies, columns patterns (a), (b), ... and the mean), eval_per_pattern.csv and
eval_episodes.csv."""
import csv
import math
import os

import numpy as np

from rlp_sim_pkg.patterns import LEARNED, UNLEARNED

from .episodes import is_learned
from .evaluation_figures import paper_label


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


def fmt_value(v, metric):
    """A table cell: 'inf' for a missing or infinite value, px to 2 decimals, ratios to 4."""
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
            lines += [_md_row([r[0]] + [fmt_value(v, metric) for v in r[1:]]) for r in rows]
            lines.append('')
            with open(os.path.join(out_dir, f'{stem}_tau{tau:.1f}.csv'), 'w', newline='') as f:
                w = csv.writer(f)
                w.writerow(header)
                w.writerows([[r[0]] + [fmt_value(v, metric) for v in r[1:]] for r in rows])
        lines += _per_pattern_md(stats, tau)
    path = os.path.join(out_dir, 'eval_tables.md')
    with open(path, 'w') as f:
        f.write('\n'.join(lines))
    with open(os.path.join(out_dir, 'eval_per_pattern.csv'), 'w', newline='') as f:
        # every key any run has (runs merged from an older evaluation lack the newer ones)
        keys = list(dict.fromkeys(k for s in stats.values() for k in s))
        w = csv.writer(f)
        w.writerow(['policy', 'tau', 'pattern'] + keys)
        for (policy, tau, pattern), s in sorted(stats.items(), key=lambda kv: kv[0][:2]):
            w.writerow([policy, f'{tau:.1f}', pattern] + [s.get(k, '') for k in keys])
    return path


def _per_pattern_md(stats, tau):
    """One row per pattern: remaining GT / PRR and Hausdorff of every policy."""
    policies = sorted({k[0] for k in stats if k[1] == tau})
    metrics = ('λ GT', 'λ PRR', 'Hausdorff', 'dot px/frame', 'ended by miss limit')
    header = ['pattern'] + [f'{p} {m}' for p in policies for m in metrics]
    lines = [f'### Per pattern (mean ± std over episodes), tau = {tau:.1f}', '', _md_row(header),
             _md_row(['---'] * len(header))]
    for pattern in _ordered_patterns(stats):
        cells = [pattern + ('' if is_learned(pattern) else ' (unlearned)')]
        for policy in policies:
            s = stats.get((policy, tau, pattern))
            if s is None:
                cells += [''] * len(metrics)
                continue
            cells += [f"{s['remaining_gt']:.3f} ± {s['remaining_gt_std']:.3f}",
                      f"{s['remaining_prr']:.3f} ± {s['remaining_prr_std']:.3f}",
                      fmt_value(s['hausdorff'], 'hausdorff'), f"{s.get('speed', math.nan):.2f}",
                      _percent(s.get('ended_miss_limit'))]
        lines.append(_md_row(cells))
    return lines + ['']


def _percent(share):
    """A share as a whole percent; '—' where the episodes do not say how they ended."""
    return '—' if share is None or not math.isfinite(share) else f'{share:.0%}'


def _md_row(cells):
    return '| ' + ' | '.join(str(c) for c in cells) + ' |'


EPISODE_FIELDS = ['policy', 'tau', 'pattern', 'learned', 'episode', 'seed', 'remaining_gt',
                  'remaining_prr', 'hausdorff', 'length', 'reward', 'speed', 'ended_by']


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
