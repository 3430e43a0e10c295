"""The training CLI: logs, checkpoints, exact --resume, SIGTERM, bad checkpoints."""
import csv
import os
import signal
import subprocess
import sys
import time

import numpy as np
import pytest
import torch

from rlp_policy_pkg import checkpoint
from rlp_policy_pkg.run_log import COLUMNS
from rlp_policy_pkg.train import main


pytestmark = pytest.mark.usefixtures('one_torch_thread')

# Four envs x 24 frames an iteration, tiny networks: a few seconds a run.
TOY = ['--env', 'toy', '--rollout-frames', '96', '--envs-per-worker', '4', '--seq-len', '8',
       '--minibatch-frames', '32', '--epochs', '2', '--max-steps', '16', '--hidden', '8',
       '--threads', '1', '--no-tensorboard', '--quiet']


def rows(out):
    with open(os.path.join(out, 'progress.csv'), newline='') as f:
        return list(csv.DictReader(f))


def wait_for(predicate, timeout, what):
    deadline = time.monotonic() + timeout
    while time.monotonic() < deadline:
        if predicate():
            return
        time.sleep(0.05)
    raise AssertionError(f'timed out waiting for {what}')


def test_ros2_run_train_writes_csv_tensorboard_and_checkpoints(tmp_path):
    out = tmp_path / 'run'
    args = [a for a in TOY if a != '--no-tensorboard']
    proc = subprocess.run(['ros2', 'run', 'rlp_policy_pkg', 'train', *args, '--curriculum', 'sdc',
                           '--frames', '384', '--ckpt-every', '2', '--out', str(out)],
                          capture_output=True, text=True, timeout=120)
    assert proc.returncode == 0, proc.stderr
    table = rows(out)
    assert [int(r['iteration']) for r in table] == [1, 2, 3, 4]
    assert [int(r['frames']) for r in table] == [96, 192, 288, 384]
    assert [int(r['restarted']) for r in table] == [1, 0, 1, 0]     # episodes restart at checkpoints
    assert set(COLUMNS) <= set(table[0])
    assert {'frames', 'episode_reward', 'remaining', 'tau'} <= set(table[0])
    assert all(0.0 <= float(r['tau']) <= 1.0 for r in table)
    assert any(name.startswith('events.out.tfevents') for name in os.listdir(out / 'tb'))
    ckpt = torch.load(out / 'checkpoint.pt', weights_only=True)
    assert ckpt['counters']['frames'] == 384 and ckpt['kind'] == 'train'
    assert not [n for n in os.listdir(out) if '.tmp' in n]
    policy = checkpoint.load_actor(out / 'policy.pt')
    policy.reset(2)
    a = policy.act(np.zeros((2, 3, 96, 96), np.uint8), {})
    assert a.shape == (2, 4) and a.dtype == np.float32


def test_a_real_environment_run(tmp_path):
    out = tmp_path / 'spr'
    code = main(['--env', 'spr', '--curriculum', 'sdc', '--frames', '256', '--rollout-frames', '256',
                 '--envs-per-worker', '4', '--seq-len', '32', '--minibatch-frames', '128',
                 '--epochs', '1', '--hidden', '16', '--threads', '1', '--no-tensorboard', '--quiet',
                 '--out', str(out)])
    assert code == 0
    (row,) = rows(out)
    assert int(row['frames']) == 256 and np.isfinite(float(row['q_loss']))
    from rlp_policy_pkg.vector_env import SPRVectorEnv
    env = SPRVectorEnv(2, tau_mode='policy', seed=0)
    obs, info = env.reset(seed=0)
    policy = checkpoint.load_actor(out / 'checkpoint.pt')
    policy.reset(2)
    for _ in range(3):
        obs, *_ , info = env.step(policy.act(obs, info))


