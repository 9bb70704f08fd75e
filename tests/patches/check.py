#!/usr/bin/env python3
"""The patched crates under patches/ are their published crates plus patches/<crate>.diff.

For each crate listed in patches/published.toml this check:

1. takes the published .crate from cargo's download cache, or has cargo download it (a
   scratch project outside the repository depending on `<crate> = "=<version>"`, no
   [patch], `cargo fetch`), and fails unless its SHA-256 is the pinned one;
2. unpacks the vendored files (`vendored`, less `left_out`) and applies the vendoring rules
   (`normalise_manifest`, `hide_registry_host`), which GUPPY_PATCH.md describes;
3. applies patches/<crate>.diff to them with `git apply` and fails unless the result is
   byte for byte the files of patches/<crate>/, the crate's own files (`ours`) aside: same
   file set, same contents, same executable bits;
4. fails unless the diff is exactly what step 5 would write (so a hunk edited by hand, even
   one that still applies, is caught).

With --write, step 5: the diff is written afresh from patches/<crate>/ (after a change to a
patched crate's source), then checked as above.

After the first run everything comes from cargo's cache; the network is used only when the
.crate is not there. Python 3.11 standard library, git and cargo.
"""

from __future__ import annotations

import argparse
import hashlib
import io
import os
import re
import shutil
import subprocess
import sys
import tarfile
import tempfile
import tomllib
from dataclasses import dataclass
from pathlib import Path

REPO = Path(__file__).resolve().parents[2]
PATCHES = REPO / "patches"
PINS = PATCHES / "published.toml"

# git with no user or system configuration, so that the diff written does not depend on the
# machine (diff.noprefix, diff.algorithm, diff.context, ...).
GIT_ENV = {
    **os.environ,
    "GIT_CONFIG_GLOBAL": os.devnull,
    "GIT_CONFIG_NOSYSTEM": "1",
    "LC_ALL": "C",
}
DIFF_OPTIONS = [
    "--no-index",
    "--no-color",
    "--no-ext-diff",
    "--no-textconv",
    "--no-renames",
    "--no-prefix",
    "--diff-algorithm=myers",
    "--unified=3",
]

# Text files are these; anything else vendored is compared byte for byte but never rewritten.
TEXT_SUFFIXES = (".rs", ".toml", ".md", ".txt")

# A link to a crate's page on the registry, e.g. in a doc comment: its host is written
# `<registry>` (the repository names no registry host).
REGISTRY_LINK = re.compile(r"https://[^/\s()<>\]]+/crates/")
REGISTRY_PLACEHOLDER = "https://<registry>/crates/"


class CheckError(Exception):
    """A check failed; the message says which and why."""


@dataclass(frozen=True)
class Crate:
    name: str
    version: str
    sha256: str
    vendored: tuple[str, ...]
    left_out: tuple[str, ...]
    ours: tuple[str, ...]

    @property
    def tree(self) -> Path:
        return PATCHES / self.name

    @property
    def diff(self) -> Path:
        return PATCHES / f"{self.name}.diff"

    @property
    def published_dir(self) -> str:
        return f"{self.name}-{self.version}"

    def is_vendored(self, path: str) -> bool:
        def under(prefixes: tuple[str, ...]) -> bool:
            return any(
                path == p or (p.endswith("/") and path.startswith(p)) for p in prefixes
            )

        return under(self.vendored) and not under(self.left_out)


def load_pins() -> list[Crate]:
    try:
        table = tomllib.loads(PINS.read_text())
    except (OSError, tomllib.TOMLDecodeError) as e:
        raise CheckError(f"cannot read {PINS.relative_to(REPO)}: {e}") from e
    crates = []
    for name, entry in table.get("crate", {}).items():
        try:
            crates.append(
                Crate(
                    name=name,
                    version=entry["version"],
                    sha256=entry["sha256"].lower(),
                    vendored=tuple(entry["vendored"]),
                    left_out=tuple(entry.get("left_out", [])),
                    ours=tuple(entry.get("ours", [])),
                )
            )
        except KeyError as e:
            raise CheckError(f"{PINS.relative_to(REPO)}: [crate.{name}] lacks {e}") from e
    if not crates:
        raise CheckError(f"{PINS.relative_to(REPO)} lists no [crate.<name>]")
    return crates


# -- 1. The published .crate -----------------------------------------------------------


def cargo_home() -> Path:
    return Path(os.environ.get("CARGO_HOME", Path.home() / ".cargo"))


