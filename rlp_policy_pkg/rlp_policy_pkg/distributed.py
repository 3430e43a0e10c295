"""Synchronous distributed learning (paper Fig. 7, eqs. 12-13) on torch.distributed.

Each of N workers collects M / N frames with its own copy of the networks; the root (rank 0)
gathers the rollouts, runs the PPO update and broadcasts its parameters; every other worker then
takes the soft target update

    w <- beta * w_own + (1 - beta) * w_root,     beta = 0.05.

Launched by torchrun (RANK / WORLD_SIZE / MASTER_ADDR in the environment): gloo on CPU, NCCL
on GPU (rollouts and small objects still travel over a gloo group, parameters over NCCL).
Without torchrun, `Comm.single()` is one process and every collective is a no-op, and
`launch_local` starts N workers on this machine as torchrun would.
"""
import datetime
import os
import signal
import socket
import subprocess
import sys
import time

import torch
import torch.distributed as dist


def parameters_to_vector(params):
    """The parameters as one flat vector, each in its logical (shape) order whatever its memory
    layout (torch's own version refuses the channels_last convolution weights Agent keeps)."""
    return torch.cat([p.detach().reshape(-1) for p in params])


@torch.no_grad()
def vector_to_parameters(vec, params):
    """The inverse: copies `vec` into the parameters in place, keeping their layouts."""
    offset = 0
    for p in params:
        p.copy_(vec[offset:offset + p.numel()].view_as(p))
        offset += p.numel()
    if offset != vec.numel():
        raise ValueError(f'a vector of {vec.numel()} numbers for {offset} parameters')


class Comm:
    def __init__(self, rank=0, world=1, cpu_group=None, initialized=False):
        self.rank, self.world, self.cpu_group, self._initialized = rank, world, cpu_group, initialized

    @property
    def is_root(self):
        return self.rank == 0

    @classmethod
    def single(cls):
        return cls()

    @classmethod
    def from_env(cls, device='cpu', timeout_s=1800):
        """torch.distributed when launched by torchrun, else one process."""
        if 'RANK' not in os.environ or 'WORLD_SIZE' not in os.environ:
            return cls.single()
        backend = 'nccl' if torch.device(device).type == 'cuda' else 'gloo'
        return cls.init(backend, int(os.environ['RANK']), int(os.environ['WORLD_SIZE']),
                        timeout_s=timeout_s)

    @classmethod
    def init(cls, backend, rank, world, init_method='env://', timeout_s=1800):
        dist.init_process_group(backend, init_method=init_method, rank=rank, world_size=world,
                                timeout=datetime.timedelta(seconds=timeout_s))
        cpu_group = dist.new_group(backend='gloo') if backend != 'gloo' else None
        return cls(rank, world, cpu_group, initialized=True)

    def close(self):
        if self._initialized and dist.is_initialized():
            dist.destroy_process_group()
            self._initialized = False

    # --- parameters ---
    def sync_parameters(self, module):
        """Everyone starts from the root's parameters exactly."""
        self.soft_update(module, beta=0.0)

    def soft_update(self, module, beta):
        """Eqs. 12-13 on every worker but the root (which keeps its updated parameters)."""
        if self.world == 1:
            return
        params = list(module.parameters())
        with torch.no_grad():
            root = parameters_to_vector(params)          # a new tensor (torch.cat)
            dist.broadcast(root, src=0)
            if not self.is_root:
                own = parameters_to_vector(params)
                vector_to_parameters(beta * own + (1.0 - beta) * root, params)
            for buffer in module.buffers():          # e.g. the value statistics: the root's, exactly
                if buffer.is_floating_point():
                    dist.broadcast(buffer, src=0)

    # --- rollouts and statistics ---
    def gather_sequences(self, seqs):
        """Every worker's sequence dict -> the list of all of them on the root, None elsewhere."""
        if self.world == 1:
            return [seqs]
        out = [{} for _ in range(self.world)] if self.is_root else None
        for key, value in seqs.items():
            tensors = value if key == 'state0' else (value,)
            gathered = []
            for tensor in tensors:
                device = tensor.device
                local = tensor.detach().cpu().contiguous()
                bucket = [torch.empty_like(local) for _ in range(self.world)] if self.is_root else None
                dist.gather(local, bucket, dst=0, group=self.cpu_group)
                gathered.append([b.to(device) for b in bucket] if self.is_root else None)
            if self.is_root:
                for r in range(self.world):
                    parts = [g[r] for g in gathered]
                    out[r][key] = tuple(parts) if key == 'state0' else parts[0]
        return out

    def gather_object(self, obj):
        """-> list of every worker's obj on the root, None elsewhere."""
        if self.world == 1:
            return [obj]
        out = [None] * self.world if self.is_root else None
        dist.gather_object(obj, out, dst=0, group=self.cpu_group)
        return out

    def broadcast_object(self, obj):
        if self.world == 1:
            return obj
        box = [obj]
        dist.broadcast_object_list(box, src=0, group=self.cpu_group)
        return box[0]

    def any(self, flag):
        """True on every worker when `flag` is true on any of them."""
        if self.world == 1:
            return bool(flag)
        t = torch.tensor([1 if flag else 0], dtype=torch.int32)
        dist.all_reduce(t, op=dist.ReduceOp.MAX, group=self.cpu_group)
        return bool(t.item())


def launch_local(module, argv, workers):
    """`python -m module argv` as N local workers (what torchrun would start), gloo over
    loopback; signals are forwarded to them. -> the exit code furthest from 0."""
    with socket.socket() as s:
        s.bind(('127.0.0.1', 0))
        port = s.getsockname()[1]
    procs = []
    for rank in range(workers):
        env = dict(os.environ, RANK=str(rank), LOCAL_RANK=str(rank), WORLD_SIZE=str(workers),
                   LOCAL_WORLD_SIZE=str(workers), MASTER_ADDR='127.0.0.1', MASTER_PORT=str(port))
        env.setdefault('GLOO_SOCKET_IFNAME', 'lo')
        procs.append(subprocess.Popen([sys.executable, '-m', module, *argv], env=env))

    def forward(signum, frame):
        for proc in procs:
            if proc.poll() is None:
                proc.send_signal(signum)
    signal.signal(signal.SIGTERM, forward)
    signal.signal(signal.SIGINT, forward)
    # A worker that fails leaves the others waiting in a collective: stop them too.
    while any(proc.poll() is None for proc in procs):
        if any(proc.poll() not in (None, 0) for proc in procs):
            forward(signal.SIGKILL, None)
        time.sleep(0.2)
    return max((proc.returncode for proc in procs), key=abs)
