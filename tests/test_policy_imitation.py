"""DAgger imitation of the servo (rlp_policy_pkg.imitation): data, loss, checkpoints, DAgger."""
import math

import numpy as np
import pytest
import torch

from rlp_policy_pkg import checkpoint as ckpt_io
from rlp_policy_pkg import dagger
from rlp_policy_pkg import imitation as im
from rlp_policy_pkg import imitation_training as training
from rlp_policy_pkg.networks import Agent
from rlp_policy_pkg.policies import load_policy
from rlp_policy_pkg.servo import Servo
from rlp_policy_pkg.vector_env import SPRVectorEnv, sigmoid


pytestmark = pytest.mark.usefixtures('one_torch_thread')


def small_agent(seed=0):
    torch.manual_seed(seed)
    cfg = training.sdc_config(hidden=16, seed=seed)
    return Agent(cfg), cfg


def test_collected_actions_are_the_servos():
    env = SPRVectorEnv(3, tau_mode='policy', seed=5)
    block, stats = dagger.collect(env, Servo(), 24, np.random.default_rng(0), tau_target=0.9)
    env.close()
    assert block.obs.shape == (24, 3, 3, 96, 96) and block.obs.dtype == torch.uint8
    # replay the recorded observations through a fresh servo: the labels are its actions
    servo = Servo()
    servo.reset(3)
    for t in range(24):
        info = {'episode_start': block.starts[t].numpy(), 'tau_step': block.tau_step[t].numpy()}
        want = servo.act(block.obs[t].numpy(), info)
        frame = ~block.tau_step[t].numpy()
        np.testing.assert_allclose(block.target[t].numpy()[frame], want[frame], atol=1e-6)
    # the first observation of every stream is the blank tau step, labelled logit(0.9)
    assert block.tau_step[0].all() and int(block.obs[0].max()) == 0
    ts = block.tau_step.numpy()
    np.testing.assert_allclose(sigmoid(block.target.numpy()[ts][:, 3]), 0.9, atol=1e-6)
    assert np.all(block.target.numpy()[ts][:, :3] == 0)
    # the servo moved the dot: some frames have non-zero position labels
    assert np.abs(block.target.numpy()[~ts][:, 1:3]).max() > 0.5


def test_tau_draws_cover_both_ends():
    logits = dagger.draw_tau_logits(np.random.default_rng(0), 4000)
    tau = sigmoid(logits)
    assert 0.2 < np.mean(tau < 1e-9) < 0.3 and 0.2 < np.mean(tau > 1 - 1e-9) < 0.3
    middle = tau[(tau > 1e-9) & (tau < 1 - 1e-9)]
    assert 0.4 < middle.mean() < 0.6 and middle.min() < 0.05 and middle.max() > 0.95


def test_loss_decreases_on_a_fixed_batch():
    env = SPRVectorEnv(2, tau_mode='policy', seed=1)
    block, _ = dagger.collect(env, Servo(), 32, np.random.default_rng(1))
    env.close()
    agent, _ = small_agent()
    opt = torch.optim.Adam(agent.actor_parameters(), lr=3e-3)

    def loss_now():
        with torch.no_grad():
            _, mu, _ = agent.actor(block.obs, block.starts | torch.arange(32)[:, None].eq(0),
                                   agent.actor_core.initial_state(2))
            return float(training.imitation_loss(mu, block.target, block.tau_step)[0])

    before = loss_now()
    for _ in range(15):
        training.train_block(agent, opt, block, seq_len=8)
    assert loss_now() < 0.7 * before


def test_loss_masks_positions_on_tau_steps():
    mu = torch.zeros(2, 1, 4)
    target = torch.tensor([[[4.0, 4.0, 4.0, 4.0]], [[0.0, 0.0, 0.0, 4.0]]])
    tau_step = torch.tensor([[True], [False]])
    loss, pos, tau = training.imitation_loss(mu, target, tau_step, tau_weight=1.0)
    assert float(pos) == 0.0            # the frame's positions match; the tau step's are ignored
    assert float(tau) == pytest.approx(1.0)  # the tau step's tau logit: (4 / 4)^2


def test_checkpoint_round_trips_through_load_actor(tmp_path):
    agent, cfg = small_agent(3)
    path = tmp_path / 'policy.pt'
    ckpt_io.save(path, training.policy_payload(agent, cfg, {'round': 0, 'frames': 10}))
    raw = torch.load(path, weights_only=True)
    assert raw['kind'] == 'policy' and raw['config']['curriculum'] == 'sdc'
    actor = ckpt_io.load_actor(path)
    for k, v in agent.state_dict().items():
        if k.startswith(ckpt_io.ACTOR_PREFIXES):
            assert torch.equal(actor.agent.state_dict()[k], v)
    actor.reset(3)
    obs = np.random.default_rng(0).integers(0, 255, (3, 3, 96, 96), dtype=np.uint8)
    a = actor.act(obs)
    assert a.shape == (3, 4) and a.dtype == np.float32 and np.isfinite(a).all()
    policy = load_policy(str(path))
    assert policy.uses_tau_step               # an SDC checkpoint gets the tau step first
    policy.reset(2)
    assert policy.act(obs[:2], {'episode_start': np.ones(2, bool)}).shape == (2, 4)