def cached_crate_files(crate: Crate) -> list[Path]:
    cache = cargo_home() / "registry" / "cache"
    return sorted(cache.glob(f"*/{crate.name}-{crate.version}.crate"))


def host_triple() -> str:
    out = subprocess.run(["rustc", "-vV"], capture_output=True, text=True, check=True).stdout
    for line in out.splitlines():
        if line.startswith("host: "):
            return line.removeprefix("host: ")
    raise CheckError("`rustc -vV` printed no host triple")


def cargo_download(crate: Crate) -> None:
    """Has cargo download the crate into its cache, through a scratch project."""
    print(f"   {crate.name} {crate.version} is not in cargo's cache: `cargo fetch`")
    with tempfile.TemporaryDirectory(prefix=f"guppy-fetch-{crate.name}-") as scratch:
        root = Path(scratch)
        (root / "src").mkdir()
        (root / "src" / "lib.rs").write_text("")
        (root / "Cargo.toml").write_text(
            "[package]\n"
            'name = "guppy-fetch-published"\n'
            'version = "0.0.0"\n'
            'edition = "2021"\n'
            "\n"
            "[dependencies]\n"
            f'{crate.name} = {{ version = "={crate.version}", default-features = false }}\n'
            "\n"
            "[workspace]\n"
        )
        # The repository's lock file, so that the rest of the tree resolves to versions cargo
        # most likely has already (the patched crates' entries are resolved afresh: no
        # [patch] here).
        shutil.copy(REPO / "Cargo.lock", root / "Cargo.lock")
        result = subprocess.run(
            ["cargo", "fetch", "--target", host_triple()],
            cwd=root,
            capture_output=True,
            text=True,
        )
        if result.returncode != 0:
            raise CheckError(
                f"`cargo fetch` of {crate.name} {crate.version} failed "
                f"(offline and not cached?):\n{result.stderr.strip()}"
            )


def published_crate(crate: Crate) -> bytes:
    found = cached_crate_files(crate)
    if not found:
        cargo_download(crate)
        found = cached_crate_files(crate)
        if not found:
            raise CheckError(
                f"cargo fetched {crate.name} {crate.version} but no "
                f"{crate.name}-{crate.version}.crate is under {cargo_home()}/registry/cache"
            )
    for path in found:
        data = path.read_bytes()
        digest = hashlib.sha256(data).hexdigest()
        if digest != crate.sha256:
            raise CheckError(
                f"{path} has SHA-256 {digest}, but {PINS.relative_to(REPO)} pins "
                f"{crate.sha256} for {crate.name} {crate.version}: the published crate is "
                "not the one the patch was made against (or the cache is damaged)"
            )
    return found[0].read_bytes()


# -- 2. The vendored files of the published crate ----------------------------------------


@dataclass
class File:
    data: bytes
    executable: bool


def unpack(crate: Crate, archive: bytes) -> dict[str, File]:
    files: dict[str, File] = {}
    prefix = crate.published_dir + "/"
    with tarfile.open(fileobj=io.BytesIO(archive), mode="r:gz") as tar:
        for member in tar.getmembers():
            if not member.name.startswith(prefix):
                raise CheckError(f"unexpected path {member.name!r} in the .crate")
            path = member.name.removeprefix(prefix)
            if member.isdir() or not crate.is_vendored(path):
                continue
            if not member.isfile() or ".." in Path(path).parts:
                raise CheckError(f"{member.name!r} in the .crate is not a plain file")
            extracted = tar.extractfile(member)
            assert extracted is not None
            files[path] = File(extracted.read(), bool(member.mode & 0o111))
    for wanted in crate.vendored:
        if not any(crate.is_vendored(p) and (p == wanted or p.startswith(wanted)) for p in files):
            raise CheckError(f"the published crate has no {wanted} to vendor")
    return files


