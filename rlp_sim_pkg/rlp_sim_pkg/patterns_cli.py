"""`ros2 run rlp_sim_pkg patterns --out DIR`: one PNG per pattern and a contact sheet."""
import argparse
import pathlib
import sys

import cv2

from . import patterns as P


def contact_sheet(items, path, size_px=200):
    """A 5-column grid of (title, texture) pairs with the 0.36 m circle drawn faintly."""
    import matplotlib
    matplotlib.use('Agg')
    import matplotlib.pyplot as plt
    cols = 5
    rows = (len(items) + cols - 1) // cols
    fig, axes = plt.subplots(rows, cols, figsize=(cols * 2.2, rows * 2.4), squeeze=False)
    for ax in axes.flat:
        ax.axis('off')
    for ax, (title, tex) in zip(axes.flat, items):
        ax.imshow(tex, cmap='gray', vmin=0, vmax=255)
        ax.add_patch(matplotlib.patches.Circle(
            ((size_px - 1) / 2, (size_px - 1) / 2), size_px * P.CIRCLE_DIAMETER / P.BOARD_SIZE / 2,
            fill=False, ls=':', lw=0.6, color='tab:blue'))
        ax.set_title(title, fontsize=8)
    fig.suptitle('RLP target patterns on the 0.5 m board (dotted: the 0.36 m circle)', fontsize=9)
    fig.tight_layout()
    fig.savefig(path, dpi=100)
    plt.close(fig)


def main(argv=None):
    ap = argparse.ArgumentParser(prog='patterns', description=__doc__)
    ap.add_argument('--out', required=True, help='output directory')
    ap.add_argument('--size', type=int, default=400, help='texture size in pixels (whole board)')
    ap.add_argument('--pattern', action='append', default=None,
                    help='pattern name, superformula:... spec or PNG path (repeatable; '
                         'default: all 20)')
    args = ap.parse_args(argv)
    out = pathlib.Path(args.out)
    out.mkdir(parents=True, exist_ok=True)
    try:
        pats = [P.resolve(s) for s in (args.pattern or list(P.PATTERNS))]
    except ValueError as e:
        print(f'patterns: {e}', file=sys.stderr)
        return 2
    items = []
    for i, pat in enumerate(pats):
        tex = pat.texture(args.size)
        stem = pat.name if pat.name in P.PATTERNS else f'user_{i:02d}'
        cv2.imwrite(str(out / f'{stem}.png'), tex)
        label = ('learned' if pat.learned else 'unlearned') if pat.name in P.PATTERNS else 'user'
        items.append((f'{stem} ({label})', pat.texture(200)))
    contact_sheet(items, out / 'contact_sheet.png')
    print(f'wrote {len(pats)} patterns and contact_sheet.png to {out}')
    return 0


if __name__ == '__main__':
    sys.exit(main())
