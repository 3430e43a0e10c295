"""`ros2 launch PKG FILE [name:=value ...]` and `ros2 launch PATH [name:=value ...]`."""
import os

from ament_index_python.packages import PackageNotFoundError, get_package_share_directory


class MultipleLaunchFilesError(Exception):
    pass


def add_arguments(parser):
    parser.add_argument('-n', '--noninteractive', action='store_true',
                        help='Run the launch system non-interactively, with no terminal')
    parser.add_argument('-d', '--debug', action='store_true',
                        help='Put the launch system in debug mode, provides more verbose output.')
    group = parser.add_mutually_exclusive_group()
    group.add_argument('-p', '--print', '--print-description', action='store_true',
                       help='Print the launch description to the console without launching it.')
    group.add_argument('-s', '--show-args', '--show-arguments', action='store_true',
                       help='Show arguments that may be given to the launch file.')
    parser.add_argument('-a', '--show-all-subprocesses-output', action='store_true',
                        help='Show all launched subprocesses\' output by overriding their output'
                             ' configuration using the OVERRIDE_LAUNCH_PROCESS_OUTPUT envvar.')
    parser.add_argument('--launch-prefix', metavar='LAUNCH_PREFIX',
                        help='Prefix command, which should go before all executables.')
    parser.add_argument('package_name', help='Name of the ROS package which contains the '
                        'launch file, or the path of a launch file')
    parser.add_argument('launch_file_name', nargs='?',
                        help='Name of the launch file')
    parser.add_argument('launch_arguments', nargs='*',
                        help="Arguments to the launch file; '<name>:=<value>' (for duplicates, "
                             'last one wins)')
    parser.set_defaults(_launch_parser=parser)


def get_share_file_path_from_package(*, package_name, file_name):
    """Find `file_name` anywhere under the package's share directory, as ROS 2 does."""
    share = get_package_share_directory(package_name, print_warning=False)
    matches = [os.path.join(root, name)
               for root, _, files in os.walk(share) for name in files if name == file_name]
    if not matches:
        raise FileNotFoundError(
            "file '{}' was not found in the share directory of package '{}' which is at "
            "'{}'".format(file_name, package_name, share))
    if len(matches) > 1:
        raise MultipleLaunchFilesError(
            'Found multiple launch files with same name: {}'.format(matches))
    return matches[0]


def parse_launch_arguments(parser, arguments):
    parsed = []
    for argument in arguments:
        name, sep, value = argument.partition(':=')
        if not sep or not name:
            parser.error(
                f"malformed launch argument '{argument}', expected format '<name>:=<value>'")
        parsed.append((name, value))
    return parsed


def main(args):
    # Imported here so that `ros2 run`/`ros2 topic` do not pay for loading launch.
    from launch import LaunchDescription, LaunchService
    from launch.actions import IncludeLaunchDescription
    from launch.launch_description_sources import (
        InvalidPythonLaunchFileError, PythonLaunchDescriptionSource,
        get_launch_description_from_python_launch_file)

    arguments = list(args.launch_arguments)
    # One argument, or a first argument that is an existing file: `ros2 launch PATH [args]`.
    if args.launch_file_name is None or os.path.isfile(args.package_name) \
            or ':=' in args.launch_file_name:
        path = args.package_name
        if args.launch_file_name is not None:
            arguments.insert(0, args.launch_file_name)
        if not os.path.isfile(path):
            return f"launch file '{path}' does not exist"
    else:
        try:
            path = get_share_file_path_from_package(
                package_name=args.package_name, file_name=args.launch_file_name)
        except PackageNotFoundError as e:
            return f"Package '{args.package_name}' not found: {e}"
        except (FileNotFoundError, MultipleLaunchFilesError) as e:
            return str(e)
    launch_arguments = parse_launch_arguments(args._launch_parser, arguments)

    if args.show_args or args.print:
        try:
            description = get_launch_description_from_python_launch_file(path)
        except InvalidPythonLaunchFileError as e:
            return str(e)
        if args.show_args:
            print_arguments(description)
        else:
            print_description(description)
        return 0

    if args.show_all_subprocesses_output:
        os.environ['OVERRIDE_LAUNCH_PROCESS_OUTPUT'] = 'both'
    service = LaunchService(argv=arguments, noninteractive=args.noninteractive,
                            debug=args.debug)
    if args.launch_prefix:
        service.context.launch_configurations['launch-prefix'] = args.launch_prefix
    service.include_launch_description(LaunchDescription([
        IncludeLaunchDescription(PythonLaunchDescriptionSource(path),
                                 launch_arguments=launch_arguments)]))
    return service.run()


def print_arguments(description):
    arguments = description.get_launch_arguments()
    print("Arguments (pass arguments as '<name>:=<value>'):")
    if not arguments:
        print('\n  No arguments.')
    for argument in arguments:
        print(f"\n    '{argument.name}':")
        print(f'        {argument.description}')
        if argument.default_value is not None:
            default = ' + '.join(s.describe() for s in argument.default_value)
            print(f'        (default: {default})')


def print_description(description, indent=''):
    print(f'{indent}<launch.LaunchDescription object>')
    for entity in description.entities:
        _print_entity(entity, indent + '\u2500\u2500')


def _print_entity(entity, indent):
    describe = getattr(entity, 'describe', None)
    print(f'{indent}{describe() if describe else type(entity).__name__}')
    for sub in entity.describe_sub_entities():
        _print_entity(sub, '    ' + indent)
