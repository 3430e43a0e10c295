"""results/comparison/run_all.sh: the nine runs of the paper's comparisons, each resumable."""
import os
import subprocess

from conftest import REPO

# A recipe the script's nine flag sets all accept, on the toy env: seconds a run.
TOY_RECIPE = ('--env toy --rollout-frames 96 --envs-per-worker 4 --seq-len 8 '
              '--minibatch-frames 32 --epochs 2 --max-steps 16 --hidden 8')
RUNS = ('sdc', 'ere', 'lic', 'eie', 'fc', 'lstm2', 'lstm3', 'pr_cb', 'pr')


def run_all(out, frames):
    env = dict(os.environ, RECIPE=TOY_RECIPE, FRAMES=str(frames), OUT=str(out), THREADS='1')
    return subprocess.run(['bash', str(REPO / 'results' / 'comparison' / 'run_all.sh')], env=env,
                          capture_output=True, text=True, timeout=600)


def test_run_all_makes_nine_runs_skips_the_finished_and_resumes_the_stopped(tmp_path):
    proc = run_all(tmp_path, 96)
    assert proc.returncode == 0, proc.stderr[-2000:]
    for name in RUNS:
        assert (tmp_path / f'cmp_{name}' / 'policy.pt').is_file(), name
    lines = [ln for ln in proc.stdout.splitlines() if ln.startswith('cmp_')]
    assert len(lines) == 9 and all('python -m rlp_policy_pkg.train' in ln for ln in lines)
    assert '--network lstm3' in lines[RUNS.index('lstm3')]
    assert '--reward pr ' in lines[RUNS.index('pr')] + ' '
    again = run_all(tmp_path, 96)
    assert again.returncode == 0
    assert [ln for ln in again.stdout.splitlines() if ln.startswith('cmp_')] == \
        [f'cmp_{name}: done' for name in RUNS]
    # a run stopped before its end (no policy.pt) continues from its checkpoint
    (tmp_path / 'cmp_sdc' / 'policy.pt').unlink()
    longer = run_all(tmp_path, 192)
    assert longer.returncode == 0, longer.stderr[-2000:]
    assert '--resume' in longer.stdout.splitlines()[0]
    rows = (tmp_path / 'cmp_sdc' / 'progress.csv').read_text().splitlines()[1:]
    assert [r.split(',')[1] for r in rows] == ['96', '192']