def normalise_manifest(crate: Crate, text: str) -> str:
    """The published Cargo.toml as vendored.

    - cargo's generated header (the comment block before `[package]`) is dropped: it names
      the registry's host;
    - a `readme` key whose file is not vendored is dropped;
    - `[[bin]]`, `[[example]]`, `[[test]]` and `[[bench]]` targets whose `path` is not
      vendored are dropped, with the blank line after each.
    """
    lines = text.splitlines(keepends=True)
    while lines and lines[0].startswith("#"):
        lines.pop(0)
    while lines and not lines[0].strip():
        lines.pop(0)

    # Split into tables: each starts at a `[` line and runs to the next one.
    tables: list[list[str]] = []
    for line in lines:
        if line.startswith("[") or not tables:
            tables.append([])
        tables[-1].append(line)

    kept: list[str] = []
    target_header = re.compile(r"^\[\[(bin|example|test|bench)\]\]\s*$")
    path_key = re.compile(r'^path\s*=\s*"([^"]*)"\s*$')
    readme_key = re.compile(r'^readme\s*=\s*"([^"]*)"\s*$')
    for table in tables:
        if target_header.match(table[0]):
            paths = [m.group(1) for line in table if (m := path_key.match(line))]
            if len(paths) != 1:
                raise CheckError(f"Cargo.toml: a target without one `path`: {table[0].strip()}")
            if not crate.is_vendored(paths[0]):
                continue
        for line in table:
            m = readme_key.match(line)
            if m and not crate.is_vendored(m.group(1)):
                continue
            kept.append(line)
    return "".join(kept)


def hide_registry_host(text: str) -> str:
    return REGISTRY_LINK.sub(REGISTRY_PLACEHOLDER, text)


def vendored_published(crate: Crate, archive: bytes) -> dict[str, File]:
    files = unpack(crate, archive)
    for path, file in files.items():
        if not path.endswith(TEXT_SUFFIXES):
            continue
        try:
            text = file.data.decode("utf-8")
        except UnicodeDecodeError as e:
            raise CheckError(f"published {path} is not UTF-8: {e}") from e
        if path == "Cargo.toml":
            text = normalise_manifest(crate, text)
        file.data = hide_registry_host(text).encode("utf-8")
    return files


# -- 3. The tree in use -----------------------------------------------------------------


def tree_paths(crate: Crate) -> list[Path]:
    """The files of patches/<crate>/ as the repository sees them: tracked or not yet added,
    less what .gitignore ignores (a build directory); every file outside a git checkout."""
    result = subprocess.run(
        ["git", "ls-files", "-z", "--cached", "--others", "--exclude-standard", "--", "."],
        cwd=crate.tree,
        env=GIT_ENV,
        capture_output=True,
    )
    if result.returncode != 0:
        return sorted(p for p in crate.tree.rglob("*") if not p.is_dir())
    names = {name for name in result.stdout.decode("utf-8").split("\0") if name}
    # A tracked file deleted from the work tree is missing, which the comparison reports.
    return sorted(crate.tree / name for name in names if (crate.tree / name).exists())


def tree_files(crate: Crate) -> dict[str, File]:
    if not crate.tree.is_dir():
        raise CheckError(f"{crate.tree.relative_to(REPO)} does not exist")
    files: dict[str, File] = {}
    for path in tree_paths(crate):
        relative = path.relative_to(crate.tree).as_posix()
        if path.is_symlink():
            raise CheckError(f"{path.relative_to(REPO)} is a symbolic link")
        if relative in crate.ours:
            continue
        files[relative] = File(path.read_bytes(), os.access(path, os.X_OK))
    for own in crate.ours:
        if not (crate.tree / own).is_file():
            raise CheckError(f"{crate.tree.relative_to(REPO)}/{own} (listed in `ours`) is missing")
    return files


def write_files(root: Path, files: dict[str, File]) -> None:
    for path, file in files.items():
        target = root / path
        target.parent.mkdir(parents=True, exist_ok=True)
        target.write_bytes(file.data)
        target.chmod(0o755 if file.executable else 0o644)


def read_files(root: Path) -> dict[str, File]:
    return {
        p.relative_to(root).as_posix(): File(p.read_bytes(), os.access(p, os.X_OK))
        for p in sorted(root.rglob("*"))
        if p.is_file() and ".git" not in p.relative_to(root).parts
    }


def git(args: list[str], cwd: Path, ok_codes: tuple[int, ...] = (0,)) -> str:
    result = subprocess.run(["git", *args], cwd=cwd, env=GIT_ENV, capture_output=True)
    if result.returncode not in ok_codes:
        raise CheckError(
            f"`git {' '.join(args)}` failed:\n{result.stderr.decode(errors='replace').strip()}"
        )
    return result.stdout.decode("utf-8")


