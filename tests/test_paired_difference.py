"""results/paired_difference.py: A − B over twin episodes, learned and unlearned apart."""
import csv
import importlib.util
import math

import pytest

from conftest import REPO

spec = importlib.util.spec_from_file_location('paired_difference',
                                              REPO / 'results' / 'paired_difference.py')
pd = importlib.util.module_from_spec(spec)
spec.loader.exec_module(pd)

FIELDS = ('policy', 'tau', 'pattern', 'learned', 'episode', 'seed', 'remaining_gt')


def write(path, rows):
    with open(path, 'w', newline='') as f:
        w = csv.DictWriter(f, FIELDS)
        w.writeheader()
        for pattern, learned, seed, value in rows:
            w.writerow({'policy': 'x', 'tau': '1.0', 'pattern': pattern, 'learned': learned,
                        'episode': 0, 'seed': seed, 'remaining_gt': value})
    return path


def test_twins_are_matched_by_pattern_and_seed_not_by_row_order(tmp_path):
    a = write(tmp_path / 'a.csv', [('circle', 'True', 1, 0.5), ('circle', 'True', 2, 0.3),
                                   ('diamond', 'True', 1, 0.4), ('line', 'False', 7, 0.9),
                                   ('circle', 'True', 99, 0.0)])     # no twin in b
    b = write(tmp_path / 'b.csv', [('line', 'False', 7, 0.6), ('diamond', 'True', 1, 0.2),
                                   ('circle', 'True', 2, 0.2), ('circle', 'True', 1, 0.4)])
    result = pd.paired(pd.read_episodes(a, 'remaining_gt'), pd.read_episodes(b, 'remaining_gt'))
    n, mean, se = result['learned']
    diffs = [0.1, 0.1, 0.2]
    assert n == 3 and mean == pytest.approx(sum(diffs) / 3)
    m = sum(diffs) / 3
    assert se == pytest.approx(math.sqrt(sum((d - m) ** 2 for d in diffs) / 2 / 3))
    assert result['unlearned'][:2] == (1, pytest.approx(0.3))
    assert result['unpaired'] == 1


def test_a_missing_column_is_a_clear_error(tmp_path):
    a = write(tmp_path / 'a.csv', [('circle', 'True', 1, 0.5)])
    with pytest.raises(SystemExit, match='no column'):
        pd.read_episodes(a, 'speed')


def test_the_cli_prints_both_groups(tmp_path, capsys):
    a = write(tmp_path / 'a.csv', [('circle', 'True', 1, 0.5), ('circle', 'True', 2, 0.5),
                                   ('line', 'False', 3, 0.2), ('line', 'False', 4, 0.4)])
    b = write(tmp_path / 'b.csv', [('circle', 'True', 1, 0.7), ('circle', 'True', 2, 0.9),
                                   ('line', 'False', 3, 0.2), ('line', 'False', 4, 0.2)])
    assert pd.main([str(a), str(b)]) == 0
    out = capsys.readouterr().out
    assert 'learned: A − B = -0.3000 ± 0.1000 over 2 paired episodes' in out
    assert 'unlearned: A − B = +0.1000 ± 0.1000 over 2 paired episodes' in out
