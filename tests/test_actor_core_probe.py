"""results/actor_core_probe.py: the size of what an actor's core hands its mean head."""
import importlib.util
import math

import torch

from conftest import REPO
from rlp_policy_pkg import checkpoint
from rlp_policy_pkg.config import Config
from rlp_policy_pkg.networks import Agent

spec = importlib.util.spec_from_file_location('actor_core_probe',
                                              REPO / 'results' / 'actor_core_probe.py')
probe = importlib.util.module_from_spec(spec)
spec.loader.exec_module(probe)


def actor_file(path, network):
    torch.manual_seed(0)
    cfg = Config(network=network, hidden=16)
    checkpoint.save(path, {'format': checkpoint.FORMAT, 'version': checkpoint.VERSION,
                           'kind': 'policy', 'config': cfg.to_dict(),
                           'model': Agent(cfg).state_dict(), 'counters': {}})
    return path


def test_an_lstm_core_is_bounded_and_its_means_are_bounded_by_the_head(tmp_path):
    s = probe.core_stats(actor_file(tmp_path / 'lstm.pt', 'lstm'), scenes=2, frames=3)
    assert s['network'] == 'lstm'
    assert 0.0 < s['h_norm'] <= math.sqrt(16)          # 16 units, each in (-1, 1)
    assert 0.0 <= s['saturated'] <= 1.0
    # mu = W h with a zero bias at init: |mu_i| <= |W_i| |h| (Cauchy-Schwarz)
    assert s['mu_turn'] <= s['w_rows'] * math.sqrt(16)


def test_an_fc_core_has_no_saturation_to_report(tmp_path):
    s = probe.core_stats(actor_file(tmp_path / 'fc.pt', 'fc'), scenes=2, frames=3)
    assert s['network'] == 'fc' and math.isnan(s['saturated']) and s['h_norm'] > 0.0