@pytest.mark.parametrize('env', ['toy', 'spr'])
def test_resume_reproduces_an_uninterrupted_run(tmp_path, env):
    whole, parts = str(tmp_path / 'whole'), str(tmp_path / 'parts')
    common = TOY + ['--env', env, '--curriculum', 'sdc', '--ckpt-every', '2', '--seed', '3']
    assert main(common + ['--frames', '384', '--out', whole]) == 0
    assert main(common + ['--frames', '192', '--out', parts]) == 0
    assert main(common + ['--frames', '384', '--out', parts, '--resume']) == 0
    a = torch.load(os.path.join(whole, 'checkpoint.pt'), weights_only=True)
    b = torch.load(os.path.join(parts, 'checkpoint.pt'), weights_only=True)
    assert a['counters']['iteration'] == b['counters']['iteration'] == 4
    for key, tensor in a['model'].items():
        assert torch.equal(tensor, b['model'][key]), key
    for name in ('optim_actor', 'optim_critic'):
        for sa, sb in zip(a[name]['state'].values(), b[name]['state'].values()):
            assert all(torch.equal(sa[k], sb[k]) for k in sa)
    assert torch.equal(a['workers'][0]['rng']['torch'], b['workers'][0]['rng']['torch'])
    keep = ('iteration', 'frames', 'episodes', 'episode_reward', 'remaining', 'tau', 'q_loss')
    assert [[r[k] for k in keep] for r in rows(whole)] == [[r[k] for k in keep] for r in rows(parts)]


@pytest.mark.parametrize('signum', [signal.SIGTERM, signal.SIGINT])
def test_sigterm_or_ctrl_c_writes_a_checkpoint_and_exits_0(tmp_path, signum):
    out = tmp_path / 'long'
    proc = subprocess.Popen([sys.executable, '-m', 'rlp_policy_pkg.train', *TOY, '--frames', '100000000',
                             '--ckpt-every', '1000', '--out', str(out)],
                            stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True)
    try:
        wait_for(lambda: (out / 'progress.csv').exists() and len(rows(out)) >= 1, 60, 'an iteration')
        assert not (out / 'checkpoint.pt').exists()
        proc.send_signal(signum)
        stdout, stderr = proc.communicate(timeout=60)
    finally:
        if proc.poll() is None:
            proc.kill()
    assert proc.returncode == 0, stderr
    assert 'stopped: checkpoint' in stdout
    ckpt = checkpoint.load(out / 'checkpoint.pt', kind='train')
    assert ckpt['counters']['iteration'] >= 1


def test_corrupt_or_mismatched_checkpoints_are_one_line_errors(tmp_path, capsys):
    good = str(tmp_path / 'good')
    assert main(TOY + ['--frames', '96', '--out', good]) == 0
    path = os.path.join(good, 'checkpoint.pt')
    capsys.readouterr()

    assert main(TOY + ['--frames', '192', '--out', good, '--resume', '--network', 'fc']) == 2
    err = capsys.readouterr().err.strip()
    assert len(err.splitlines()) == 1 and 'network' in err

    for name, content in (('garbage', b'not a checkpoint at all'),
                          ('truncated', open(path, 'rb').read()[:2000])):
        bad = tmp_path / f'{name}.pt'
        bad.write_bytes(content)
        assert main(TOY + ['--frames', '192', '--out', good, '--resume', str(bad)]) == 2
        err = capsys.readouterr().err.strip()
        assert len(err.splitlines()) == 1 and 'corrupt' in err, err
        with pytest.raises(checkpoint.CheckpointError, match='corrupt'):
            checkpoint.load_actor(bad)

    assert main(TOY + ['--out', good, '--resume', str(tmp_path / 'missing.pt')]) == 2
    assert 'no such file' in capsys.readouterr().err

    ckpt = torch.load(path, weights_only=True)
    ckpt['model']['mu_head.weight'] = torch.zeros(3, 3)
    torch.save(ckpt, tmp_path / 'shapes.pt')
    with pytest.raises(checkpoint.CheckpointError, match='mu_head.weight has shape'):
        checkpoint.load_actor(tmp_path / 'shapes.pt')
    ckpt['version'] = 99
    torch.save(ckpt, tmp_path / 'version.pt')
    assert main(TOY + ['--out', good, '--resume', str(tmp_path / 'version.pt')]) == 2
    assert 'version 99' in capsys.readouterr().err


