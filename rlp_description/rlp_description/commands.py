"""Checking a /rlp/joint_command before it moves a joint (docs/design.md section 8).

One rule for the robot and the simulator: NaN, inf, missing or ambiguous joints are refused
with a reason, values outside the limits are clamped. No ROS: the nodes log the reasons.
"""
import math

# The laser safety rule (docs/safety.md): lit only while valid joint commands keep arriving
# within this period; 50 ms inside the 250 ms of docs/design.md section 8.
WATCHDOG_S = 0.2


class BadCommand(ValueError):
    """A command that must not reach the board; the message says why."""


def joint_targets(names, positions, joint_names, limits):
    """Orders, checks and clamps one JointState-style command.

    names: the command's joint names (empty: positions are in joint_names order);
    limits: one (min, max) per joint. Returns (targets, clamped) where clamped lists the
    joints that were outside their limits. Raises BadCommand for NaN/inf values, missing
    joints or a wrong count.
    """
    positions = list(positions)
    if names:
        if len(names) != len(positions):
            raise BadCommand(f'{len(names)} names but {len(positions)} positions')
        if len(set(names)) != len(names):
            raise BadCommand(f'a joint named twice in {", ".join(names)}')
        by_name = dict(zip(names, positions))
        missing = [n for n in joint_names if n not in by_name]
        if missing:
            raise BadCommand(f'no position for {", ".join(missing)} (got {", ".join(names)})')
        positions = [by_name[n] for n in joint_names]
    elif len(positions) != len(joint_names):
        raise BadCommand(f'{len(positions)} positions without names, expected {len(joint_names)} '
                         f'({", ".join(joint_names)})')
    bad = [f'{n}={v}' for n, v in zip(joint_names, positions) if not math.isfinite(v)]
    if bad:
        raise BadCommand(f'non-finite position {", ".join(bad)}')
    targets, clamped = [], []
    for name, value, (lo, hi) in zip(joint_names, positions, limits):
        if value < lo or value > hi:
            clamped.append(f'{name}={value:.3f} to [{lo:.3f}, {hi:.3f}]')
            value = min(max(value, lo), hi)
        targets.append(float(value))
    return targets, clamped
