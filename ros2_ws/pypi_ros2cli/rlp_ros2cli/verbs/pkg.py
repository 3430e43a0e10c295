"""`ros2 pkg prefix|list|executables`."""
import os

from ament_index_python.packages import (
    PackageNotFoundError, get_package_prefix, get_package_share_directory,
    get_packages_with_prefixes)

from .executables import get_executable_paths

PACKAGE_NOT_FOUND = 'Package not found'


class Prefix:

    @staticmethod
    def add_arguments(parser):
        parser.add_argument('package_name', help='The package name')
        parser.add_argument('--share', action='store_true',
                            help='Show share directory for the package')

    @staticmethod
    def main(args):
        try:
            path = (get_package_share_directory(args.package_name, print_warning=False)
                    if args.share else get_package_prefix(args.package_name))
        except PackageNotFoundError:
            return PACKAGE_NOT_FOUND
        print(path)
        return 0


class List:

    @staticmethod
    def add_arguments(parser):
        pass

    @staticmethod
    def main(args):
        for name in sorted(get_packages_with_prefixes()):
            print(name)
        return 0


class Executables:

    @staticmethod
    def add_arguments(parser):
        parser.add_argument('package_name', nargs='?', help='The package name')
        parser.add_argument('--full-path', action='store_true',
                            help='Show the full path of each executable')

    @staticmethod
    def main(args):
        if args.package_name is not None:
            packages = [args.package_name]
        else:
            packages = sorted(get_packages_with_prefixes())
        lines = []
        for package in packages:
            try:
                paths = get_executable_paths(package)
            except PackageNotFoundError:
                return PACKAGE_NOT_FOUND
            for path in paths:
                lines.append(path if args.full_path
                             else f'{package} {os.path.basename(path)}')
        for line in sorted(lines):
            print(line)
        return 0
