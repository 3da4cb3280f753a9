"""``python -m slipguard.codegen``: regenerate the committed filters in generated/."""
from __future__ import annotations

import argparse
from pathlib import Path

from ..config import GENERATED_DIR, VEHICLES_DIR
from .generate import generate_file


def main(argv: list[str] | None = None) -> None:
    parser = argparse.ArgumentParser(prog="python -m slipguard.codegen", description=__doc__)
    parser.add_argument("vehicles", nargs="*", type=Path,
                        help="vehicle files (default: every vehicles/*.toml)")
    parser.add_argument("--out", type=Path, default=GENERATED_DIR, help="output folder")
    args = parser.parse_args(argv)
    for path in args.vehicles or sorted(VEHICLES_DIR.glob("*.toml")):
        for files in generate_file(path, args.out):
            print(f"codegen: {path.name} -> {files.source.name}, {files.header.name}")


if __name__ == "__main__":
    main()