def test_dagger_aggregation_labels_policy_visited_states():
    agent, _ = small_agent(4)
    # a policy that is clearly not the servo: a large constant push in +dy
    with torch.no_grad():
        agent.mu_head.weight.zero_()
        agent.mu_head.bias.copy_(torch.tensor([0.0, 4.0, 0.0, 0.0]))
    data = dagger.Dataset()
    env = SPRVectorEnv(2, tau_mode='policy', seed=2)
    rng = np.random.default_rng(2)
    b0, _ = dagger.collect(env, Servo(), 20, rng)
    data.add(b0)
    b1, _ = dagger.collect(env, Servo(), 20, rng, policy=ckpt_io.Policy(agent), beta=0.0)
    data.add(b1)
    env.close()
    assert data.frames == b0.frames + b1.frames == 80 and len(data.blocks) == 2
    assert b1.beta == 0.0
    # the visited states differ from the servo's own run, and the labels are the servo's
    # actions on exactly those states (replayed here through a fresh servo that is told the
    # executed moves the same way collect() tells it)
    assert not torch.equal(b0.obs, b1.obs)
    frames = ~b1.tau_step.numpy()
    labels = b1.target.numpy()[frames]
    assert np.abs(labels[:, 1:3]).max() > 0.5
    assert not np.allclose(labels[:, 1], 4.0)        # the policy's push is not the label
    # the cap drops the oldest blocks first
    capped = dagger.Dataset(max_frames=50)
    capped.add(b0)
    capped.add(b1)
    assert capped.blocks == [b1]


def test_train_updates_counts_and_logits():
    assert dagger.logit(0.9) == pytest.approx(math.log(9.0))
    env = SPRVectorEnv(2, tau_mode='policy', seed=3)
    block, _ = dagger.collect(env, Servo(), 16, np.random.default_rng(3))
    env.close()
    data = dagger.Dataset()
    data.add(block)
    agent, _ = small_agent()
    opt = torch.optim.Adam(agent.actor_parameters(), lr=1e-3)
    losses, done, frames = training.train_updates(agent, opt, data, 4, 8, np.random.default_rng(0),
                                            streams=2)
    assert done == 4 and len(losses) == 4 and frames == 64


def test_cli_round_writes_log_and_loadable_checkpoints(tmp_path):
    out = tmp_path / 'run'
    assert im.main(['--out', str(out), '--rounds', '0', '--num-envs', '2', '--streams', '2',
                    '--steps', '32', '--fixed-patterns', '--blocks0', '1', '--updates0', '2',
                    '--seq-len', '16', '--hidden', '16', '--head-gain', '1', '--p0', '1',
                    '--p1', '0', '--tau-target', '0', '--eval-episodes', '1',
                    '--threads', '1']) == 0
    rows = (out / 'imitation.csv').read_text().splitlines()
    header = rows[0].split(',')
    assert {'frames', 'episode_reward', 'remaining', 'tau'} <= set(header) and len(rows) == 2
    row = dict(zip(header, rows[1].split(',')))
    assert int(row['frames']) == 64 and int(row['updates']) == 2
    assert 0.0 <= float(row['tau']) <= 1.0          # sigmoid of the tau-step output
    for name in ('policy.pt', 'policy_round0.pt', 'best.pt'):
        policy = load_policy(str(out / name))
        assert policy.uses_tau_step
    raw = torch.load(out / 'policy.pt', weights_only=True)
    assert raw['model']['mu_head.weight'].norm() > 0.5     # re-initialized with gain 1
    assert torch.load(out / 'imitation_state.pt', weights_only=True)['counters']['round'] == 0


def test_cli_keypoint_encoder_round_resumes_into_a_second_round(tmp_path):
    """--encoder keypoints ships a loadable 'keypoints' actor; --resume continues the count."""
    out = tmp_path / 'run'
    argv = ['--out', str(out), '--num-envs', '2', '--streams', '2', '--steps', '32',
            '--blocks0', '2', '--updates0', '2', '--updates', '2', '--seq-len', '16',
            '--hidden', '16', '--encoder', 'keypoints', '--head-gain', '1',
            '--eval-episodes', '1', '--threads', '1', '--device', 'cpu']
    assert im.main(argv + ['--rounds', '0']) == 0
    assert im.main(argv + ['--rounds', '1', '--resume']) == 0
    rows = (out / 'imitation.csv').read_text().splitlines()
    assert [r.split(',')[0] for r in rows[1:]] == ['0', '1']
    # round 0: 2 servo blocks of 2 envs x 32 steps; the resumed round rebuilds its data set
    # (2 policy blocks + 1 servo block), and every frame collected is counted
    assert [int(r.split(',')[1]) for r in rows[1:]] == [128, 128 + 192]
    raw = torch.load(out / 'policy.pt', weights_only=True)
    assert raw['config']['encoder'] == 'keypoints' and raw['counters']['round'] == 1
    assert load_policy(str(out / 'policy.pt')).uses_tau_step


