"""The evaluation CLI: fixed seeds, paper-style tables, the summary JSON, path figures,
training plots, merging runs, and clear errors."""
import csv
import hashlib
import json
import math
import os
import pathlib
import sys

import numpy as np
import pytest

ROOT = pathlib.Path(__file__).resolve().parents[1]
for pkg in ('rlp_sim_pkg', 'rlp_perception_pkg', 'rlp_policy_pkg'):
    sys.path.insert(0, str(ROOT / pkg))

from rlp_policy_pkg import episodes  # noqa: E402
from rlp_policy_pkg import evaluate as E  # noqa: E402
from rlp_policy_pkg import evaluation_tables  # noqa: E402
from rlp_policy_pkg.policies import Policy, ServoPolicy, load_policy  # noqa: E402
from rlp_sim_pkg.patterns import parse_list  # noqa: E402

SUMMARY_KEYS = ('learned_mean_remaining_gt', 'learned_mean_remaining_prr',
                'unlearned_mean_remaining_gt', 'learned_mean_hausdorff')


class TauStepServo(ServoPolicy):
    """The servo, declared as a policy that expects SDC's tau step (as an SDC actor does)."""
    uses_tau_step = True


def write_training_log(path):
    with open(path, 'w', newline='') as f:
        w = csv.writer(f)
        w.writerow(['frames', 'episode_reward', 'remaining', 'tau', 'loss'])
        for k in range(40):
            w.writerow([4096 * (k + 1), 10 + k, 1 - k / 50, min(1.0, k / 30), 0.1])


@pytest.fixture(scope='module')
def evaluated(tmp_path_factory):
    out = tmp_path_factory.mktemp('eval')
    log = out / 'train.csv'
    write_training_log(log)
    rc = E.main(['--policy', 'servo', '--patterns', 'circle,line', '--episodes', '2',
                 '--tau', '0', '1', '--num-envs', '3', '--out', str(out), '--no-progress',
                 '--training-log', str(log)])
    return rc, out


def test_cli_writes_tables_summary_and_figures(evaluated):
    rc, out = evaluated
    assert rc == 0
    summary = json.loads((out / 'eval_summary.json').read_text())
    for tau in ('0.0', '1.0'):
        entry = summary['servo'][tau]
        for key in SUMMARY_KEYS:
            assert entry[key] is not None and entry[key] >= 0
        assert set(entry['per_pattern']) == {'circle', 'line'}
        assert entry['per_pattern']['circle']['episodes'] == 2
        assert entry['learned_mean_remaining_gt'] < 0.3      # the servo traces the circle
    with open(out / 'eval_episodes.csv') as f:
        rows = list(csv.DictReader(f))
    assert len(rows) == 2 * 2 * 2
    assert all(float(r['speed']) > 0 for r in rows)
    assert {r['ended_by'] for r in rows} <= {'cap', 'miss_limit', 'off_plane'}
    for tau in ('0.0', '1.0'):
        circle = summary['servo'][tau]['per_pattern']['circle']
        ends = [circle[f'ended_{end}'] for end in ('cap', 'miss_limit', 'off_plane')]
        assert sum(ends) == pytest.approx(1.0)
    assert summary['servo']['1.0']['learned_mean_speed'] > 0
    md = (out / 'eval_tables.md').read_text()
    assert '(a) circle' in md and '(a) line' in md and 'cf. paper Table 8' in md
    with open(out / 'remaining_gt_learned_tau0.0.csv') as f:
        table = list(csv.reader(f))
    assert table[0] == ['policy', '(a) circle', 'mean'] and table[1][0] == 'servo'
    for name in ('paths_servo_tau0.0_learned.png', 'paths_servo_tau1.0_unlearned.png',
                 'learning_curve.png', 'tau.png'):
        assert (out / 'figures' / name).read_bytes()[:4] == b'\x89PNG'


