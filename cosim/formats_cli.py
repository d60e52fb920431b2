"""``gaitcore formats``: the table of every fixed-point format in the project."""

from __future__ import annotations

import importlib
import pkgutil

from gaitcore.files import atomic_write_text
from gaitcore.golden.fixedpoint import registered_formats


def load_all_formats():
    """Import every golden module so that each registers its formats; return them by name."""
    import gaitcore.golden as pkg
    for info in pkgutil.iter_modules(pkg.__path__):
        importlib.import_module(f"{pkg.__name__}.{info.name}")
    return registered_formats()


def markdown_table() -> str:
    rows = ["| name | Q | width | signed | LSB | min | max | unit | meaning |",
            "|---|---|---|---|---|---|---|---|---|"]
    for name, f in sorted(load_all_formats().items()):
        rows.append(f"| `{name}` | {f.describe()} | {f.width} | {'yes' if f.signed else 'no'} "
                    f"| 2^-{f.frac_bits} = {f.lsb:.6g} | {f.min_value:.6g} | {f.max_value:.6g} "
                    f"| {f.unit} | {f.meaning} |")
    return "\n".join(rows) + "\n"


def configure(parser):
    parser.add_argument("--markdown", metavar="FILE",
                        help="write the table as Markdown to FILE instead of printing it")


def run(args) -> int:
    table = markdown_table()
    if args.markdown:
        atomic_write_text(args.markdown, table)
    else:
        print(table, end="")
    return 0
