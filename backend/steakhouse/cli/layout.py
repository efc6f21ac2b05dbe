"""`steakhouse layout check FILE…`, `layout list`, `layout generate` and `layout import FILE.layout`.

`check` validates layout TOML files and Overcooked-AI `.layout` files (a folder stands for the
layout files inside it). Every problem goes to stderr on its own line, naming the file and, where
it has one, the grid row and column; each valid file gets an `ok` line on stdout. Exit 0 when every
file is valid, 1 otherwise (as `study check`). Two files declaring the same layout name are a
problem too, since layouts/ is looked up by name.
"""

from __future__ import annotations

import argparse
import json
import sys
from pathlib import Path

from steakhouse.domain.layout import LAYOUT_SUFFIXES, Layout, LayoutError, LayoutProblem


def register(subparsers: argparse._SubParsersAction) -> None:
    parser = subparsers.add_parser(
        "layout",
        help="layout files: check, list, generate, import",
        description="Kitchen layouts: validate, list a folder, generate kitchens, import Overcooked-AI files.",
    )
    sub = parser.add_subparsers(dest="layout_command", metavar="ACTION", required=True)
    check = sub.add_parser(
        "check",
        help="validate layout files (.toml or Overcooked-AI .layout)",
        description=(
            "Validate layout TOML files and Overcooked-AI .layout files (a folder stands for the layout "
            "files in it): each problem on stderr with file, row and column; exit 1 if any."
        ),
    )
    check.add_argument("files", nargs="+", type=Path, metavar="FILE", help="layout files or folders of them")
    check.set_defaults(func=run_check)
    listing = sub.add_parser(
        "list",
        help="list the layouts of a folder (default: the repository's layouts/)",
        description="List the layouts of a folder, TOML and Overcooked-AI .layout files alike: name, family, size.",
    )
    listing.add_argument(
        "--layouts-dir",
        type=Path,
        default=None,
        metavar="DIR",
        help="a folder of your own layouts, listed with the shipped ones",
    )
    listing.add_argument("--json", action="store_true", help="print the layouts as JSON")
    listing.set_defaults(func=run_list)
    gen = sub.add_parser(
        "generate",
        help="random valid kitchens (by seed) that no planner was tuned on",
        description=(
            "Writes generated kitchens as layout TOML files (or prints one). A generated kitchen is "
            "also known by its name, generated_<seed>, wherever a layout name is asked for."
        ),
    )
    gen.add_argument("--seed", type=int, default=0, help="seed of the first kitchen (default 0)")
    gen.add_argument("--count", type=int, default=1, help="how many kitchens, seeds seed..seed+count-1")
    gen.add_argument("--out", type=Path, default=None, metavar="DIR", help="write DIR/generated_<seed>.toml files")
    gen.set_defaults(func=run_generate)
    imp = sub.add_parser(
        "import",
        help="convert an Overcooked-AI .layout file to layout TOML",
        description=(
            "Convert an Overcooked-AI .layout file (read as a dict literal, never run) to a Steakhouse "
            "layout TOML, saying on stderr what it kept, mapped or ignored. A soup kitchen (pots, no "
            "meat, sink or board) is refused unless --map-soup (see docs/layouts.md)."
        ),
    )
    imp.add_argument("file", type=Path, metavar="FILE.layout", help="the Overcooked-AI layout file")
    imp.add_argument(
        "--out", type=Path, default=None, metavar="DIR", help="write DIR/<name>.toml (default: print the TOML)"
    )
    imp.add_argument(
        "--map-soup",
        action="store_true",
        help="map a soup kitchen: pot -> grill, tomato/last onion dispenser -> meat, counters -> board, sink",
    )
    imp.add_argument("--force", action="store_true", help="overwrite an existing DIR/<name>.toml")
    imp.set_defaults(func=run_import)


def expand(paths: list[Path]) -> list[Path]:
    """Files as given; a folder becomes its layout files, sorted."""
    out: list[Path] = []
    for path in paths:
        if path.is_dir():
            out.extend(sorted(p for p in path.iterdir() if p.suffix in LAYOUT_SUFFIXES))
        else:
            out.append(path)
    return out


