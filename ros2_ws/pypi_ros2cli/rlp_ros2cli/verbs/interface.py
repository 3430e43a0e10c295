"""`ros2 interface show TYPE`: the .msg/.srv text, nested types expanded with tabs as in ROS 2."""
import os

from ament_index_python.packages import PackageNotFoundError, get_package_share_directory

PRIMITIVES = {
    'bool', 'byte', 'char', 'float32', 'float64', 'int8', 'uint8', 'int16', 'uint16',
    'int32', 'uint32', 'int64', 'uint64', 'string', 'wstring'}


def add_arguments(parser):
    parser.add_argument('type', help="Show an interface definition (e.g. 'std_msgs/msg/String')")
    parser.add_argument('--all-comments', action='store_true',
                        help='Show all comments, including for nested interface definitions')
    parser.add_argument('--no-comments', action='store_true',
                        help='Show no comments or whitespace')


def _read(package, kind, name):
    """The definition as installed: <share>/<package>/<kind>/<name>.<kind>."""
    try:
        path = os.path.join(get_package_share_directory(package), kind, f'{name}.{kind}')
        with open(path, encoding='utf-8') as f:
            return f.read()
    except (PackageNotFoundError, OSError, ValueError):
        return None


def _field_type(line):
    """The type of a field line without array bounds; None for comments and constants."""
    words = line.split('#', 1)[0].split()
    if len(words) < 2 or '=' in words[1] or (len(words) > 2 and words[2].startswith('=')):
        return None
    return words[0].split('[')[0].split('<=')[0]


def _expand(text, package, depth, comments):
    """`comments`: 'top' (ROS 2's default), 'all' or 'none'."""
    show_comments = comments == 'all' or (comments == 'top' and depth == 0)
    lines = []
    for line in text.splitlines():
        stripped = line.strip()
        if stripped == '---':
            lines.append('---')
            continue
        if not stripped.split('#', 1)[0].strip():  # blank or comment-only
            if show_comments:
                lines.append('\t' * depth + line)
            continue
        lines.append('\t' * depth + (line if show_comments else line.split('#', 1)[0].rstrip()))
        field_type = _field_type(stripped)
        if field_type is None or field_type in PRIMITIVES:
            continue
        pkg, _, name = field_type.rpartition('/')
        pkg = pkg or package
        nested = _read(pkg, 'msg', name)
        if nested is not None:
            lines.extend(_expand(nested, pkg, depth + 1, comments))
    return lines


def main(args):
    parts = args.type.split('/')
    if len(parts) != 3 or parts[1] not in ('msg', 'srv'):
        return f"Invalid name '{args.type}'. Expected three parts separated by '/'"
    package, kind, name = parts
    text = _read(package, kind, name)
    if text is None:
        return f"Unknown interface '{args.type}'"
    comments = 'all' if args.all_comments else 'none' if args.no_comments else 'top'
    print('\n'.join(_expand(text, package, 0, comments)))
    return 0