def test_workers_2_launches_two_gloo_processes_and_resumes(tmp_path, capsys):
    out = str(tmp_path / 'two')
    common = TOY + ['--workers', '2', '--rollout-frames', '128', '--ckpt-every', '1', '--out', out]
    env = dict(os.environ, GLOO_SOCKET_IFNAME='lo')
    run = lambda *extra: subprocess.run([sys.executable, '-m', 'rlp_policy_pkg.train', *common, *extra],  # noqa: E731
                                        capture_output=True, text=True, timeout=120, env=env)
    proc = run('--frames', '128')
    assert proc.returncode == 0, proc.stderr
    ckpt = checkpoint.load(os.path.join(out, 'checkpoint.pt'), kind='train')
    assert ckpt['world'] == 2 and ckpt['workers'][0]['params'] is None
    params = sum(v.numel() for k, v in ckpt['model'].items() if k not in ('value_mean', 'value_std'))
    assert ckpt['workers'][1]['params'].numel() == params          # buffers come from the root
    proc = run('--frames', '256', '--resume')
    assert proc.returncode == 0, proc.stderr
    assert [int(r['frames']) for r in rows(out)] == [128, 256]
    assert main(TOY + ['--rollout-frames', '128', '--out', out, '--frames', '384', '--resume']) == 2
    assert 'written by 2 workers' in capsys.readouterr().err


def test_init_starts_the_actor_from_a_policy_and_takes_its_shape(tmp_path):
    from rlp_policy_pkg.config import Config
    from rlp_policy_pkg.imitation_training import policy_payload
    from rlp_policy_pkg.networks import Agent
    torch.manual_seed(3)
    cfg = Config(encoder='keypoints', keypoints=4, hidden=12, curriculum='sdc')
    source = Agent(cfg)
    with torch.no_grad():
        source.mu_head.bias.fill_(0.5)           # unlike any fresh init (bias 0)
    init = tmp_path / 'init.pt'
    checkpoint.save(init, policy_payload(source, cfg, {'round': 0}))
    i = TOY.index('--hidden')
    base = TOY[:i] + TOY[i + 2:]
    out = tmp_path / 'run'
    assert main([*base, '--frames', '96', '--epochs', '1', '--out', str(out),
                 '--init', str(init)]) == 0
    trained = torch.load(out / 'checkpoint.pt', weights_only=True)
    assert trained['config']['encoder'] == 'keypoints' and trained['config']['hidden'] == 12
    # one small PPO update moves the head's bias a little, not back to a fresh 0
    assert torch.allclose(trained['model']['mu_head.bias'], torch.full((4,), 0.5), atol=0.05)


def test_init_refuses_a_conflicting_width_and_resume_together(tmp_path, capsys):
    from rlp_policy_pkg.config import Config
    from rlp_policy_pkg.imitation_training import policy_payload
    from rlp_policy_pkg.networks import Agent
    cfg = Config(hidden=12)
    init = tmp_path / 'init.pt'
    checkpoint.save(init, policy_payload(Agent(cfg), cfg, {}))
    assert main([*TOY, '--frames', '96', '--out', str(tmp_path / 'a'), '--init', str(init)]) == 2
    assert 'has hidden=12, this run asks for 8' in capsys.readouterr().err
    assert main([*TOY, '--out', str(tmp_path / 'b'), '--init', str(init), '--resume']) == 2
    assert 'not both' in capsys.readouterr().err
    assert main([*TOY, '--out', str(tmp_path / 'c'), '--init', str(tmp_path / 'none.pt')]) == 2
    assert 'no such file' in capsys.readouterr().err


@pytest.mark.parametrize('args, words', [
    (['--seq-len', '0'], 'seq_len must be an integer'),
    (['--patterns', 'nosuch'], "unknown pattern 'nosuch'"),
    (['--frames', '0'], 'less than one rollout'),
    (['--hidden', '100000000'], 'hidden must be an integer'),
    (['--gae-lambda', '1.5'], 'gae_lambda must be in [0, 1]'),
    (['--aux-coef', '-1'], 'aux_coef must be >= 0')])
def test_bad_arguments_are_one_line_errors_and_write_nothing(tmp_path, capsys, args, words):
    out = tmp_path / 'run'
    assert main(TOY + ['--out', str(out)] + args) == 2
    err = capsys.readouterr().err.strip().splitlines()
    assert len(err) == 1 and err[0].startswith('train: error:') and words in err[0]
    assert not out.exists() or not any(out.iterdir())


