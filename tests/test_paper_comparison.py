"""results/paper_comparison.py: a group of runs evaluated once each, tables beside the paper's."""
import csv
import hashlib
import json
import os
import shutil
import subprocess
import sys

import torch

from conftest import REPO
from rlp_policy_pkg import checkpoint
from rlp_policy_pkg.config import Config
from rlp_policy_pkg.networks import Agent

SCRIPT = REPO / 'results' / 'paper_comparison.py'


def fake_run(path, seed):
    """A run folder: a small actor as policy.pt and a progress.csv of three iterations."""
    path.mkdir()
    torch.manual_seed(seed)
    cfg = Config(hidden=8)
    checkpoint.save(path / 'policy.pt', {'format': checkpoint.FORMAT, 'version': checkpoint.VERSION,
                                         'kind': 'policy', 'config': cfg.to_dict(),
                                         'model': Agent(cfg).state_dict(), 'counters': {}})
    with open(path / 'progress.csv', 'w', newline='') as f:
        w = csv.writer(f)
        w.writerow(['iteration', 'frames', 'episode_reward', 'episode_length', 'remaining_gt'])
        for i in range(3):
            w.writerow([i + 1, 4096 * (i + 1), 10.0 + i, 100, 0.9 - 0.1 * i])


def compare(tmp_path, *runs, seed=0):
    cmd = [sys.executable, str(SCRIPT), '--group', 'curricula', '--patterns', 'circle,diamond',
           '--episodes', '1', '--num-envs', '1', '--seed', str(seed), '--out', str(tmp_path / 'out')]
    for name in runs:
        cmd += ['--run', f'{name}={tmp_path / name}']
    proc = subprocess.run(cmd, capture_output=True, text=True, timeout=600, cwd=REPO)
    assert proc.returncode == 0, proc.stderr[-2000:]
    return proc.stdout


def test_runs_are_evaluated_once_each_and_the_tables_sit_beside_the_papers(tmp_path):
    fake_run(tmp_path / 'sdc', 0)
    fake_run(tmp_path / 'ere', 1)
    out = compare(tmp_path, 'sdc')
    assert 'evaluated before' not in out
    out = compare(tmp_path, 'sdc', 'ere')                  # a run added later: only it is evaluated
    assert 'sdc: evaluated before' in out and 'ere: evaluated before' not in out
    md = (tmp_path / 'out' / 'comparison.md').read_text()
    table8 = md.split('### Table 8')[1].split('###')[0]
    lines = [line for line in table8.splitlines() if line.startswith('| ')]
    assert lines[0] == '| policy | (a) circle | (d) diamond | mean |'
    rows = {line.split(' | ')[0][2:]: line.split(' | ')[1:] for line in lines[2:]}
    assert list(rows) == ['ere', 'sdc', 'paper: EIE, its own fixed scene', 'paper: ere', 'paper: sdc']
    # the paper's (a) and (d) under ours; its 15-pattern average is not a mean over these two
    assert rows['paper: sdc'] == ['0.1509', '0.1577', '— |']
    assert (tmp_path / 'out' / 'curves.png').stat().st_size > 0
    for name in ('sdc', 'ere'):
        assert (tmp_path / 'out' / 'eval_runs' / name / 'eval_episodes.csv').is_file()
    # the cache is the evaluation CLI's own record of which actor it evaluated
    sources = json.loads((tmp_path / 'out' / 'eval_runs' / 'sdc' / 'eval_sources.json').read_text())
    digest = hashlib.sha256((tmp_path / 'sdc' / 'policy.pt').read_bytes()).hexdigest()
    assert sources['sdc']['sha256'] == digest and sources['sdc']['tau'] == [1.0]
    # a changed actor (a run that finished after an earlier evaluation) is evaluated again;
    # a copied one (a fresh clone: new file times, the same bytes) is not
    actor = tmp_path / 'sdc' / 'policy.pt'
    os.utime(actor, ns=(actor.stat().st_atime_ns, actor.stat().st_mtime_ns + 10**9))
    assert 'sdc: evaluated before' in compare(tmp_path, 'sdc', 'ere')
    # other evaluation settings are another evaluation
    assert 'evaluated before' not in compare(tmp_path, 'sdc', seed=1)
    shutil.rmtree(tmp_path / 'sdc')
    fake_run(tmp_path / 'sdc', 2)
    out = compare(tmp_path, 'sdc', 'ere')
    assert 'ere: evaluated before' in out and 'sdc: evaluated before' not in out


def test_the_papers_average_stands_only_under_a_mean_over_all_its_fifteen_patterns():
    sys.path.insert(0, str(REPO / 'results'))
    try:
        from paper_comparison import PAPER_TABLE7, PAPER_TABLE8, paper_row
    finally:
        sys.path.pop(0)
    columns = [f'({c}) p{c}' for c in 'abcdefghijklmno'] + ['mean']
    assert paper_row(PAPER_TABLE8['sdc'], columns) == PAPER_TABLE8['sdc']
    assert paper_row(PAPER_TABLE8['sdc'], ['(o) modified_rose2', 'mean'])[0] == 0.1648
    assert str(paper_row(PAPER_TABLE8['sdc'], ['(o) modified_rose2', 'mean'])[1]) == 'nan'
    assert paper_row(PAPER_TABLE7['ere'], ['(b) x', '(e) y', 'mean'])[:2] == [float('inf'), 13.03]


def test_the_papers_fixed_scene_eie_row_stands_only_under_the_curricula(tmp_path):
    sys.path.insert(0, str(REPO / 'results'))
    try:
        from paper_comparison import PAPER_TABLE8, markdown_table
    finally:
        sys.path.pop(0)
    with open(tmp_path / 'remaining_gt_learned_tau1.0.csv', 'w', newline='') as f:
        csv.writer(f).writerows([['policy', '(a) circle', 'mean'], ['fc', '0.3', '0.3']])
    args = ('remaining_gt_learned', 'Table 8', PAPER_TABLE8, tmp_path)
    networks = markdown_table(*args)
    curricula = markdown_table(*args, baseline=True)
    assert [line for line in networks if line.startswith('| paper')] == []
    assert [line.split(' | ')[0] for line in curricula if line.startswith('| paper')] == \
        ['| paper: EIE, its own fixed scene']


def test_the_curves_trailing_mean_skips_iterations_without_an_ended_episode():
    sys.path.insert(0, str(REPO / 'results'))
    try:
        from training_log import trailing_mean
    finally:
        sys.path.pop(0)
    nan = float('nan')
    means = trailing_mean([1.0, nan, 3.0, 5.0, nan, nan, nan], k=3)
    # each window's finite points only; a NaN must not blank the curve after it
    assert list(means[:5]) == [1.0, 1.0, 2.0, 4.0, 4.0]
    assert means[5] == 5.0 and str(means[6]) == 'nan'
    assert list(trailing_mean([2.0, 4.0, 6.0], k=2)) == [2.0, 3.0, 5.0]
