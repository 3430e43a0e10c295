"""Evaluation's aggregates: per (policy, tau, pattern) statistics over episodes, and
eval_summary.json, which merges the runs evaluated into one directory."""
import json
import math
import os

import numpy as np


def _finite_mean(values, empty=math.inf):
    values = [v for v in values if math.isfinite(v)]
    return float(np.mean(values)) if values else empty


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
            reward=float(np.mean([e.reward for e in eps])),
            speed=_finite_mean([e.speed for e in eps], empty=math.nan),
            **{f'ended_{end}': _share(eps, end) for end in ENDS})
    return stats


ENDS = ('cap', 'miss_limit', 'off_plane')


def _share(eps, end):
    """The fraction of the episodes that ended by `end` (NaN where none says why)."""
    known = [e.ended_by for e in eps if e.ended_by]
    return known.count(end) / len(known) if known else math.nan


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
                for key in ('remaining_gt', 'remaining_prr', 'hausdorff', 'speed',
                            *(f'ended_{end}' for end in ENDS)):
                    vals = [s[key] for s in rows if s.get(key) is not None]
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
