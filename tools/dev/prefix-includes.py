#!/usr/bin/env python3
"""Rewrites the project's quoted #includes to the prefixed form, e.g. "util/parse.hpp" -> "cocarry/util/parse.hpp".

The prefixed tree is the one the build makes in <build>/include/cocarry (cmake/CocarryIncludes.cmake):
    common/<lib>/X       -> cocarry/<lib>/X
    sim/src/X            -> cocarry/sim/X
    processes/<name>/X   -> cocarry/processes/<name>/X
    tools/<name>/X       -> cocarry/tools/<name>/X
The project's CMakeLists lose their own include roots for the INTERFACE target cocarry_include.
Each include is resolved to the file it names today (next to the including file, then from the include roots the
build used before the prefix), so the rewrite is exact and idempotent. Headers of the tests (tests/**, fuzz/**) keep
their local names: they are test support, not part of the project's include tree.

    tools/dev/prefix-includes.py [--check]     # --check: list what would change, exit 1 if anything would
"""
import pathlib
import re
import sys

ROOT = pathlib.Path(__file__).resolve().parents[2]
SOURCE_DIRS = ["common", "sim", "processes", "tools", "tests", "fuzz", "bench"]
# Roots the unprefixed includes were found from (target_include_directories before the prefix).
LEGACY_ROOTS = ([ROOT / "common", ROOT, ROOT / "tools", ROOT / "processes"]
                + sorted(p for p in (ROOT / "tests").iterdir() if p.is_dir()) + [ROOT / "fuzz"]
                + sorted(p for d in ("processes", "tools") for p in (ROOT / d).iterdir() if p.is_dir()))
INCLUDE = re.compile(r'^(\s*#\s*include\s+)"([^"]+)"', re.M)
# A project target's own include root, replaced by the one include tree (cmake/CocarryIncludes.cmake).
OLD_ROOT = re.compile(r"target_include_directories\((\S+) (PUBLIC|PRIVATE) "
                      r"\$\{(?:CMAKE_SOURCE_DIR\}(?:/common|/tools|/processes)?|CMAKE_CURRENT_SOURCE_DIR\})\)")
PROJECT_CMAKE_DIRS = ["common", "sim", "processes", "tools"]


def rewrite_cmake(path: pathlib.Path, text: str) -> str:
    in_project = path.relative_to(ROOT).parts[0] in PROJECT_CMAKE_DIRS

    def repl(m):
        if not in_project and "CMAKE_SOURCE_DIR}/common" not in m.group(0):
            return m.group(0)  # a test folder's own support headers
        return f"target_link_libraries({m.group(1)} {m.group(2)} cocarry_include)"

    return OLD_ROOT.sub(repl, text)


def prefixed(target: pathlib.Path):
    rel = target.relative_to(ROOT).parts
    if rel[0] == "common" and len(rel) >= 3:
        return "cocarry/" + "/".join(rel[1:])
    if rel[:2] == ("sim", "src"):
        return "cocarry/sim/" + "/".join(rel[2:])
    if rel[0] in ("processes", "tools") and len(rel) >= 3:
        return "cocarry/" + "/".join(rel)
    return None  # tests/, fuzz/, bench/: local support headers


def resolve(including: pathlib.Path, name: str):
    if name.startswith("cocarry/"):
        return None  # already prefixed (or an LCM type header)
    for base in [including.parent] + LEGACY_ROOTS:
        cand = (base / name).resolve()
        if cand.is_file() and ROOT in cand.parents:
            return cand
    return None


def main():
    check = "--check" in sys.argv[1:]
    changed = []
    for d in SOURCE_DIRS:
        for path in sorted((ROOT / d).rglob("*")):
            if path.name == "CMakeLists.txt":
                text = path.read_text()
                out = rewrite_cmake(path, text)
                if out != text:
                    changed.append(path.relative_to(ROOT))
                    if not check:
                        path.write_text(out)
                continue
            if path.suffix not in (".hpp", ".cpp", ".h", ".cc"):
                continue
            text = path.read_text()

            def repl(m):
                target = resolve(path, m.group(2))
                new = prefixed(target) if target else None
                return f'{m.group(1)}"{new}"' if new else m.group(0)

            out = INCLUDE.sub(repl, text)
            if out != text:
                changed.append(path.relative_to(ROOT))
                if not check:
                    path.write_text(out)
    for c in changed:
        print(("would rewrite " if check else "rewrote ") + str(c))
    return 1 if (check and changed) else 0


if __name__ == "__main__":
    sys.exit(main())
