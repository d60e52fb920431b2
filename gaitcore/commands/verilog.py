"""``gaitcore verilog --out DIR [CORE ...]``: Verilog and a JSON port map for each core."""

from __future__ import annotations

import sys
import traceback

from gaitcore.cosim.rtl.verilog import write_core
from gaitcore.files import ensure_out_dir
from gaitcore.hdl.registry import CORES, check_names, load_core, module_name


def configure(parser):
    parser.add_argument("--out", metavar="DIR", required=True,
                        help="output folder (created if missing)")
    parser.add_argument("cores", nargs="*", metavar="CORE",
                        help=f"cores to write (default: all of {', '.join(sorted(CORES))})")


def run(args) -> int:
    names = check_names(args.cores) if args.cores else sorted(CORES)
    out = ensure_out_dir(args.out, "--out")
    failed = []
    for name in names:
        try:
            v_path, j_path = write_core(load_core(name), module_name(name), out, name,
                                        core=name)
        except Exception as exc:  # one broken core must not stop the others
            failed.append(name)
            print(f"gaitcore verilog: core {name} failed: {type(exc).__name__}: {exc}",
                  file=sys.stderr)
            traceback.print_exc(limit=3, file=sys.stderr)
            continue
        print(f"{name}: wrote {v_path} and {j_path} (module {module_name(name)})")
    if failed:
        print(f"gaitcore verilog: {len(failed)} of {len(names)} cores failed: "
              f"{', '.join(failed)}", file=sys.stderr)
        return 1
    return 0