def check_files(paths: list[Path]) -> tuple[list[tuple[Path, Layout]], list[LayoutProblem]]:
    """Load every file; collect all problems instead of stopping at the first bad file."""
    from steakhouse.domain.layout import load_layout

    layouts: list[tuple[Path, Layout]] = []
    problems: list[LayoutProblem] = []
    first_file: dict[str, Path] = {}
    for path in paths:
        if path.suffix not in LAYOUT_SUFFIXES:
            problems.append(LayoutProblem(str(path), "not a layout file (expected .toml or .layout)"))
            continue
        try:
            layout = load_layout(path)
        except LayoutError as exc:
            problems.extend(exc.problems)
            continue
        if layout.name in first_file:
            problems.append(
                LayoutProblem(str(path), f"duplicate layout name {layout.name!r} (also in {first_file[layout.name]})")
            )
            continue
        first_file[layout.name] = path
        layouts.append((path, layout))
    return layouts, problems


def run_check(args: argparse.Namespace) -> int:
    paths = expand(args.files)
    if not paths:
        print("no layout files found", file=sys.stderr)
        return 1
    layouts, problems = check_files(paths)
    for problem in problems:
        print(problem, file=sys.stderr)
    for path, layout in layouts:
        print(
            f"{path}: ok: layout {layout.name!r} ({layout.family}), {layout.width}x{layout.height}, "
            f"{layout.orders} orders"
        )
    return 1 if problems else 0


def run_list(args: argparse.Namespace) -> int:
    from steakhouse.domain.layout import available_layouts

    try:
        layouts = available_layouts(args.layouts_dir)
    except LayoutError as exc:
        for problem in exc.problems:
            print(problem, file=sys.stderr)
        return 1
    if args.json:
        print(json.dumps([lay.to_dict() for lay in layouts.values()], indent=2))
        return 0
    for lay in layouts.values():
        mark = "sim" if lay.sim_set else ""
        print(f"{lay.name:<14} {lay.family:<10} {lay.width:>2}x{lay.height:<2} {mark:<3} {lay.description}")
    return 0


def run_generate(args: argparse.Namespace) -> int:
    from steakhouse.domain.layout import generate_layout, layout_toml

    if args.seed < 0 or args.count < 1:
        print("steakhouse layout generate: error: --seed must be >= 0 and --count >= 1", file=sys.stderr)
        return 2
    if args.out is None and args.count > 1:
        print("steakhouse layout generate: error: --count > 1 needs --out DIR", file=sys.stderr)
        return 2
    for seed in range(args.seed, args.seed + args.count):
        layout = generate_layout(seed)
        text = layout_toml(layout)
        if args.out is None:
            print(text, end="")
            continue
        args.out.mkdir(parents=True, exist_ok=True)
        path = args.out / f"{layout.name}.toml"
        path.write_text(text, encoding="utf-8")
        print(f"{path}: {layout.width}x{layout.height}, grills {len(layout.positions('P'))}")
    return 0


def run_import(args: argparse.Namespace) -> int:
    from steakhouse.domain.layout import layout_toml
    from steakhouse.domain.layout_import import describe, import_layout

    try:
        imported = import_layout(args.file, map_soup=args.map_soup)
    except LayoutError as exc:
        for problem in exc.problems:
            print(problem, file=sys.stderr)
        return 1
    for line in describe(imported):
        print(f"{args.file}: {line}", file=sys.stderr)
    text = layout_toml(imported.layout)
    if args.out is None:
        sys.stdout.write(text)
        return 0
    target = args.out / f"{imported.layout.name}.toml"
    if target.exists() and not args.force:
        print(f"{target}: exists (--force overwrites)", file=sys.stderr)
        return 1
    args.out.mkdir(parents=True, exist_ok=True)
    target.write_text(text, encoding="utf-8")
    print(target)
    return 0
