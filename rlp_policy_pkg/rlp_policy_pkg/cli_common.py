"""What the command lines (train, imitate, evaluate, demo) share.

Every CLI reports a bad argument as one line on stderr and exits 2; the pattern lists use
the one syntax of rlp_sim_pkg.patterns.parse_list.
"""
import sys


def fail(prog, msg):
    """'prog: error: msg' on stderr; returns the exit code 2."""
    print(f'{prog}: error: {msg}', file=sys.stderr)
    return 2


def resolve_device(name, local_rank=0):
    """'auto' | 'cpu' | 'cuda' -> a torch.device (cuda: the local rank's GPU). ValueError
    for 'cuda' without a CUDA device."""
    import torch                    # not at import time: demo's CLI needs no torch
    if name == 'auto':
        name = 'cuda' if torch.cuda.is_available() else 'cpu'
    if name == 'cuda':
        if not torch.cuda.is_available():
            raise ValueError('--device cuda: no CUDA device is available')
        torch.cuda.set_device(local_rank % torch.cuda.device_count())
        return torch.device('cuda', local_rank % torch.cuda.device_count())
    return torch.device('cpu')