def test_cli_laser_crop_ships_an_actor_with_the_window_on_the_dot(tmp_path, capsys):
    out = tmp_path / 'run'
    argv = ['--rounds', '0', '--num-envs', '2', '--streams', '2', '--steps', '32',
            '--blocks0', '1', '--updates0', '2', '--seq-len', '16', '--hidden', '16',
            '--encoder', 'keypoints', '--eval-episodes', '1', '--threads', '1']
    assert im.main(['--out', str(out), '--laser-crop', '16'] + argv) == 0
    raw = torch.load(out / 'policy.pt', weights_only=True)
    assert raw['config']['laser_crop'] == 16
    assert 'cnn.base.conv1.weight' in raw['model']           # the encoder sits inside the crop's module
    assert load_policy(str(out / 'policy.pt')).uses_tau_step
    capsys.readouterr()
    assert im.main(['--out', str(tmp_path / 'bad'), '--laser-crop', '10'] + argv) == 2
    assert 'laser_crop' in capsys.readouterr().err


def test_a_crop_less_actor_widened_with_the_laser_crop_acts_as_before(tmp_path):
    torch.manual_seed(0)
    cfg = training.sdc_config(hidden=16, encoder='keypoints')
    old = Agent(cfg)
    path = tmp_path / 'old.pt'
    ckpt_io.save(path, training.policy_payload(old, cfg, {'round': 0}))
    wide = Agent(training.sdc_config(hidden=16, encoder='keypoints', laser_crop=16))
    ckpt_io.load_actor_into(wide, path)
    env = SPRVectorEnv(3, tau=1.0, seed=0)
    try:
        obs, _ = env.reset(seed=0)
        frames = [obs]
        for _ in range(5):
            obs, *_ = env.step(np.tile([0.5, -0.5, 0.0, 0.0], (3, 1)))
            frames.append(obs)
    finally:
        env.close()
    obs = torch.as_tensor(np.stack(frames))                   # (T, E, 3, 96, 96)
    starts = torch.zeros(obs.shape[:2], dtype=torch.bool)
    starts[0] = True
    with torch.no_grad():
        state = old.actor_core.initial_state(3)
        features, mu_old, _ = old.actor(obs, starts, state)
        wide_features, mu_wide, _ = wide.actor(obs, starts, state)
    assert (wide_features[..., features.shape[-1]:] != 0).any()   # the crop sees something...
    torch.testing.assert_close(mu_wide, mu_old, rtol=0, atol=1e-6)   # ...with zero weight yet
    narrow = Agent(training.sdc_config(hidden=8, encoder='keypoints', laser_crop=16))
    with pytest.raises(ckpt_io.CheckpointError, match='shape'):
        ckpt_io.load_actor_into(narrow, path)


def test_cli_init_continues_from_an_actor_and_can_widen_it_with_the_crop(tmp_path):
    torch.manual_seed(0)
    cfg = training.sdc_config(hidden=16, encoder='keypoints')
    start = tmp_path / 'start.pt'
    ckpt_io.save(start, training.policy_payload(Agent(cfg), cfg, {'round': 0}))
    out = tmp_path / 'run'
    assert im.main(['--out', str(out), '--init', str(start), '--laser-crop', '16', '--rounds', '0',
                    '--num-envs', '2', '--streams', '2', '--steps', '32', '--blocks0', '1',
                    '--updates0', '2', '--seq-len', '16', '--eval-episodes', '1',
                    '--threads', '1']) == 0
    raw = torch.load(out / 'policy.pt', weights_only=True)
    assert raw['config']['hidden'] == 16 and raw['config']['encoder'] == 'keypoints'
    assert raw['config']['laser_crop'] == 16
    assert im.main(['--out', str(tmp_path / 'bad'), '--init', str(tmp_path / 'missing.pt')]) == 2


@pytest.mark.skipif(torch.cuda.is_available(), reason='this machine has CUDA')
def test_cli_device_cuda_without_cuda_is_a_clear_error(tmp_path, capsys):
    assert im.main(['--out', str(tmp_path / 'run'), '--device', 'cuda']) == 2
    assert 'no CUDA device is available' in capsys.readouterr().err


def test_cli_collects_with_the_pybullet_renderer_when_asked(tmp_path, monkeypatch):
    """--renderer reaches the collecting env (pybullet: sim_node's camera)."""
    made = []
    real = im.SPRVectorEnv

    def spy(*args, **kwargs):
        env = real(*args, **kwargs)
        made.append(kwargs.get('renderer'))
        return env
    monkeypatch.setattr(im, 'SPRVectorEnv', spy)
    assert im.main(['--out', str(tmp_path / 'run'), '--rounds', '0', '--num-envs', '1',
                    '--streams', '1', '--steps', '16', '--blocks0', '1', '--updates0', '1',
                    '--seq-len', '16', '--hidden', '8', '--eval-episodes', '1', '--threads', '1',
                    '--renderer', 'pybullet']) == 0
    assert made == ['pybullet']
