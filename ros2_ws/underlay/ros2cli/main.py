"""Entry point of `ros2`: one argparse parser per command and verb, as ROS 2's ros2cli builds.

A verb's `main(args)` returns an exit code, or a string: the error message that ROS 2 prints
on stderr before exiting with 1. Argument errors exit with 2 (argparse's usage message).
"""
import argparse
import signal
import sys

from .verbs import (
    interface, launch, node, pkg, run, service,
    topic_echo, topic_hz, topic_info, topic_list, topic_pub)

# command -> (help, {verb: (module, help)}); a module with no verbs is the command itself.
COMMANDS = {
    'run': ('Run a package specific executable', run),
    'launch': ('Run a launch file', launch),
    'pkg': ('Various package related sub-commands', {
        'executables': (pkg.Executables, 'Output a list of package specific executables'),
        'list': (pkg.List, 'Output a list of available packages'),
        'prefix': (pkg.Prefix, 'Output the prefix path of a package'),
    }),
    'topic': ('Various topic related sub-commands', {
        'echo': (topic_echo, 'Output messages from a topic'),
        'hz': (topic_hz, 'Print the average publishing rate to screen'),
        'info': (topic_info, 'Print information about a topic'),
        'list': (topic_list, 'Output a list of available topics'),
        'pub': (topic_pub, 'Publish a message to a topic'),
    }),
    'node': ('Various node related sub-commands', {
        'list': (node, 'Output a list of available nodes'),
    }),
    'service': ('Various service related sub-commands', {
        'call': (service.Call, 'Call a service'),
        'list': (service.List, 'Output a list of available services'),
    }),
    'interface': ('Show information about ROS interfaces', {
        'show': (interface, 'Output the interface definition'),
    }),
}


def build_parser():
    parser = argparse.ArgumentParser(
        prog='ros2', description='ros2 is an extensible command-line tool for ROS 2.')
    commands = parser.add_subparsers(title='Commands', dest='_command', metavar='Call `ros2 <command> -h` for more detailed usage.')
    for command, (help_text, target) in COMMANDS.items():
        command_parser = commands.add_parser(command, help=help_text, description=help_text)
        if not isinstance(target, dict):
            target.add_arguments(command_parser)
            command_parser.set_defaults(_main=target.main)
            continue
        verbs = command_parser.add_subparsers(
            title='Commands', dest='_verb', metavar=f'Call `ros2 {command} <command> -h` for more detailed usage.')
        command_parser.set_defaults(_main=None, _parser=command_parser)
        for verb, (module, verb_help) in target.items():
            verb_parser = verbs.add_parser(verb, help=verb_help, description=verb_help)
            module.add_arguments(verb_parser)
            verb_parser.set_defaults(_main=module.main, _parser=verb_parser)
    return parser


def main(argv=None):
    parser = build_parser()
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
        rc = signal.SIGINT  # as ros2cli does: Ctrl-C is not an error worth a traceback
    except RuntimeError as e:
        rc = str(e)
    if isinstance(rc, str):
        print(rc, file=sys.stderr)
        return 1
    return rc or 0


if __name__ == '__main__':
    sys.exit(main())
