"""Entry point of `ros2`: one argparse parser per command and verb, as ROS 2's ros2cli builds.

Only the modules of the command being run are imported, so `ros2 run` and `ros2 launch` do
not load rclpy. A verb's `main(args)` returns an exit code, or a string: the error message
ROS 2 prints on stderr before exiting with 1. Argument errors exit with 2 (argparse).
"""
import argparse
import importlib
import os
import signal
import sys

from .environment import prepare

# command -> (help, target); target is 'module[:Class]' or {verb: ('module[:Class]', help)}.
COMMANDS = {
    'interface': ('Show information about ROS interfaces', {
        'show': ('interface', 'Output the interface definition'),
    }),
    'launch': ('Run a launch file', 'launch'),
    'node': ('Various node related sub-commands', {
        'list': ('node', 'Output a list of available nodes'),
    }),
    'param': ('Various param related sub-commands', {
        'get': ('param:Get', 'Get parameter'),
        'list': ('param:List', 'Output a list of available parameters'),
        'set': ('param:Set', 'Set parameter'),
    }),
    'pkg': ('Various package related sub-commands', {
        'executables': ('pkg:Executables', 'Output a list of package specific executables'),
        'list': ('pkg:List', 'Output a list of available packages'),
        'prefix': ('pkg:Prefix', 'Output the prefix path of a package'),
    }),
    'run': ('Run a package specific executable', 'run'),
    'service': ('Various service related sub-commands', {
        'call': ('service:Call', 'Call a service'),
        'list': ('service:List', 'Output a list of available services'),
    }),
    'topic': ('Various topic related sub-commands', {
        'echo': ('topic_echo', 'Output messages from a topic'),
        'hz': ('topic_hz', 'Print the average publishing rate to screen'),
        'info': ('topic_info', 'Print information about a topic'),
        'list': ('topic_list', 'Output a list of available topics'),
        'pub': ('topic_pub', 'Publish a message to a topic'),
    }),
}


def _load(target):
    module_name, _, attr = target.partition(':')
    module = importlib.import_module(f'rlp_ros2cli.verbs.{module_name}')
    return getattr(module, attr) if attr else module


def _add_verb(parser, target):
    verb = _load(target)
    verb.add_arguments(parser)
    parser.set_defaults(_main=verb.main, _parser=parser)


def build_parser(command_wanted=None):
    """The full parser; verbs are loaded only for `command_wanted` (all when None)."""
    parser = argparse.ArgumentParser(
        prog='ros2', description='ros2 is an extensible command-line tool for ROS 2.')
    commands = parser.add_subparsers(
        title='Commands', dest='_command',
        metavar='Call `ros2 <command> -h` for more detailed usage.')
    for command, (help_text, target) in COMMANDS.items():
        command_parser = commands.add_parser(command, help=help_text, description=help_text)
        command_parser.set_defaults(_main=None, _parser=command_parser)
        load = command_wanted in (None, command)
        if isinstance(target, str):
            if load:
                _add_verb(command_parser, target)
            continue
        verbs = command_parser.add_subparsers(
            title='Commands', dest='_verb',
            metavar=f'Call `ros2 {command} <command> -h` for more detailed usage.')
        for verb, (verb_target, verb_help) in target.items():
            verb_parser = verbs.add_parser(verb, help=verb_help, description=verb_help)
            if load:
                _add_verb(verb_parser, verb_target)
    return parser


def main(argv=None):
    argv = sys.argv[1:] if argv is None else list(argv)
    prepare()
    command = next((a for a in argv if not a.startswith('-')), None)
    parser = build_parser(command if command in COMMANDS else '')
    args = parser.parse_args(argv)
    if args._command is None:
        parser.print_help()
        return 0
    if args._main is None:  # a command given without its verb
        args._parser.print_help()
        return 0
    try:
        rc = args._main(args)
    except KeyboardInterrupt:
        rc = signal.SIGINT  # as ros2cli does: Ctrl-C is not worth a traceback
    except RuntimeError as e:
        rc = str(e)
    except BrokenPipeError:
        # The reader went away (`ros2 topic list | head`): stop quietly, as shell tools do.
        os.dup2(os.open(os.devnull, os.O_WRONLY), sys.stdout.fileno())
        return 1
    if isinstance(rc, str):
        print(rc, file=sys.stderr)
        return 1
    return rc or 0


if __name__ == '__main__':
    sys.exit(main())
