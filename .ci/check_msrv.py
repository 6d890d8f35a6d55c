"""Checks that the crate's rust-version is at least every dependency's rust-version.

We cannot install an older toolchain here, so the declared minimum is checked against the
minimums the dependency tree itself declares: a newer one anywhere makes ours a false claim.
"""
import json
import subprocess
import sys


def parse(v):
    return tuple(int(x) for x in (v.split(".") + ["0", "0"])[:3])


meta = json.loads(
    subprocess.check_output(
        ["cargo", "metadata", "--format-version", "1", "--locked", "--all-features"], text=True
    )
)
ours = next(
    p
    for p in meta["packages"]
    if p["id"] in meta["workspace_members"] and p["name"] == "coverage-control"
)
declared = parse(ours["rust_version"])
resolve = {n["id"]: n for n in meta["resolve"]["nodes"]}


def normal_deps(pid, seen):
    """Packages reachable through normal (non-dev, non-build) dependency edges."""
    for dep in resolve[pid]["deps"]:
        kinds = {k["kind"] for k in dep["dep_kinds"]}
        if None in kinds and dep["pkg"] not in seen:
            seen.add(dep["pkg"])
            normal_deps(dep["pkg"], seen)
    return seen


needed = normal_deps(ours["id"], set())
worst = []
for p in meta["packages"]:
    if p["id"] in needed and p.get("rust_version"):
        if parse(p["rust_version"]) > declared:
            worst.append(f'{p["name"]} {p["version"]} needs {p["rust_version"]}')
if worst:
    print(f'rust-version {ours["rust_version"]} is too low:', *worst, sep="\n  ")
    sys.exit(1)
print(f'rust-version {ours["rust_version"]}: ok for {len(needed)} dependencies')
