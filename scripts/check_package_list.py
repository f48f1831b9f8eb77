#!/usr/bin/env python3
"""Checks that debian-packages.txt pulls in every Debian package the build uses.

Collects the system headers the compiler read (the *.d dependency files of a CMake build folder)
and the shared libraries the built programs load (ldd), finds the Debian package that owns each
(dpkg -S), and fails naming every file whose package is neither in the list nor among the
(recursive) Depends / Pre-Depends of the packages in it. What was installed by hand, or came in
as a Recommends, does not count: a fresh machine would not have it.
"""
import argparse
import os
import re
import subprocess
import sys


def listed_packages(path):
    with open(path) as f:
        return [l.split("#")[0].strip() for l in f if l.split("#")[0].strip()]


def installed_graph():
    """package -> list of alternatives groups [[a, b], [c]], and virtual name -> providers."""
    out = subprocess.run(
        ["dpkg-query", "-W", "-f=${db:Status-Status}\t${Package}\t${Depends}, ${Pre-Depends}\t${Provides}\n"],
        capture_output=True, text=True, check=True).stdout
    deps, provides = {}, {}
    for line in out.splitlines():
        status, pkg, depends, prov = (line.split("\t") + ["", "", "", ""])[:4]
        if status != "installed":
            continue
        groups = []
        for group in depends.split(","):
            alts = [re.sub(r"[\s(:].*", "", a.strip()) for a in group.split("|")]
            alts = [a for a in alts if a]
            if alts:
                groups.append(alts)
        deps[pkg] = groups
        for p in prov.split(","):
            name = re.sub(r"[\s(:].*", "", p.strip())
            if name:
                provides.setdefault(name, []).append(pkg)
    return deps, provides


def closure(roots, deps, provides):
    seen, todo = set(), list(roots)
    while todo:
        pkg = todo.pop()
        if pkg in seen:
            continue
        seen.add(pkg)
        for alts in deps.get(pkg, []):
            # apt installs the first alternative that is satisfiable; count every installed one.
            for a in alts:
                for real in ([a] if a in deps else []) + provides.get(a, []):
                    todo.append(real)
    return seen


def used_files(build_dir):
    headers, programs = set(), set()
    for dirpath, _, names in os.walk(build_dir):
        for n in names:
            path = os.path.join(dirpath, n)
            if n.endswith(".d") and ".dir" in dirpath:
                with open(path, errors="replace") as f:
                    for tok in f.read().replace("\\\n", " ").split():
                        if tok.startswith("/usr/") and not tok.endswith(":"):
                            headers.add(os.path.realpath(tok))
    return headers


def loaded_libraries(binaries):
    libs = set()
    for b in binaries:
        out = subprocess.run(["ldd", b], capture_output=True, text=True).stdout
        for m in re.finditer(r"=>\s+(/\S+)", out):
            if "/.ws/" not in m.group(1):
                libs.add(os.path.realpath(m.group(1)))
    return libs


def owners(paths):
    """path -> package, through dpkg -S (which knows paths as installed: /usr/lib and /lib)."""
    result = {}
    paths = sorted(paths)
    for i in range(0, len(paths), 500):
        chunk = paths[i:i + 500]
        queries = []
        for p in chunk:
            queries.append(p)
            if p.startswith("/usr/lib/") or p.startswith("/usr/bin/"):
                queries.append(p[len("/usr"):])  # merged /usr: dpkg may record /lib/...
        out = subprocess.run(["dpkg", "-S"] + queries, capture_output=True, text=True).stdout
        for line in out.splitlines():
            pkgs, _, path = line.partition(": ")
            if not path:
                continue
            path = path.strip()
            key = path if path in chunk else "/usr" + path
            result.setdefault(key, pkgs.split(",")[0].split(":")[0].strip())
    return result


def main():
    parser = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    parser.add_argument("build_dir", help="CMake build folder of the package (with its *.d files)")
    parser.add_argument("package_list", help="debian-packages.txt")
    parser.add_argument("binaries", nargs="*", help="built programs and libraries whose ldd to check")
    args = parser.parse_args()
    if not os.path.isdir(args.build_dir):
        print(f"check_package_list: no build folder '{args.build_dir}'", file=sys.stderr)
        return 2

    listed = listed_packages(args.package_list)
    deps, provides = installed_graph()
    missing_listed = [p for p in listed if p not in deps]
    if missing_listed:
        print("listed but not installed (run make deps): " + " ".join(missing_listed))
        return 1
    pulled_in = closure(listed, deps, provides)

    files = used_files(args.build_dir) | loaded_libraries(args.binaries)
    if not files:
        print("check_package_list: found no used system files; is the build folder right?", file=sys.stderr)
        return 2
    owner = owners(files)
    problems = []
    for path in sorted(files):
        pkg = owner.get(path)
        if pkg is None:
            continue  # not from a package (generated, or /usr/local): not ours to judge
        if pkg not in pulled_in:
            problems.append(f"{path} comes from '{pkg}', which {os.path.basename(args.package_list)} does not pull in")
    print(f"{len(files)} system files used, from {len(set(owner.values()))} packages; "
          f"{len(listed)} listed packages pull in {len(pulled_in)}")
    for p in problems:
        print("MISSING:", p)
    return 1 if problems else 0


if __name__ == "__main__":
    sys.exit(main())
