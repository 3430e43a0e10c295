"""Checking joint commands before they go to the board (DESIGN.md section 8).

Pure functions, no ROS: driver_node calls them and logs the reasons.
"""
import math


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
