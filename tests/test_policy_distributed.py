"""Synchronous distributed PPO (paper eqs. 12-13): two gloo processes, one iteration."""
import os
import socket

import torch
import torch.multiprocessing as mp

from rlp_policy_pkg.config import Config

BETA = 0.05


def test_the_parameter_vector_round_trips_channels_last_weights_in_their_layout():
    import pytest
    from rlp_policy_pkg.distributed import parameters_to_vector, vector_to_parameters
    from rlp_policy_pkg.networks import Agent
    torch.manual_seed(0)
    params = list(Agent(Config(encoder='keypoints', laser_crop=24, hidden=8)).parameters())
    conv = next(p for p in params if p.dim() == 4 and p.shape[-1] > 1)
    assert conv.is_contiguous(memory_format=torch.channels_last) and not conv.is_contiguous()
    before = [p.detach().clone() for p in params]
    vec = parameters_to_vector(params)
    assert vec.numel() == sum(p.numel() for p in params)
    assert torch.equal(vec[:params[0].numel()], params[0].detach().contiguous().view(-1))  # logical order
    vector_to_parameters(vec * 2, params)
    assert all(torch.equal(p, 2 * b) for p, b in zip(params, before))
    assert conv.is_contiguous(memory_format=torch.channels_last)                  # layout kept
    with pytest.raises(ValueError, match='numbers for'):
        vector_to_parameters(torch.cat([vec, vec[:1]]), params)


def free_port():
    with socket.socket() as s:
        s.bind(('127.0.0.1', 0))
        return s.getsockname()[1]


def worker(rank, port, out_dir):
    os.environ['GLOO_SOCKET_IFNAME'] = 'lo'
    torch.set_num_threads(1)
    from rlp_policy_pkg.distributed import Comm
    from rlp_policy_pkg.distributed import parameters_to_vector as flat
    from rlp_policy_pkg.toy_env import ToyVectorEnv
    from rlp_policy_pkg.trainer import Trainer

    comm = Comm.init('gloo', rank, 2, init_method=f'tcp://127.0.0.1:{port}', timeout_s=60)
    try:
        # gather_sequences brings every worker's data to the root, in rank order
        probe = {'x': torch.full((2, 3), float(rank)), 'state0': (torch.full((1, 3, 2), rank + 10.0),) * 4}
        got = comm.gather_sequences(probe)
        if rank == 0:
            assert [g['x'][0, 0].item() for g in got] == [0.0, 1.0]
            assert [g['state0'][2][0, 0, 0].item() for g in got] == [10.0, 11.0]
        else:
            assert got is None
        cfg = Config(hidden=8, rollout_frames=96, envs_per_worker=3, seq_len=8, minibatch_frames=24,
                     epochs=1, max_steps=12, curriculum='sdc', beta=BETA, seed=rank)
        trainer = Trainer(cfg, comm, env=ToyVectorEnv(3, max_steps=12, tau_mode='policy', seed=rank))
        pre = flat(trainer.agent.parameters()).detach().clone()
        metrics = trainer.train_iteration()
        post = flat(trainer.agent.parameters()).detach().clone()
        torch.save({'pre': pre, 'post': post, 'metrics': metrics},
                   os.path.join(out_dir, f'rank{rank}.pt'))
    finally:
        comm.close()


def test_two_workers_soft_update_towards_the_root(tmp_path):
    mp.start_processes(worker, args=(free_port(), str(tmp_path)), nprocs=2, join=True,
                       start_method='spawn')
    r0 = torch.load(tmp_path / 'rank0.pt', weights_only=True)
    r1 = torch.load(tmp_path / 'rank1.pt', weights_only=True)
    # both start from the root's networks although their seeds differ
    assert torch.equal(r0['pre'], r1['pre'])
    # the root took a PPO step on the gathered rollouts of both workers...
    assert not torch.equal(r0['post'], r0['pre'])
    assert r0['metrics']['frames'] == 96 and r1['metrics'] == {}
    # ...and the worker moved to beta * own + (1 - beta) * root
    expected = BETA * r1['pre'] + (1 - BETA) * r0['post']
    torch.testing.assert_close(r1['post'], expected, rtol=0, atol=1e-7)
    assert not torch.equal(r1['post'], r0['post'])
