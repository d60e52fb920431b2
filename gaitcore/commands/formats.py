"""``gaitcore formats``: the table of every fixed-point format in the project."""

from __future__ import annotations

import importlib
import pkgutil

import gaitcore.golden as pkg
from gaitcore.files import atomic_write_text
from gaitcore.golden.fixedpoint import registered_formats


def load_all_formats():
    """Import every golden module, subpackages' included, so that each registers its
    formats; return them by name."""
    for info in pkgutil.walk_packages(pkg.__path__, prefix=f"{pkg.__name__}."):
        importlib.import_module(info.name)
    return registered_formats()


def markdown_table() -> str:
    rows = ["| name | Q | width | signed | LSB | min | max | unit | meaning |",
            "|---|---|---|---|---|---|---|---|---|"]
    for name, f in sorted(load_all_formats().items()):
        meaning = f.meaning.replace("|", "\\|")
        rows.append(f"| `{name}` | {f.describe()} | {f.width} | {'yes' if f.signed else 'no'} "
                    f"| 2^{-f.frac_bits} = {f.lsb:.6g} | {f.min_value:.10g} | {f.max_value:.10g} "
                    f"| {f.unit} | {meaning} |")
    return "\n".join(rows) + "\n"


BEGIN, END = "<!-- formats-table:begin -->", "<!-- formats-table:end -->"


def table_in_doc(text: str) -> str:
    """The table between the markers of docs/fixed-point.md."""
    if BEGIN not in text or END not in text:
        raise ValueError(f"the page has no {BEGIN} ... {END} markers")
    return text.split(BEGIN, 1)[1].split(END, 1)[0].strip("\n") + "\n"


def configure(parser):
    parser.add_argument("--markdown", metavar="FILE",
                        help="write the table as Markdown to FILE instead of printing it")
    parser.add_argument("--update-doc", metavar="PAGE",
                        help="replace the table between the formats-table markers of PAGE "
                             "(docs/fixed-point.md)")


def run(args) -> int:
    table = markdown_table()
    if args.update_doc:
        try:
            with open(args.update_doc, encoding="utf-8") as f:
                text = f.read()
        except OSError as exc:
            raise ValueError(f"--update-doc {args.update_doc}: {exc.strerror}") from None
        table_in_doc(text)
        head, rest = text.split(BEGIN, 1)
        tail = rest.split(END, 1)[1]
        atomic_write_text(args.update_doc, f"{head}{BEGIN}\n{table}{END}{tail}")
    elif args.markdown:
        atomic_write_text(args.markdown, table)
    else:
        print(table, end="")
    return 0