def test_episodes_are_seeded_per_pattern_and_episode_and_repeat_exactly():
    jobs = [(p, ep, episodes.episode_seed(p, ep)) for p in ('circle', 'eye') for ep in range(2)]
    assert len({j[2] for j in jobs}) == 4
    assert episodes.episode_seed('circle', 1) == jobs[1][2]          # independent of the job list
    first = episodes.run_episodes(ServoPolicy(), jobs, 1.0, num_envs=3)
    again = episodes.run_episodes(ServoPolicy(), jobs[::-1], 1.0, num_envs=4)
    key = lambda e: (e.pattern, e.episode)                    # noqa: E731
    for a, b in zip(sorted(first, key=key), sorted(again, key=key)):
        assert (a.remaining_gt, a.remaining_prr, a.hausdorff) == \
            (b.remaining_gt, b.remaining_prr, b.hausdorff)


class Still(Policy):
    """Holds the laser where it starts."""
    name = 'still'

    def act(self, obs, info=None):
        return np.zeros((len(obs), 4), np.float32)


def test_the_dot_speed_is_its_mean_step_on_the_image():
    jobs = [(p, 0, episodes.episode_seed(p, 0)) for p in ('circle', 'diamond')]
    moving = episodes.run_episodes(ServoPolicy(), jobs, 0.0, keep_images=lambda job: True)
    still = episodes.run_episodes(Still(), jobs, 0.0, keep_images=lambda job: True)
    for e in moving:
        steps = np.linalg.norm(np.diff(e.path, axis=0), axis=1)
        # at tau 0 the dot is seen in every frame: the speed is the path's mean step
        assert len(e.path) >= e.length
        assert e.speed == pytest.approx(steps.mean())
        assert e.speed > 0.5
    for e in still:
        assert e.speed < 0.05
        # a dot that stays put reduces nothing after its first frames: the miss limit ends it
        assert e.ended_by == 'miss_limit' and e.length < 60


def test_dot_speed_counts_only_steps_seen_at_both_ends_of_live_episodes():
    nan = math.nan
    speed = episodes.DotSpeed(3)
    speed.add([[0, 0], [nan, nan], [0, 0]], [[3, 4], [1, 1], [0, 2]], [True, True, True])
    speed.add([[3, 4], [1, 1], [0, 2]], [[3, 5], [2, 1], [9, 9]], [True, True, False])
    # episode 0: steps 5 and 1; 1: only the step seen at both ends (1); 2: ended before step two
    assert speed.per_episode() == pytest.approx([3.0, 1.0, 2.0])
    assert speed.pooled() == pytest.approx((5 + 1 + 1 + 2) / 4)
    never = episodes.DotSpeed(1)
    never.add([[nan, nan]], [[1, 1]], [True])
    assert math.isnan(never.per_episode()[0]) and math.isnan(never.pooled())


def test_sdc_policies_get_the_tau_step_with_the_tau_forced():
    jobs = [('lemniscate', 0, episodes.episode_seed('lemniscate', 0))]
    plain = episodes.run_episodes(ServoPolicy(), jobs, 1.0)[0]
    sdc = episodes.run_episodes(TauStepServo(), jobs, 1.0)[0]
    assert sdc.tau == 1.0
    # same scene, and the servo ignores the blank step: the same episode
    assert (sdc.remaining_gt, sdc.length) == (plain.remaining_gt, plain.length)


def test_runs_merge_so_policies_sit_side_by_side(evaluated, tmp_path):
    _, first = evaluated
    out = tmp_path / 'merged'
    out.mkdir()
    (out / 'eval_summary.json').write_text((first / 'eval_summary.json').read_text())
    rc = E.main(['--policy', 'servo', '--name', 'servo_again', '--patterns', 'circle',
                 '--episodes', '1', '--tau', '0', '--out', str(out), '--no-progress'])
    assert rc == 0
    summary = json.loads((out / 'eval_summary.json').read_text())
    assert set(summary) == {'servo', 'servo_again'}
    assert set(summary['servo']) == {'0.0', '1.0'}
    with open(out / 'remaining_gt_learned_tau0.0.csv') as f:
        assert [r[0] for r in csv.reader(f)][1:] == ['servo', 'servo_again']


