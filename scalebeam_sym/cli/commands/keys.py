"""scalebeam keys [TABLE] [--json]: every scene key with its unit, default, valid range and
meaning (one call of :func:`scalebeam_sym.scene.keys_doc.key_rows`)."""
from __future__ import annotations

import json

#: the one-line help of the command (read without building its options)
HELP = "every scene key (or one table's) with unit, default, valid range and meaning"


def add_parser(sub, name):
    p = sub.add_parser(name, help=HELP)
    p.add_argument("table", nargs="?", default=None,
                   help="only this table's keys (beam, scales, fluid, load, output; "
                        "'' for the top level)")
    p.add_argument("--json", action="store_true", help="a JSON list of objects on stdout")
    return p


def run(args) -> int:
    from ...scene.keys_doc import key_rows, keys_text

    if args.json:
        print(json.dumps(key_rows(args.table)))
    else:
        print(keys_text(args.table))
    return 0
