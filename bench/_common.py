"""What every benchmark shares: the --quick flag, the results file and the last line.

Each benchmark prints, as its last line, `NAME: VALUE UNIT (context)` and writes
bench/results/NAME.json with every figure it measured.
"""
import argparse
import json
import os
import pathlib
import platform
import time

RESULTS = pathlib.Path(__file__).resolve().parent / 'results'

# Benchmarks, like tests, keep DDS on loopback (the rule of config/localhost_dds.sh).
if not os.environ.get('FASTRTPS_DEFAULT_PROFILES_FILE') and \
        os.environ.get('ROS_AUTOMATIC_DISCOVERY_RANGE', 'LOCALHOST') == 'LOCALHOST':
    os.environ['FASTRTPS_DEFAULT_PROFILES_FILE'] = str(
        pathlib.Path(__file__).resolve().parents[1] / 'config' / 'fastdds_localhost.xml')
    os.environ['ROS_AUTOMATIC_DISCOVERY_RANGE'] = 'SYSTEM_DEFAULT'


def parser(description):
    p = argparse.ArgumentParser(description=description)
    p.add_argument('--quick', action='store_true', help='a short run (finishes within 30 s)')
    return p


def report(name, figures, headline_value, unit, context):
    """Write bench/results/NAME.json and print the one-line summary."""
    RESULTS.mkdir(parents=True, exist_ok=True)
    record = {
        'name': name,
        'time': time.strftime('%Y-%m-%dT%H:%M:%SZ', time.gmtime()),
        'machine': {'cpu': platform.processor() or platform.machine(),
                    'cores': os.cpu_count(), 'python': platform.python_version()},
        'figures': figures,
    }
    (RESULTS / f'{name}.json').write_text(json.dumps(record, indent=2) + '\n')
    print(f'{name}: {headline_value} {unit} ({context})')
