"""results/comparison/run_all.sh: the nine runs of the paper's comparisons and one of ours, each resumable."""
import fcntl
import os
import subprocess

from conftest import REPO

# A recipe the script's ten flag sets all accept, on the toy env: seconds a run.
TOY_RECIPE = ('--env toy --rollout-frames 96 --envs-per-worker 4 --seq-len 8 '
              '--minibatch-frames 32 --epochs 2 --max-steps 16 --hidden 8')
RUNS = ('sdc', 'ere', 'lic', 'eie', 'fc', 'pr_cb', 'pr', 'lstm2', 'lstm3', 'sdc_gain3')


def run_all(out, frames, *names, recorded=None):
    env = dict(os.environ, RECIPE=TOY_RECIPE, FRAMES=str(frames), OUT=str(out), THREADS='1',
               RECORDED=str(recorded or out / 'recorded'))
    proc = subprocess.run(['bash', str(REPO / 'results' / 'comparison' / 'run_all.sh'), *names],
                          env=env, capture_output=True, text=True, timeout=600)
    assert proc.returncode == 0, proc.stderr[-2000:]
    return [line for line in proc.stdout.splitlines() if line.startswith('cmp_')]


def test_run_all_makes_the_ten_runs_once_each_and_resumes_a_stopped_one(tmp_path):
    # another instance holds cmp_sdc: this one makes the other nine
    with open(tmp_path / 'cmp_sdc.lock', 'w') as held:
        fcntl.flock(held, fcntl.LOCK_EX)
        lines = run_all(tmp_path, 96)
    assert lines[0] == 'cmp_sdc: another instance is making it'
    assert len(lines) == len(RUNS) and all('python -m rlp_policy_pkg.train' in ln for ln in lines[1:])
    assert '--network lstm3' in lines[RUNS.index('lstm3')]
    assert '--sdc-gain 3' in lines[RUNS.index('sdc_gain3')]
    assert '--reward pr ' in lines[RUNS.index('pr')] + ' '
    for name in RUNS[1:]:
        assert (tmp_path / f'cmp_{name}' / 'policy.pt').is_file(), name
    assert not (tmp_path / 'cmp_sdc').exists()
    # names on the command line: only those
    lines = run_all(tmp_path, 96, 'sdc')
    assert len(lines) == 1 and lines[0].startswith('cmp_sdc: ') and '--curriculum sdc' in lines[0]
    assert run_all(tmp_path, 96) == [f'cmp_{name}: done' for name in RUNS]
    # a run stopped before its end (no policy.pt) continues from its checkpoint
    (tmp_path / 'cmp_sdc' / 'policy.pt').unlink()
    lines = run_all(tmp_path, 192)
    assert '--resume' in lines[0] and lines[1:] == [f'cmp_{name}: done' for name in RUNS[1:]]
    rows = (tmp_path / 'cmp_sdc' / 'progress.csv').read_text().splitlines()[1:]
    assert [r.split(',')[1] for r in rows] == ['96', '192']


def test_a_run_recorded_in_results_is_not_made_again(tmp_path):
    # a fresh clone has no runs/, but finished runs are kept in results/comparison/runs/
    recorded = tmp_path / 'recorded'
    (recorded / 'cmp_ere').mkdir(parents=True)
    (recorded / 'cmp_ere' / 'policy.pt').write_bytes(b'')
    lines = run_all(tmp_path / 'runs', 96, 'sdc', 'ere', recorded=recorded)
    assert lines[0].startswith('cmp_sdc: ') and 'python -m rlp_policy_pkg.train' in lines[0]
    assert lines[1] == f'cmp_ere: done ({recorded})'
    assert not (tmp_path / 'runs' / 'cmp_ere').exists()