def test_init_log_std_replaces_the_checkpoints_sigma(tmp_path):
    from rlp_policy_pkg.config import Config
    from rlp_policy_pkg.imitation_training import policy_payload
    from rlp_policy_pkg.networks import Agent
    cfg = Config(hidden=8)
    init = tmp_path / 'init.pt'
    checkpoint.save(init, policy_payload(Agent(cfg), cfg, {}))
    out = tmp_path / 'run'
    assert main(TOY + ['--out', str(out), '--frames', '96', '--init', str(init),
                       '--init-log-std', '-1.5', '--actor-frozen-frames', '96']) == 0
    ckpt = checkpoint.load(out / 'checkpoint.pt', kind='train')
    torch.testing.assert_close(ckpt['model']['log_std'], torch.full((4,), -1.5))   # frozen: kept


def test_the_dpg_term_reaches_the_config_and_the_log(tmp_path):
    out = tmp_path / 'run'
    assert main(TOY + ['--out', str(out), '--frames', '192', '--dpg-coef', '0.5']) == 0
    assert checkpoint.load(out / 'checkpoint.pt', kind='train')['config'].dpg_coef == 0.5
    with open(out / 'progress.csv', newline='') as f:
        rows = list(csv.DictReader(f))
    assert len(rows) == 2 and all(float(r['dpg_loss']) != 0 for r in rows)
    assert main(TOY + ['--out', str(tmp_path / 'v'), '--frames', '96', '--dpg-coef', '0.5',
                       '--critic', 'v']) == 2


def test_hyperparameter_flags_reach_the_config(tmp_path):
    out = tmp_path / 'run'
    assert main(TOY + ['--out', str(out), '--frames', '96', '--c2', '0', '--actor-lr', '3e-4',
                       '--init-log-std', '-1', '--value-norm', '--critic', 'v', '--reward', 'pr',
                       '--baseline', 'taken_action', '--aux-coef', '0.5', '--gae-lambda', '0.5',
                       '--tau-init', '0.1', '--input-norm', '--critic-trains-encoder',
                       '--encoder-lr', '5e-5', '--noise-correlation', '0.9', '--critic-next-pixel']) == 0
    ckpt = checkpoint.load(out / 'checkpoint.pt', kind='train')
    cfg = ckpt['config']
    assert (cfg.c2, cfg.actor_lr, cfg.init_log_std, cfg.value_norm, cfg.critic) == (0.0, 3e-4, -1.0, True, 'v')
    assert (cfg.reward, cfg.baseline, cfg.aux_coef, cfg.gae_lambda) == ('pr', 'taken_action', 0.5, 0.5)
    assert cfg.tau_init == 0.1 and cfg.input_norm and cfg.critic_trains_encoder
    assert cfg.encoder_lr == 5e-5 and cfg.noise_correlation == 0.9 and cfg.critic_next_pixel
    assert ckpt['model']['state_norm.mean'].shape == (25 + 4,)
    assert [g['lr'] for g in ckpt['optim_actor']['param_groups']] == [5e-5, 3e-4]
    assert int(ckpt['model']['feature_norm.count']) >= 1 and int(ckpt['model']['state_norm.count']) >= 1
    checkpoint.load_actor(out / 'policy.pt')              # the aux head is not part of the actor
    # the reward's terms reach the SPR env the trainer builds
    from rlp_policy_pkg.curricula import Curriculum
    from rlp_policy_pkg.trainer import make_env
    env = make_env('spr', cfg, 1, Curriculum(cfg.curriculum, cfg.total_frames))
    params = env.reward_fn.params
    assert (params.w_p, params.w_c, params.w_m) == (1.0, 0.0, 0.0)


