"""Writes rlp_policy_pkg/models/policy.json: how the shipped model was made and how it scores.

    python results/write_metadata.py RUN_DIR SOURCE_CHECKPOINT results/eval_summary.json

RUN_DIR is an imitation run (args.json, run_meta.json) or a `train` run (config.json, and a
run_meta.json with the commit, the recipe in words and the evaluation command).
"""
import json
import os
import platform
import sys

import torch


def cpu_model():
    with open('/proc/cpuinfo') as f:
        for line in f:
            if line.startswith('model name'):
                return line.split(':', 1)[1].strip()
    return platform.processor()


def goals(summary):
    """The issue's quality goals (learned mean ground-truth remaining ratio) for 'sdc'."""
    gt = {tau: summary['sdc'][tau]['learned_mean_remaining_gt'] for tau in ('0.0', '1.0')}
    return {'tau1_learned_gt_le_0.128': gt['1.0'] <= 0.128,
            'tau0_learned_gt_le_0.082': gt['0.0'] <= 0.082,
            'stretch_tau1_le_0.06': gt['1.0'] <= 0.06,
            'finetune_tau1_le_0.04': gt['1.0'] <= 0.04}         # issue 14's fine-tuning goal


def evaluation_of(summary):
    keys = ('learned_mean_remaining_gt', 'learned_mean_remaining_prr',
            'unlearned_mean_remaining_gt', 'unlearned_mean_remaining_prr',
            'learned_mean_hausdorff', 'unlearned_mean_hausdorff', 'episodes_per_pattern')
    return {pol: {tau: {k: v[k] for k in keys if k in v} for tau, v in taus.items()}
            for pol, taus in summary.items()}


def ppo_meta(run_dir, source, summary):
    """policy.json of a `train` run (PPO): its argv, config and counters, as trained."""
    run = json.load(open(os.path.join(run_dir, 'config.json')))
    meta_run = json.load(open(os.path.join(run_dir, 'run_meta.json')))
    ck = torch.load(source, weights_only=True)
    return {
        'model': 'rlp_policy_pkg/models/policy.pt',
        'kind': 'policy checkpoint (checkpoint.py), actor only; loads with weights_only=True',
        'recipe': meta_run['recipe'],
        'training_command': 'python -m rlp_policy_pkg.train ' + ' '.join(run['argv']),
        'code_commit': meta_run['commit'],
        'seed': run['config']['seed'],
        'config': ck['config'],
        'counters': ck['counters'],
        'frames_collected': ck['counters']['frames'],
        'wall_time_s': ck['counters']['wall_time'],
        'started_utc': meta_run['started_utc'],
        'source_checkpoint': os.path.relpath(source),
        'init': meta_run.get('init', ''),
        'machine': {'cpu': cpu_model(), 'cores': os.cpu_count(), 'gpu': None,
                    'device': run.get('device', 'cpu'), 'torch': torch.__version__},
        'evaluation_command': meta_run.get('evaluation_command', ''),
        'evaluation': evaluation_of(summary),
        'goals': goals(summary),
    }


def main(run_dir, source, summary_path, out='rlp_policy_pkg/rlp_policy_pkg/models/policy.json'):
    if not os.path.exists(os.path.join(run_dir, 'args.json')):
        meta = ppo_meta(run_dir, source, json.load(open(summary_path)))
        with open(out, 'w') as f:
            json.dump(meta, f, indent=2)
        print(f'wrote {out}')
        return
    args = json.load(open(os.path.join(run_dir, 'args.json')))
    meta_run = json.load(open(os.path.join(run_dir, 'run_meta.json')))
    ck = torch.load(source, weights_only=True)
    summary = json.load(open(summary_path))
    evaluation = evaluation_of(summary)
    meta = {
        'model': 'rlp_policy_pkg/models/policy.pt',
        'kind': 'policy checkpoint (checkpoint.py), actor only; loads with weights_only=True',
        'recipe': meta_run['recipe'],
        'training_command': meta_run['command'],
        'code_commit': meta_run['commit'],
        'code_note': meta_run.get('code_note', ''),
        'seed': args['args']['seed'],
        'config': ck['config'],
        'counters': ck['counters'],
        'frames_collected': ck['counters']['frames'] + meta_run.get('frames_uncounted', 0),
        'frames_note': meta_run.get('frames_note', ''),
        'sample_frames_trained': ck['counters']['sample_frames'],
        'optimizer_updates': ck['counters']['updates'],
        'wall_time_s': ck['counters']['wall_time'],
        'started_utc': meta_run['started_utc'],
        'source_checkpoint': os.path.relpath(source),
        'machine': {'cpu': cpu_model(), 'cores': os.cpu_count(), 'gpu': None,
                    'torch_threads': args['args']['threads'], 'torch': torch.__version__},
        'evaluation_command': meta_run.get('evaluation_command', ''),
        'evaluation': evaluation,
        'goals': goals(summary),
    }
    with open(out, 'w') as f:
        json.dump(meta, f, indent=2)
    print(f'wrote {out}')


if __name__ == '__main__':
    main(*sys.argv[1:])