def make_diff(crate: Crate, published: dict[str, File], tree: dict[str, File]) -> str:
    """The diff published -> tree, with a note on top (which `git apply` skips)."""
    with tempfile.TemporaryDirectory(prefix=f"guppy-diff-{crate.name}-") as scratch:
        root = Path(scratch)
        old, new = crate.published_dir, crate.name
        write_files(root / old, published)
        write_files(root / new, tree)
        body = git(["diff", *DIFF_OPTIONS, old, new], cwd=root, ok_codes=(0, 1))
    # The `index <blob>..<blob>` lines name git objects of a scratch directory; they carry
    # nothing a reader or `git apply` needs.
    body = "".join(
        line
        for line in body.splitlines(keepends=True)
        if not re.match(r"^index [0-9a-f]+\.\.[0-9a-f]+( [0-7]+)?$", line)
    )
    note = (
        f"{crate.name} {crate.version} as published (the .crate's SHA-256 is pinned in\n"
        f"patches/published.toml, its vendored files are listed there) -> patches/{crate.name},\n"
        f"the changes described in patches/{crate.name}/GUPPY_PATCH.md.\n"
        "Written and checked by tests/patches/check.py; apply with `git apply -p1` in the\n"
        "unpacked published crate.\n"
        "\n"
    )
    return note + body


def compare(crate: Crate, expected: dict[str, File], tree: dict[str, File]) -> list[str]:
    problems = []
    where = crate.tree.relative_to(REPO)
    for path in sorted(expected.keys() - tree.keys()):
        problems.append(f"{where}/{path}: missing (the published crate plus the diff has it)")
    for path in sorted(tree.keys() - expected.keys()):
        problems.append(
            f"{where}/{path}: neither the published crate plus the diff nor listed in `ours`"
        )
    for path in sorted(expected.keys() & tree.keys()):
        if expected[path].data != tree[path].data:
            problems.append(f"{where}/{path}: differs from the published crate plus the diff")
        elif expected[path].executable != tree[path].executable:
            problems.append(f"{where}/{path}: executable bit differs")
    return problems


def check_crate(crate: Crate, write: bool) -> None:
    published = vendored_published(crate, published_crate(crate))
    tree = tree_files(crate)
    canonical = make_diff(crate, published, tree)
    diff_name = crate.diff.relative_to(REPO)
    if write:
        crate.diff.write_text(canonical)
        print(f"   wrote {diff_name}")
    if not crate.diff.is_file():
        raise CheckError(f"{diff_name} does not exist (tests/patches/check.py --write)")

    # 3: the published files plus the diff, by `git apply`, against the tree.
    with tempfile.TemporaryDirectory(prefix=f"guppy-apply-{crate.name}-") as scratch:
        root = Path(scratch)
        write_files(root, published)
        git(["init", "--quiet"], cwd=root)
        git(["apply", "-p1", "--whitespace=nowarn", str(crate.diff)], cwd=root)
        applied = read_files(root)
    problems = compare(crate, applied, tree)

    # 4: the diff is the canonical one.
    if crate.diff.read_text() != canonical:
        problems.append(
            f"{diff_name} is not the diff of the published crate and "
            f"{crate.tree.relative_to(REPO)} (edited by hand, or the tree changed: "
            "after changing the tree, tests/patches/check.py --write)"
        )
    if problems:
        shown = problems[:20] + ([f"... and {len(problems) - 20} more"] if len(problems) > 20 else [])
        raise CheckError(f"{crate.name}:\n  " + "\n  ".join(shown))

    changed = sum(1 for line in canonical.splitlines() if line.startswith("diff --git "))
    added = sum(
        1 for line in canonical.splitlines() if line.startswith("+") and not line.startswith("+++")
    )
    removed = sum(
        1 for line in canonical.splitlines() if line.startswith("-") and not line.startswith("---")
    )
    print(
        f"   {crate.name} {crate.version}: {len(tree)} files = published (SHA-256 "
        f"{crate.sha256[:12]}...) + {diff_name} ({changed} files, +{added} -{removed})"
    )


def main() -> int:
    parser = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    parser.add_argument(
        "--write",
        action="store_true",
        help="write patches/<crate>.diff from patches/<crate>/ first, then check",
    )
    parser.add_argument("crates", nargs="*", help="only these crates (default: all pinned)")
    args = parser.parse_args()
    sys.stdout.reconfigure(line_buffering=True)
    try:
        crates = load_pins()
        unknown = set(args.crates) - {c.name for c in crates}
        if unknown:
            raise CheckError(f"not in {PINS.relative_to(REPO)}: {', '.join(sorted(unknown))}")
        for crate in crates:
            if not args.crates or crate.name in args.crates:
                check_crate(crate, args.write)
    except CheckError as e:
        print(f"patch check FAILED: {e}", file=sys.stderr)
        return 1
    return 0


if __name__ == "__main__":
    sys.exit(main())