def test_a_summary_from_before_the_end_reasons_still_merges(evaluated, tmp_path):
    _, first = evaluated
    old = json.loads((first / 'eval_summary.json').read_text())
    for entry in old['servo'].values():
        for stats in entry['per_pattern'].values():
            for end in ('cap', 'miss_limit', 'off_plane'):
                del stats[f'ended_{end}']
    out = tmp_path / 'older'
    out.mkdir()
    (out / 'eval_summary.json').write_text(json.dumps(old))
    rc = E.main(['--policy', 'servo', '--name', 'servo_new', '--patterns', 'circle',
                 '--episodes', '1', '--tau', '0', '--out', str(out), '--no-progress'])
    assert rc == 0
    with open(out / 'eval_per_pattern.csv') as f:
        rows = {(r['policy'], r['tau'], r['pattern']): r for r in csv.DictReader(f)}
    assert rows[('servo', '0.0', 'circle')]['ended_cap'] == ''
    assert rows[('servo_new', '0.0', 'circle')]['ended_cap'] != ''
    assert '| — |' in (out / 'eval_tables.md').read_text()


def test_paper_table_layout_with_an_empty_path():
    stats = {('a', 0.0, 'circle'): {'hausdorff': 4.0},
             ('a', 0.0, 'lemniscate'): {'hausdorff': math.inf},     # no path: inf
             ('b', 0.0, 'circle'): {'hausdorff': 2.0},
             ('b', 0.0, 'lemniscate'): {'hausdorff': 6.0}}
    header, rows, _ = evaluation_tables.paper_table(stats, 0.0, 'hausdorff', True)
    assert header == ['policy', '(a) circle', '(c) lemniscate', 'mean']
    assert rows[0][0] == 'a' and rows[0][2] == math.inf and rows[0][3] == 4.0
    assert rows[1] == ['b', 2.0, 6.0, 4.0]
    assert evaluation_tables.fmt_value(math.inf, 'hausdorff') == 'inf'


def test_pattern_groups_and_bad_input():
    assert len(parse_list('learned')) == 15
    assert len(parse_list('unlearned')) == 5
    assert len(parse_list('all')) == 20
    assert parse_list('circle, spark') == ['circle', 'spark']
    with pytest.raises(ValueError):
        parse_list('circle,nonsense')
    assert E.main(['--policy', 'servo', '--patterns', 'nonsense', '--no-progress']) == 2
    assert E.main(['--policy', 'servo', '--tau', '2', '--no-progress']) == 2
    assert E.main(['--policy', '/no/such/model.pt', '--no-progress']) == 2
    assert E.main([]) == 2


def test_load_policy_errors_are_one_line(tmp_path):
    with pytest.raises(ValueError, match='not found') as missing:
        load_policy(str(tmp_path / 'missing.pt'))
    assert '\n' not in str(missing.value)
    bad = tmp_path / 'bad.pt'
    bad.write_bytes(b'not a checkpoint')
    with pytest.raises(ValueError) as corrupt:
        load_policy(str(bad))
    assert '\n' not in str(corrupt.value)
    assert isinstance(load_policy('servo'), ServoPolicy)
    actions = load_policy('servo').act(np.zeros((2, 3, 96, 96), np.uint8))
    assert actions.shape == (2, 4) and not actions.any()


