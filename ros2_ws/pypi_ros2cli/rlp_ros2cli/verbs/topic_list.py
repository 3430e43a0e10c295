"""`ros2 topic list [-t] [-c] [-v] [--include-hidden-topics]`."""
from ..cli_node import CliNode, add_spin_time_argument, is_hidden_name


def add_arguments(parser):
    add_spin_time_argument(parser)
    parser.add_argument('-t', '--show-types', action='store_true',
                        help='Additionally show the topic type')
    parser.add_argument('-c', '--count-topics', action='store_true',
                        help='Only display the number of topics discovered')
    parser.add_argument('--include-hidden-topics', action='store_true',
                        help='Consider hidden topics as well')
    parser.add_argument('-v', '--verbose', action='store_true',
                        help='List full details about each topic')


def main(args):
    with CliNode(args) as node:
        topics = [(name, types) for name, types in sorted(node.get_topic_names_and_types())
                  if args.include_hidden_topics or not is_hidden_name(name)]
        if args.count_topics:
            print(len(topics))
        elif args.verbose:
            _print_verbose(node, topics)
        else:
            for name, types in topics:
                print(f"{name} [{', '.join(types)}]" if args.show_types else name)
    return 0


def _print_verbose(node, topics):
    for title, count in (('Published topics:', node.count_publishers),
                         ('Subscribed topics:', node.count_subscribers)):
        print(title)
        for name, types in topics:
            n = count(name)
            if n:
                kind = 'publisher' if count == node.count_publishers else 'subscriber'
                print(f" * {name} [{', '.join(types)}] {n} {kind}{'s' if n > 1 else ''}")
        print()