def test_resume_may_anneal_the_rates_c2_target_kl_and_sdc_gain_but_not_add_an_encoder_group(tmp_path, capsys):
    out = str(tmp_path / 'run')
    assert main(TOY + ['--out', out, '--frames', '96', '--actor-lr', '3e-4', '--encoder-lr', '5e-5']) == 0
    before = checkpoint.load(os.path.join(out, 'checkpoint.pt'), kind='train')
    assert main(TOY + ['--out', out, '--frames', '192', '--resume', '--actor-lr', '1e-5',
                       '--encoder-lr', '2e-6', '--critic-lr', '3e-4', '--c2', '0',
                       '--target-kl', '0.05', '--sdc-gain', '3']) == 0
    ckpt = checkpoint.load(os.path.join(out, 'checkpoint.pt'), kind='train')
    cfg = ckpt['config']
    assert (cfg.actor_lr, cfg.encoder_lr, cfg.critic_lr, cfg.c2) == (1e-5, 2e-6, 3e-4, 0.0)
    assert (cfg.target_kl, cfg.sdc_gain) == (0.05, 3.0)
    assert before['config'].sdc_gain == 20.0
    assert [g['lr'] for g in ckpt['optim_actor']['param_groups']] == [2e-6, 1e-5]
    assert [g['lr'] for g in ckpt['optim_critic']['param_groups']] == [3e-4]
    assert ckpt['counters']['iteration'] == 2
    # Adam's moments carried on: the step count is the whole run's, not the resumed part's
    def adam_steps(c):
        return max(float(s['step']) for s in c['optim_critic']['state'].values())
    assert adam_steps(ckpt) == 2 * adam_steps(before)
    capsys.readouterr()
    plain = str(tmp_path / 'plain')
    assert main(TOY + ['--out', plain, '--frames', '96']) == 0
    assert main(TOY + ['--out', plain, '--frames', '192', '--resume', '--encoder-lr', '5e-5']) == 2
    err = capsys.readouterr().err
    assert 'encoder_lr' in err and len(err.strip().splitlines()) == 1
    assert main(TOY + ['--out', plain, '--frames', '192', '--resume', '--hidden', '16']) == 2


def test_resume_with_a_new_init_log_std_forks_the_run_at_that_sigma_once(tmp_path):
    out = str(tmp_path / 'run')
    assert main(TOY + ['--out', out, '--frames', '96']) == 0

    def log_std():
        return checkpoint.load(os.path.join(out, 'checkpoint.pt'), kind='train')['model']['log_std']
    assert torch.all(log_std().abs() < 0.5)
    # the fork: sigma set to e^-1, then an iteration at an actor rate of 0 keeps it exactly
    assert main(TOY + ['--out', out, '--frames', '192', '--resume', '--init-log-std', '-1',
                       '--actor-lr', '0']) == 0
    assert torch.equal(log_std(), torch.full((4,), -1.0))
    # the fork trains on, and a resume with the same flag goes on from there, not from -1 again
    assert main(TOY + ['--out', out, '--frames', '288', '--resume', '--init-log-std', '-1',
                       '--actor-lr', '3e-4']) == 0
    trained = log_std()
    assert not torch.equal(trained, torch.full((4,), -1.0))
    assert main(TOY + ['--out', out, '--frames', '384', '--resume', '--init-log-std', '-1',
                       '--actor-lr', '0']) == 0
    assert torch.equal(log_std(), trained)


def test_keep_every_keeps_one_actor_per_frame_bucket(tmp_path):
    out = tmp_path / 'run'
    assert main(TOY + ['--out', str(out), '--frames', '480', '--ckpt-every', '1',
                       '--keep-every', '192']) == 0
    kept = sorted(os.listdir(out / 'snapshots'))
    # checkpoints at 96, 192, ..., 480 frames: the first of each 192-frame bucket is kept
    assert kept == ['policy_192.pt', 'policy_384.pt', 'policy_96.pt']
    for name in kept:
        policy = checkpoint.load(out / 'snapshots' / name, kind='policy')
        assert policy['counters']['frames'] == int(name[len('policy_'):-3])
    assert main(TOY + ['--out', str(tmp_path / 'bad'), '--frames', '96', '--keep-every', '-1']) == 2
    assert not (tmp_path / 'bad').exists()


def test_the_laser_crop_reaches_the_config_and_the_exported_actor(tmp_path):
    out = tmp_path / 'run'
    assert main(TOY + ['--out', str(out), '--frames', '96', '--encoder', 'keypoints',
                       '--laser-crop', '16']) == 0
    assert checkpoint.load(out / 'checkpoint.pt', kind='train')['config'].laser_crop == 16
    policy = checkpoint.load_actor(out / 'policy.pt')
    assert policy.agent.features == 3 * 32 + 32 * 4 * 4 + 3
    obs = np.full((2, 3, 96, 96), 255, np.uint8)          # a board, the dot at two places
    obs[0, :, 30:33, 30:33] = obs[1, :, 60:63, 50:53] = np.array([255, 0, 0], np.uint8)[:, None, None]
    policy.reset(2)
    actions = policy.act(obs)
    assert actions.shape == (2, 4) and np.isfinite(actions).all()
    assert main(TOY + ['--out', str(tmp_path / 'bad'), '--frames', '96', '--laser-crop', '10']) == 2
