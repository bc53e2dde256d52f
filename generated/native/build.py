"""Compile the generated C into the shared libraries the native bindings load.

Usage: ``python -m generated.native.build [--build-dir DIR]`` (run by ``make install`` and
``make codegen``). The flags are the strict ones the generated C must pass (STYLE.md 7).
"""

from __future__ import annotations

import argparse
import json
import subprocess
from pathlib import Path

from generated.native._loader import GENERATED_DIRECTORY, build_directory

__all__ = ["STRICT_FLAGS", "build_all", "build_library", "build_program"]

STRICT_FLAGS = ("-std=c99", "-pedantic", "-Wall", "-Wextra", "-Werror")
OPTIMISATION_FLAGS = ("-O2", "-fPIC")


def build_library(system: str, source_directory: Path, output_directory: Path,
                  compiler: str = "cc") -> Path:
    """Compile ``<system>.c`` and ``<system>_api.c`` into ``lib<system>.so``.

    Args:
        system: System name.
        source_directory: Folder holding the generated C.
        output_directory: Folder for the library (created).
        compiler: C compiler command.

    Returns:
        The library's path.
    """
    output_directory.mkdir(parents=True, exist_ok=True)
    target = output_directory / f"lib{system}.so"
    sources = [source_directory / f"{system}.c", source_directory / f"{system}_api.c"]
    command = [compiler, *STRICT_FLAGS, *OPTIMISATION_FLAGS, "-shared",
               *map(str, sources), "-o", str(target), "-lm"]
    subprocess.run(command, check=True)
    return target


EMBEDDED_DIRECTORY = GENERATED_DIRECTORY.parent / "runtime" / "embedded"


def build_program(source: Path, systems: list[str], output_directory: Path,
                  compiler: str = "cc") -> Path:
    """Compile a stand-alone C program against the generated C of ``systems``."""
    output_directory.mkdir(parents=True, exist_ok=True)
    target = output_directory / source.stem
    sources = [str(GENERATED_DIRECTORY / "c" / f"{system}{suffix}.c")
               for system in systems for suffix in ("", "_api")]
    command = [compiler, *STRICT_FLAGS, OPTIMISATION_FLAGS[0], f"-I{GENERATED_DIRECTORY / 'c'}",
               str(source), *sources, "-o", str(target), "-lm"]
    subprocess.run(command, check=True)
    return target


def build_all(output_directory: Path | None = None) -> list[Path]:
    """Build every system listed in the manifest, and the embedded example programs."""
    manifest = json.loads((GENERATED_DIRECTORY / "MANIFEST.json").read_text())
    folder = output_directory or build_directory()
    built = [build_library(system, GENERATED_DIRECTORY / "c", folder)
             for system in sorted(manifest["systems"])]
    for source in sorted(EMBEDDED_DIRECTORY.glob("pantograph_*.c")):
        built.append(build_program(source, ["pantograph"], folder))
    return built


def main() -> None:
    """Command-line entry point."""
    parser = argparse.ArgumentParser(description=__doc__)
    parser.add_argument("--build-dir", type=Path, default=None)
    arguments = parser.parse_args()
    for path in build_all(arguments.build_dir):
        print(f"built {path}")


if __name__ == "__main__":
    main()