def test_a_checkpoint_is_evaluated_through_load_actor(tmp_path):
    """An (untrained) SDC actor saved as a policy checkpoint runs end to end."""
    import torch
    from rlp_policy_pkg import checkpoint
    from rlp_policy_pkg.config import Config
    from rlp_policy_pkg.networks import Agent

    torch.manual_seed(0)
    path = tmp_path / 'sdc.pt'
    checkpoint.save(path, {'format': checkpoint.FORMAT, 'version': checkpoint.VERSION,
                           'kind': 'policy', 'config': Config(curriculum='sdc').to_dict(),
                           'model': Agent(Config()).state_dict()})
    policy = load_policy(str(path))
    assert policy.name == 'sdc' and policy.uses_tau_step
    out = tmp_path / 'out'
    assert E.main(['--policy', str(path), 'servo', '--patterns', 'circle', '--episodes', '1',
                   '--tau', '1', '--out', str(out), '--no-progress']) == 0
    summary = json.loads((out / 'eval_summary.json').read_text())
    assert set(summary) == {'sdc', 'servo'}
    assert 0.0 <= summary['sdc']['1.0']['learned_mean_remaining_gt'] <= 1.0
    # Each name is traced to what made it: the checkpoint by its SHA-256, the built-in by name.
    sources = json.loads((out / 'eval_sources.json').read_text())
    assert sources['sdc']['sha256'] == hashlib.sha256(path.read_bytes()).hexdigest()
    assert sources['sdc']['policy'] == str(path) and sources['sdc']['episodes'] == 1
    assert sources['servo']['policy'] == 'servo' and 'sha256' not in sources['servo']


def test_imitation_logs_get_a_heldout_figure_and_ppo_logs_do_not(tmp_path):
    from rlp_policy_pkg import evaluation_figures as figs
    ppo = tmp_path / 'ppo' / 'train.csv'
    ppo.parent.mkdir()
    write_training_log(ppo)
    assert [os.path.basename(p) for p in figs.training_figures([ppo], tmp_path / 'a')] == \
        ['learning_curve.png', 'tau.png']
    imitation = tmp_path / 'imitation' / 'imitation.csv'
    imitation.parent.mkdir()
    with open(imitation, 'w', newline='') as f:
        w = csv.writer(f)
        w.writerow(['round', 'frames', 'episode_reward', 'remaining', 'tau',
                    'remaining_gt_tau0', 'remaining_gt_tau1'])
        for r in range(5):
            w.writerow([r, 8192 * (r + 1), 5 + r, 0.5 - r / 20, 0.9, 0.4 - r / 20, 0.6 - r / 20])
    written = figs.training_figures([ppo, imitation], tmp_path / 'b')
    assert [os.path.basename(p) for p in written] == \
        ['learning_curve.png', 'tau.png', 'heldout_remaining.png']
    assert (tmp_path / 'b' / 'heldout_remaining.png').read_bytes()[:4] == b'\x89PNG'


def test_one_pattern_list_syntax_with_superformula_specs_and_pngs(tmp_path, capsys):
    import cv2
    png = tmp_path / 'box.png'
    img = np.full((80, 80), 255, np.uint8)
    cv2.rectangle(img, (20, 20), (60, 60), 0, 4)
    cv2.imwrite(str(png), img)
    spec = 'superformula:m=5,n1=2,n2=7,n3=7'
    assert parse_list(f'circle,{spec},{png},spark') == ['circle', spec, str(png), 'spark']
    assert parse_list(f'unlearned,{spec}')[-1] == spec
    with pytest.raises(ValueError, match='no pattern'):
        parse_list('')
    assert E.main(['--policy', 'servo', '--patterns', '', '--no-progress']) == 2
    assert 'no pattern' in capsys.readouterr().err
    # What README promises: a spec works wherever a pattern name does.
    assert E.main(['--policy', 'servo', '--patterns', spec, '--episodes', '1', '--tau', '0',
                   '--out', str(tmp_path / 'eval'), '--no-progress']) == 0
    out = capsys.readouterr().out
    assert 'unlearned remaining GT' in out and 'inf' not in out    # the group run, no other
